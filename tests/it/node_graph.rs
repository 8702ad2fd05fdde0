//! The node as a Jazzy graph citizen, over real DDS on loopback: rejection of each bad input,
//! transient-local status for late joiners, parameters over the rcl_interfaces services,
//! remapping and namespaces (with a launch_ros style params file), `/clock` with
//! `use_sim_time`, and `/rosout`.

use crate::support::dds::*;
use nosecap::msgs::builtin_interfaces::Time;
use nosecap::msgs::geometry_msgs::PoseStamped;
use nosecap::msgs::nosecap_msgs::{BoosterState, ClearanceStatus, ContactEvent, SeparationCommand};
use nosecap::msgs::rosgraph_msgs::Clock;
use ros2_client::parameters::raw;
use ros2_client::qos::{Durability, History};
use ros2_client::rcl_interfaces::{
    GetParametersRequest, GetParametersResponse, ListParametersRequest, ListParametersResponse,
    SetParametersRequest, SetParametersResponse,
};
use ros2_client::{
    Log, MessageTypeName, Name, Parameter, ParameterValue, QosProfile, ServiceMapping,
    ServiceTypeName,
};
use std::io::Write;
use std::time::Duration;

const T: Duration = Duration::from_secs(30);

fn status_qos() -> QosProfile {
    reliable(100, Durability::TransientLocal)
}

fn of(s: &[ClearanceStatus], id: u32) -> Option<ClearanceStatus> {
    s.iter().rev().find(|m| m.command_id == id).cloned()
}

fn is_final(m: &ClearanceStatus) -> bool {
    matches!(
        m.phase,
        ClearanceStatus::CLEARED | ClearanceStatus::CONTACT | ClearanceStatus::REJECTED
    )
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore = "needs a network namespace"]
async fn every_bad_input_is_rejected_with_a_reason_and_repeats_are_logged() {
    require_netns();
    let domain = domain();
    // Real time, so that a second command arrives while the first runs.
    let node = start_node(domain, setup(&["--ros-args", "-p", "time_scale:=1.0"]));
    let mut peer = Peer::new(domain, "tester");
    let booster = peer.publisher::<BoosterState>("/booster_state", best_effort(10));
    let commands = peer
        .publisher::<SeparationCommand>("/separation_command", reliable(10, Durability::Volatile));
    let status = peer.subscription::<ClearanceStatus>("/clearance_status", status_qos());
    let rosout_qos = reliable(1000, Durability::TransientLocal);
    let rosout_topic = peer
        .node
        .create_topic(
            &Name::parse("/rosout").unwrap(),
            MessageTypeName::new("rcl_interfaces", "Log"),
            &rosout_qos,
        )
        .unwrap();
    let rosout = peer
        .node
        .create_subscription::<Log>(&rosout_topic, Some(rosout_qos))
        .unwrap();
    peer.wait_matched(&commands, "separation_command").await;
    peer.wait_matched(&booster, "booster_state").await;
    peer.wait_publisher(&status, "clearance_status").await;

    let ask = |id: u32| {
        let status = &status;
        async move {
            let st = collect_until(status, T, |s| of(s, id).is_some_and(|m| is_final(&m))).await;
            of(&st, id).unwrap()
        }
    };

    // No booster state yet.
    commands.publish(run0464_command(1, true)).unwrap();
    let r = ask(1).await;
    assert_eq!(r.phase, ClearanceStatus::REJECTED);
    assert!(r.detail.contains("no booster_state"), "{}", r.detail);

    // Bad booster fields, one at a time.
    let good = run0464_booster();
    let cases: Vec<(BoosterState, &str)> = vec![
        (
            BoosterState {
                dynamic_pressure: f64::NAN,
                ..good.clone()
            },
            "booster_state.dynamic_pressure = NaN",
        ),
        (
            BoosterState {
                angle_of_attack: f64::INFINITY,
                ..good.clone()
            },
            "booster_state.angle_of_attack = inf",
        ),
        (
            BoosterState {
                flight_path_angle: 2.0,
                ..good.clone()
            },
            "booster_state.flight_path_angle = 2",
        ),
        (
            BoosterState {
                pitch_rate: -500.0,
                ..good.clone()
            },
            "booster_state.pitch_rate = -500",
        ),
        (
            BoosterState {
                dynamic_pressure: -1.0,
                ..good.clone()
            },
            "booster_state.dynamic_pressure = -1",
        ),
        (
            BoosterState {
                air_density: -0.5,
                ..good.clone()
            },
            "booster_state.air_density = -0.5",
        ),
        (
            BoosterState {
                gravity: f64::NAN,
                ..good.clone()
            },
            "booster_state.gravity = NaN",
        ),
        (
            BoosterState {
                air_density: 0.0,
                altitude: 200_000.0,
                ..good.clone()
            },
            "booster_state.altitude = 200000",
        ),
    ];
    for (i, (b, why)) in cases.into_iter().enumerate() {
        send_booster(&booster, &b).await;
        let id = 10 + i as u32;
        commands.publish(run0464_command(id, true)).unwrap();
        let r = ask(id).await;
        assert_eq!(r.phase, ClearanceStatus::REJECTED, "{why}");
        assert!(r.detail.contains(why), "{why}: {}", r.detail);
    }

    // Bad command fields.
    send_booster(&booster, &good).await;
    for (id, c, why) in [
        (
            30,
            command(30, f64::NAN, true),
            "separation_command.delta_v = NaN",
        ),
        (
            31,
            command(31, -3.0, true),
            "separation_command.delta_v = -3",
        ),
        (
            32,
            command(32, 5000.0, true),
            "separation_command.delta_v = 5000",
        ),
        (
            33,
            SeparationCommand {
                duration: -1.0,
                ..run0464_command(33, true)
            },
            "separation_command.duration = -1",
        ),
        (
            34,
            SeparationCommand {
                duration: f64::INFINITY,
                ..run0464_command(34, true)
            },
            "separation_command.duration = inf",
        ),
    ] {
        commands.publish(c).unwrap();
        let r = ask(id).await;
        assert_eq!(r.phase, ClearanceStatus::REJECTED, "{why}");
        assert!(r.detail.contains(why), "{why}: {}", r.detail);
    }

    // Busy: a second command while the first runs (0.16 s in real time).
    commands.publish(run0464_command(40, true)).unwrap();
    tokio::time::sleep(Duration::from_millis(20)).await;
    commands.publish(run0464_command(41, true)).unwrap();
    let r = ask(41).await;
    assert_eq!(r.phase, ClearanceStatus::REJECTED);
    assert!(r.detail.contains("busy: separation 40"), "{}", r.detail);
    assert_eq!(ask(40).await.phase, ClearanceStatus::CLEARED);

    // A repeated id is ignored (no new status) and logged on /rosout.
    commands.publish(run0464_command(40, true)).unwrap();
    commands.publish(run0464_command(42, true)).unwrap();
    let st = collect_until(&status, T, |s| of(s, 42).is_some_and(|m| is_final(&m))).await;
    assert!(
        st.iter().all(|m| m.command_id != 40),
        "id 40 was not run again: {st:?}"
    );
    let logs = collect_until(&rosout, T, |l| {
        l.iter()
            .any(|m| m.get_msg().contains("ignored separation_command id 40"))
    })
    .await;
    let line = logs
        .iter()
        .find(|m| m.get_msg().contains("ignored separation_command id 40"))
        .unwrap();
    assert_eq!(line.name(), "nosecap");
    assert_eq!(line.get_level(), Log::INFO);
    assert!(logs
        .iter()
        .any(|m| m.get_level() == Log::WARN
            && m.get_msg().contains("REJECTED separation_command id 41")));

    node.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore = "needs a network namespace"]
async fn a_late_subscriber_sees_the_current_phase_and_the_contact() {
    let mut rig = Rig::start(&["--ros-args", "-p", "time_scale:=0.0"], "tester");
    let domain = rig.domain;
    let Io {
        booster,
        commands,
        status,
    } = rig.io().await;
    send_booster(&booster, &run0464_booster()).await;
    commands.publish(run0464_command(5, false)).unwrap();
    let st = collect_until(&status, T, |s| of(s, 5).is_some_and(|m| is_final(&m))).await;
    assert_eq!(of(&st, 5).unwrap().phase, ClearanceStatus::CONTACT);

    // A new participant joining now, as a late `ros2 topic echo` would: the last status it
    // receives is the current phase. (RustDDS 0.15.1 trims a reliable writer's history to its
    // depth only every 6 s, so right after a run a late joiner may first get the run's
    // earlier statuses too.)
    let mut late = Peer::new(domain, "late_echo");
    let status2 = late.subscription::<ClearanceStatus>("/clearance_status", status_qos());
    let contacts = late
        .subscription::<ContactEvent>("/contact_event", reliable(10, Durability::TransientLocal));
    let got = collect_until(&status2, T, |s| {
        s.last().is_some_and(|m| m.command_id == 5 && is_final(m))
    })
    .await;
    assert_eq!(got.last().unwrap().phase, ClearanceStatus::CONTACT);
    let c = collect_until(&contacts, T, |c| !c.is_empty()).await;
    assert_eq!(c[0].command_id, 5);
    assert_eq!(c[0].point_name, "thruster_post_corner_plus_z1");
    // After the trim, a late joiner gets exactly the current phase (depth 1).
    tokio::time::sleep(Duration::from_secs(7)).await;
    let mut later = Peer::new(domain, "later_echo");
    let status3 = later.subscription::<ClearanceStatus>("/clearance_status", status_qos());
    let got = collect_until(&status3, T, |s| !s.is_empty()).await;
    tokio::time::sleep(Duration::from_millis(300)).await;
    assert!(status3.take().unwrap().is_none(), "depth 1: one status");
    assert_eq!(
        (got[0].phase, got[0].command_id),
        (ClearanceStatus::CONTACT, 5)
    );

    rig.stop().await;
}

async fn call<Req, Resp>(
    peer: &mut Peer,
    node_fqn: &str,
    service: &str,
    srv_type: &str,
    req: Req,
) -> Resp
where
    Req: ros2_client::Message + Clone + 'static,
    Resp: ros2_client::Message + 'static,
{
    let qos = QosProfile::publisher_default().history(History::KeepLast { depth: 1 });
    let client = peer
        .node
        .create_client::<Req, Resp>(
            ServiceMapping::Enhanced,
            &Name::new(node_fqn, service).unwrap(),
            &ServiceTypeName::new("rcl_interfaces", srv_type),
            qos.clone(),
            qos,
        )
        .unwrap();
    // ros2-client's `wait_for_service` checks the match state once, then again only when a
    // graph event arrives, and drops events while its 8-deep channel is full (a burst of
    // discovery on a loaded machine): one wait can sleep through the match. Wait again every
    // second (each new wait checks the current state first) until the deadline.
    let deadline = tokio::time::Instant::now() + T;
    while tokio::time::timeout(Duration::from_secs(1), client.wait_for_service(&peer.node))
        .await
        .is_err()
    {
        assert!(
            tokio::time::Instant::now() < deadline,
            "{node_fqn}/{service} did not appear within {T:?}"
        );
    }
    // The client may see the server before the server has matched the client's response
    // reader (discovery is not symmetric in time), so the first reply can be lost: ask again,
    // as `ros2 param` would be re-run, waiting longer each time (a loaded machine answers
    // slowly), until the deadline.
    let deadline = tokio::time::Instant::now() + T;
    let mut wait = Duration::from_secs(1);
    while tokio::time::Instant::now() < deadline {
        let id = client.async_send_request(req.clone()).await.unwrap();
        if let Ok(r) = tokio::time::timeout(wait, client.async_receive_response(id)).await {
            return r.unwrap();
        }
        wait = (wait * 2).min(Duration::from_secs(8));
    }
    panic!("no response from {node_fqn}/{service} within {T:?}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore = "needs a network namespace"]
async fn remapping_namespace_launch_params_file_and_parameter_services() {
    require_netns();
    let domain = domain();
    // What launch_ros passes: name, namespace, a temporary params file keyed '/ns/name',
    // remappings, and a trailing bare --ros-args.
    let dir = tempfile::tempdir().unwrap();
    let params = dir.path().join("launch_params_abcd");
    let mut f = std::fs::File::create(&params).unwrap();
    writeln!(
        f,
        "/sim/cap:\n  ros__parameters:\n    time_scale: 0.0\n    frame_id: srb\n    child_frame_id: cap"
    )
    .unwrap();
    let params = params.to_str().unwrap().to_string();
    let node = start_node(
        domain,
        setup(&[
            "--ros-args",
            "-r",
            "__node:=cap",
            "-r",
            "__ns:=/sim",
            "--params-file",
            &params,
            "-r",
            "cap_pose:=pose_out",
            "-r",
            "cap:booster_state:=/srb/state",
            "--ros-args",
        ]),
    );
    let mut peer = Peer::new(domain, "tester");
    let booster = peer.publisher::<BoosterState>("/srb/state", best_effort(10));
    let commands = peer.publisher::<SeparationCommand>(
        "/sim/separation_command",
        reliable(10, Durability::Volatile),
    );
    let status = peer.subscription::<ClearanceStatus>("/sim/clearance_status", status_qos());
    let poses =
        peer.subscription::<PoseStamped>("/sim/pose_out", reliable(100, Durability::Volatile));
    peer.wait_matched(&commands, "/sim/separation_command")
        .await;
    peer.wait_matched(&booster, "/srb/state").await;
    peer.wait_publisher(&poses, "/sim/pose_out").await;

    // Parameters over the services of /sim/cap, as `ros2 param list/get/set` use them.
    let listed: ListParametersResponse = call(
        &mut peer,
        "/sim/cap",
        "list_parameters",
        "ListParameters",
        ListParametersRequest {
            prefixes: vec![],
            depth: 0,
        },
    )
    .await;
    for name in [
        "time_scale",
        "step",
        "duration",
        "integrator",
        "vehicle",
        "frame_id",
        "child_frame_id",
        "publish_every",
        "use_sim_time",
    ] {
        assert!(
            listed.result.names.iter().any(|n| n == name),
            "{name}: {:?}",
            listed.result.names
        );
    }
    let got: GetParametersResponse = call(
        &mut peer,
        "/sim/cap",
        "get_parameters",
        "GetParameters",
        GetParametersRequest {
            names: vec!["time_scale".into(), "frame_id".into(), "step".into()],
        },
    )
    .await;
    let values: Vec<ParameterValue> = got.values.into_iter().map(ParameterValue::from).collect();
    assert_eq!(
        values,
        [
            ParameterValue::Double(0.0),
            ParameterValue::String("srb".into()),
            ParameterValue::Double(0.00390625)
        ]
    );
    let set = |name: &str, value: ParameterValue| SetParametersRequest {
        parameter: vec![raw::Parameter::from(Parameter {
            name: name.into(),
            value,
        })],
    };
    let r: SetParametersResponse = call(
        &mut peer,
        "/sim/cap",
        "set_parameters",
        "SetParameters",
        set("time_scale", ParameterValue::Double(-2.0)),
    )
    .await;
    assert!(!r.results[0].successful);
    assert!(
        r.results[0].reason.contains("0..1e6"),
        "{}",
        r.results[0].reason
    );
    let r: SetParametersResponse = call(
        &mut peer,
        "/sim/cap",
        "set_parameters",
        "SetParameters",
        set("integrator", ParameterValue::String("euler".into())),
    )
    .await;
    assert!(!r.results[0].successful);
    assert!(
        r.results[0].reason.contains("'rk4' or 'legacy'"),
        "{}",
        r.results[0].reason
    );
    let r: SetParametersResponse = call(
        &mut peer,
        "/sim/cap",
        "set_parameters",
        "SetParameters",
        set("publish_every", ParameterValue::Integer(10)),
    )
    .await;
    assert!(r.results[0].successful, "{}", r.results[0].reason);

    // The new publish_every applies to the next run: steps 0, 10, 20, 30, 40, the last (41)
    // and the step holding the envelope crossing (the report's DISTIN event).
    let sled = nosecap::config::builtin_case("run0464_sled")
        .unwrap()
        .run()
        .unwrap();
    let crossing_step = (sled.crossing.unwrap().elapsed_s / 0.00390625).ceil() as u64;
    let mut want: Vec<u64> = vec![0, 10, 20, 30, 40, 41, crossing_step];
    want.sort();
    want.dedup();
    let booster_task = keep_booster_coming(booster);
    wait_booster_held(&commands, &status, 900..1000).await;
    commands.publish(run0464_command(3, true)).unwrap();
    let st = collect_until(&status, T, |s| of(s, 3).is_some_and(|m| is_final(&m))).await;
    assert_eq!(of(&st, 3).unwrap().phase, ClearanceStatus::CLEARED);
    assert_eq!(of(&st, 3).unwrap().header.frame_id, "srb");
    let p = collect_until(&poses, T, |p| p.len() >= want.len()).await;
    assert!(p.iter().all(|p| p.header.frame_id == "srb"));
    tokio::time::sleep(Duration::from_millis(200)).await;
    let extra = poses.take().unwrap();
    assert!(
        extra.is_none(),
        "no more than {} poses: {p:?} then {extra:?}",
        want.len()
    );
    booster_task.abort();
    node.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore = "needs a network namespace"]
async fn use_sim_time_follows_clock_and_catches_up_in_whole_steps() {
    require_netns();
    let domain = domain();
    let node = start_node(domain, setup(&["--ros-args", "-p", "use_sim_time:=true"]));
    let mut peer = Peer::new(domain, "tester");
    let booster = peer.publisher::<BoosterState>("/booster_state", best_effort(10));
    let commands = peer
        .publisher::<SeparationCommand>("/separation_command", reliable(10, Durability::Volatile));
    // As `ros2 bag play --clock` publishes it: rclcpp's ClockQoS.
    let clock = peer.publisher::<Clock>("/clock", best_effort(1));
    let poses = peer.subscription::<PoseStamped>("/cap_pose", reliable(100, Durability::Volatile));
    let status = peer.subscription::<ClearanceStatus>("/clearance_status", status_qos());
    peer.wait_matched(&commands, "separation_command").await;
    peer.wait_matched(&booster, "booster_state").await;
    peer.wait_matched(&clock, "/clock").await;
    peer.wait_publisher(&poses, "cap_pose").await;

    let step_ns: i64 = 3_906_250;
    let t0: i64 = 100_000_000_000;
    let tick = |ns: i64| Clock {
        clock: Time::from_nanos(ns),
    };
    // Time reads 0 until the first /clock: the IDLE status is stamped 0.
    let idle = collect_until(&status, T, |s| !s.is_empty()).await;
    assert_eq!(idle[0].header.stamp.to_nanos(), 0);
    for _ in 0..3 {
        clock.publish(tick(t0)).unwrap();
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    send_booster(&booster, &run0464_booster()).await;
    commands.publish(run0464_command(9, true)).unwrap();
    let first = collect_until(&poses, T, |p| !p.is_empty()).await;
    assert_eq!(
        first[0].header.stamp.to_nanos(),
        t0,
        "step 0 at the clock's time"
    );
    // The clock stands still: no step.
    tokio::time::sleep(Duration::from_millis(300)).await;
    assert!(
        poses.take().unwrap().is_none(),
        "no step without /clock moving"
    );
    // Ten steps and a half: exactly ten steps.
    clock
        .publish(tick(t0 + 10 * step_ns + step_ns / 2))
        .unwrap();
    let p = collect_until(&poses, T, |p| p.len() >= 10).await;
    let stamps: Vec<i64> = p.iter().map(|p| p.header.stamp.to_nanos()).collect();
    assert_eq!(
        stamps,
        (1..=10).map(|k| t0 + k * step_ns).collect::<Vec<_>>()
    );
    tokio::time::sleep(Duration::from_millis(200)).await;
    assert!(poses.take().unwrap().is_none(), "still ten steps");
    // A jump of 10 s: the rest of the run in whole steps, ending CLEARED at step 41.
    clock.publish(tick(t0 + 10_000_000_000)).unwrap();
    let end = t0 + 41 * step_ns;
    let p = collect_until(&poses, T, |p| {
        p.iter().any(|p| p.header.stamp.to_nanos() == end)
    })
    .await;
    let stamps: Vec<i64> = p.iter().map(|p| p.header.stamp.to_nanos()).collect();
    assert!(stamps.windows(2).all(|w| w[1] > w[0]), "{stamps:?}");
    assert!(
        stamps
            .iter()
            .all(|s| (s - t0) % step_ns == 0 && *s > t0 + 10 * step_ns),
        "whole steps after step 10: {stamps:?}"
    );
    let st = collect_until(&status, T, |s| of(s, 9).is_some_and(|m| is_final(&m))).await;
    let fin = of(&st, 9).unwrap();
    assert_eq!(fin.phase, ClearanceStatus::CLEARED);
    assert_eq!(fin.header.stamp.to_nanos(), t0 + 41 * step_ns);
    node.stop().await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore = "needs a network namespace"]
async fn garbage_on_a_subscribed_topic_is_logged_and_dropped() {
    require_netns();
    let domain = domain();
    let node = start_node(domain, setup(&["--ros-args", "-p", "time_scale:=0.0"]));
    let mut peer = Peer::new(domain, "tester");
    // Writers with the right DDS type names whose payloads are not those types: one byte, too
    // short for any field.
    let qos = reliable(10, Durability::Volatile);
    let garbage_topic = |peer: &mut Peer, topic: &str, ty: &str| {
        let t = peer
            .node
            .create_topic(
                &Name::parse(topic).unwrap(),
                MessageTypeName::new("nosecap_msgs", ty),
                &qos,
            )
            .unwrap();
        peer.node
            .create_publisher::<u8>(&t, Some(qos.clone()))
            .unwrap()
    };
    let bad_booster = garbage_topic(&mut peer, "/booster_state", "BoosterState");
    let bad_command = garbage_topic(&mut peer, "/separation_command", "SeparationCommand");
    let booster = peer.publisher::<BoosterState>("/booster_state", best_effort(10));
    let commands = peer
        .publisher::<SeparationCommand>("/separation_command", reliable(10, Durability::Volatile));
    let status = peer.subscription::<ClearanceStatus>("/clearance_status", status_qos());
    let rosout_qos = reliable(1000, Durability::TransientLocal);
    let rosout_topic = peer
        .node
        .create_topic(
            &Name::parse("/rosout").unwrap(),
            MessageTypeName::new("rcl_interfaces", "Log"),
            &rosout_qos,
        )
        .unwrap();
    let rosout = peer
        .node
        .create_subscription::<Log>(&rosout_topic, Some(rosout_qos))
        .unwrap();
    peer.wait_matched(&bad_booster, "booster_state").await;
    peer.wait_matched(&bad_command, "separation_command").await;
    peer.wait_matched(&commands, "separation_command").await;
    peer.wait_matched(&booster, "booster_state").await;
    // The node's booster_state reader is best effort: what the garbage writer sends before the
    // node's side of discovery has matched it is lost. Keep the garbage coming until both drops
    // are logged.
    let garbage = tokio::spawn(async move {
        for i in 0u8.. {
            let _ = bad_booster.publish(i);
            let _ = bad_command.publish(i);
            tokio::time::sleep(Duration::from_millis(50)).await;
        }
    });
    let logs = collect_until(&rosout, T, |l| {
        let dropped = |topic: &str| {
            l.iter().any(|m| {
                m.get_msg()
                    .contains(&format!("dropped an undecodable message on {topic}"))
            })
        };
        dropped("/booster_state") && dropped("/separation_command")
    })
    .await;
    garbage.abort();
    assert!(logs.iter().all(|m| m.get_level() <= Log::WARN));
    // The node keeps serving.
    let booster_task = keep_booster_coming(booster);
    wait_booster_held(&commands, &status, 900..1000).await;
    commands.publish(run0464_command(8, true)).unwrap();
    let st = collect_until(&status, T, |s| of(s, 8).is_some_and(|m| is_final(&m))).await;
    assert_eq!(of(&st, 8).unwrap().phase, ClearanceStatus::CLEARED);
    booster_task.abort();
    node.stop().await;
}
