//! Benchmark of the ROS 2 node over loopback DDS (run it with `benches/node_latency.sh`, which
//! builds in release and runs this inside a private network namespace).
//!
//! The node runs as its own process (`nosecap node`), a ros2-client peer in this process drives
//! it, and the figures are:
//! - command -> first `cap_pose` latency (time_scale 0), p50/p99/max;
//! - a full 0.16 s run (41 steps) at time_scale 0: command -> final status over DDS, and the
//!   engine alone (no DDS) in this process;
//! - real-time pacing error as the node measures it (its `/rosout` line at the end of each run)
//!   and as a subscriber sees it (pose arrival against t0 + k*step), and command -> first
//!   `cap_pose` at time_scale 1 (the same path as at time_scale 0 with no step computed and
//!   sent right behind it: the difference is what the rest of the run costs the first pose);
//! - `booster_state` at 10 kHz for 5 s: whether the node keeps up (the next command latches the
//!   last state sent) and its CPU while doing so;
//! - the node's CPU while idle;
//! - a plain ros2-client/RustDDS echo (`--relay`: this binary as a process of its own, on the
//!   same runtime layout as the node, taking `SeparationCommand` from `/relay_in` with the node's
//!   reader QoS and republishing it on `/relay_out` with the node's writer QoS), measured by the
//!   same peer interleaved with the node's command -> first `cap_pose`: the library's own round
//!   trip beside the node's;
//! - Cyclone DDS's C `ddsperf` ping/pong (Debian `cyclonedds-tools`), the floor of this machine,
//!   and Cyclone's Python round trip (tests/peers/cyclonedds_peer.py);
//! - after this binary, `benches/node_latency.sh` builds and runs a Fast DDS 2.9 C++ peer
//!   (`benches/fastdds`, Debian's `libfastrtps-dev`): one listener-driven Fast DDS client times a
//!   listener-driven Fast DDS echo (the same topics and QoS as the relay) and the node's
//!   command -> first `cap_pose` (the endpoints and messages of this peer), and their ratio;
//! - then `benches/node_latency.sh` runs `benches/rclpy_relay.py`: the peer users
//!   would write instead (an rclpy relay) beside the node's command -> first `cap_pose`, both
//!   timed from one rclpy client (ROS 2 Jazzy's wheels, `.ci/jazzy.sh`), and their ratio.
//!
//! - with `NODE_BENCH_PERF=1`, syscalls and context switches counted by `perf stat`
//!   (`raw_syscalls:sys_enter`, `context-switches`, every thread): in the node per command
//!   (less its idle rate) and in the relay per echo over 300 echoes back to back; counts, unlike
//!   times, stay comparable on a shared machine. `NODE_BENCH_NODE_EXE` runs another build of the
//!   node (before/after comparisons).
//!
//! Everything stays on loopback (ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST semantics on both ends).

use futures::StreamExt;
use nosecap::engine::{CommandOutcome, Engine};
use nosecap::msgs::geometry_msgs::PoseStamped;
use nosecap::msgs::nosecap_msgs::{BoosterState, CapState, ClearanceStatus, SeparationCommand};
use nosecap::msgs::RosMessage;
use nosecap::ros::dds::DdsEnv;
use nosecap::ros::params::NodeParams;
use ros2_client::qos::{Durability, History, Reliability, WhenFull};
use ros2_client::{
    Log, MessageTypeName, Name, Node, NodeName, NodeOptions, Publisher, QosProfile, Subscription,
};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

const DOMAIN: u16 = 77;

fn reliable(depth: usize, d: Durability) -> QosProfile {
    QosProfile::publisher_default()
        .reliability(Reliability::Reliable {
            when_full: WhenFull::Wait(Duration::from_millis(100)),
        })
        .durability(d)
        .history(History::KeepLast { depth })
}

fn type_name<T: RosMessage>() -> MessageTypeName {
    let p: Vec<&str> = T::TYPE_NAME.split('/').collect();
    MessageTypeName::new(p[0], p[2])
}

struct Peer {
    node: Node,
}

impl Peer {
    fn publisher<T: RosMessage>(&mut self, topic: &str, qos: QosProfile) -> Publisher<T> {
        let t = self
            .node
            .create_topic(&Name::parse(topic).unwrap(), type_name::<T>(), &qos)
            .unwrap();
        self.node.create_publisher(&t, Some(qos)).unwrap()
    }
    fn subscription<T: RosMessage>(&mut self, topic: &str, qos: QosProfile) -> Subscription<T> {
        let t = self
            .node
            .create_topic(&Name::parse(topic).unwrap(), type_name::<T>(), &qos)
            .unwrap();
        self.node.create_subscription(&t, Some(qos)).unwrap()
    }
}

fn pct(v: &mut [f64], q: f64) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    v[((v.len() - 1) as f64 * q).round() as usize]
}

fn summary(name: &str, unit: &str, v: &mut [f64]) {
    if v.is_empty() {
        println!("| {name} | no samples | | | |");
        return;
    }
    let n = v.len();
    let p50 = pct(v, 0.5);
    let p99 = pct(v, 0.99);
    let max = pct(v, 1.0);
    println!("| {name} | {p50:.1} {unit} | {p99:.1} {unit} | {max:.1} {unit} | {n} |");
}

/// CPU time (user + system) of a process, s.
fn cpu_s(pid: u32) -> f64 {
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).unwrap_or_default();
    let after = stat.rsplit_once(')').map(|(_, r)| r).unwrap_or("");
    let f: Vec<&str> = after.split_whitespace().collect();
    let ticks: f64 = f.get(11).and_then(|u| u.parse::<f64>().ok()).unwrap_or(0.0)
        + f.get(12).and_then(|s| s.parse::<f64>().ok()).unwrap_or(0.0);
    // Clock ticks per second: 100 on Linux.
    ticks / 100.0
}

fn spawn_node(time_scale: &str) -> Child {
    // NODE_BENCH_NODE_EXE: another build of the node (a before/after comparison of counts).
    let exe = std::env::var_os("NODE_BENCH_NODE_EXE")
        .unwrap_or_else(|| env!("CARGO_BIN_EXE_nosecap").into());
    Command::new(exe)
        .args([
            "node",
            "--ros-args",
            "-p",
            &format!("time_scale:={time_scale}"),
        ])
        .env("ROS_DOMAIN_ID", DOMAIN.to_string())
        .env("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
        .stdout(Stdio::null())
        .stderr(Stdio::inherit())
        .spawn()
        .expect("start nosecap node")
}

/// Stop the node with SIGTERM (a clean shutdown) and wait for it.
fn stop(child: &mut Child) {
    let _ = Command::new("kill")
        .args(["-TERM", &child.id().to_string()])
        .status();
    let end = Instant::now() + Duration::from_secs(10);
    while Instant::now() < end {
        if let Ok(Some(status)) = child.try_wait() {
            println!("| node stopped by SIGTERM | exit {status} | | | |");
            return;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    println!("| node stopped by SIGTERM | did not exit within 10 s (killed) | | | |");
    let _ = child.kill();
    let _ = child.wait();
}

fn booster(q: f64) -> BoosterState {
    BoosterState {
        dynamic_pressure: q,
        angle_of_attack: 80f64.to_radians(),
        air_density: 1.2255708292,
        gravity: 9.81456,
        ..Default::default()
    }
}

fn command(id: u32) -> SeparationCommand {
    SeparationCommand {
        id,
        delta_v: 23.1648,
        free_flight: true,
        ..Default::default()
    }
}

async fn wait<F: FnMut() -> bool>(what: &str, mut f: F) {
    let end = Instant::now() + Duration::from_secs(30);
    while !f() {
        assert!(Instant::now() < end, "{what} did not match within 30 s");
        tokio::time::sleep(Duration::from_millis(5)).await;
    }
}

fn is_final(s: &ClearanceStatus) -> bool {
    matches!(
        s.phase,
        ClearanceStatus::CLEARED | ClearanceStatus::CONTACT | ClearanceStatus::REJECTED
    )
}

/// The echo: what the node does with a command, minus the node (same runtime layout).
async fn relay() {
    let ctx = DdsEnv::localhost(DOMAIN).context().expect("participant");
    let node = ctx
        .new_node(
            NodeName::new("/", "relay").unwrap(),
            NodeOptions::new().enable_rosout(false),
        )
        .unwrap();
    let mut peer = Peer { node };
    let spinner = peer.node.spinner().unwrap();
    tokio::spawn(async move {
        let _ = spinner.spin().await;
    });
    let input = peer.subscription::<SeparationCommand>(
        "/relay_in",
        nosecap::ros::qos::of(&nosecap::engine::topics::SEPARATION_COMMAND),
    );
    let output = peer.publisher::<SeparationCommand>(
        "/relay_out",
        nosecap::ros::qos::of(&nosecap::engine::topics::CAP_POSE),
    );
    let stream = input.async_stream();
    futures::pin_mut!(stream);
    while let Some(m) = stream.next().await {
        if let Ok((c, _)) = m {
            let _ = output.publish(c);
        }
    }
}

/// Context switches (voluntary and not) of every thread of process `pid` so far: each is a
/// thread going to sleep or being woken, the cost a round trip pays per hop between threads.
fn ctx_switches(pid: u32) -> u64 {
    let Ok(tasks) = std::fs::read_dir(format!("/proc/{pid}/task")) else {
        return 0;
    };
    tasks
        .flatten()
        .map(|t| {
            std::fs::read_to_string(t.path().join("status"))
                .unwrap_or_default()
                .lines()
                .filter(|l| l.contains("ctxt_switches:"))
                .filter_map(|l| l.split_whitespace().nth(1)?.parse::<u64>().ok())
                .sum::<u64>()
        })
        .sum()
}

fn spawn_relay() -> Child {
    Command::new(std::env::current_exe().expect("own path"))
        .arg("--relay")
        .env("ROS_DOMAIN_ID", DOMAIN.to_string())
        .stdout(Stdio::null())
        .stderr(Stdio::inherit())
        .spawn()
        .expect("start the relay")
}

/// `perf stat` counting syscalls (`raw_syscalls:sys_enter`) and context switches on every
/// thread of a process, from `start` until `stop` (`NODE_BENCH_PERF=1`; needs `perf` and
/// tracefs). The counts, not times, are what a shared machine leaves comparable.
struct PerfCount {
    child: Child,
    out: std::path::PathBuf,
    started: Instant,
}

impl PerfCount {
    fn start(pid: u32, tag: &str) -> Option<PerfCount> {
        let out = std::env::temp_dir().join(format!("node_latency_perf_{tag}_{pid}.csv"));
        let child = Command::new("perf")
            .args([
                "stat",
                "-x,",
                "-e",
                "raw_syscalls:sys_enter,context-switches",
                "-p",
            ])
            .arg(pid.to_string())
            .arg("-o")
            .arg(&out)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .ok()?;
        // perf attaches in a few ms; do not count its start-up as part of the interval.
        std::thread::sleep(Duration::from_millis(200));
        Some(PerfCount {
            child,
            out,
            started: Instant::now(),
        })
    }

    /// (syscalls, context switches, seconds counted).
    fn stop(mut self) -> Option<(f64, f64, f64)> {
        let secs = self.started.elapsed().as_secs_f64();
        // SAFETY: kill(2) on our own child's pid.
        unsafe { libc::kill(self.child.id() as libc::pid_t, libc::SIGINT) };
        let _ = self.child.wait();
        let text = std::fs::read_to_string(&self.out).ok()?;
        let _ = std::fs::remove_file(&self.out);
        let count = |event: &str| -> Option<f64> {
            text.lines()
                .find(|l| l.contains(event))?
                .split(',')
                .next()?
                .parse()
                .ok()
        };
        Some((count("raw_syscalls")?, count("context-switches")?, secs))
    }
}

/// Counts per event: the busy interval's counts less the idle rate over its length.
fn per_event(busy: (f64, f64, f64), idle: (f64, f64, f64), events: u32) -> (f64, f64) {
    let n = f64::from(events.max(1));
    let scale = busy.2 / idle.2;
    ((busy.0 - idle.0 * scale) / n, (busy.1 - idle.1 * scale) / n)
}

/// Cyclone's C `ddsperf` ping/pong on loopback for `secs` s: the medians of its per-second
/// round-trip p50 and p99, in us, and its sample count.
fn ddsperf(secs: u32) -> Result<(f64, f64, u64, f64), String> {
    let uri = "<CycloneDDS><Domain id=\"any\"><General><Interfaces><NetworkInterface name=\"lo\" multicast=\"true\"/></Interfaces></General></Domain></CycloneDDS>";
    let mut pong = Command::new("ddsperf")
        .args(["-D", &(secs + 2).to_string(), "pong"])
        .env("CYCLONEDDS_URI", uri)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .map_err(|e| format!("ddsperf not found ({e}): apt-get install cyclonedds-tools"))?;
    std::thread::sleep(Duration::from_millis(500));
    let cs0 = ctx_switches(pong.id());
    let ping = Command::new("ddsperf")
        .args(["-D", &secs.to_string(), "ping", "1000Hz"])
        .env("CYCLONEDDS_URI", uri)
        .output()
        .map_err(|e| e.to_string())?;
    let cs = ctx_switches(pong.id()).saturating_sub(cs0);
    let _ = pong.wait();
    let text = String::from_utf8_lossy(&ping.stdout);
    let (mut p50, mut p99, mut cnt) = (Vec::new(), Vec::new(), 0u64);
    let num = |l: &str, key: &str| -> Option<f64> {
        l.split(key)
            .nth(1)?
            .split_whitespace()
            .next()?
            .trim_end_matches("us")
            .parse()
            .ok()
    };
    // Lines: "[pid] T  vm:peer size 12 mean Xus min Xus 50% Xus 90% Xus 99% Xus max Xus cnt N"
    for l in text.lines().filter(|l| l.contains(" 50% ")) {
        if let (Some(a), Some(b)) = (num(l, " 50% "), num(l, " 99% ")) {
            p50.push(a);
            p99.push(b);
            cnt += num(l, " cnt ").unwrap_or(0.0) as u64;
        }
    }
    if p50.is_empty() {
        return Err(format!("no round trips in its output: {text}"));
    }
    Ok((
        pct(&mut p50, 0.5),
        pct(&mut p99, 0.5),
        cnt,
        cs as f64 / cnt.max(1) as f64,
    ))
}

#[tokio::main(flavor = "multi_thread", worker_threads = 2)]
async fn main() {
    if std::env::args().any(|a| a == "--relay") {
        relay().await;
        return;
    }
    // `cargo test --all-targets` runs this binary without `--bench`: nothing to do then.
    if !std::env::args().any(|a| a == "--bench") {
        println!("node_latency: a benchmark, not run in test mode (nor its ddsperf, Fast DDS C++ and rclpy parts); run benches/node_latency.sh (or cargo bench --bench node_latency inside a network namespace)");
        return;
    }
    let only_lo = std::fs::read_to_string("/proc/net/dev")
        .map(|t| t.lines().skip(2).all(|l| l.trim_start().starts_with("lo:")))
        .unwrap_or(false);
    if !only_lo {
        eprintln!("node_latency: run inside a private network namespace (benches/node_latency.sh)");
        std::process::exit(2);
    }
    let runs: u32 = std::env::var("NODE_BENCH_RUNS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(200);
    println!(
        "# nosecap node benchmark (loopback DDS, release build, {} CPUs)",
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(0)
    );
    println!();
    println!("| measure | p50 | p99 | max | samples |");
    println!("|---|---|---|---|---|");

    // Engine alone: one 0.16 s run (41 steps) with every output message built.
    {
        let p = NodeParams::default().engine;
        let mut v = Vec::new();
        for i in 0..2000u32 {
            let mut e = Engine::new();
            e.booster_state(booster(9576.051797));
            let t = Instant::now();
            let CommandOutcome::Accepted(_) = e.command(&p, &command(i), Default::default()) else {
                panic!("not accepted")
            };
            while let Some(r) = e.step(Default::default()) {
                std::hint::black_box(r.ok());
            }
            v.push(t.elapsed().as_secs_f64() * 1e6);
        }
        summary(
            "full 0.16 s run, engine and messages only (no DDS)",
            "us",
            &mut v,
        );
    }

    let ctx = DdsEnv::localhost(DOMAIN).context().expect("participant");
    let node = ctx
        .new_node(
            NodeName::new("/", "bench").unwrap(),
            NodeOptions::new().enable_rosout(false),
        )
        .unwrap();
    let mut peer = Peer { node };
    let spinner = peer.node.spinner().unwrap();
    tokio::spawn(async move {
        let _ = spinner.spin().await;
    });
    let be = QosProfile::publisher_default()
        .reliability(Reliability::BestEffort)
        .history(History::KeepLast { depth: 10 });
    let booster_pub = peer.publisher::<BoosterState>("/booster_state", be);
    let cmd_pub = peer
        .publisher::<SeparationCommand>("/separation_command", reliable(10, Durability::Volatile));
    let status_sub = peer.subscription::<ClearanceStatus>(
        "/clearance_status",
        reliable(100, Durability::TransientLocal),
    );
    let pose_sub =
        peer.subscription::<PoseStamped>("/cap_pose", reliable(100, Durability::Volatile));
    let state_sub =
        peer.subscription::<CapState>("/cap_state", reliable(100, Durability::Volatile));
    let rosout_qos = reliable(1000, Durability::TransientLocal);
    let rosout_t = peer
        .node
        .create_topic(
            &Name::parse("/rosout").unwrap(),
            MessageTypeName::new("rcl_interfaces", "Log"),
            &rosout_qos,
        )
        .unwrap();
    let rosout = peer
        .node
        .create_subscription::<Log>(&rosout_t, Some(rosout_qos))
        .unwrap();

    let relay_in =
        peer.publisher::<SeparationCommand>("/relay_in", reliable(10, Durability::Volatile));
    let relay_out =
        peer.subscription::<SeparationCommand>("/relay_out", reliable(100, Durability::Volatile));

    // ---- time_scale 0: latency and full-run time over DDS ----
    let mut relay_child = spawn_relay();
    let mut child = spawn_node("0.0");
    wait("relay_in", || {
        relay_in.get_subscription_count(&peer.node) > 0
    })
    .await;
    wait("relay_out", || {
        relay_out.get_publisher_count(&peer.node) > 0
    })
    .await;
    wait("separation_command", || {
        cmd_pub.get_subscription_count(&peer.node) > 0
    })
    .await;
    wait("booster_state", || {
        booster_pub.get_subscription_count(&peer.node) > 0
    })
    .await;
    wait("cap_pose", || pose_sub.get_publisher_count(&peer.node) > 0).await;
    wait("clearance_status", || {
        status_sub.get_publisher_count(&peer.node) > 0
    })
    .await;
    tokio::time::sleep(Duration::from_millis(500)).await;
    for _ in 0..5 {
        booster_pub.publish(booster(9576.051797)).unwrap();
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
    let mut first_pose = Vec::new();
    // Each command's send time (ms from the first) beside its two figures, for a look at when
    // the slow ones happen (`NODE_BENCH_SAMPLES=<file>`).
    let mut sent_at = Vec::new();
    let bench_t0 = Instant::now();
    // The same moment on CLOCK_MONOTONIC (what `Instant` reads on Linux), s: lines the
    // samples up with a trace taken with that clock (`perf record -k mono`).
    let bench_t0_mono = {
        let mut ts = libc::timespec {
            tv_sec: 0,
            tv_nsec: 0,
        };
        // SAFETY: clock_gettime writes into the timespec it is given.
        unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
        ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9
    };
    let mut full_run = Vec::new();
    let mut echo = Vec::new();
    let mut relay_switches = 0u64;
    let counting = std::env::var("NODE_BENCH_PERF").as_deref() == Ok("1");
    let mut back_to_back = None;
    // The node over the interleaved loop, less its idle rate (3 s counted before the loop). The
    // relay is counted in its own phase below: over this loop it also reads the node's
    // multicast traffic (every participant on the host gets it), which is no part of an echo.
    let idle_count = counting
        .then(|| {
            let n = PerfCount::start(child.id(), "node_idle");
            std::thread::sleep(Duration::from_secs(3));
            n.and_then(PerfCount::stop)
        })
        .flatten();
    let busy_count = counting
        .then(|| PerfCount::start(child.id(), "node"))
        .flatten();
    {
        let poses = pose_sub.async_stream();
        let statuses = status_sub.async_stream();
        let echoes = relay_out.async_stream();
        futures::pin_mut!(poses, statuses, echoes);
        while let Ok(Some(_)) =
            tokio::time::timeout(Duration::from_millis(200), statuses.next()).await
        {}
        for id in 1..=runs {
            let t = Instant::now();
            sent_at.push(t.duration_since(bench_t0).as_secs_f64() * 1e3);
            cmd_pub.publish(command(id)).unwrap();
            let _ = tokio::time::timeout(Duration::from_secs(5), poses.next())
                .await
                .expect("first pose");
            first_pose.push(t.elapsed().as_secs_f64() * 1e6);
            loop {
                let s = tokio::time::timeout(Duration::from_secs(5), statuses.next())
                    .await
                    .expect("status");
                if let Some(Ok((s, _))) = s {
                    if s.command_id == id && is_final(&s) {
                        break;
                    }
                }
            }
            full_run.push(t.elapsed().as_secs_f64() * 1e3);
            while let Ok(Some(_)) =
                tokio::time::timeout(Duration::from_millis(20), poses.next()).await
            {}
            // The plain echo, right after (same peer, same moment's machine load).
            let cs0 = ctx_switches(relay_child.id());
            let t = Instant::now();
            relay_in.publish(command(id)).unwrap();
            echo_of(&mut echoes, id).await;
            echo.push(t.elapsed().as_secs_f64() * 1e6);
            relay_switches += ctx_switches(relay_child.id()).saturating_sub(cs0);
            tokio::time::sleep(Duration::from_millis(5)).await;
        }
        // NODE_BENCH_PERF=1: echoes back to back, the relay alone counted (no idle time in
        // the interval to subtract).
        if counting {
            let n = 300u32;
            let count = PerfCount::start(relay_child.id(), "relay_back_to_back");
            for id in runs + 1..=runs + n {
                relay_in.publish(command(id)).unwrap();
                echo_of(&mut echoes, id).await;
            }
            back_to_back = count
                .and_then(PerfCount::stop)
                .map(|(sys, cs, _)| (sys / f64::from(n), cs / f64::from(n)));
        }
    }
    let node_counts = busy_count
        .and_then(PerfCount::stop)
        .zip(idle_count)
        .map(|(b, i)| per_event(b, i, runs));
    stop(&mut relay_child);
    if let Ok(path) = std::env::var("NODE_BENCH_SAMPLES") {
        let rows: String = sent_at
            .iter()
            .zip(first_pose.iter().zip(&echo))
            .map(|(t, (p, e))| format!("{t:.3} {p:.1} {e:.1}\n"))
            .collect();
        std::fs::write(&path, format!("# sent_ms first_cap_pose_us echo_us (sent_ms from CLOCK_MONOTONIC {bench_t0_mono:.6} s)\n{rows}"))
            .expect("write NODE_BENCH_SAMPLES");
    }
    let echo_p50 = pct(&mut echo.clone(), 0.5);
    let pose_p50 = pct(&mut first_pose.clone(), 0.5);
    let floor = ddsperf(10);
    summary(
        "ros2-client/RustDDS echo round trip (relay process, same QoS and peer)",
        "us",
        &mut echo,
    );
    println!(
        "| thread context switches in the relay per echo | {:.1} | | | |",
        relay_switches as f64 / f64::from(runs.max(1))
    );
    if let Some((sys, cs)) = back_to_back {
        println!("| perf stat: syscalls / context switches in the relay per echo, 300 back to back | {sys:.1} / {cs:.2} | | | |");
    }
    if counting {
        match node_counts {
            Some((sys, cs)) => println!("| perf stat: syscalls / context switches in the node per command (a 41-step run at time_scale 0) | {sys:.1} / {cs:.2} | | | |"),
            None => println!("| perf stat: syscalls / context switches in the node | not counted (perf stat failed) | | | |"),
        }
        if back_to_back.is_none() {
            println!("| perf stat: syscalls / context switches in the relay | not counted (perf stat failed) | | | |");
        }
    }
    match &floor {
        Ok((p50, p99, n, cs)) => println!(
            "| Cyclone DDS C round trip (ddsperf ping/pong 1 kHz, 10 s; medians of its per-second percentiles) | {p50:.1} us | {p99:.1} us | | {n} |\n| thread context switches in ddsperf pong per round trip | {cs:.1} | | | |"
        ),
        Err(e) => println!("| Cyclone DDS C round trip (ddsperf) | not run: {e} | | | |"),
    }
    println!(
        "| command -> first cap_pose p50 / echo round trip p50 | {:.2}x | | | |",
        pose_p50 / echo_p50
    );
    if let Ok((c50, _, _, _)) = floor {
        println!(
            "| echo round trip p50 / Cyclone C round trip p50 | {:.2}x | | | |",
            echo_p50 / c50
        );
    }
    summary(
        "command -> first cap_pose (time_scale 0)",
        "us",
        &mut first_pose,
    );
    summary(
        "full 0.16 s run over DDS, command -> final status (time_scale 0)",
        "ms",
        &mut full_run,
    );

    // ---- booster_state at 10 kHz for 5 s ----
    let cpu0 = cpu_s(child.id());
    let t0 = Instant::now();
    let n = 50_000u32;
    let period = Duration::from_micros(100);
    let mut late_max = Duration::ZERO;
    for i in 0..n {
        let due = t0 + period * i;
        let now = Instant::now();
        if due > now {
            std::thread::sleep(due - now);
        } else {
            late_max = late_max.max(now - due);
        }
        booster_pub
            .publish(booster(9000.0 + f64::from(i) * 0.01))
            .unwrap();
    }
    let sent_for = t0.elapsed().as_secs_f64();
    let cpu_stream = (cpu_s(child.id()) - cpu0) / sent_for;
    let last_q = 9000.0 + f64::from(n - 1) * 0.01;
    // The next command latches the last state sent (no backlog): its first CapState is the one
    // the engine gives for that state.
    let expected_qa = {
        let mut e = Engine::new();
        e.booster_state(booster(last_q));
        match e.command(
            &NodeParams::default().engine,
            &command(runs + 1),
            Default::default(),
        ) {
            CommandOutcome::Accepted(first) => first.messages.cap_state.dynamic_pressure_area,
            _ => f64::NAN,
        }
    };
    let t = Instant::now();
    cmd_pub.publish(command(runs + 1)).unwrap();
    let mut latched = None;
    {
        let states = state_sub.async_stream();
        futures::pin_mut!(states);
        while let Ok(Some(Ok((s, _)))) =
            tokio::time::timeout(Duration::from_secs(5), states.next()).await
        {
            if s.command_id == runs + 1 {
                latched = Some((s.dynamic_pressure_area, t.elapsed()));
                break;
            }
        }
    }
    let (qa, after) = latched.expect("a CapState for the command after the stream");
    println!(
        "| booster_state at 10 kHz for {sent_for:.2} s ({n} messages, publisher late by at most {:.2} ms) | {} | first cap_state {:.2} ms after the command | node CPU {:.1} % of one core | |",
        late_max.as_secs_f64() * 1e3,
        if qa == expected_qa {
            format!("the next command latched the last state sent (q = {last_q:.2} Pa): no backlog")
        } else {
            format!("BACKLOG: latched q*A = {qa} N, the last state gives {expected_qa} N")
        },
        after.as_secs_f64() * 1e3,
        cpu_stream * 100.0
    );

    // ---- idle CPU ----
    tokio::time::sleep(Duration::from_secs(1)).await;
    let c0 = cpu_s(child.id());
    tokio::time::sleep(Duration::from_secs(10)).await;
    let idle = (cpu_s(child.id()) - c0) / 10.0;
    println!(
        "| node CPU while idle (10 s) | {:.2} % of one core | | | |",
        idle * 100.0
    );
    stop(&mut child);
    wait("the first node to leave", || {
        cmd_pub.get_subscription_count(&peer.node) == 0
    })
    .await;

    // ---- real-time pacing (time_scale 1) ----
    let mut child = spawn_node("1.0");
    wait("separation_command", || {
        cmd_pub.get_subscription_count(&peer.node) > 0
    })
    .await;
    wait("cap_pose", || pose_sub.get_publisher_count(&peer.node) > 0).await;
    tokio::time::sleep(Duration::from_millis(500)).await;
    for _ in 0..5 {
        booster_pub.publish(booster(9576.051797)).unwrap();
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
    let pacing_runs = (runs / 10).max(20);
    let mut node_p99 = Vec::new();
    let mut node_max = Vec::new();
    let mut node_p50 = Vec::new();
    let mut seen_err = Vec::new();
    let mut paced_first = Vec::new();
    {
        let logs = rosout.async_stream();
        let poses = pose_sub.async_stream();
        futures::pin_mut!(logs, poses);
        while let Ok(Some(_)) = tokio::time::timeout(Duration::from_millis(200), poses.next()).await
        {
        }
        for id in 0..pacing_runs {
            let cid = 100_000 + id;
            let sent = Instant::now();
            cmd_pub.publish(command(cid)).unwrap();
            let mut arrivals = Vec::new();
            while arrivals.len() < 42 {
                match tokio::time::timeout(Duration::from_secs(5), poses.next()).await {
                    Ok(Some(Ok(_))) => arrivals.push(Instant::now()),
                    _ => break,
                }
            }
            if let Some(a0) = arrivals.first() {
                paced_first.push((*a0 - sent).as_secs_f64() * 1e6);
                for (k, a) in arrivals.iter().enumerate() {
                    let due = *a0 + Duration::from_nanos(3_906_250 * k as u64);
                    let e = if *a >= due {
                        (*a - due).as_secs_f64()
                    } else {
                        -(due - *a).as_secs_f64()
                    };
                    seen_err.push(e * 1e6);
                }
            }
            // The node's own line: "... pacing error p50 X us, p99 Y us, max Z us over 41 steps".
            let end = Instant::now() + Duration::from_secs(5);
            while Instant::now() < end {
                let Ok(Some(Ok((l, _)))) =
                    tokio::time::timeout(Duration::from_secs(5), logs.next()).await
                else {
                    break;
                };
                let m = l.get_msg();
                if m.contains(&format!("separation {cid} ")) && m.contains("pacing error") {
                    let num = |key: &str| -> f64 {
                        m.split(key)
                            .nth(1)
                            .and_then(|r| r.split_whitespace().next())
                            .and_then(|x| x.parse().ok())
                            .unwrap_or(f64::NAN)
                    };
                    node_p50.push(num("p50 "));
                    node_p99.push(num("p99 "));
                    node_max.push(num("max "));
                    break;
                }
            }
        }
    }
    let within_1ms = node_max.iter().filter(|m| **m <= 1000.0).count();
    println!(
        "| real-time runs whose every step was within 1 ms of its deadline (node's own measure) | {within_1ms} of {} runs ({} steps each) | | | |",
        node_max.len(),
        41
    );
    summary(
        "real-time pacing error per run, node's own p50 (time_scale 1)",
        "us",
        &mut node_p50,
    );
    summary(
        "real-time pacing error per run, node's own p99 (time_scale 1)",
        "us",
        &mut node_p99,
    );
    summary(
        "real-time pacing error per run, node's own max (time_scale 1)",
        "us",
        &mut node_max,
    );
    summary(
        "command -> first cap_pose at time_scale 1 (no step right behind it)",
        "us",
        &mut paced_first,
    );
    summary(
        "pose arrival vs t0 + k*step at the subscriber (includes DDS jitter)",
        "us",
        &mut seen_err,
    );
    stop(&mut child);

    // ---- Cyclone DDS's own round trip ----
    let script = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/peers/cyclonedds_peer.py"
    );
    let uri = "<CycloneDDS><Domain id=\"any\"><General><Interfaces><NetworkInterface name=\"lo\" multicast=\"true\"/></Interfaces></General><Discovery><ParticipantIndex>auto</ParticipantIndex><Peers><Peer address=\"127.0.0.1\"/></Peers></Discovery></Domain></CycloneDDS>";
    match Command::new(std::env::var("PYTHON").unwrap_or_else(|_| "python3".into()))
        .args([script, "roundtrip", "--domain", "78", "--count", "1000"])
        .env("CYCLONEDDS_URI", uri)
        .output()
    {
        Ok(o) if o.status.success() => {
            let line = String::from_utf8_lossy(&o.stdout);
            let v: serde_json::Value =
                serde_json::from_str(line.lines().last().unwrap_or("{}")).unwrap_or_default();
            println!(
                "| Cyclone DDS round trip (Python ping -> pong -> ping, reliable, loopback) | {:.1} us | {:.1} us | {:.1} us | {} |",
                v["p50_us"].as_f64().unwrap_or(f64::NAN),
                v["p99_us"].as_f64().unwrap_or(f64::NAN),
                v["max_us"].as_f64().unwrap_or(f64::NAN),
                v["samples"]
            );
        }
        Ok(o) => println!(
            "| Cyclone DDS round trip | failed: {} | | | |",
            String::from_utf8_lossy(&o.stderr)
                .lines()
                .last()
                .unwrap_or("")
        ),
        Err(e) => println!("| Cyclone DDS round trip | not run: {e} | | | |"),
    }
}

/// Wait for the relay's echo of command `id` (earlier samples are skipped).
async fn echo_of<S, E, I>(echoes: &mut S, id: u32)
where
    S: futures::Stream<Item = Result<(SeparationCommand, I), E>> + Unpin,
{
    loop {
        match tokio::time::timeout(Duration::from_secs(5), echoes.next()).await {
            Ok(Some(Ok((c, _)))) if c.id == id => break,
            Ok(Some(_)) => continue,
            _ => panic!("no echo of {id} from the relay"),
        }
    }
}
