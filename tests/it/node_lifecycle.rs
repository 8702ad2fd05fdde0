//! A managed node (`-p managed:=true`) walked through its lifecycle by a foreign peer: Eclipse
//! Cyclone DDS (PyPI `cyclonedds`, tests/peers/cyclonedds_peer.py `lifecycle`) calls the
//! lifecycle services as `ros2 lifecycle` and nav2's lifecycle manager do and reads every
//! `~/transition_event`, `~/get_state` and `~/get_available_transitions` on the way.
//!
//! The expected states, transitions, ids and labels are rcl_lifecycle's default state machine
//! (ros2/rcl, `rcl_lifecycle/src/default_state_machine.c`, with the ids of
//! `lifecycle_msgs/msg/State.msg` and `Transition.msg`), written out here from that source; the
//! run's outcome is the batch model's for the same case.
//!
//! Skips (with a message) when the `cyclonedds` Python package is missing, except in CI.

use crate::support::cyclone::Cyclone;
use crate::support::dds::*;
use nosecap::config::builtin_case;
use serde_json::{json, Value};

/// rcl_lifecycle's states: (id, label).
fn st(id: u8) -> Value {
    let label = match id {
        0 => "unknown",
        1 => "unconfigured",
        2 => "inactive",
        3 => "active",
        4 => "finalized",
        10 => "configuring",
        11 => "cleaningup",
        12 => "shuttingdown",
        13 => "activating",
        14 => "deactivating",
        15 => "errorprocessing",
        _ => unreachable!(),
    };
    json!([id, label])
}

/// One `~/transition_event`: [start id, start label, goal id, goal label].
fn ev(from: u8, to: u8) -> Value {
    let (a, b) = (st(from), st(to));
    json!([a[0], a[1], b[0], b[1]])
}

/// One transition description: [id, label, start id, start label, goal id, goal label].
fn tr(id: u8, label: &str, from: u8, to: u8) -> Value {
    let (a, b) = (st(from), st(to));
    json!([id, label, a[0], a[1], b[0], b[1]])
}

/// The public transitions rcl_lifecycle registers from each primary state, in its order.
fn available(state: u8) -> Value {
    match state {
        1 => json!([tr(1, "configure", 1, 10), tr(5, "shutdown", 1, 12)]),
        2 => json!([
            tr(2, "cleanup", 2, 11),
            tr(3, "activate", 2, 13),
            tr(6, "shutdown", 2, 12)
        ]),
        3 => json!([tr(4, "deactivate", 3, 14), tr(7, "shutdown", 3, 12)]),
        4 => json!([]),
        _ => unreachable!(),
    }
}

fn f(v: &Value, key: &str) -> f64 {
    f64::from_bits(v[format!("{key}_bits")].as_u64().expect(key))
}

/// Check the walk the peer reports (see `scenario_lifecycle`), `failed_first` when the first
/// configure was to fail.
fn check_walk(got: &Value, failed_first: bool) {
    assert_eq!(got["initial_state"], st(1), "{got}");
    // Every state, primary ones first, as rcl_lifecycle registers them.
    let all: Vec<Value> = [0, 1, 2, 3, 4, 10, 11, 12, 13, 14, 15]
        .into_iter()
        .map(st)
        .collect();
    assert_eq!(got["available_states"], json!(all));
    let graph = got["graph"].as_array().unwrap();
    assert_eq!(graph.len(), 25, "{graph:?}");
    for (i, want) in [
        tr(1, "configure", 1, 10),
        tr(10, "transition_success", 10, 2),
        tr(11, "transition_failure", 10, 1),
        tr(12, "transition_error", 10, 15),
    ]
    .iter()
    .enumerate()
    {
        assert_eq!(&graph[i], want);
    }
    assert_eq!(graph[19], tr(50, "transition_success", 12, 4));
    assert_eq!(graph[24], tr(62, "transition_error", 15, 4));
    assert_eq!(got["initial_transitions"], available(1));

    // (request label, success, events, state after)
    let mut want = vec![];
    if failed_first {
        want.push(("configure", false, vec![ev(1, 10), ev(10, 1)], 1));
    }
    want.extend([
        ("configure", true, vec![ev(1, 10), ev(10, 2)], 2),
        ("activate", true, vec![ev(2, 13), ev(13, 3)], 3),
        ("deactivate", true, vec![ev(3, 14), ev(14, 2)], 2),
        ("cleanup", true, vec![ev(2, 11), ev(11, 1)], 1),
        ("shutdown", true, vec![ev(1, 12), ev(12, 4)], 4),
    ]);
    let steps = got["steps"].as_array().unwrap();
    assert_eq!(steps.len(), want.len(), "{steps:?}");
    for (s, (label, success, events, state)) in steps.iter().zip(want) {
        assert_eq!(s["request"][1], label);
        assert_eq!(s["success"], success, "{label}: {s}");
        assert_eq!(s["events"], json!(events), "{label}: both halves, in order");
        assert_eq!(s["state"], st(state), "{label}: ~/get_state");
        assert_eq!(s["available"], available(state), "{label}");
    }
    assert_eq!(got["after_shutdown"], json!([]));
    assert_eq!(got["refused"], false, "finalized has no transition");
    assert_eq!(got["unexpected_events"], json!([]));

    // Commands before activation: REJECTED, detail `inactive`.
    for key in ["unconfigured_command", "inactive_command"] {
        assert_eq!(got[key]["phase"], 4, "{key}: {got}");
        assert_eq!(got[key]["detail"], "inactive", "{key}");
    }
    // Active: a run as the batch model runs it.
    assert_eq!(got["set_time_scale_0"], json!([true]));
    let sled = builtin_case("run0464_sled").unwrap().run().unwrap();
    assert_eq!(got["active_run"]["phase"], 2, "CLEARED: {got}");
    assert_eq!(f(&got["active_run"], "min_clearance"), sled.min_clearance_m);
    // Deactivated during a (slow) run: the run is CANCELED.
    assert_eq!(got["set_time_scale_slow"], json!([true]));
    assert_eq!(got["slow_run_started"], 1, "SEPARATING");
    let canceled = &got["deactivated_run"];
    assert_eq!(canceled["phase"], 5, "CANCELED: {got}");
    assert!(
        canceled["detail"]
            .as_str()
            .unwrap()
            .starts_with("canceled after"),
        "{canceled}"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore = "needs a network namespace"]
async fn a_managed_node_walks_the_lifecycle_from_a_foreign_peer() {
    let Some(cyclone) = Cyclone::start() else {
        return;
    };
    let node = start_node(
        cyclone.domain,
        setup(&["--ros-args", "-p", "managed:=true", "-p", "time_scale:=0.0"]),
    );
    let got = cyclone
        .run("lifecycle", &["--id", "100", "--framing", "plain"])
        .await;
    check_walk(&got, false);
    node.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore = "needs a network namespace"]
async fn a_failed_configure_returns_to_unconfigured_with_the_reason() {
    let Some(cyclone) = Cyclone::start() else {
        return;
    };
    let node = start_node(
        cyclone.domain,
        setup(&[
            "--ros-args",
            "-p",
            "managed:=true",
            "-p",
            "vehicle:=/nonexistent/vehicle.toml",
        ]),
    );
    let got = cyclone
        .run(
            "lifecycle",
            &["--id", "200", "--framing", "plain", "--bad-vehicle"],
        )
        .await;
    let d = &got["diagnostics"];
    assert_eq!(d["level"], 2, "ERROR: {got}");
    let message = d["message"].as_str().unwrap();
    assert!(
        message.starts_with("configure failed: parameter 'vehicle'")
            && message.contains("/nonexistent/vehicle.toml"),
        "{message}"
    );
    // Set in the unconfigured state under the same rules; the next configure loads it.
    assert_eq!(got["set_vehicle"], json!([true]));
    check_walk(&got, true);
    node.stop().await;
}

/// An unmanaged node (the default) has none of it: no lifecycle services, no
/// `managed` parameter, and it starts accepting commands (the other node tests).
#[test]
fn managed_is_a_start_up_switch_read_from_the_ros_arguments() {
    assert!(setup(&["--ros-args", "-p", "managed:=true"]).managed);
    assert!(!setup(&["--ros-args"]).managed);
    assert!(!setup(&["--ros-args", "-p", "managed:=false"]).managed);
    // A managed node loads its vehicle on configure, not at start.
    let s = setup(&[
        "--ros-args",
        "-p",
        "managed:=true",
        "-p",
        "vehicle:=/no/such.toml",
    ]);
    assert_eq!(s.params.vehicle_path, "/no/such.toml");
    let argv: Vec<String> = ["--ros-args", "-p", "vehicle:=/no/such.toml"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    let parsed = nosecap::ros::args::parse(&argv).unwrap();
    let e = nosecap::ros::NodeSetup::from_ros_args(&parsed.ros).unwrap_err();
    assert!(e.to_string().contains("vehicle"), "{e}");
    let argv: Vec<String> = ["--ros-args", "-p", "managed:=maybe"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    let parsed = nosecap::ros::args::parse(&argv).unwrap();
    let e = nosecap::ros::NodeSetup::from_ros_args(&parsed.ros).unwrap_err();
    assert!(e.to_string().contains("managed"), "{e}");
}
