//! The DDS rig: the node in this process (or the binary as a child, `support::process`) on a
//! loopback-only domain of its own, and a second ros2-client participant talking to it.
//!
//! DDS traffic must stay on this machine: every test that opens a participant is
//! `#[ignore = "needs a network namespace"]` and runs (`cargo test -- --include-ignored`, as
//! `.ci/test` does) inside a private network namespace whose only interface is loopback;
//! [`require_netns`] fails such a test run anywhere else (unless `CI=true`), so a skip shows in
//! the summary as ignored, never as a pass.
pub use super::fixtures::{command, run0464_booster, run0464_command};
use futures::StreamExt;
use nosecap::msgs::geometry_msgs::PoseStamped;
use nosecap::msgs::nosecap_msgs::{BoosterState, ClearanceStatus, ContactEvent, SeparationCommand};
use nosecap::msgs::RosMessage;
use nosecap::ros::{args, dds::DdsEnv, NodeSetup};
use ros2_client::qos::{Durability, History, Reliability, WhenFull};
use ros2_client::{
    Context, MessageTypeName, Name, Node, NodeName, NodeOptions, Publisher, QosProfile,
    Subscription,
};
use serde::{de::DeserializeOwned, Serialize};
use std::sync::atomic::{AtomicU16, Ordering};
use std::time::Duration;
use tokio::sync::oneshot;
use tokio::task::JoinHandle;

/// Fail unless DDS traffic is confined to this machine: inside a network namespace whose only
/// interface is `lo`, or in CI (`CI=true`, where the namespace is the runner's).
pub fn require_netns() {
    // /proc/net/dev lists the interfaces of this process's network namespace.
    let only_lo = std::fs::read_to_string("/proc/net/dev")
        .map(|t| {
            t.lines()
                .skip(2)
                .filter_map(|l| l.split(':').next())
                .all(|name| name.trim() == "lo")
        })
        .unwrap_or(false);
    assert!(
        only_lo || std::env::var("CI").is_ok_and(|v| v == "true"),
        "DDS tests run only inside a private network namespace (only 'lo'), e.g. unshare -n sh \
         -c 'ip link set lo up; ip link set lo multicast on; ip route add 224.0.0.0/4 dev lo; \
         cargo test -- --include-ignored', or with CI=true"
    );
}

/// A DDS domain id of its own for each call in this process (so tests running at the same time
/// never see each other's participants). Ids 10..=229 (RustDDS's port mapping stops at 232).
pub fn domain() -> u16 {
    static NEXT: AtomicU16 = AtomicU16::new(10);
    let d = NEXT.fetch_add(1, Ordering::Relaxed);
    assert!(d <= 229, "out of DDS domain ids");
    d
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
    start_node_on(ctx, setup)
}

/// Start the node on a participant of the test's making (e.g. one with security credentials).
pub fn start_node_on(ctx: Context, setup: NodeSetup) -> RunningNode {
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

/// How long discovery may take to match two endpoints: generous, since a loaded 2-core machine
/// (a build next to the tests) slows SPDP/SEDP by seconds; a healthy match takes well under 1 s.
pub const MATCH_TIMEOUT: Duration = Duration::from_secs(30);

/// The test's own ROS 2 participant and node.
pub struct Peer {
    /// The participant (kept open as long as the peer; the security test reads it).
    #[allow(dead_code)]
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
    /// A peer named `name` on a loopback-only participant of `domain`.
    pub fn new(domain: u16, name: &str) -> Self {
        let context = DdsEnv::localhost(domain)
            .context()
            .expect("peer participant");
        Self::on(context, name)
    }

    /// A peer named `name` on `context` (e.g. one with security credentials), its node spun.
    pub fn on(context: Context, name: &str) -> Self {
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
        self.try_publisher(topic, qos)
            .unwrap_or_else(|e| panic!("a writer on {topic}: {e}"))
    }

    /// A writer on `topic`, or why the participant may not have one (e.g. its permissions).
    pub fn try_publisher<T: RosMessage + Serialize>(
        &mut self,
        topic: &str,
        qos: QosProfile,
    ) -> Result<Publisher<T>, String> {
        let t = self
            .node
            .create_topic(&Name::parse(topic).unwrap(), type_name::<T>(), &qos)
            .map_err(|e| e.to_string())?;
        self.node
            .create_publisher(&t, Some(qos))
            .map_err(|e| e.to_string())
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

    /// Wait until `p` has a matched subscriber (polls the match count the spinner keeps), at
    /// most [`MATCH_TIMEOUT`].
    pub async fn wait_matched<T: Serialize>(&self, p: &Publisher<T>, what: &str) {
        let deadline = tokio::time::Instant::now() + MATCH_TIMEOUT;
        while p.get_subscription_count(&self.node) == 0 {
            assert!(
                tokio::time::Instant::now() < deadline,
                "no subscriber matched {what} within {MATCH_TIMEOUT:?}"
            );
            tokio::time::sleep(Duration::from_millis(10)).await;
        }
    }

    /// Wait until `s` has a matched publisher, at most [`MATCH_TIMEOUT`].
    pub async fn wait_publisher<T: 'static>(&self, s: &Subscription<T>, what: &str) {
        let deadline = tokio::time::Instant::now() + MATCH_TIMEOUT;
        while s.get_publisher_count(&self.node) == 0 {
            assert!(
                tokio::time::Instant::now() < deadline,
                "no publisher matched {what} within {MATCH_TIMEOUT:?}"
            );
            tokio::time::sleep(Duration::from_millis(10)).await;
        }
    }

    /// The node's inputs and its status stream ([`Io`]), every one matched.
    pub async fn io(&mut self) -> Io {
        let booster = self.publisher::<BoosterState>("/booster_state", best_effort(10));
        let commands = self.publisher::<SeparationCommand>(
            "/separation_command",
            reliable(10, Durability::Volatile),
        );
        let status = self.subscription::<ClearanceStatus>(
            "/clearance_status",
            reliable(1000, Durability::TransientLocal),
        );
        self.wait_matched(&commands, "separation_command").await;
        self.wait_matched(&booster, "booster_state").await;
        self.wait_publisher(&status, "clearance_status").await;
        Io {
            booster,
            commands,
            status,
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

/// Publish run 0464's booster state at 20 Hz until the returned task is aborted.
pub fn keep_booster_coming(p: Publisher<BoosterState>) -> tokio::task::JoinHandle<()> {
    tokio::spawn(async move {
        loop {
            let _ = p.publish(run0464_booster());
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
    })
}

/// Wait until the node holds a booster state while the caller keeps publishing one
/// ([`keep_booster_coming`]): the
/// node's reader is best effort, and samples a writer sends before the node's side of
/// discovery has matched it are lost, so a match seen from the writer's side is not enough.
/// Probes with commands the node refuses either way (a non-finite duration; ids `probe_ids`):
/// "no booster_state received yet" until it holds one, then the duration's rule. Fails after
/// [`MATCH_TIMEOUT`].
pub async fn wait_booster_held(
    commands: &Publisher<SeparationCommand>,
    status: &Subscription<ClearanceStatus>,
    probe_ids: std::ops::Range<u32>,
) {
    let deadline = tokio::time::Instant::now() + MATCH_TIMEOUT;
    for id in probe_ids {
        commands
            .publish(SeparationCommand {
                duration: f64::NAN,
                ..run0464_command(id, true)
            })
            .unwrap();
        let st = collect_until(status, MATCH_TIMEOUT, |s| {
            s.iter().any(|m| m.command_id == id)
        })
        .await;
        let answer = st.iter().find(|m| m.command_id == id).unwrap();
        assert_eq!(answer.phase, ClearanceStatus::REJECTED, "{answer:?}");
        if !answer.detail.starts_with("no booster_state") {
            return;
        }
        assert!(
            tokio::time::Instant::now() < deadline,
            "no booster state reached the node within {MATCH_TIMEOUT:?}"
        );
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    panic!("no booster state reached the node within the probe ids");
}

/// Publish a booster state a few times (the node's reader is best effort).
pub async fn send_booster(p: &Publisher<BoosterState>, b: &BoosterState) {
    for _ in 0..5 {
        p.publish(b.clone()).unwrap();
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
}

/// A node in this process on a domain of its own, and a peer on the same domain.
pub struct Rig {
    pub domain: u16,
    pub node: RunningNode,
    pub peer: Peer,
}

/// The node's inputs and its status stream, as a peer sees them, every one matched.
pub struct Io {
    /// `/booster_state`, best effort (as the node reads it).
    pub booster: Publisher<BoosterState>,
    /// `/separation_command`, reliable, volatile.
    pub commands: Publisher<SeparationCommand>,
    /// `/clearance_status`, reliable, transient local (depth 1000).
    pub status: Subscription<ClearanceStatus>,
}

impl Rig {
    /// The node with `ros_args` (`["--ros-args", "-p", ...]`) and a peer named `peer`; fails
    /// outside a network namespace ([`require_netns`]).
    pub fn start(ros_args: &[&str], peer: &str) -> Rig {
        require_netns();
        let domain = domain();
        let node = start_node(domain, setup(ros_args));
        let peer = Peer::new(domain, peer);
        Rig { domain, node, peer }
    }

    /// The inputs and the status stream, matched ([`Peer::io`]).
    pub async fn io(&mut self) -> Io {
        self.peer.io().await
    }

    /// `/cap_pose` (reliable, volatile, depth 1000), matched.
    pub async fn poses(&mut self) -> Subscription<PoseStamped> {
        let s = self
            .peer
            .subscription::<PoseStamped>("/cap_pose", reliable(1000, Durability::Volatile));
        self.peer.wait_publisher(&s, "cap_pose").await;
        s
    }

    /// `/contact_event` (reliable, transient local), matched.
    pub async fn contacts(&mut self) -> Subscription<ContactEvent> {
        let s = self.peer.subscription::<ContactEvent>(
            "/contact_event",
            reliable(10, Durability::TransientLocal),
        );
        self.peer.wait_publisher(&s, "contact_event").await;
        s
    }

    /// Stop the node (it must exit without error).
    pub async fn stop(self) {
        self.node.stop().await
    }
}
