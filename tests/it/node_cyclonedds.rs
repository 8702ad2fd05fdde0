//! Interoperability with a foreign DDS: Eclipse Cyclone DDS (PyPI `cyclonedds`) publishes
//! BoosterState and SeparationCommand and reads ClearanceStatus with IDL types built from
//! `msg/` under the ROS 2 DDS names (`nosecap_msgs::msg::dds_::BoosterState_`, topics `rt/...`),
//! and publishes `/clock` as `rosgraph_msgs::msg::dds_::Clock_` for a node with use_sim_time.
//! Cyclone is configured for the loopback interface only (CYCLONEDDS_URI).
//!
//! Skips (with a message) when the `cyclonedds` Python package is missing, except in CI.

use crate::support::cyclone::Cyclone;
use crate::support::dds::*;
use nosecap::config::builtin_case;

/// A float64 the peer sent as its IEEE-754 bits.
fn f(v: &serde_json::Value, key: &str) -> f64 {
    f64::from_bits(
        v[format!("{key}_bits")]
            .as_u64()
            .unwrap_or_else(|| panic!("{key} in {v}")),
    )
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore = "needs a network namespace"]
async fn cyclone_dds_drives_the_node_with_the_ros2_dds_names() {
    let Some(cyclone) = Cyclone::start() else {
        return;
    };
    let node = start_node(
        cyclone.domain,
        setup(&["--ros-args", "-r", "__ns:=/sim", "-p", "time_scale:=0.0"]),
    );
    // Afterbody present: contact, as the batch runner says.
    let want = builtin_case("run0464_proximity").unwrap().run().unwrap();
    let got = cyclone.run("run", &["--ns", "/sim", "--id", "77"]).await;
    assert_eq!(got["command_id"], 77);
    assert_eq!(got["phase"], 3, "CONTACT: {got}");
    assert_eq!(f(&got, "min_clearance"), want.min_clearance_m);
    assert_eq!(f(&got, "elapsed"), want.final_sample.elapsed_s);
    assert_eq!(got["frame_id"], "booster");
    // Sled: cleared.
    let want = builtin_case("run0464_sled").unwrap().run().unwrap();
    let got = cyclone
        .run("run", &["--ns", "/sim", "--id", "78", "--free-flight"])
        .await;
    assert_eq!(got["phase"], 2, "CLEARED: {got}");
    assert_eq!(f(&got, "min_clearance"), want.min_clearance_m);
    node.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore = "needs a network namespace"]
async fn a_cyclone_clock_publisher_drives_use_sim_time() {
    let Some(cyclone) = Cyclone::start() else {
        return;
    };
    let node = start_node(
        cyclone.domain,
        setup(&["--ros-args", "-p", "use_sim_time:=true"]),
    );
    let got = cyclone.run("clock", &["--id", "5"]).await;
    assert_eq!(got["phase"], 2, "CLEARED: {got}");
    // The final status is stamped in sim time: the clock at separation plus 41 steps.
    let t0 = got["t0_ns"].as_i64().unwrap();
    let step = got["step_ns"].as_i64().unwrap();
    assert_eq!(got["stamp_ns"].as_i64().unwrap(), t0 + 41 * step, "{got}");
    node.stop().await;
}

/// The ROS name of a DDS type name as the rmws write them (`pkg::msg::dds_::Type_`, a
/// service's `pkg::srv::dds_::Type_Request_` / `_Response_`).
fn ros_type(dds: &str) -> String {
    let parts: Vec<&str> = dds.split("::").collect();
    let ty = parts.last().unwrap().trim_end_matches('_');
    let ty = ty
        .strip_suffix("_Request")
        .or_else(|| ty.strip_suffix("_Response"))
        .unwrap_or(ty);
    format!("{}/{}/{ty}", parts[0], parts[1])
}

/// The Jazzy hash of the DDS type `dds`: a message's, a service's (its request and response
/// types), or for an action's parts (`pkg::action::dds_::Name_SendGoal_Request_`, ...) the
/// hash of that part (`<action> parts` in the golden file).
fn golden_hash(golden: &serde_json::Value, dds: &str) -> String {
    let parts: Vec<&str> = dds.split("::").collect();
    if parts.get(1) == Some(&"action") {
        let ty = parts.last().unwrap().trim_end_matches('_');
        let ty = ty
            .strip_suffix("_Request")
            .or_else(|| ty.strip_suffix("_Response"))
            .unwrap_or(ty);
        for suffix in ["_SendGoal", "_GetResult", "_FeedbackMessage"] {
            if let Some(action) = ty.strip_suffix(suffix) {
                let key = format!("{}/action/{action} parts", parts[0]);
                return golden[&key][suffix]
                    .as_str()
                    .unwrap_or_else(|| panic!("{dds}: no Jazzy hash"))
                    .to_string();
            }
        }
        panic!("{dds}: not a part of an action");
    }
    let ty = ros_type(dds);
    golden[&ty]
        .as_str()
        .unwrap_or_else(|| panic!("{ty}: no Jazzy hash"))
        .to_string()
}

/// The Jazzy rosidl hashes committed in `tests/data/jazzy_type_hashes.json` (see
/// `tests/data/jazzy_type_hashes.py`).
fn jazzy_hashes() -> serde_json::Value {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/tests/data/jazzy_type_hashes.json"
    );
    serde_json::from_slice(&std::fs::read(path).unwrap()).unwrap()
}

async fn graph(cyclone: &Cyclone) -> Vec<serde_json::Value> {
    let got = cyclone.run("graph", &["--seconds", "3"]).await;
    got["endpoints"].as_array().unwrap().clone()
}

/// Seen from Cyclone's builtin discovery topics: no `/clock` reader without use_sim_time, and
/// with it one reader typed `rosgraph_msgs::msg::dds_::Clock_`; every endpoint (the node's
/// topics, rosout, parameter events, ROS discovery, and the request and reply topics of every
/// service) announces `typehash=<hash>;` in USER_DATA with the hash rosidl gives its type.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore = "needs a network namespace"]
async fn cyclone_reads_every_endpoint_with_its_type_hash_and_no_clock_reader() {
    let golden = jazzy_hashes();
    for sim_time in [false, true] {
        // A domain for each node, so the first one's endpoints cannot linger into the second.
        let Some(cyclone) = Cyclone::start() else {
            return;
        };
        let node = start_node(
            cyclone.domain,
            setup(&["--ros-args", "-p", &format!("use_sim_time:={sim_time}")]),
        );
        let endpoints = graph(&cyclone).await;
        node.stop().await;
        let topics: Vec<&str> = endpoints
            .iter()
            .map(|e| e["topic"].as_str().unwrap())
            .collect();
        for t in [
            "rt/cap_pose",
            "rt/booster_state",
            "rt/diagnostics",
            "rt/rosout",
            "rt/parameter_events",
            "ros_discovery_info",
            "rq/nosecap/get_type_descriptionRequest",
            "rr/nosecap/describe_parametersReply",
        ] {
            assert!(topics.contains(&t), "{t} missing from {topics:?}");
        }
        for t in [
            "rq/nosecap/separate/_action/send_goalRequest",
            "rr/nosecap/separate/_action/send_goalReply",
            "rq/nosecap/separate/_action/cancel_goalRequest",
            "rr/nosecap/separate/_action/get_resultReply",
            "rt/nosecap/separate/_action/feedback",
            "rt/nosecap/separate/_action/status",
        ] {
            assert!(topics.contains(&t), "{t} missing from {topics:?}");
        }
        for e in &endpoints {
            let dds = e["type"].as_str().unwrap();
            let hash = golden_hash(&golden, dds);
            assert_eq!(e["user_data"], format!("typehash={hash};"), "{e}");
        }
        let clock: Vec<_> = endpoints
            .iter()
            .filter(|e| e["topic"] == "rt/clock")
            .collect();
        if sim_time {
            assert_eq!(clock.len(), 1, "{clock:?}");
            assert_eq!(clock[0]["kind"], "reader");
            assert_eq!(clock[0]["type"], "rosgraph_msgs::msg::dds_::Clock_");
        } else {
            assert!(
                clock.is_empty(),
                "a /clock endpoint without use_sim_time: {clock:?}"
            );
        }
    }
}

/// The Cyclone peer calls `~/get_type_description` for every nosecap_msgs type and recomputes
/// each hash from the served description (as rosidl does), reads the sources (the files of
/// `msg/`), has a wrong hash refused, calls `~/describe_parameters` and reads `/diagnostics`.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore = "needs a network namespace"]
async fn cyclone_calls_the_introspection_services_and_reads_diagnostics() {
    let Some(cyclone) = Cyclone::start() else {
        return;
    };
    let node = start_node(
        cyclone.domain,
        setup(&["--ros-args", "-p", "time_scale:=0.0"]),
    );
    let got = cyclone.run("introspect", &[]).await;
    node.stop().await;
    let types = got["types"].as_object().unwrap();
    assert_eq!(types.len(), 5, "{got}");
    for (ty, t) in types {
        assert_eq!(t["served_hash"], t["golden_hash"], "{ty}");
        assert!(t["golden_hash"].as_str().unwrap().starts_with("RIHS01_"));
        assert_eq!(t["source_matches_msg_dir"], true, "{ty}");
        assert!(t["sources"]
            .as_array()
            .unwrap()
            .iter()
            .any(|s| s == "std_msgs/msg/Header"));
    }
    assert!(got["refused"].as_str().unwrap().contains("hash mismatch"));
    let p = &got["parameters"];
    for spec in nosecap::ros::params::SPECS
        .iter()
        .filter(|s| ["time_scale", "publish_every", "integrator", "step"].contains(&s.name))
    {
        assert_eq!(p[spec.name]["description"], spec.description);
        assert_eq!(p[spec.name]["additional_constraints"], spec.constraints);
        assert_eq!(p[spec.name]["read_only"], spec.read_only);
    }
    // rcl_interfaces/msg/ParameterType: 2 integer, 3 double, 4 string.
    assert_eq!(p["time_scale"]["type"], 3);
    assert_eq!(
        p["time_scale"]["floating_point_range"],
        serde_json::json!([[0.0, 1.0e6, 0.0]])
    );
    assert_eq!(p["publish_every"]["type"], 2);
    assert_eq!(
        p["publish_every"]["integer_range"],
        serde_json::json!([[1, 1_000_000, 1]])
    );
    assert_eq!(p["integrator"]["type"], 4);
    let diag = got["diagnostics"].as_array().expect("a /diagnostics array");
    let names: Vec<&str> = diag.iter().map(|d| d["name"].as_str().unwrap()).collect();
    assert_eq!(
        names,
        [
            "/nosecap: pacing",
            "/nosecap: inputs",
            "/nosecap: commands",
            "/nosecap: recorder"
        ]
    );
    assert!(diag.iter().all(|d| d["level"] == 0), "{diag:?}");
}

/// The `~/separate` action driven by the Cyclone peer as an rclpy ActionClient does: goal,
/// feedback, result, a second goal during a run rejected the way a second command is (its
/// REJECTED status published too), and cancel (result CANCELED, final status CANCELED). The
/// result and the final status equal the batch runner's on the same inputs.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore = "needs a network namespace"]
async fn cyclone_drives_the_separate_action_goal_feedback_result_and_cancel() {
    let Some(cyclone) = Cyclone::start() else {
        return;
    };
    // Ten times slower than real time: a run lasts about 1.6 s, long enough to send a second
    // goal into it and to cancel one.
    let node = start_node(
        cyclone.domain,
        setup(&["--ros-args", "-p", "time_scale:=0.1"]),
    );
    let got = cyclone.run("action", &["--id", "300"]).await;
    node.stop().await;
    assert_eq!(got["framing"], "plain");
    assert_action_walk(&got);
}

/// The same walk through `~/separate` from a client framed as rmw_cyclonedds_cpp frames its
/// requests (`cdds_request_header_t` {guid, seq} ahead of each send_goal, cancel_goal and
/// get_result request, ros2/rmw_cyclonedds `serdata.hpp`): every reply carries that header
/// back (the peer takes a reply only when its guid is the request writer's instance handle
/// and its seq the request's), and the goals, feedback, result, rejection and cancel are the
/// same as for the sample-identity client, checked against the batch runner.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore = "needs a network namespace"]
async fn cyclone_framed_action_client_gets_goal_feedback_result_rejection_and_cancel() {
    let Some(cyclone) = Cyclone::start() else {
        return;
    };
    let node = start_node(
        cyclone.domain,
        setup(&["--ros-args", "-p", "time_scale:=0.1"]),
    );
    let got = cyclone
        .run("action", &["--id", "300", "--framing", "cyclone"])
        .await;
    node.stop().await;
    assert_eq!(got["framing"], "cyclone");
    // 3 goals, 4 results, 3 cancels: every reply behind its own request's header.
    assert_eq!(got["requests"], 10, "{got}");
    assert_eq!(got["headers_echoed"], got["requests"], "{got}");
    assert_action_walk(&got);
}

/// What the action scenario of the Cyclone peer saw, against the batch runner's run of the
/// same inputs and action_msgs' codes: GoalStatus STATUS_UNKNOWN 0, STATUS_SUCCEEDED 4,
/// STATUS_CANCELED 5; CancelGoal ERROR_NONE 0, ERROR_UNKNOWN_GOAL_ID 2, ERROR_GOAL_TERMINATED 3
/// (rcl_action's `rcl_action_process_cancel_request`).
fn assert_action_walk(got: &serde_json::Value) {
    let want = builtin_case("run0464_sled").unwrap().run().unwrap();
    assert_eq!(got["accepted_1"], true, "{got}");
    assert_eq!(got["accepted_2"], false, "{got}");
    assert_eq!(
        got["rejected_status_2"],
        "busy: separation 300 is running; wait for its CLEARED or CONTACT status",
        "{got}"
    );
    let r1 = &got["result_1"];
    // action_msgs/msg/GoalStatus: STATUS_SUCCEEDED 4, STATUS_CANCELED 5.
    assert_eq!(r1["status"], 4, "{got}");
    assert_eq!(r1["outcome"], 2, "CLEARED: {got}");
    assert_eq!(r1["contact"], false);
    assert_eq!(f(r1, "min_clearance"), want.min_clearance_m);
    let distin = want.crossing.unwrap().distance_up_pack_m;
    assert!(
        (r1["distin"].as_f64().unwrap() - distin).abs() < 1e-9,
        "{got}"
    );
    assert!(got["feedback_1"].as_u64().unwrap() > 5, "{got}");
    assert_eq!(got["feedback_1_elapsed_increasing"], true);
    assert_eq!(
        f(&got["feedback_1_last"], "min_clearance"),
        want.min_clearance_m
    );
    assert_eq!(got["final_status_1"]["phase"], 2);
    assert_eq!(
        f(&got["final_status_1"], "min_clearance"),
        want.min_clearance_m
    );
    // The ended goal's result is kept; it can no longer be canceled; an unknown goal id.
    assert_eq!(got["result_1_again"]["status"], 4, "{got}");
    assert_eq!(
        got["result_1_again"]["min_clearance_bits"],
        r1["min_clearance_bits"]
    );
    assert_eq!(got["cancel_ended_return_code"], 3, "{got}");
    assert_eq!(
        got["cancel_unknown"],
        serde_json::json!({"return_code": 2, "goals": 0}),
        "{got}"
    );
    // The rejected goal was never the server's.
    assert_eq!(got["result_2_status"], 0, "{got}");
    // Cancel.
    assert_eq!(got["accepted_3"], true, "{got}");
    assert!(got["feedback_3_before_cancel"].as_u64().unwrap() >= 1);
    assert_eq!(got["cancel_return_code"], 0, "{got}");
    assert_eq!(got["cancel_goals"], serde_json::json!([true]), "{got}");
    assert_eq!(got["result_3"]["status"], 5, "{got}");
    assert_eq!(got["result_3"]["outcome"], 5, "{got}");
    let final3 = &got["final_status_3"];
    assert_eq!(final3["phase"], 5, "CANCELED: {got}");
    assert!(final3["detail"]
        .as_str()
        .unwrap()
        .starts_with("canceled after"));
    // Stopped early: less elapsed than a whole run.
    assert!(final3["elapsed"].as_f64().unwrap() < want.final_sample.elapsed_s);
}

/// Every parameter service and `~/get_type_description` answered for a client framed as
/// rmw_fastrtps_cpp frames its requests (the bare request) and for one framed as
/// rmw_cyclonedds_cpp does (`cdds_request_header_t` ahead of the request, read from
/// ros2/rmw_cyclonedds `serdata.hpp` / `rmw_node.cpp`; the peer takes a reply only when its
/// header carries the request writer's instance handle and the request's sequence number back),
/// one after the other against the same node: the same answers, each checked against the
/// parameter table, the rules' refusals and the Jazzy rosidl hash.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore = "needs a network namespace"]
async fn every_service_answers_both_rmw_request_mappings() {
    let Some(cyclone) = Cyclone::start() else {
        return;
    };
    let node = start_node(
        cyclone.domain,
        setup(&["--ros-args", "-p", "time_scale:=0.0"]),
    );
    let plain = cyclone.run("services", &["--framing", "plain"]).await;
    let framed = cyclone.run("services", &["--framing", "cyclone"]).await;
    for got in [&plain, &framed] {
        let mut names: Vec<&str> = nosecap::ros::params::SPECS.iter().map(|s| s.name).collect();
        names.sort();
        assert_eq!(got["list"], serde_json::json!(names), "{got}");
        let d = &got["describe"];
        assert_eq!(
            d[0]["floating_point_range"],
            serde_json::json!([[0.0, 1.0e6]])
        );
        assert_eq!(d[1]["integer_range"], serde_json::json!([[1, 1_000_000]]));
        assert_eq!(
            (d[2]["type"].as_u64(), d[2]["read_only"].as_bool()),
            (Some(0), Some(true))
        );
        assert_eq!(got["get"][1]["string"], "rk4");
        assert_eq!(got["get"][2]["type"], 0, "NOT_SET for an unknown name");
        assert_eq!(got["types"], serde_json::json!([3, 4, 0]));
        assert_eq!(got["set"][0], serde_json::json!([true, ""]));
        assert_eq!(got["set"][1][0], false);
        assert!(got["set"][1][1].as_str().unwrap().contains("time_scale"));
        // Atomic: the bad integrator refuses both, publish_every stays 1.
        assert_eq!(got["atomic_refused"][0], false);
        assert!(got["atomic_refused"][1]
            .as_str()
            .unwrap()
            .contains("integrator"));
        assert_eq!(got["after_atomic"][0]["double"], 2.5);
        assert_eq!(got["after_atomic"][1]["integer"], 1);
        assert_eq!(got["after_atomic"][2]["string"], "rk4");
        let td = &got["type_description"];
        assert_eq!(td["successful"], true);
        assert_eq!(
            td["hash"], td["golden"],
            "served description hashes to rosidl's"
        );
    }
    // One parameter store behind both: the second client reads what the first set.
    assert_eq!(plain["get"][0]["double"], 0.0);
    assert_eq!(framed["get"][0]["double"], 2.5);
    // Otherwise the cyclone-framed answers equal the plain ones, field for field.
    let strip = |v: &serde_json::Value| {
        let mut v = v.clone();
        v.as_object_mut().unwrap().remove("framing");
        v.as_object_mut().unwrap().remove("get");
        v
    };
    assert_eq!(strip(&plain), strip(&framed));
    assert_eq!(framed["framing"], "cyclone");
    node.stop().await;
}
