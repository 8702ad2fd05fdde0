//! Out-of-range physics through the node, over real DDS on loopback: every field of
//! `BoosterState` and `SeparationCommand` at NaN, +-infinity, zero, negative and huge values
//! (and a few edge values: the angle-of-attack table ends, a tumbling cap) gets a defined
//! outcome: `REJECTED` with a detail naming the field, or a run that ends in `CLEARED`/`CONTACT`
//! (or `REJECTED` when the integration stops) in which every number the node published on every
//! output topic is finite. Non-finite inputs are always `REJECTED`.
//!
//! The outcome of every row is printed as a table (`--nocapture`), quoted by docs/hardening.md.

use crate::support::dds::*;
use nosecap::msgs::dynamic::{self, Value};
use nosecap::msgs::geometry_msgs::PoseStamped;
use nosecap::msgs::nosecap_msgs::{
    BoosterState, CapState, ClearanceStatus, ContactEvent, SeparationCommand,
};
use nosecap::msgs::tf2_msgs::TFMessage;
use nosecap::msgs::visualization_msgs::MarkerArray;
use nosecap::msgs::{self, RosMessage};
use ros2_client::qos::Durability;
use ros2_client::Subscription;
use serde::de::DeserializeOwned;
use std::sync::{Arc, Mutex};
use std::time::Duration;

const T: Duration = Duration::from_secs(30);

/// Every float of a decoded message, with its path, that is not finite.
fn non_finite(v: &Value, path: &str, out: &mut Vec<String>) {
    match v {
        Value::Float64(x) if !x.is_finite() => out.push(format!("{path} = {x}")),
        Value::Float32(x) if !x.is_finite() => out.push(format!("{path} = {x}")),
        Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                non_finite(x, &format!("{path}[{i}]"), out);
            }
        }
        Value::Struct(f) => {
            for (n, x) in f {
                non_finite(x, &format!("{path}.{n}"), out);
            }
        }
        _ => {}
    }
}

/// What the node published: (topic, non-finite fields) per message, and counts.
#[derive(Default)]
struct Seen {
    messages: u64,
    bad: Vec<String>,
}

/// Read `sub` forever, checking every float of every message by the dynamic decoder (which
/// walks every field the .msg declares).
fn watch<T: RosMessage + DeserializeOwned + Clone>(
    sub: Subscription<T>,
    topic: &'static str,
    seen: Arc<Mutex<Seen>>,
) {
    std::thread::spawn(move || loop {
        match sub.take() {
            Ok(Some((m, _))) => {
                let v = dynamic::decode_value(msgs::type_set(), T::TYPE_NAME, &msgs::encode(&m))
                    .expect("the node's own message decodes");
                let mut bad = Vec::new();
                non_finite(&v, topic, &mut bad);
                let mut s = seen.lock().unwrap();
                s.messages += 1;
                s.bad.extend(bad);
            }
            Ok(None) => std::thread::sleep(Duration::from_micros(500)),
            Err(_) => {}
        }
    });
}

#[derive(Clone, Copy, Debug)]
enum Field {
    Booster(&'static str),
    Command(&'static str),
}

fn set(b: &mut BoosterState, c: &mut SeparationCommand, f: Field, v: f64) {
    match f {
        Field::Booster(name) => {
            let slot = match name {
                "altitude" => &mut b.altitude,
                "dynamic_pressure" => &mut b.dynamic_pressure,
                "angle_of_attack" => &mut b.angle_of_attack,
                "flight_path_angle" => &mut b.flight_path_angle,
                "pitch_rate" => &mut b.pitch_rate,
                "air_density" => &mut b.air_density,
                "gravity" => &mut b.gravity,
                _ => unreachable!(),
            };
            *slot = v;
        }
        Field::Command(name) => {
            let slot = match name {
                "delta_v" => &mut c.delta_v,
                "duration" => &mut c.duration,
                _ => unreachable!(),
            };
            *slot = v;
        }
    }
}

fn field_name(f: Field) -> String {
    match f {
        Field::Booster(n) => format!("booster_state.{n}"),
        Field::Command(n) => format!("separation_command.{n}"),
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore = "needs a network namespace"]
async fn every_input_field_at_extreme_values_gets_a_defined_outcome() {
    let mut rig = Rig::start(&["--ros-args", "-p", "time_scale:=0.0"], "extremes");
    let Io {
        booster,
        commands,
        status,
    } = rig.io().await;
    let peer = &mut rig.peer;
    let seen = Arc::new(Mutex::new(Seen::default()));
    let stream_qos = || reliable(1000, Durability::Volatile);
    let poses = peer.subscription::<PoseStamped>("/cap_pose", stream_qos());
    let states = peer.subscription::<CapState>("/cap_state", stream_qos());
    let contacts = peer
        .subscription::<ContactEvent>("/contact_event", reliable(10, Durability::TransientLocal));
    let tf = peer.subscription::<TFMessage>("/tf", stream_qos());
    let markers = peer.subscription::<MarkerArray>("/markers", stream_qos());
    peer.wait_publisher(&poses, "cap_pose").await;
    peer.wait_publisher(&states, "cap_state").await;
    peer.wait_publisher(&contacts, "contact_event").await;
    peer.wait_publisher(&tf, "tf").await;
    peer.wait_publisher(&markers, "markers").await;
    watch(poses, "cap_pose", seen.clone());
    watch(states, "cap_state", seen.clone());
    watch(contacts, "contact_event", seen.clone());
    watch(tf, "tf", seen.clone());
    watch(markers, "markers", seen.clone());

    let fields = [
        Field::Booster("altitude"),
        Field::Booster("dynamic_pressure"),
        Field::Booster("angle_of_attack"),
        Field::Booster("flight_path_angle"),
        Field::Booster("pitch_rate"),
        Field::Booster("air_density"),
        Field::Booster("gravity"),
        Field::Command("delta_v"),
        Field::Command("duration"),
    ];
    let values = [
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
        0.0,
        -0.0,
        -1.0,
        -1e300,
        1e300,
        f64::MIN_POSITIVE,
        1e6,
    ];
    let mut rows: Vec<(Field, f64)> = Vec::new();
    for f in fields {
        for v in values {
            rows.push((f, v));
        }
    }
    // Edge values: both ends of the angle-of-attack table and past them, a cap tumbling
    // through 360 deg, altitudes at and past the atmosphere's range (density and gravity from
    // altitude), a long run.
    let pi = std::f64::consts::PI;
    for v in [pi, -pi, 2.0 * pi, 3.5, -3.5] {
        rows.push((Field::Booster("angle_of_attack"), v));
    }
    for v in [pi, -pi, 1.6, -1.6] {
        rows.push((Field::Booster("flight_path_angle"), v));
    }
    for v in [60.0, -60.0, 400.0] {
        rows.push((Field::Booster("pitch_rate"), v));
    }
    for v in [2.0, 10.0] {
        rows.push((Field::Command("duration"), v));
    }

    let mut table = Vec::new();
    let mut id = 1000u32;
    for (f, v) in rows {
        id += 1;
        let (mut b, mut c) = (run0464_booster(), run0464_command(id, true));
        // Altitude matters only where density or gravity come from it.
        if matches!(f, Field::Booster("altitude")) {
            b.air_density = 0.0;
            b.gravity = 0.0;
        }
        set(&mut b, &mut c, f, v);
        send_booster(&booster, &b).await;
        let before = seen.lock().unwrap().messages;
        commands.publish(c).unwrap();
        let st = collect_until(&status, T, |s| {
            s.iter().any(|m| {
                m.command_id == id
                    && matches!(
                        m.phase,
                        ClearanceStatus::CLEARED
                            | ClearanceStatus::CONTACT
                            | ClearanceStatus::REJECTED
                    )
            })
        })
        .await;
        let run: Vec<&ClearanceStatus> = st.iter().filter(|m| m.command_id == id).collect();
        let last = run.last().unwrap();
        let name = field_name(f);
        let mut bad = Vec::new();
        for m in &run {
            let v = dynamic::decode_value(
                msgs::type_set(),
                ClearanceStatus::TYPE_NAME,
                &msgs::encode(*m),
            )
            .unwrap();
            non_finite(&v, "clearance_status", &mut bad);
        }
        assert!(bad.is_empty(), "{name} = {v:e}: {bad:?}");
        let outcome = match last.phase {
            ClearanceStatus::REJECTED => {
                let started = run.len() > 1;
                if !started {
                    // The field, by name or in words ("at this air density").
                    let words = name.rsplit('.').next().unwrap().replace('_', " ");
                    assert!(
                        last.detail.contains(&name) || last.detail.contains(&words),
                        "{name} = {v:e}: REJECTED at start without naming the field: {}",
                        last.detail
                    );
                }
                assert!(!last.detail.trim().is_empty());
                format!(
                    "REJECTED{}: {}",
                    if started { " during the run" } else { "" },
                    last.detail
                )
            }
            p => {
                assert!(
                    v.is_finite(),
                    "{name} = {v:e}: a non-finite input was accepted ({})",
                    ClearanceStatus::phase_name(p)
                );
                format!(
                    "{} after {:.4} s, min clearance {:.4} m",
                    ClearanceStatus::phase_name(p),
                    last.elapsed,
                    last.min_clearance
                )
            }
        };
        // Let the streams of the run arrive before the next row.
        if run.len() > 1 {
            let deadline = tokio::time::Instant::now() + Duration::from_secs(10);
            while seen.lock().unwrap().messages < before + 4 * run.len() as u64
                && tokio::time::Instant::now() < deadline
            {
                tokio::time::sleep(Duration::from_millis(5)).await;
            }
        }
        table.push(format!("| `{name}` | {v:e} | {outcome} |"));
    }
    tokio::time::sleep(Duration::from_millis(300)).await;
    let (messages, bad) = {
        let s = seen.lock().unwrap();
        (s.messages, s.bad.clone())
    };
    println!("| field | value | outcome |\n|---|---|---|");
    for r in &table {
        println!("{r}");
    }
    println!(
        "{} rows, {} output messages checked field by field",
        table.len(),
        messages
    );
    assert!(
        bad.is_empty(),
        "non-finite numbers published: {:?}",
        &bad[..bad.len().min(20)]
    );
    assert!(messages > 1000, "{messages} output messages");
    rig.stop().await;
}
