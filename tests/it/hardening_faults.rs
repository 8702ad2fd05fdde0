//! Faults around the `nosecap node` binary, over real DDS on loopback:
//! - participants, subscribers and publishers that come and go during a run do not disturb it:
//!   a steady subscriber receives every step in order, every command of a passing participant
//!   is answered, and the node serves the next command;
//! - the node killed (SIGKILL) mid-run and restarted: the transient-local `clearance_status`
//!   tells late joiners where things stand before (the final phase of the last run, or the
//!   running separation) and after (the new node's IDLE), and the new node serves commands;
//!   SIGTERM mid-run stops it cleanly (exit 0);
//! - recording (`nosecap node --record DIR`): SIGTERM leaves a complete bag the `rosbags`
//!   reader opens; SIGKILL leaves one `nosecap bag recover` restores up to its last chunk; a
//!   full disk is reported and the node keeps publishing.

use crate::support::bags::{rosbags_try_read, MSG_DIR};
use crate::support::dds::*;
use crate::support::process::*;
use nosecap::msgs::geometry_msgs::PoseStamped;
use nosecap::msgs::nosecap_msgs::{BoosterState, ClearanceStatus, SeparationCommand};
use ros2_client::qos::Durability;
use ros2_client::Subscription;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Duration;

const T: Duration = Duration::from_secs(30);

fn is_final(m: &ClearanceStatus) -> bool {
    matches!(
        m.phase,
        ClearanceStatus::CLEARED | ClearanceStatus::CONTACT | ClearanceStatus::REJECTED
    )
}

fn long_command(id: u32, duration_s: f64) -> SeparationCommand {
    SeparationCommand {
        duration: duration_s,
        ..run0464_command(id, true)
    }
}

fn status_qos() -> ros2_client::QosProfile {
    reliable(1000, Durability::TransientLocal)
}

/// What a new subscriber in a new participant (reliable, transient local, keep last 1, as a
/// late `ros2 topic echo` of a latched topic) holds once the writer's history has arrived: the
/// current phase. (RustDDS trims a writer's history to its depth only every few seconds, so a
/// deeper reader may also receive older statuses first; and a new reader in a participant that
/// already had one on the topic also gets what that participant's cache holds, including
/// samples of a writer that has died: hence a participant of its own.)
async fn late_join(domain: u16, name: &str) -> ClearanceStatus {
    let mut peer = Peer::new(domain, name);
    let sub: Subscription<ClearanceStatus> =
        peer.subscription("/clearance_status", reliable(1, Durability::TransientLocal));
    let mut last = collect_until(&sub, T, |s| !s.is_empty()).await[0].clone();
    tokio::time::sleep(Duration::from_millis(500)).await;
    while let Ok(Some((m, _))) = sub.take() {
        last = m;
    }
    last
}

fn log_text(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_default()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore = "needs a network namespace"]
async fn endpoints_that_come_and_go_mid_run_do_not_disturb_it() {
    require_netns();
    let domain = domain();
    let tmp = tempfile::tempdir().unwrap();
    let log = tmp.path().join("node.log");
    let mut node = spawn_node(domain, &["-p", "time_scale:=1.0"], &log);
    // A 12 s run (3072 steps at 2^-8 s) in real time, and participants that come and go during
    // its first 6 s: a joiner takes a second or more to be matched on a loaded machine, and the
    // last one's command must still find the run going (answered busy).
    const RUN_S: f64 = 12.0;
    const CHURN: Duration = Duration::from_secs(6);
    let steps = (RUN_S * 256.0) as usize;
    let mut peer = Peer::new(domain, "steady");
    let booster = peer.publisher::<BoosterState>("/booster_state", best_effort(10));
    let commands = peer
        .publisher::<SeparationCommand>("/separation_command", reliable(10, Durability::Volatile));
    let status = peer.subscription::<ClearanceStatus>("/clearance_status", status_qos());
    let poses = peer.subscription::<PoseStamped>("/cap_pose", reliable(4000, Durability::Volatile));
    peer.wait_matched(&commands, "separation_command").await;
    peer.wait_matched(&booster, "booster_state").await;
    peer.wait_publisher(&poses, "cap_pose").await;
    let booster_task = keep_booster_coming(booster);
    wait_booster_held(&commands, &status, 900..1000).await;

    commands.publish(long_command(1, RUN_S)).unwrap();
    let pose_reader = tokio::spawn(async move {
        collect_until(&poses, Duration::from_secs(90), |p| p.len() > steps).await
    });

    // Meanwhile: participants that join with readers of every output and a command writer,
    // send a command (answered REJECTED busy), and leave; and, in one participant, readers
    // created and dropped every 20 ms.
    let mut churn = Peer::new(domain, "churn");
    let mut churn_ids = Vec::new();
    let t0 = tokio::time::Instant::now();
    let mut k = 0u32;
    while t0.elapsed() < CHURN {
        k += 1;
        let mut passer = Peer::new(domain, &format!("passer_{k}"));
        let _p: Subscription<PoseStamped> =
            passer.subscription("/cap_pose", reliable(10, Durability::Volatile));
        let _s: Subscription<ClearanceStatus> =
            passer.subscription("/clearance_status", status_qos());
        let _t: Subscription<nosecap::msgs::tf2_msgs::TFMessage> =
            passer.subscription("/tf", reliable(10, Durability::Volatile));
        let w = passer.publisher::<SeparationCommand>(
            "/separation_command",
            reliable(10, Durability::Volatile),
        );
        passer.wait_matched(&w, "separation_command (passer)").await;
        let id = 100 + k;
        w.publish(run0464_command(id, true)).unwrap();
        churn_ids.push(id);
        for _ in 0..5 {
            let s: Subscription<PoseStamped> =
                churn.subscription("/cap_pose", reliable(10, Durability::Volatile));
            tokio::time::sleep(Duration::from_millis(20)).await;
            drop(s);
        }
        // Stay until the answer is out (a writer deleted before delivery loses its sample).
        let answered = collect_until(&status, T, |s| {
            s.iter().any(|m| m.command_id == id && is_final(m))
        })
        .await;
        assert!(answered.iter().any(|m| m.command_id == id
            && m.phase == ClearanceStatus::REJECTED
            && m.detail.starts_with("busy")));
        drop(passer);
    }
    assert!(k >= 3, "only {k} participants came and went during the run");

    let p = pose_reader.await.unwrap();
    assert_eq!(
        p.len(),
        steps + 1,
        "the steady subscriber received every step"
    );
    let stamps: Vec<i64> = p.iter().map(|p| p.header.stamp.to_nanos()).collect();
    assert!(
        stamps.windows(2).all(|w| w[1] - w[0] == 3_906_250),
        "steps in order, none missing: {stamps:?}"
    );
    let st = collect_until(&status, T, |s| {
        s.iter().any(|m| m.command_id == 1 && is_final(m))
    })
    .await;
    let last = st.iter().rev().find(|m| m.command_id == 1).unwrap();
    assert_eq!(last.phase, ClearanceStatus::CLEARED, "{last:?}");
    assert_eq!(last.elapsed, RUN_S);

    // And the next command is served.
    commands.publish(run0464_command(2, false)).unwrap();
    let st = collect_until(&status, T, |s| {
        s.iter().any(|m| m.command_id == 2 && is_final(m))
    })
    .await;
    let last = st.iter().rev().find(|m| m.command_id == 2).unwrap();
    assert_eq!(last.phase, ClearanceStatus::CONTACT, "{last:?}");
    println!(
        "{k} participants joined and left during a {RUN_S} s run ({} command writers, {} \
         reader creations and deletions); {} of {} steps received in order",
        churn_ids.len(),
        k * 5 + k * 3,
        p.len(),
        steps + 1
    );
    booster_task.abort();
    assert_eq!(terminate(&mut node), Some(0), "{}", log_text(&log));
    assert!(!log_text(&log).contains("panicked"));
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore = "needs a network namespace"]
async fn a_restarted_node_tells_late_joiners_where_things_stand() {
    require_netns();
    let domain = domain();
    let tmp = tempfile::tempdir().unwrap();
    let log = tmp.path().join("node.log");
    let args = ["-p", "time_scale:=1.0"];
    let mut node = spawn_node(domain, &args, &log);
    let mut peer = Peer::new(domain, "upstream");
    let booster = peer.publisher::<BoosterState>("/booster_state", best_effort(10));
    let commands = peer
        .publisher::<SeparationCommand>("/separation_command", reliable(10, Durability::Volatile));
    let status = peer.subscription::<ClearanceStatus>("/clearance_status", status_qos());
    peer.wait_matched(&commands, "separation_command").await;
    peer.wait_matched(&booster, "booster_state").await;
    let booster_task = keep_booster_coming(booster);
    wait_booster_held(&commands, &status, 900..1000).await;

    // A finished run: a late joiner sees its final phase.
    commands.publish(long_command(1, 0.5)).unwrap();
    collect_until(&status, T, |s| {
        s.iter().any(|m| m.command_id == 1 && is_final(m))
    })
    .await;
    let l = late_join(domain, "late_1").await;
    assert_eq!(
        (l.phase, l.command_id),
        (ClearanceStatus::CLEARED, 1),
        "{l:?}"
    );

    // A running separation: a late joiner sees SEPARATING with its id.
    commands.publish(long_command(2, 30.0)).unwrap();
    collect_until(&status, T, |s| {
        s.iter()
            .any(|m| m.command_id == 2 && m.phase == ClearanceStatus::SEPARATING && m.elapsed > 0.5)
    })
    .await;
    let l = late_join(domain, "late_2").await;
    assert_eq!(
        (l.phase, l.command_id),
        (ClearanceStatus::SEPARATING, 2),
        "{l:?}"
    );
    assert!(l.elapsed > 0.5);

    // Killed mid-run (no chance to say anything) and restarted.
    node.kill().unwrap();
    node.wait().unwrap();
    let log2 = tmp.path().join("node2.log");
    let mut node = spawn_node(domain, &args, &log2);
    // The steady subscriber and a late joiner both hear the new node's IDLE.
    let st = collect_until(&status, T, |s| {
        s.iter().any(|m| m.phase == ClearanceStatus::IDLE)
    })
    .await;
    let idle = st
        .iter()
        .find(|m| m.phase == ClearanceStatus::IDLE)
        .unwrap();
    assert_eq!(idle.command_id, 0);
    assert!(
        !st.iter().any(|m| m.command_id == 2 && is_final(m)),
        "the interrupted run has no final phase"
    );
    let l = late_join(domain, "late_3").await;
    assert_eq!(l.phase, ClearanceStatus::IDLE, "{l:?}");
    // The new node serves the sequence on.
    tokio::time::sleep(Duration::from_millis(300)).await;
    commands.publish(long_command(3, 0.5)).unwrap();
    let st = collect_until(&status, T, |s| {
        s.iter().any(|m| m.command_id == 3 && is_final(m))
    })
    .await;
    let last = st.iter().rev().find(|m| m.command_id == 3).unwrap();
    assert_eq!(last.phase, ClearanceStatus::CLEARED, "{last:?}");

    // SIGTERM mid-run: a clean stop.
    commands.publish(long_command(4, 30.0)).unwrap();
    collect_until(&status, T, |s| {
        s.iter()
            .any(|m| m.command_id == 4 && m.phase == ClearanceStatus::SEPARATING)
    })
    .await;
    let t = std::time::Instant::now();
    assert_eq!(terminate(&mut node), Some(0), "{}", log_text(&log2));
    println!("SIGTERM mid-run: exit 0 after {:?}", t.elapsed());
    booster_task.abort();
    for l in [&log, &log2] {
        assert!(!log_text(l).contains("panicked"), "{}", log_text(l));
    }
}

// ---------------------------------------------------------------------------------------------
// Recording

/// `nosecap node --record DIR` exists in this build.
fn node_records() -> bool {
    let o = Command::new(env!("CARGO_BIN_EXE_nosecap"))
        .args(["node", "--help"])
        .output()
        .unwrap();
    String::from_utf8_lossy(&o.stdout).contains("--record")
}

fn rosbags_read(bag: &Path) -> Result<serde_json::Value, String> {
    rosbags_try_read(bag, &["--msg-dir", MSG_DIR, "--max-per-topic", "0"])
}

/// Message counts per topic as the rosbags reader reports them.
fn rosbags_counts(v: &serde_json::Value) -> std::collections::BTreeMap<String, u64> {
    let mut m = std::collections::BTreeMap::new();
    if let Some(topics) = v.get("topics").and_then(|t| t.as_object()) {
        for (name, t) in topics {
            m.insert(
                name.clone(),
                t.get("count").and_then(|c| c.as_u64()).unwrap_or(0),
            );
        }
    }
    m
}

/// The `/clearance_status` messages of a bag, in order, as (command id, phase, elapsed bits),
/// read by the project's reader; and the bag's message count per topic.
type StatusKey = (u32, u8, u64);

fn bag_statuses(bag: &Path) -> (Vec<StatusKey>, std::collections::BTreeMap<String, u64>) {
    let mut r = nosecap::bag::BagReader::open(bag).unwrap();
    let names: Vec<String> = r.topics().iter().map(|t| t.name.clone()).collect();
    let mut counts = std::collections::BTreeMap::new();
    let mut st = Vec::new();
    for m in r.messages() {
        let m = m.unwrap();
        *counts.entry(names[m.topic].clone()).or_default() += 1;
        if names[m.topic] == "/clearance_status" {
            let s: ClearanceStatus = nosecap::msgs::decode(&m.data).unwrap();
            st.push((s.command_id, s.phase, s.elapsed.to_bits()));
        }
    }
    (st, counts)
}

fn key(s: &ClearanceStatus) -> StatusKey {
    (s.command_id, s.phase, s.elapsed.to_bits())
}

/// Run a recording node, send `runs` short separations (each answered), then stop it with
/// `signal`; returns (bag dir, every status received live, in order, the node's log).
async fn record_and_stop(
    domain: u16,
    dir: &Path,
    runs: u32,
    signal: &str,
) -> (PathBuf, Vec<ClearanceStatus>, String) {
    let bag = dir.join("rec");
    let log = dir.join("node.log");
    let out = std::fs::File::create(&log).unwrap();
    let mut node = KillOnDrop(
        Command::new(env!("CARGO_BIN_EXE_nosecap"))
            .arg("node")
            .arg("--record")
            .arg(&bag)
            .args(["--ros-args", "-p", "time_scale:=0.0"])
            .env("ROS_DOMAIN_ID", domain.to_string())
            .env("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
            .stdout(std::process::Stdio::from(out.try_clone().unwrap()))
            .stderr(std::process::Stdio::from(out))
            .spawn()
            .unwrap(),
    );
    let mut peer = Peer::new(domain, "recorder_test");
    let Io {
        booster,
        commands,
        status,
    } = peer.io().await;
    let mut got = collect_until(&status, T, |s| !s.is_empty()).await;
    let booster_task = keep_booster_coming(booster);
    tokio::time::sleep(Duration::from_millis(300)).await;
    for id in 1..=runs {
        commands.publish(run0464_command(id, id % 2 == 0)).unwrap();
        got.extend(
            collect_until(&status, T, |s| {
                s.iter().any(|m| m.command_id == id && is_final(m))
            })
            .await,
        );
    }
    booster_task.abort();
    tokio::time::sleep(Duration::from_millis(200)).await;
    let _ = Command::new("kill")
        .args([signal, &node.id().to_string()])
        .status();
    let code = node.wait().unwrap();
    let text = log_text(&log);
    if signal == "-TERM" {
        assert_eq!(code.code(), Some(0), "{text}");
    }
    (bag, got, text)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore = "needs a network namespace"]
async fn sigterm_while_recording_leaves_a_complete_bag() {
    require_netns();
    assert!(node_records(), "`nosecap node --help` lists no --record");
    let tmp = tempfile::tempdir().unwrap();
    let runs = 6u32;
    let (bag, live, log) = record_and_stop(domain(), tmp.path(), runs, "-TERM").await;
    let v = rosbags_read(&bag).unwrap_or_else(|e| panic!("rosbags refuses the bag: {e}\n{log}"));
    let counts = rosbags_counts(&v);
    let (recorded, ours) = bag_statuses(&bag);
    assert_eq!(counts, ours, "rosbags and nosecap count the same messages");
    // Nothing lost: the bag holds every status the live subscriber received, in the same
    // order: IDLE, then per run the 42 statuses of steps 0..=41 (the last CLEARED/CONTACT).
    let live: Vec<_> = live.iter().map(key).collect();
    assert_eq!(
        recorded, live,
        "the recorded statuses are the ones published"
    );
    assert_eq!(recorded.len() as u32, 1 + 42 * runs);
    assert_eq!(
        counts.get("/separation_command"),
        Some(&u64::from(runs)),
        "{counts:?}"
    );
    assert_eq!(
        counts.get("/cap_pose"),
        Some(&u64::from(42 * runs)),
        "{counts:?}"
    );
    assert!(
        counts.get("/booster_state").copied().unwrap_or(0) > 0,
        "{counts:?}"
    );
    println!("SIGTERM while recording: {counts:?}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore = "needs a network namespace"]
async fn sigkill_while_recording_leaves_a_bag_recover_restores() {
    require_netns();
    assert!(node_records(), "`nosecap node --help` lists no --record");
    let tmp = tempfile::tempdir().unwrap();
    let (bag, live, log) = record_and_stop(domain(), tmp.path(), 40, "-KILL").await;
    let out = tmp.path().join("recovered");
    let o = Command::new(env!("CARGO_BIN_EXE_nosecap"))
        .args(["bag", "recover"])
        .arg(&bag)
        .arg(&out)
        .output()
        .unwrap();
    let report = String::from_utf8_lossy(&o.stdout).into_owned();
    assert!(
        o.status.success(),
        "{}\n{log}",
        String::from_utf8_lossy(&o.stderr)
    );
    let v = rosbags_read(&out).unwrap_or_else(|e| panic!("rosbags refuses the recovered bag: {e}"));
    let counts = rosbags_counts(&v);
    let (recorded, ours) = bag_statuses(&out);
    assert_eq!(counts, ours, "rosbags and nosecap count the same messages");
    // What survived is the beginning of what was published, without a gap.
    let live: Vec<_> = live.iter().map(key).collect();
    assert!(!recorded.is_empty(), "nothing recovered: {report}");
    assert_eq!(
        recorded[..],
        live[..recorded.len()],
        "the recovered statuses are a prefix"
    );
    println!(
        "SIGKILL while recording: {} of {} statuses recovered ({report}); {counts:?}",
        recorded.len(),
        live.len()
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore = "needs a network namespace"]
async fn a_full_disk_while_recording_is_reported_and_the_node_keeps_publishing() {
    require_netns();
    assert!(node_records(), "`nosecap node --help` lists no --record");
    // A 256 KiB tmpfs in a private mount namespace (the network namespace is this process's).
    let tmp = tempfile::tempdir().unwrap();
    let mnt = tmp.path().join("mnt");
    std::fs::create_dir(&mnt).unwrap();
    let log = tmp.path().join("node.log");
    let domain = domain();
    let script = format!(
        "mount -t tmpfs -o size=256k tmpfs {m} || exit 90; exec {bin} node --record {m}/bag \
         --ros-args -p time_scale:=0.0 > {log} 2>&1",
        m = mnt.display(),
        bin = env!("CARGO_BIN_EXE_nosecap"),
        log = log.display()
    );
    let mut node = KillOnDrop(
        Command::new("unshare")
            .args(["-m", "sh", "-c", &script])
            .env("ROS_DOMAIN_ID", domain.to_string())
            .env("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
            .spawn()
            .unwrap(),
    );
    let mut peer = Peer::new(domain, "disk_full_test");
    let booster = peer.publisher::<BoosterState>("/booster_state", best_effort(10));
    let commands = peer
        .publisher::<SeparationCommand>("/separation_command", reliable(10, Durability::Volatile));
    let status = peer.subscription::<ClearanceStatus>("/clearance_status", status_qos());
    peer.wait_matched(&commands, "separation_command").await;
    let booster_task = keep_booster_coming(booster);
    tokio::time::sleep(Duration::from_millis(300)).await;
    // Far more than 256 KiB of outputs (each run publishes 42 of every stream); every command
    // is answered, before and after the disk fills.
    let mut full_at = None;
    for id in 1..=60u32 {
        commands.publish(run0464_command(id, true)).unwrap();
        let st = collect_until(&status, T, |s| {
            s.iter().any(|m| m.command_id == id && is_final(m))
        })
        .await;
        let last = st.iter().rev().find(|m| m.command_id == id).unwrap();
        assert_eq!(last.phase, ClearanceStatus::CLEARED, "{last:?}");
        if full_at.is_none() && log_text(&log).contains("No space left on device") {
            full_at = Some(id);
        }
    }
    let text = log_text(&log);
    let full_at = full_at.unwrap_or_else(|| panic!("the disk never filled: {text}"));
    assert!(full_at < 50, "the disk filled only at command {full_at}");
    assert_eq!(
        text.matches("No space left on device").count(),
        1,
        "the full disk is logged once: {text}"
    );
    booster_task.abort();
    assert_eq!(terminate(&mut node), Some(0), "{text}");
    println!(
        "disk full (256 KiB tmpfs) at command {full_at}; commands {}..=60 answered after it",
        full_at + 1
    );
}
