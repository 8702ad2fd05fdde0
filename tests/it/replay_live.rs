//! Replay equals live: a node run over DDS with `--record` (its inputs as received, its outputs
//! as published), then `nosecap replay` of that recording's inputs; the two bags hold the same
//! output messages in the same order, payload for payload. Stamps are left out of the
//! comparison: live they are the node's ROS time, in replay the bag time of the inputs, which
//! differs from it by the few microseconds between a message's receipt and its handling.

use crate::support::dds::*;
use nosecap::bag::BagReader;
use nosecap::engine::Output;
use nosecap::msgs::builtin_interfaces::Time;
use nosecap::msgs::geometry_msgs::PoseStamped;
use nosecap::msgs::nosecap_msgs::{CapState, ClearanceStatus, ContactEvent};
use nosecap::msgs::tf2_msgs::TFMessage;
use nosecap::msgs::visualization_msgs::MarkerArray;
use nosecap::msgs::{self, RosMessage};
use std::path::Path;
use std::time::Duration;

const T: Duration = Duration::from_secs(30);

/// The output messages of a bag, in bag order: (topic, CDR with every stamp zeroed).
fn outputs(bag: &Path) -> Vec<(String, Vec<u8>)> {
    let mut r = BagReader::open(bag).unwrap_or_else(|e| panic!("{}: {e}", bag.display()));
    let names: Vec<String> = r.topics().iter().map(|t| t.name.clone()).collect();
    let wanted: Vec<String> = Output::TOPICS.iter().map(|t| t.default_name()).collect();
    let zero = Time::default();
    let mut v = Vec::new();
    for m in r.messages() {
        let m = m.unwrap();
        let topic = names[m.topic].clone();
        if !wanted.contains(&topic) {
            continue;
        }
        fn again<M: RosMessage>(data: &[u8], f: impl FnOnce(&mut M)) -> Vec<u8> {
            let mut x: M = msgs::decode(data).unwrap();
            f(&mut x);
            msgs::encode(&x)
        }
        let data = match topic.as_str() {
            "/tf" | "/tf_static" => again::<TFMessage>(&m.data, |x| {
                x.transforms.iter_mut().for_each(|t| t.header.stamp = zero)
            }),
            "/markers" | "/markers_static" => again::<MarkerArray>(&m.data, |x| {
                x.markers.iter_mut().for_each(|t| t.header.stamp = zero)
            }),
            "/cap_pose" => again::<PoseStamped>(&m.data, |x| x.header.stamp = zero),
            "/cap_state" => again::<CapState>(&m.data, |x| x.header.stamp = zero),
            "/clearance_status" => again::<ClearanceStatus>(&m.data, |x| x.header.stamp = zero),
            "/contact_event" => again::<ContactEvent>(&m.data, |x| x.header.stamp = zero),
            other => panic!("unexpected output topic {other}"),
        };
        v.push((topic, data));
    }
    v
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore = "needs a network namespace"]
async fn a_replayed_recording_matches_the_live_run_message_for_message() {
    require_netns();
    let tmp = tempfile::tempdir().unwrap();
    let live = tmp.path().join("live");
    let d = domain();
    let mut s = setup(&["--ros-args", "-p", "time_scale:=1.0"]);
    s.record = Some(live.clone());
    let node = start_node(d, s);
    let mut peer = Peer::new(d, "tester");
    let Io {
        booster,
        commands,
        status,
    } = peer.io().await;
    let done = |id: u32| {
        move |s: &[ClearanceStatus]| {
            s.iter().any(|m| {
                m.command_id == id
                    && matches!(m.phase, ClearanceStatus::CLEARED | ClearanceStatus::CONTACT)
            })
        }
    };
    send_booster(&booster, &run0464_booster()).await;
    // With the afterbody (a contact), then the sled (clears).
    commands.publish(run0464_command(1, false)).unwrap();
    collect_until(&status, T, done(1)).await;
    commands.publish(run0464_command(2, true)).unwrap();
    collect_until(&status, T, done(2)).await;
    node.stop().await;

    let replayed = tmp.path().join("replayed");
    let report = nosecap::pipeline::replay::replay(
        &live,
        &replayed,
        &nosecap::pipeline::replay::ReplayOptions::default(),
        &mut |_, _| {},
    )
    .unwrap();
    assert_eq!(report.separations.len(), 2, "{report:?}");
    let a = outputs(&live);
    let b = outputs(&replayed);
    let count = |v: &[(String, Vec<u8>)], t: &str| v.iter().filter(|m| m.0 == t).count();
    assert_eq!(count(&a, "/cap_pose"), 84, "two runs of 42 steps");
    assert_eq!(count(&a, "/contact_event"), 1);
    assert_eq!(a.len(), b.len(), "as many output messages");
    for (i, (x, y)) in a.iter().zip(&b).enumerate() {
        assert_eq!(x.0, y.0, "message {i}: topic");
        assert!(x.1 == y.1, "message {i} on {}: payloads differ", x.0);
    }
}
