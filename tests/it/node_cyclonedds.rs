//! Interoperability with a foreign DDS: Eclipse Cyclone DDS (PyPI `cyclonedds`) publishes
//! BoosterState and SeparationCommand and reads ClearanceStatus with IDL types built from
//! `msg/` under the ROS 2 DDS names (`nosecap_msgs::msg::dds_::BoosterState_`, topics `rt/...`),
//! and publishes `/clock` as `rosgraph_msgs::msg::dds_::Clock_` for a node with use_sim_time.
//! Cyclone is configured for the loopback interface only (CYCLONEDDS_URI).
//!
//! Skips (with a message) when the `cyclonedds` Python package is missing, except in CI.

use crate::support::dds::*;
use nosecap::config::builtin_case;
use std::process::Command;
use std::time::Duration;

/// Cyclone DDS on `lo` only, with 127.0.0.1 as a discovery peer.
const CYCLONE_LOOPBACK: &str = "<CycloneDDS><Domain id=\"any\"><General><Interfaces>\
<NetworkInterface name=\"lo\" multicast=\"true\"/></Interfaces></General><Discovery>\
<ParticipantIndex>auto</ParticipantIndex><MaxAutoParticipantIndex>60</MaxAutoParticipantIndex>\
<Peers><Peer address=\"127.0.0.1\"/></Peers></Discovery></Domain></CycloneDDS>";

fn python() -> String {
    std::env::var("PYTHON").unwrap_or_else(|_| "python3".into())
}

fn cyclone_available(test: &str) -> bool {
    let ok = Command::new(python())
        .args(["-c", "import cyclonedds.domain"])
        .output()
        .is_ok_and(|o| o.status.success());
    if ok {
        return true;
    }
    assert!(
        std::env::var("CI").map_or(true, |v| v != "true"),
        "{test}: the cyclonedds Python package is required in CI (pip install cyclonedds)"
    );
    eprintln!(
        "SKIPPED {test}: the cyclonedds Python package is not installed (pip install cyclonedds)"
    );
    false
}

/// Run the Cyclone peer with `args`; returns its JSON output.
async fn peer(args: &[String]) -> serde_json::Value {
    let script = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/peers/cyclonedds_peer.py"
    );
    let mut cmd = tokio::process::Command::new(python());
    cmd.arg(script)
        .args(args)
        .env("CYCLONEDDS_URI", CYCLONE_LOOPBACK)
        .kill_on_drop(true);
    let out = tokio::time::timeout(Duration::from_secs(60), cmd.output())
        .await
        .expect("cyclone peer finishes within 60 s")
        .expect("cyclone peer starts");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "cyclone peer failed: {}\nstdout: {stdout}\nstderr: {}",
        out.status,
        String::from_utf8_lossy(&out.stderr)
    );
    let line = stdout.lines().last().unwrap_or("");
    serde_json::from_str(line).unwrap_or_else(|e| panic!("peer output {stdout:?}: {e}"))
}

/// A float64 the peer sent as its IEEE-754 bits.
fn f(v: &serde_json::Value, key: &str) -> f64 {
    f64::from_bits(
        v[format!("{key}_bits")]
            .as_u64()
            .unwrap_or_else(|| panic!("{key} in {v}")),
    )
}

fn s(v: &str) -> String {
    v.to_string()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore = "needs a network namespace"]
async fn cyclone_dds_drives_the_node_with_the_ros2_dds_names() {
    let name = "cyclone_dds_drives_the_node_with_the_ros2_dds_names";
    require_netns();
    if !cyclone_available(name) {
        return;
    }
    let domain = domain();
    let node = start_node(
        domain,
        setup(&["--ros-args", "-r", "__ns:=/sim", "-p", "time_scale:=0.0"]),
    );
    // Afterbody present: contact, as the batch runner says.
    let want = builtin_case("run0464_proximity").unwrap().run().unwrap();
    let got = peer(&[
        s("run"),
        s("--domain"),
        domain.to_string(),
        s("--ns"),
        s("/sim"),
        s("--id"),
        s("77"),
    ])
    .await;
    assert_eq!(got["command_id"], 77);
    assert_eq!(got["phase"], 3, "CONTACT: {got}");
    assert_eq!(f(&got, "min_clearance"), want.min_clearance_m);
    assert_eq!(f(&got, "elapsed"), want.final_sample.elapsed_s);
    assert_eq!(got["frame_id"], "booster");
    // Sled: cleared.
    let want = builtin_case("run0464_sled").unwrap().run().unwrap();
    let got = peer(&[
        s("run"),
        s("--domain"),
        domain.to_string(),
        s("--ns"),
        s("/sim"),
        s("--id"),
        s("78"),
        s("--free-flight"),
    ])
    .await;
    assert_eq!(got["phase"], 2, "CLEARED: {got}");
    assert_eq!(f(&got, "min_clearance"), want.min_clearance_m);
    node.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore = "needs a network namespace"]
async fn a_cyclone_clock_publisher_drives_use_sim_time() {
    let name = "a_cyclone_clock_publisher_drives_use_sim_time";
    require_netns();
    if !cyclone_available(name) {
        return;
    }
    let domain = domain();
    let node = start_node(domain, setup(&["--ros-args", "-p", "use_sim_time:=true"]));
    let got = peer(&[
        s("clock"),
        s("--domain"),
        domain.to_string(),
        s("--id"),
        s("5"),
    ])
    .await;
    assert_eq!(got["phase"], 2, "CLEARED: {got}");
    // The final status is stamped in sim time: the clock at separation plus 41 steps.
    let t0 = got["t0_ns"].as_i64().unwrap();
    let step = got["step_ns"].as_i64().unwrap();
    assert_eq!(got["stamp_ns"].as_i64().unwrap(), t0 + 41 * step, "{got}");
    node.stop().await;
}
