//! The stepper-to-message mapping (`msgs::outputs`) on real runs of the SRB nose cap, checked
//! against geometry and kinematics that do not use the mapping: rigid-body distances, the
//! quaternion acting on the cap axis, finite differences of the published positions, and the
//! model's own run summary.

use nosecap::config;
use nosecap::model::contact::FeatureNames;
use nosecap::model::{Case, Separation};
use nosecap::msgs::builtin_interfaces::Time;
use nosecap::msgs::geometry_msgs::{Point, Quaternion};
use nosecap::msgs::nosecap_msgs::ClearanceStatus;
use nosecap::msgs::outputs::{self, FrameIds, OutputBuilder, SampleMessages, Trail};
use nosecap::msgs::visualization_msgs::Marker;

/// Rotate `v` by the unit quaternion `q` (q v q*).
fn rotate(q: &Quaternion, v: [f64; 3]) -> [f64; 3] {
    let (w, x, y, z) = (q.w, q.x, q.y, q.z);
    // t = 2 (q_vec x v); v' = v + w t + q_vec x t
    let t = [
        2.0 * (y * v[2] - z * v[1]),
        2.0 * (z * v[0] - x * v[2]),
        2.0 * (x * v[1] - y * v[0]),
    ];
    [
        v[0] + w * t[0] + (y * t[2] - z * t[1]),
        v[1] + w * t[1] + (z * t[0] - x * t[2]),
        v[2] + w * t[2] + (x * t[1] - y * t[0]),
    ]
}

fn sub(a: &Point, b: &Point) -> [f64; 3] {
    [a.x - b.x, a.y - b.y, a.z - b.z]
}

fn close(a: [f64; 3], b: [f64; 3], tol: f64) -> bool {
    (0..3).all(|i| (a[i] - b[i]).abs() <= tol)
}

struct Run {
    sep: Separation,
    initial: SampleMessages,
    steps: Vec<SampleMessages>,
}

fn run(case: &Case, command_id: u32) -> Run {
    let mut sep = case.start().unwrap();
    let mut b = OutputBuilder::new(command_id, FrameIds::default(), 64);
    let t0 = Time {
        sec: 100,
        nanosec: 0,
    };
    let initial = b.initial(&sep, t0);
    let mut steps = Vec::new();
    while let Some(out) = sep.step().unwrap() {
        let stamp = outputs::offset_stamp(t0, out.sample.elapsed_s);
        steps.push(b.step(&sep, &out, stamp));
    }
    Run {
        sep,
        initial,
        steps,
    }
}

fn run0464() -> Case {
    config::builtin_case("run0464_proximity").expect("built-in case")
}

#[test]
fn analytic_pose_quaternion_turns_the_cap_axis_nose_up() {
    for theta in [-0.7f64, -0.1, 0.0, 0.3, 1.2] {
        let b = nosecap::model::separation::BoosterFrame {
            theta_rad: theta,
            ..Default::default()
        };
        let q = outputs::cap_pose_in_booster(&b).orientation;
        let norm = (q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w).sqrt();
        assert!((norm - 1.0).abs() < 1e-15);
        // The cap axis (nose_cap x) in the booster frame: a nose-up pitch raises it toward +z.
        let axis = rotate(&q, [1.0, 0.0, 0.0]);
        assert!(
            close(axis, [theta.cos(), 0.0, theta.sin()], 1e-15),
            "{theta}: {axis:?}"
        );
        // y (left) is the rotation axis.
        assert!(close(rotate(&q, [0.0, 1.0, 0.0]), [0.0, 1.0, 0.0], 1e-15));
    }
}

#[test]
fn analytic_mated_state_places_p_and_q_on_the_base_plane() {
    let case = run0464();
    let r = run(&case, 1);
    let g = &case.vehicle.data.geometry;
    let s = &r.initial.cap_state;
    assert_eq!(s.elapsed, 0.0);
    assert_eq!((s.cg.x, s.cg.y, s.cg.z), (0.0, 0.0, 0.0));
    // P is on the report's -Z1 side: up in the booster frame.
    assert!(close(
        [s.point_p.x, s.point_p.y, s.point_p.z],
        [-g.base_offset_m, 0.0, g.base_half_width_m],
        1e-12
    ));
    assert!(close(
        [s.point_q.x, s.point_q.y, s.point_q.z],
        [-g.base_offset_m, 0.0, -g.base_half_width_m],
        1e-12
    ));
    assert_eq!(
        r.initial.clearance_status.phase,
        ClearanceStatus::SEPARATING
    );
}

#[test]
fn cap_state_pose_and_tf_agree_step_by_step() {
    let case = run0464();
    let r = run(&case, 7);
    let g = &case.vehicle.data.geometry;
    assert_eq!(r.steps.len() as u64, r.sep.total_steps());
    for m in std::iter::once(&r.initial).chain(&r.steps) {
        let s = &m.cap_state;
        let pose = &m.cap_pose.pose;
        let tf = &m.tf.transforms[0];
        assert_eq!(m.cap_pose.header.frame_id, "booster");
        assert_eq!(
            (tf.header.frame_id.as_str(), tf.child_frame_id.as_str()),
            ("booster", "nose_cap")
        );
        assert_eq!(tf.header.stamp, m.cap_pose.header.stamp);
        assert_eq!(
            (tf.transform.translation.x, tf.transform.translation.z),
            (pose.position.x, pose.position.z)
        );
        assert_eq!(tf.transform.rotation, pose.orientation);
        assert_eq!((s.cg.x, s.cg.z), (pose.position.x, pose.position.z));
        assert_eq!(s.command_id, 7);
        // P and Q ride with the cap: body offsets turned by the published orientation.
        let q = &pose.orientation;
        let p_body = rotate(q, [-g.base_offset_m, 0.0, g.base_half_width_m]);
        let q_body = rotate(q, [-g.base_offset_m, 0.0, -g.base_half_width_m]);
        assert!(
            close(sub(&s.point_p, &s.cg), p_body, 1e-9),
            "P at {}",
            s.elapsed
        );
        assert!(
            close(sub(&s.point_q, &s.cg), q_body, 1e-9),
            "Q at {}",
            s.elapsed
        );
        // The pitch in the state is the pose's.
        let axis = rotate(q, [1.0, 0.0, 0.0]);
        assert!((axis[2].atan2(axis[0]) - s.pitch).abs() < 1e-12);
        // Angle of attack from the published body velocities; speed from U, W.
        assert!((s.angle_of_attack - (-s.w1).atan2(s.u1)).abs() < 1e-12);
        assert!((s.velocity - s.u.hypot(s.w)).abs() < 1e-9);
        assert!((s.pitch - (s.attitude - r.initial.cap_state.attitude)).abs() < 1e-12);
        assert_eq!(s.step_size, case.options.step_s);
        assert_eq!(m.clearance_status.clearance, s.clearance);
        assert_eq!(m.clearance_status.axial_separation, s.axial_separation);
    }
    // U and W are the rates of the published CG position (central differences, O(h^2)).
    let h = case.options.step_s;
    for k in 1..r.steps.len() - 1 {
        let (a, b, c) = (
            &r.steps[k - 1].cap_state,
            &r.steps[k].cap_state,
            &r.steps[k + 1].cap_state,
        );
        let u = (c.cg.x - a.cg.x) / (2.0 * h);
        let w = (c.cg.z - a.cg.z) / (2.0 * h);
        assert!(
            (u - b.u).abs() < 1e-2 * (1.0 + b.u.abs()),
            "U at {}: {u} vs {}",
            b.elapsed,
            b.u
        );
        assert!(
            (w - b.w).abs() < 1e-2 * (1.0 + b.w.abs()),
            "W at {}: {w} vs {}",
            b.elapsed,
            b.w
        );
        let pitch_rate = (c.pitch - a.pitch) / (2.0 * h);
        assert!((pitch_rate - b.pitch_rate).abs() < 1e-2 * (1.0 + b.pitch_rate.abs()));
    }
    // Stamps are the start stamp plus the elapsed time.
    let last = r.steps.last().unwrap();
    let dt = last.cap_pose.header.stamp.as_secs_f64() - 100.0;
    assert!((dt - last.cap_state.elapsed).abs() < 1e-9);
}

#[test]
fn phases_and_contact_events_follow_the_run_summary() {
    // Sweep the separation velocity until both outcomes are seen.
    let mut outcomes = (0, 0);
    for dv in [23.1648, 30.0, 1.0, 6.0, 12.0] {
        let mut case = run0464();
        case.conditions.delta_v_mps = dv;
        let r = run(&case, 3);
        let summary = r.sep.summary();
        let (last, rest) = r.steps.split_last().unwrap();
        assert!(rest
            .iter()
            .all(|m| m.clearance_status.phase == ClearanceStatus::SEPARATING));
        let events: Vec<_> = r
            .steps
            .iter()
            .filter_map(|m| m.contact_event.as_ref())
            .collect();
        match summary.contact {
            Some(contact) => {
                outcomes.1 += 1;
                assert_eq!(
                    last.clearance_status.phase,
                    ClearanceStatus::CONTACT,
                    "dv {dv}"
                );
                assert_eq!(events.len(), 1, "dv {dv}");
                let e = events[0];
                assert_eq!(e.distance_up_pack, contact.distance_up_pack_m);
                assert_eq!(e.elapsed, contact.elapsed_s);
                let vehicle = &r.sep.case().vehicle;
                assert_eq!(e.point_name, contact.point_name(vehicle));
                assert_eq!(e.pack_feature, contact.pack_feature_name(vehicle));
                assert_eq!(e.impact_energy, contact.impact_energy_j);
                assert_eq!(e.command_id, 3);
                assert_eq!(e.header.frame_id, "booster");
                // The contact point lies on the pack outline (booster frame, y = 0).
                let outline = r.sep.envelope().outline().vertices();
                let d = (0..outline.len())
                    .map(|i| {
                        let (a, b) = (outline[i], outline[(i + 1) % outline.len()]);
                        let (ax, az, bx, bz) = (a.x, -a.y, b.x, -b.y);
                        let (px, pz) = (e.point.x, e.point.z);
                        let (dx, dz) = (bx - ax, bz - az);
                        let t = (((px - ax) * dx + (pz - az) * dz) / (dx * dx + dz * dz))
                            .clamp(0.0, 1.0);
                        (px - ax - t * dx).hypot(pz - az - t * dz)
                    })
                    .fold(f64::INFINITY, f64::min);
                if e.located {
                    assert!(d < 1e-6, "dv {dv}: contact point {d} m off the outline");
                }
                // Stamped at the contact instant, inside its step.
                let stamp = e.header.stamp.as_secs_f64() - 100.0;
                assert!((stamp - e.elapsed).abs() < 1e-9);
                // The markers show it from then on.
                assert!(last
                    .markers
                    .markers
                    .iter()
                    .any(|m| m.ns == outputs::MARKER_NS_CONTACT));
            }
            None => {
                outcomes.0 += 1;
                assert_eq!(
                    last.clearance_status.phase,
                    ClearanceStatus::CLEARED,
                    "dv {dv}"
                );
                assert!(events.is_empty());
            }
        }
        assert_eq!(last.clearance_status.min_clearance, summary.min_clearance_m);
    }
    assert!(
        outcomes.0 > 0 && outcomes.1 > 0,
        "cleared/contact runs: {outcomes:?}"
    );
}

#[test]
fn markers_outline_the_pack_and_the_cap() {
    let case = run0464();
    let r = run(&case, 1);
    let m = &r.steps.last().unwrap().markers.markers;
    let pack = m.iter().find(|m| m.ns == outputs::MARKER_NS_PACK).unwrap();
    assert_eq!(pack.r#type, Marker::LINE_STRIP);
    assert_eq!(pack.header.frame_id, "booster");
    // The vehicle's pack outline (closed), in the booster frame (z = -z1): DIST's trapezoid
    // with its base corners relieved.
    let n = case.vehicle.envelope.outline().vertices().len();
    assert_eq!(n, 6);
    assert_eq!(pack.points.len(), n + 1);
    assert_eq!(pack.points[0], pack.points[n]);
    for (p, v) in pack
        .points
        .iter()
        .zip(case.vehicle.envelope.outline().vertices())
    {
        assert_eq!((p.x, p.z), (v.x, -v.y));
    }
    // Both sides of the pack run along DIST's side (at its angle to the axis), and the pack is
    // symmetric about the booster axis.
    let e = &case.vehicle.data.envelope;
    let sides = pack
        .points
        .windows(2)
        .filter(|w| {
            let angle = (w[1].z - w[0].z).abs().atan2((w[1].x - w[0].x).abs());
            (angle - e.side_angle_rad).abs() < 1e-9
        })
        .count();
    assert_eq!(sides, 2);
    let z_sum: f64 = pack.points[..n].iter().map(|p| p.z).sum();
    assert!(z_sum.abs() < 1e-12);
    let cap = m.iter().find(|m| m.ns == outputs::MARKER_NS_CAP).unwrap();
    assert_eq!(cap.header.frame_id, "nose_cap");
    let g = &case.vehicle.data.geometry;
    // The cap outline is the vehicle's (closed), in the cap frame (z = -z1): the nose one body
    // length ahead of the base plane.
    let outline = case.vehicle.cap.vertices();
    assert_eq!(cap.points.len(), outline.len() + 1);
    for (p, v) in cap.points.iter().zip(outline) {
        assert_eq!((p.x, p.z), (v.x, -v.y));
    }
    let nose = cap.points.iter().map(|p| p.x).fold(f64::MIN, f64::max);
    assert!((nose + g.base_offset_m - g.length_m).abs() < 1e-9, "{nose}");
    let trail = m.iter().find(|m| m.ns == outputs::MARKER_NS_TRAIL).unwrap();
    assert!(!trail.points.is_empty() && trail.points.len() <= 64);
    assert_eq!(trail.points[0], Point::new(0.0, 0.0, 0.0));
}

#[test]
fn trail_stays_bounded_and_spans_the_run() {
    let mut t = Trail::new(100);
    for i in 0..100_000 {
        t.push(Point::new(i as f64, 0.0, 0.0));
    }
    let p = t.points();
    assert!(p.len() <= 100 && p.len() >= 50, "{}", p.len());
    assert_eq!(p[0].x, 0.0);
    assert!(p.last().unwrap().x > 90_000.0);
    assert!(p.windows(2).all(|w| w[1].x > w[0].x));
}

#[test]
fn status_without_a_sample() {
    let s = outputs::status(
        ClearanceStatus::REJECTED,
        5,
        "no booster_state yet",
        Time::default(),
        "booster",
    );
    assert_eq!(
        (s.phase, s.command_id, s.detail.as_str()),
        (4, 5, "no booster_state yet")
    );
}

/// The check window in the published messages (issue 21), with the report's DIST vehicle
/// (window from 0.0195313 s): `CapState.checking` is false on every message before it and
/// true from it; `ClearanceStatus.min_clearance` is the current clearance before it and, from
/// its start, the window's minimum: never rising, never above the current clearance, and at
/// the end the run's `min_clearance`. The built-in vehicle checks from t = 0.
#[test]
fn checking_and_min_clearance_follow_the_check_window() {
    let mut case = run0464();
    case.vehicle = config::load_vehicle(
        &std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("config/vehicles/srb_nose_cap_dist.toml"),
    )
    .unwrap();
    let c = case.vehicle.envelope.check_after_s;
    let r = run(&case, 1);
    assert!(!r.initial.cap_state.checking);
    let mut last_min = f64::INFINITY;
    let mut before = 0;
    for m in &r.steps {
        let (s, st) = (&m.cap_state, &m.clearance_status);
        assert_eq!(s.checking, s.elapsed >= c, "{}", s.elapsed);
        if s.checking {
            assert!(st.min_clearance <= last_min, "rose at {}", s.elapsed);
            assert!(st.min_clearance <= st.clearance + 1e-12, "{}", s.elapsed);
            last_min = st.min_clearance;
        } else {
            before += 1;
            assert_eq!(st.min_clearance, st.clearance);
        }
    }
    assert_eq!(before, 5);
    assert_eq!(last_min, r.sep.summary().min_clearance_m);
    let r = run(&run0464(), 1);
    assert!(r.initial.cap_state.checking && r.steps.iter().all(|m| m.cap_state.checking));
}
