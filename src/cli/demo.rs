//! `nosecap demo`: the node and an upstream booster simulation in one process, over loopback DDS.
//!
//! The upstream side publishes run 0464's booster state (80 deg, 200 lb/ft^2, gamma 0, no pitch
//! rate, 0.002378 slug/ft^3, 32.2 ft/s^2) and two separation commands (DV 76 ft/s): the
//! rocket-sled test (no afterbody) and the flight case (afterbody present). It prints what the node
//! publishes the way `ros2 topic echo` does (YAML documents separated by `---`), then how to do
//! the same from a ROS 2 Jazzy shell. Discovery is limited to this host
//! (`ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST` semantics) unless `--discovery-range` says
//! otherwise; the domain is `ROS_DOMAIN_ID` (0 when unset).

use super::node::{external_lib_logs, shutdown_signal};
use super::InputError;
use crate::config::builtin_case;
use crate::engine::topics;
use crate::model::Outcome;
use crate::msgs::geometry_msgs::PoseStamped;
use crate::msgs::nosecap_msgs::{BoosterState, ClearanceStatus, ContactEvent, SeparationCommand};
use crate::ros::dds::{DdsEnv, DiscoveryRange};
use crate::ros::log::Console;
use crate::ros::node::{publisher, subscription, NodeSetup};
use crate::ros::{args as ros_args, qos};
use anyhow::Context as _;
use futures::StreamExt;
use ros2_client::{Node, NodeName, NodeOptions, Publisher, Subscription};
use serde::Serialize;
use std::time::Duration;

/// Discovery range of the demo's participants.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Range {
    /// This host only (the default: nothing is sent to another machine).
    Localhost,
    /// The local subnet (multicast on every interface), for ROS 2 tools on other machines.
    Subnet,
}

/// Arguments of `nosecap demo`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Pacing of the node: 1 = real time, N = N times faster, 0 = as fast as possible.
    #[arg(long, default_value_t = 1.0)]
    pub time_scale: f64,
    /// Print every Nth cap_pose (the first and the last always; 0 = only those).
    #[arg(long, default_value_t = 8)]
    pub every: u64,
    /// After the scenario keep the node running (for `ros2 topic echo`, RViz) until Ctrl-C.
    #[arg(long)]
    pub keep_running: bool,
    /// Discovery range (default: this host only).
    #[arg(long, value_enum, default_value_t = Range::Localhost)]
    pub discovery_range: Range,
    /// Hide the node's own log lines (they go to stderr).
    #[arg(long)]
    pub quiet: bool,
}

fn yaml<T: Serialize>(topic: &str, m: &T) -> String {
    let body = serde_yaml_ng::to_string(m).unwrap_or_else(|e| format!("# cannot print: {e}\n"));
    format!("# {topic}\n{body}---")
}

/// Run 0464's booster state and command as the demo publishes them, from the built-in
/// `config/cases/run0464_sled.toml` (80 deg, 200 lb/ft^2, 0.002378 slug/ft^3, 32.2 ft/s^2,
/// DV 76 ft/s in SI; the proximity case has the same conditions).
fn run0464() -> anyhow::Result<(BoosterState, SeparationCommand)> {
    let case = builtin_case("run0464_sled").context("the built-in case run0464_sled")?;
    let (mut b, c) = crate::engine::inputs_for(&case.conditions);
    b.header.frame_id = "booster".into();
    Ok((b, c))
}

/// The demo's side of the exchange, as an upstream booster simulation: its publishers of
/// booster state and commands, and the subscriptions that watch the node's answers.
struct Upstream {
    node: Node,
    booster: Publisher<BoosterState>,
    command: Publisher<SeparationCommand>,
    status: Subscription<ClearanceStatus>,
    pose: Subscription<PoseStamped>,
    contact: Subscription<ContactEvent>,
}

async fn wait_for(what: &str, mut matched: impl FnMut() -> bool) -> anyhow::Result<()> {
    let deadline = tokio::time::Instant::now() + Duration::from_secs(20);
    while !matched() {
        if tokio::time::Instant::now() > deadline {
            anyhow::bail!(
                "DDS discovery over loopback did not complete for {what} within 20 s \
                 (is the loopback interface up? `ip link show lo`)"
            );
        }
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
    Ok(())
}

/// One separation: send the command, print phases and poses until the final status.
async fn separation(
    d: &Upstream,
    id: u32,
    free_flight: bool,
    every: u64,
) -> anyhow::Result<(ClearanceStatus, Option<ContactEvent>)> {
    let mut cmd = SeparationCommand {
        id,
        free_flight,
        ..run0464()?.1
    };
    cmd.header.stamp =
        crate::msgs::builtin_interfaces::Time::from_nanos(crate::ros::time::system_now_ns());
    println!(
        "{}",
        yaml("/separation_command (published by the demo driver)", &cmd)
    );
    d.command
        .publish(cmd)
        .map_err(|e| anyhow::anyhow!("cannot publish the command: {e}"))?;
    let status = d.status.async_stream();
    let pose = d.pose.async_stream();
    let contact = d.contact.async_stream();
    futures::pin_mut!(status, pose, contact);
    let mut last_phase = None;
    let mut poses = Vec::new();
    let mut contact_seen = None;
    let deadline = tokio::time::Instant::now() + Duration::from_secs(120);
    loop {
        tokio::select! {
            s = status.next() => {
                let Some(Ok((s, _))) = s else { continue };
                if s.command_id != id {
                    continue;
                }
                if last_phase != Some(s.phase) {
                    println!("{}", yaml(&topics::CLEARANCE_STATUS.default_name(), &s));
                    last_phase = Some(s.phase);
                }
                if matches!(s.phase, ClearanceStatus::CLEARED | ClearanceStatus::CONTACT | ClearanceStatus::REJECTED) {
                    // Drain the poses still in flight, then report.
                    let end = tokio::time::Instant::now() + Duration::from_millis(200);
                    while let Ok(Some(Ok((p, _)))) = tokio::time::timeout_at(end, pose.next()).await {
                        poses.push(p);
                    }
                    if let Some(p) = poses.last() {
                        println!("{}", yaml(&format!("/cap_pose (the last, {} received)", poses.len()), p));
                    }
                    return Ok((s, contact_seen));
                }
            }
            p = pose.next() => {
                let Some(Ok((p, _))) = p else { continue };
                let k = poses.len() as u64;
                if k == 0 || (every > 0 && k.is_multiple_of(every)) {
                    println!("{}", yaml(&format!("/cap_pose (step {k})"), &p));
                }
                poses.push(p);
            }
            c = contact.next() => {
                let Some(Ok((c, _))) = c else { continue };
                if c.command_id == id {
                    println!("{}", yaml(&topics::CONTACT_EVENT.default_name(), &c));
                    contact_seen = Some(c);
                }
            }
            _ = tokio::time::sleep_until(deadline) => anyhow::bail!("no final status for command {id} within 120 s"),
        }
    }
}

fn phase(p: u8) -> &'static str {
    ClearanceStatus::phase_name(p)
}

/// How to do the same from a ROS 2 Jazzy shell, with the demo's own booster state and command.
fn how_to(b: &BoosterState, c: &SeparationCommand) -> String {
    format!(
        r#"
# The same from ROS 2 Jazzy (nosecap_msgs built with colcon as the README's quick start does,
# the clone in ws/src/nosecap and a link ws/src/nosecap_msgs -> nosecap/msg):
#   colcon build --packages-select nosecap_msgs nosecap --cargo-args --release
#   source install/setup.bash
#   export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST      # keep it on this machine
#   nosecap node --ros-args -p time_scale:=1.0          # terminal 1 (or: nosecap demo --keep-running)
#   ros2 topic echo /clearance_status                   # terminal 2: a late echo sees the current phase
#   ros2 topic echo /cap_pose
#   ros2 topic pub --once -w 1 /booster_state nosecap_msgs/msg/BoosterState \
#     "{{dynamic_pressure: {:.2}, angle_of_attack: {:.7}, air_density: {:.7}, gravity: {}}}"
#   ros2 topic pub --once -w 1 /separation_command nosecap_msgs/msg/SeparationCommand \
#     "{{id: 1, delta_v: {}, free_flight: true}}"
#   ros2 param list /nosecap;  ros2 param set /nosecap time_scale 0.0
#   ros2 bag record /cap_pose /cap_state /clearance_status /contact_event /tf /tf_static
#   rviz2   # fixed frame 'booster'; add TF and MarkerArray on /markers
"#,
        b.dynamic_pressure, b.angle_of_attack, b.air_density, b.gravity, c.delta_v
    )
}

/// Run `nosecap demo`.
pub fn run(args: Args) -> anyhow::Result<u8> {
    if !(args.time_scale.is_finite() && args.time_scale >= 0.0) {
        return Err(InputError(format!(
            "--time-scale {}: must be 0 (as fast as possible) or a positive factor",
            args.time_scale
        ))
        .into());
    }
    let mut env = DdsEnv::from_env().map_err(|e| InputError(e.to_string()))?;
    for note in &env.notes {
        eprintln!("[WARN] {note}");
    }
    env.range = match args.discovery_range {
        Range::Localhost => DiscoveryRange::Localhost,
        Range::Subnet => DiscoveryRange::Subnet,
    };
    // ros2-client logs an error for every match-count query before discovery completes.
    external_lib_logs(true, &["ros2_client::node"]);
    let argv = vec![
        "--ros-args".to_string(),
        "-p".into(),
        format!("time_scale:={:?}", args.time_scale),
    ];
    let parsed = ros_args::parse(&argv).map_err(|e| InputError(e.to_string()))?;
    let mut setup = NodeSetup::from_ros_args(&parsed.ros).map_err(|e| InputError(e.to_string()))?;
    setup.console = if args.quiet {
        Console::Off
    } else {
        Console::Stderr
    };
    let rt = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .context("cannot start the async runtime")?;
    rt.block_on(demo(args, env, setup))
}

async fn demo(args: Args, env: DdsEnv, setup: NodeSetup) -> anyhow::Result<u8> {
    println!(
        "# nosecap demo: the node and a scenario driver over loopback DDS ({}, time_scale {})",
        env.describe(),
        args.time_scale
    );
    println!("# run 0464: alpha 80 deg, q 200 lb/ft^2, DV 76 ft/s, gamma 0, no pitch rate; sled, then afterbody");
    let node_ctx = env
        .context()
        .map_err(|e| anyhow::anyhow!("cannot create the node's DDS participant: {e}"))?;
    let (stop_tx, stop_rx) = tokio::sync::oneshot::channel::<()>();
    let node_task = tokio::spawn(crate::ros::run(node_ctx, setup, async {
        let _ = stop_rx.await;
    }));

    let ctx = env
        .context()
        .map_err(|e| anyhow::anyhow!("cannot create the driver's DDS participant: {e}"))?;
    let mut node = ctx
        .new_node(
            NodeName::new("/", "nosecap_demo_driver").map_err(|e| anyhow::anyhow!("{e}"))?,
            NodeOptions::new().enable_rosout(false),
        )
        .map_err(|e| anyhow::anyhow!("cannot create the driver node: {e}"))?;
    let spinner = node.spinner().map_err(|e| anyhow::anyhow!("{e}"))?;
    tokio::spawn(async move {
        let _ = spinner.spin().await;
    });
    let status_qos = ros2_client::QosProfile::publisher_default()
        .durability(ros2_client::qos::Durability::TransientLocal)
        .history(ros2_client::qos::History::KeepLast { depth: 100 });
    let d = Upstream {
        booster: publisher(
            &mut node,
            &topics::BOOSTER_STATE.default_name(),
            qos::of(&topics::BOOSTER_STATE),
        )?,
        command: publisher(
            &mut node,
            &topics::SEPARATION_COMMAND.default_name(),
            qos::of(&topics::SEPARATION_COMMAND),
        )?,
        status: subscription(
            &mut node,
            &topics::CLEARANCE_STATUS.default_name(),
            status_qos,
        )?,
        pose: subscription(
            &mut node,
            &topics::CAP_POSE.default_name(),
            qos::of(&topics::CAP_POSE).history(ros2_client::qos::History::KeepLast { depth: 100 }),
        )?,
        contact: subscription(
            &mut node,
            &topics::CONTACT_EVENT.default_name(),
            qos::of(&topics::CONTACT_EVENT),
        )?,
        node,
    };
    wait_for(&topics::SEPARATION_COMMAND.default_name(), || {
        d.command.get_subscription_count(&d.node) > 0
    })
    .await?;
    wait_for(&topics::BOOSTER_STATE.default_name(), || {
        d.booster.get_subscription_count(&d.node) > 0
    })
    .await?;
    wait_for(&topics::CLEARANCE_STATUS.default_name(), || {
        d.status.get_publisher_count(&d.node) > 0
    })
    .await?;
    wait_for(&topics::CAP_POSE.default_name(), || {
        d.pose.get_publisher_count(&d.node) > 0
    })
    .await?;

    let (mut b, c) = run0464()?;
    b.header.stamp =
        crate::msgs::builtin_interfaces::Time::from_nanos(crate::ros::time::system_now_ns());
    println!(
        "{}",
        yaml("/booster_state (published by the demo driver)", &b)
    );
    for _ in 0..5 {
        let _ = d.booster.publish(b.clone());
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    // Let the IDLE status (transient local) arrive first.
    tokio::time::sleep(Duration::from_millis(100)).await;
    while let Ok(Some(_)) = d.status.take() {}

    let mut ok = true;
    let mut lines = Vec::new();
    for (id, free_flight, case) in [
        (1u32, true, "run0464_sled"),
        (2, false, "run0464_proximity"),
    ] {
        let (fin, contact) = separation(&d, id, free_flight, args.every).await?;
        let want = builtin_case(case)
            .context("built-in case")?
            .run()
            .map_err(|e| anyhow::anyhow!("{e}"))?;
        let want_phase = match want.outcome {
            Outcome::Cleared => ClearanceStatus::CLEARED,
            Outcome::Contact => ClearanceStatus::CONTACT,
        };
        let agrees = fin.phase == want_phase && fin.min_clearance == want.min_clearance_m;
        ok &= agrees;
        let mode = if free_flight {
            "sled (no afterbody)"
        } else {
            "afterbody present"
        };
        let mut line = format!(
            "# separation {id}, {mode}: {} at {:.6} s, min clearance {:.4} m",
            phase(fin.phase),
            fin.elapsed,
            fin.min_clearance
        );
        if let Some(c) = contact {
            line.push_str(&format!(
                ", contact of the {} at {:.6} s, {:.4} m up the pack side",
                c.point_name, c.elapsed, c.distance_up_pack
            ));
        }
        line.push_str(if agrees {
            " (same as `nosecap simulate`)"
        } else {
            " (DIFFERS from `nosecap simulate`)"
        });
        lines.push(line);
    }
    for l in &lines {
        println!("{l}");
    }
    print!("{}", how_to(&b, &c));
    if args.keep_running {
        println!(
            "# the node keeps running (domain {}); Ctrl-C to stop",
            env.domain_id
        );
        shutdown_signal()
            .context("cannot install the SIGINT/SIGTERM handlers")?
            .await;
    }
    let _ = stop_tx.send(());
    match tokio::time::timeout(Duration::from_secs(5), node_task).await {
        Ok(Ok(r)) => r?,
        Ok(Err(e)) => anyhow::bail!("the node task failed: {e}"),
        Err(_) => anyhow::bail!("the node did not stop within 5 s"),
    }
    Ok(if ok { 0 } else { 1 })
}
