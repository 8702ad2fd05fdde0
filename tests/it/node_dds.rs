//! The node over real DDS on loopback: a ros2-client peer publishes booster state and commands
//! and checks what the node publishes against the batch runner (`Case::run`) on the same inputs.

use crate::support::dds::*;
use crate::support::fixtures;
use nosecap::model::contact::FeatureNames;
use nosecap::model::Outcome;
use nosecap::msgs::nosecap_msgs::ClearanceStatus;
use std::time::Duration;

const T: Duration = Duration::from_secs(30);

fn final_phase(s: &[ClearanceStatus], id: u32) -> bool {
    s.iter().any(|m| {
        m.command_id == id
            && matches!(
                m.phase,
                ClearanceStatus::CLEARED | ClearanceStatus::CONTACT | ClearanceStatus::REJECTED
            )
    })
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore = "needs a network namespace"]
async fn clearing_and_contact_runs_match_the_batch_runner() {
    let mut rig = Rig::start(&["--ros-args", "-p", "time_scale:=1.0"], "tester");
    let Io {
        booster,
        commands,
        status,
    } = rig.io().await;
    let poses = rig.poses().await;
    let contacts = rig.contacts().await;

    // The node announced IDLE (transient local) at start.
    let first = collect_until(&status, T, |s| !s.is_empty()).await;
    assert_eq!(first[0].phase, ClearanceStatus::IDLE, "{first:?}");

    send_booster(&booster, &run0464_booster()).await;

    // Sled (no afterbody): clears.
    let sled = fixtures::case("run0464_sled");
    let want = sled.run().unwrap();
    assert_eq!(want.outcome, Outcome::Cleared);
    commands.publish(run0464_command(1, true)).unwrap();
    let st = collect_until(&status, T, |s| final_phase(s, 1)).await;
    let pose = collect_until(&poses, T, |p| p.len() >= 42).await;
    let run: Vec<_> = st.iter().filter(|m| m.command_id == 1).collect();
    assert!(run
        .iter()
        .take(run.len() - 1)
        .all(|m| m.phase == ClearanceStatus::SEPARATING));
    let last = run.last().unwrap();
    assert_eq!(last.phase, ClearanceStatus::CLEARED, "{last:?}");
    assert_eq!(last.elapsed, want.final_sample.elapsed_s);
    assert_eq!(last.min_clearance, want.min_clearance_m);
    assert_eq!(last.header.frame_id, "booster");
    // Real time: every step's pose arrives, in order, and the last is the batch runner's.
    assert_eq!(pose.len(), 42, "steps 0..=41");
    let p = pose.last().unwrap();
    assert_eq!(p.pose.position.x, want.final_sample.booster.x_m);
    assert_eq!(p.pose.position.z, want.final_sample.booster.z_m);
    let stamps: Vec<i64> = pose.iter().map(|p| p.header.stamp.to_nanos()).collect();
    assert!(
        stamps.windows(2).all(|w| w[1] - w[0] == 3_906_250),
        "{stamps:?}"
    );

    // Afterbody present: contact.
    let prox = fixtures::case("run0464_proximity");
    let want = prox.run().unwrap();
    let want_contact = want
        .contact
        .expect("run 0464 with the afterbody makes contact");
    commands.publish(run0464_command(2, false)).unwrap();
    let st = collect_until(&status, T, |s| final_phase(s, 2)).await;
    let last = st.iter().rev().find(|m| m.command_id == 2).unwrap();
    assert_eq!(last.phase, ClearanceStatus::CONTACT, "{last:?}");
    assert_eq!(last.min_clearance, want.min_clearance_m);
    let c = collect_until(&contacts, T, |c| c.iter().any(|c| c.command_id == 2)).await;
    let c = c.iter().find(|c| c.command_id == 2).unwrap();
    assert_eq!(c.elapsed, want_contact.elapsed_s);
    assert_eq!(c.distance_up_pack, want_contact.distance_up_pack_m);
    assert_eq!(c.point.x, want_contact.point_booster.x);
    assert_eq!(c.point.z, want_contact.point_booster.y);
    assert_eq!(c.relative_speed, want_contact.relative_speed_mps);
    let vehicle = &prox.vehicle;
    assert_eq!(c.point_name, want_contact.point_name(vehicle));
    assert_eq!(c.pack_feature, want_contact.pack_feature_name(vehicle));
    assert_eq!(c.normal_velocity, want_contact.normal_velocity_mps);
    assert_eq!(c.impact_energy, want_contact.impact_energy_j);

    rig.stop().await;
}

/// The node at its defaults (the report's step, 2^-8 s) answers CONTACT where a fine-step run of
/// the same inputs contacts: DV = 23.9 m/s with the afterbody, whose pass dips into the pack
/// between two step ends (a step-end check at 2^-8 s cleared it).
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore = "needs a network namespace"]
async fn node_at_defaults_answers_contact_where_a_fine_step_run_does() {
    let dv = 23.9;
    let mut fine = fixtures::case("run0464_proximity");
    fine.conditions.delta_v_mps = dv;
    fine.options.step_s = 0.000_061_035_156_25;
    let fine = fine.run().unwrap();
    assert_eq!(fine.outcome, Outcome::Contact, "{fine:?}");

    let mut rig = Rig::start(&[], "tester");
    let Io {
        booster,
        commands,
        status,
    } = rig.io().await;
    let contacts = rig.contacts().await;
    send_booster(&booster, &run0464_booster()).await;
    commands.publish(fixtures::command(7, dv, false)).unwrap();
    let st = collect_until(&status, T, |s| final_phase(s, 7)).await;
    let last = st.iter().rev().find(|m| m.command_id == 7).unwrap();
    assert_eq!(last.phase, ClearanceStatus::CONTACT, "{last:?}");
    assert!(last.min_clearance < 0.0, "{last:?}");
    let c = collect_until(&contacts, T, |c| c.iter().any(|c| c.command_id == 7)).await;
    let c = c.iter().find(|c| c.command_id == 7).unwrap();
    assert!(c.located, "{c:?}");
    // The same instant as the fine-step run to within the trajectories' difference.
    let f = fine.contact.unwrap();
    assert!(
        (c.elapsed - f.elapsed_s).abs() < 1e-4,
        "{} {}",
        c.elapsed,
        f.elapsed_s
    );
    assert!(c.normal_velocity < 0.0 && c.impact_energy > 0.0, "{c:?}");
    rig.stop().await;
}

/// The report's DIST vehicle (`srb_nose_cap_dist.toml`, its contact check from the report's
/// 0.0195313 s) over DDS: `CapState.checking` is false at every step before that instant and
/// true from it on, and `ClearanceStatus.min_clearance` is the current clearance before the
/// window and never rises inside it, ending at the batch runner's minimum.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore = "needs a network namespace"]
async fn dist_vehicle_checks_from_its_window_and_min_clearance_never_rises_in_it() {
    use nosecap::msgs::nosecap_msgs::CapState;
    let path = format!(
        "vehicle:={}/config/vehicles/srb_nose_cap_dist.toml",
        env!("CARGO_MANIFEST_DIR")
    );
    let vehicle =
        nosecap::config::load_vehicle(std::path::Path::new(&path["vehicle:=".len()..])).unwrap();
    let window = vehicle.envelope.check_after_s;
    assert!(window > 0.019 && window < 0.02, "{window}");
    let mut case = fixtures::case("run0464_proximity");
    case.vehicle = vehicle;
    let want = case.run().unwrap();

    let mut rig = Rig::start(
        &["--ros-args", "-p", &path, "-p", "time_scale:=1.0"],
        "tester",
    );
    let Io {
        booster,
        commands,
        status,
    } = rig.io().await;
    let states = rig.peer.subscription::<CapState>(
        "/cap_state",
        reliable(1000, ros2_client::qos::Durability::Volatile),
    );
    rig.peer.wait_publisher(&states, "cap_state").await;
    send_booster(&booster, &run0464_booster()).await;
    commands.publish(run0464_command(3, false)).unwrap();
    let st = collect_until(&status, T, |s| final_phase(s, 3)).await;
    let cap = collect_until(&states, T, |c| c.len() >= 42).await;

    let before = cap.iter().filter(|c| c.elapsed < window).count();
    assert_eq!(before, 6, "steps 0..=5 lie before {window} s");
    for c in &cap {
        assert_eq!(c.checking, c.elapsed >= window, "step {}", c.step);
    }
    let run: Vec<&ClearanceStatus> = st
        .iter()
        .filter(|m| m.command_id == 3 && m.phase == ClearanceStatus::SEPARATING)
        .collect();
    let (mut last, mut inside) = (f64::INFINITY, 0);
    for m in &run {
        if m.elapsed < window {
            assert_eq!(
                m.min_clearance, m.clearance,
                "before the window, at {} s",
                m.elapsed
            );
        } else {
            assert!(
                m.min_clearance <= last && m.min_clearance <= m.clearance,
                "min_clearance rose at {} s: {} after {last}",
                m.elapsed,
                m.min_clearance
            );
            last = m.min_clearance;
            inside += 1;
        }
    }
    assert!(inside >= 30, "{inside} statuses inside the window");
    let end = st.iter().rev().find(|m| m.command_id == 3).unwrap();
    assert_eq!(end.min_clearance, want.min_clearance_m, "{end:?}");
    println!(
        "DIST vehicle over DDS: {before} cap_state before the {window} s window with checking \
         false, {inside} statuses inside it with min_clearance never rising, final {} m",
        end.min_clearance
    );
    rig.stop().await;
}
