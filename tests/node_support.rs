//! Shared by the `node_*` tests (included with `#[path]`): run the node in-process on a
//! loopback-only DDS domain and talk to it with a second ros2-client participant.
//!
//! DDS traffic must stay on this machine: the tests use `ROS_AUTOMATIC_DISCOVERY_RANGE`
//! LOCALHOST semantics and expect to run inside a private network namespace (`unshare -n`, as
//! `.ci/run` does). Outside one, and not in CI, they skip with a message.
#![allow(dead_code)]

use futures::StreamExt;
use nosecap::msgs::nosecap_msgs::{BoosterState, SeparationCommand};
use nosecap::msgs::RosMessage;
use nosecap::ros::{args, dds::DdsEnv, NodeSetup};
use ros2_client::qos::{Durability, History, Reliability, WhenFull};
use ros2_client::{
    Context, MessageTypeName, Name, Node, NodeName, NodeOptions, Publisher, QosProfile,
    Subscription,
};
use serde::{de::DeserializeOwned, Serialize};
use std::time::Duration;
use tokio::sync::oneshot;
use tokio::task::JoinHandle;

/// Whether DDS tests may run here: inside a network namespace with only `lo`, or in CI.
pub fn dds_allowed(test: &str) -> bool {
    // /proc/net/dev lists the interfaces of this process's network namespace.
    let only_lo = std::fs::read_to_string("/proc/net/dev")
        .map(|t| {
            t.lines()
                .skip(2)
                .filter_map(|l| l.split(':').next())
                .all(|name| name.trim() == "lo")
        })
        .unwrap_or(false);
    if only_lo || std::env::var("CI").is_ok_and(|v| v == "true") {
        return true;
    }
    eprintln!(
        "SKIPPED {test}: DDS tests run only inside a private network namespace (only 'lo'), \
         e.g. unshare -n sh -c 'ip link set lo up; ip link set lo multicast on; \
         ip route add 224.0.0.0/4 dev lo; cargo test --test <name>', or with CI=true"
    );
    false
}

/// A node running in this process.
pub struct RunningNode {
    stop: Option<oneshot::Sender<()>>,
    handle: Option<JoinHandle<Result<(), nosecap::ros::NodeError>>>,
}

impl RunningNode {
    pub async fn stop(mut self) {
        if let Some(s) = self.stop.take() {
            let _ = s.send(());
        }
        if let Some(h) = self.handle.take() {
            let r = tokio::time::timeout(Duration::from_secs(10), h)
                .await
                .expect("node stops within 10 s");
            r.expect("node task").expect("node ran without error");
        }
    }
}

/// The node setup for a ROS command line (`--ros-args ...`), logs off the console.
pub fn setup(ros_args: &[&str]) -> NodeSetup {
    let argv: Vec<String> = ros_args.iter().map(|s| s.to_string()).collect();
    let parsed = args::parse(&argv).expect("ROS arguments parse");
    let mut s = NodeSetup::from_ros_args(&parsed.ros).expect("node setup");
    if std::env::var("NOSECAP_TEST_LOGS").is_err() {
        s.console = nosecap::ros::log::Console::Off;
    }
    s
}

/// Start the node on `domain` (loopback only).
pub fn start_node(domain: u16, setup: NodeSetup) -> RunningNode {
    let ctx = DdsEnv::localhost(domain)
        .context()
        .expect("node participant");
    let (tx, rx) = oneshot::channel::<()>();
    let handle = tokio::spawn(async move {
        nosecap::ros::run(ctx, setup, async {
            let _ = rx.await;
        })
        .await
    });
    RunningNode {
        stop: Some(tx),
        handle: Some(handle),
    }
}

/// The test's own ROS 2 participant and node.
pub struct Peer {
    pub context: Context,
    pub node: Node,
}

pub fn reliable(depth: usize, durability: Durability) -> QosProfile {
    QosProfile::publisher_default()
        .reliability(Reliability::Reliable {
            when_full: WhenFull::Wait(Duration::from_millis(100)),
        })
        .durability(durability)
        .history(History::KeepLast { depth })
}

pub fn best_effort(depth: usize) -> QosProfile {
    QosProfile::publisher_default()
        .reliability(Reliability::BestEffort)
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth })
}

fn type_name<T: RosMessage>() -> MessageTypeName {
    let parts: Vec<&str> = T::TYPE_NAME.split('/').collect();
    MessageTypeName::new(parts[0], parts[2])
}

impl Peer {
    pub fn new(domain: u16, name: &str) -> Self {
        let context = DdsEnv::localhost(domain)
            .context()
            .expect("peer participant");
        let mut node = context
            .new_node(
                NodeName::new("/", name).unwrap(),
                NodeOptions::new().enable_rosout(false),
            )
            .expect("peer node");
        let spinner = node.spinner().expect("spinner");
        tokio::spawn(async move {
            let _ = spinner.spin().await;
        });
        Self { context, node }
    }

    pub fn publisher<T: RosMessage + Serialize>(
        &mut self,
        topic: &str,
        qos: QosProfile,
    ) -> Publisher<T> {
        let t = self
            .node
            .create_topic(&Name::parse(topic).unwrap(), type_name::<T>(), &qos)
            .unwrap();
        self.node.create_publisher(&t, Some(qos)).unwrap()
    }

    pub fn subscription<T: RosMessage + DeserializeOwned>(
        &mut self,
        topic: &str,
        qos: QosProfile,
    ) -> Subscription<T> {
        let t = self
            .node
            .create_topic(&Name::parse(topic).unwrap(), type_name::<T>(), &qos)
            .unwrap();
        self.node.create_subscription(&t, Some(qos)).unwrap()
    }

    /// Wait until `p` has a matched subscriber (polls the match count the spinner keeps).
    pub async fn wait_matched<T: Serialize>(&self, p: &Publisher<T>, what: &str) {
        let deadline = tokio::time::Instant::now() + Duration::from_secs(20);
        while p.get_subscription_count(&self.node) == 0 {
            assert!(
                tokio::time::Instant::now() < deadline,
                "no subscriber matched {what} within 20 s"
            );
            tokio::time::sleep(Duration::from_millis(10)).await;
        }
    }

    /// Wait until `s` has a matched publisher.
    pub async fn wait_publisher<T: 'static>(&self, s: &Subscription<T>, what: &str) {
        let deadline = tokio::time::Instant::now() + Duration::from_secs(20);
        while s.get_publisher_count(&self.node) == 0 {
            assert!(
                tokio::time::Instant::now() < deadline,
                "no publisher matched {what} within 20 s"
            );
            tokio::time::sleep(Duration::from_millis(10)).await;
        }
    }
}

/// Receive messages from `sub` until `done` says so (it sees every message so far), or fail
/// after `timeout`.
pub async fn collect_until<T: DeserializeOwned + Clone + 'static>(
    sub: &Subscription<T>,
    timeout: Duration,
    mut done: impl FnMut(&[T]) -> bool,
) -> Vec<T> {
    let mut got = Vec::new();
    let stream = sub.async_stream();
    futures::pin_mut!(stream);
    let deadline = tokio::time::Instant::now() + timeout;
    while !done(&got) {
        match tokio::time::timeout_at(deadline, stream.next()).await {
            Ok(Some(Ok((m, _)))) => got.push(m),
            Ok(Some(Err(e))) => panic!("read error: {e:?}"),
            Ok(None) => break,
            Err(_) => panic!(
                "timed out after {timeout:?} with {} message(s) received",
                got.len()
            ),
        }
    }
    got
}

/// Publish a booster state a few times (the node's reader is best effort).
pub async fn send_booster(p: &Publisher<BoosterState>, b: &BoosterState) {
    for _ in 0..5 {
        p.publish(b.clone()).unwrap();
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
}

pub fn command(id: u32, delta_v: f64, free_flight: bool) -> SeparationCommand {
    SeparationCommand {
        id,
        delta_v,
        free_flight,
        duration: 0.0,
        ..Default::default()
    }
}

/// Run 0464's booster state: 80 deg, 200 lb/ft^2, gamma 0, rate 0, 0.002378 slug/ft^3 and
/// 32.2 ft/s^2 in SI.
pub fn run0464_booster() -> BoosterState {
    BoosterState {
        altitude: 0.0,
        dynamic_pressure: 9576.051797,
        angle_of_attack: 80f64.to_radians(),
        flight_path_angle: 0.0,
        pitch_rate: 0.0,
        air_density: 1.2255708292,
        gravity: 9.81456,
        ..Default::default()
    }
}
