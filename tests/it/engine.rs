//! The engine (`nosecap::engine`) without DDS: a run matches the batch runner and ends in its
//! outcome, commands are rejected with the reason or ignored when repeated, density and gravity
//! come from the altitude when not given, and `publish_every` thins the per-step streams.
//! Run 0464 comes from `config/cases` (see `support::fixtures`).

use crate::support::fixtures::{case, run0464_booster, run0464_command};
use nosecap::engine::{conditions, inputs_for, CommandOutcome, Engine, EngineConfig, StepOutputs};
use nosecap::model::{atmosphere, Outcome, Vehicle};
use nosecap::msgs::builtin_interfaces::Time;
use nosecap::msgs::nosecap_msgs::{BoosterState, ClearanceStatus, SeparationCommand};
use std::sync::Arc;

fn config() -> EngineConfig {
    EngineConfig::with_vehicle(Arc::new(Vehicle::srb_nose_cap()))
}

/// Run 0464 (`config/cases/run0464_sled.toml`) as a booster state and command 7.
fn run0464(free_flight: bool) -> (BoosterState, SeparationCommand) {
    (run0464_booster(), run0464_command(7, free_flight))
}

fn drive(e: &mut Engine) -> Vec<StepOutputs> {
    let mut v = Vec::new();
    while let Some(r) = e.step(Time::default()) {
        v.push(r.unwrap());
    }
    v
}

#[test]
fn a_run_matches_the_batch_runner_and_ends_in_its_outcome() {
    for free_flight in [false, true] {
        let p = config();
        let mut e = Engine::new();
        let (b, c) = run0464(free_flight);
        e.booster_state(b.clone());
        let case = e.case_for(&p, &b, &c).unwrap();
        let summary = case.run().unwrap();
        let CommandOutcome::Accepted(first) = e.command(&p, &c, Time::default()) else {
            panic!("not accepted")
        };
        assert_eq!(
            first.messages.clearance_status.phase,
            ClearanceStatus::SEPARATING
        );
        assert_eq!(first.step, 0);
        let emits = drive(&mut e);
        assert_eq!(emits.len() as u64, case.options.total_steps().unwrap());
        let last = emits.last().unwrap();
        let want = match summary.outcome {
            Outcome::Cleared => ClearanceStatus::CLEARED,
            Outcome::Contact => ClearanceStatus::CONTACT,
        };
        let st = &last.messages.clearance_status;
        assert_eq!(st.phase, want);
        assert_eq!(st.min_clearance, summary.min_clearance_m);
        assert_eq!(st.elapsed, summary.final_sample.elapsed_s);
        assert_eq!(
            last.messages.cap_pose.pose.position.x,
            summary.final_sample.booster.x_m
        );
        let contacts: Vec<_> = emits
            .iter()
            .filter_map(|x| x.messages.contact_event.clone())
            .collect();
        assert_eq!(contacts.len(), usize::from(summary.contact.is_some()));
        if let (Some(k), Some(m)) = (contacts.first(), summary.contact) {
            assert_eq!(k.elapsed, m.elapsed_s);
            assert_eq!(k.distance_up_pack, m.distance_up_pack_m);
        }
        assert!(emits[..emits.len() - 1].iter().all(|x| {
            x.messages.clearance_status.phase == ClearanceStatus::SEPARATING
                && x.command_id == 7
                && x.messages.cap_state.command_id == 7
        }));
        assert!(!e.is_running());
    }
}

#[test]
fn rejections_say_why_and_repeats_are_ignored() {
    let p = config();
    let mut e = Engine::new();
    let (b, c) = run0464(false);
    let t = Time::default();
    let detail = |o: CommandOutcome| match o {
        CommandOutcome::Rejected(s) => {
            assert_eq!(s.phase, ClearanceStatus::REJECTED);
            s.detail
        }
        other => panic!("{other:?}"),
    };
    assert!(detail(e.command(&p, &c, t)).contains("no booster_state"));
    assert!(matches!(e.command(&p, &c, t), CommandOutcome::Repeated(7)));
    let with = |id: u32| SeparationCommand { id, ..c.clone() };
    let mut bad = b.clone();
    bad.dynamic_pressure = f64::NAN;
    e.booster_state(bad);
    assert!(detail(e.command(&p, &with(8), t)).contains("booster_state.dynamic_pressure = NaN"));
    let mut bad = b.clone();
    bad.angle_of_attack = 4.0;
    e.booster_state(bad);
    assert!(detail(e.command(&p, &with(9), t)).contains("booster_state.angle_of_attack = 4"));
    let mut bad = b.clone();
    bad.air_density = 0.0;
    bad.altitude = 1e6;
    e.booster_state(bad);
    assert!(detail(e.command(&p, &with(10), t)).contains("booster_state.altitude = 1000000"));
    let mut bad = b.clone();
    bad.gravity = -1.0;
    e.booster_state(bad);
    assert!(detail(e.command(&p, &with(15), t)).contains("booster_state.gravity = -1"));
    e.booster_state(b.clone());
    for (cmd, why) in [
        (
            SeparationCommand {
                id: 11,
                delta_v: f64::INFINITY,
                ..c.clone()
            },
            "separation_command.delta_v = inf",
        ),
        (
            SeparationCommand {
                id: 12,
                delta_v: -1.0,
                ..c.clone()
            },
            "separation_command.delta_v = -1",
        ),
        (
            SeparationCommand {
                id: 13,
                duration: -1.0,
                ..c.clone()
            },
            "separation_command.duration = -1",
        ),
        (
            SeparationCommand {
                id: 14,
                duration: 1e9,
                ..c.clone()
            },
            "10 000 000 steps",
        ),
    ] {
        let d = detail(e.command(&p, &cmd, t));
        assert!(d.contains(why), "{d}");
    }
    assert!(matches!(
        e.command(&p, &with(20), t),
        CommandOutcome::Accepted(_)
    ));
    assert!(detail(e.command(&p, &with(21), t)).contains("busy: separation 20"));
    assert!(matches!(
        e.command(&p, &with(20), t),
        CommandOutcome::Repeated(20)
    ));
}

#[test]
fn density_and_gravity_from_altitude_when_zero() {
    let (mut b, c) = run0464(false);
    b.air_density = 0.0;
    b.gravity = 0.0;
    b.altitude = 5000.0;
    let cond = conditions(&b, &c).unwrap();
    assert_eq!(
        cond.air_density_kg_m3,
        atmosphere::standard_air(5000.0).unwrap().density_kg_m3
    );
    assert_eq!(cond.gravity_mps2, atmosphere::gravity(5000.0).unwrap());
}

#[test]
fn publish_every_thins_the_streams_but_keeps_the_last_step() {
    let p = EngineConfig {
        publish_every: 10,
        ..config()
    };
    let mut e = Engine::new();
    let (b, c) = run0464(true);
    e.booster_state(b);
    assert!(matches!(
        e.command(&p, &c, Time::default()),
        CommandOutcome::Accepted(_)
    ));
    let emits = drive(&mut e);
    let published: Vec<u64> = emits.iter().filter(|x| x.publish).map(|x| x.step).collect();
    assert!(published.contains(&10) && published.contains(&40) && published.contains(&41));
    assert!(!published.contains(&1));
}

#[test]
fn inputs_for_a_case_give_back_its_conditions() {
    for stem in ["run0464_sled", "run0464_proximity"] {
        let want = case(stem).conditions;
        let (b, c) = inputs_for(&want);
        let got = conditions(&b, &c).unwrap();
        assert_eq!(format!("{got:?}"), format!("{want:?}"), "{stem}");
    }
}
