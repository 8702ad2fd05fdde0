//! The continuous contact check (issue 10): a pass that dips into the pack only between two step
//! ends, built analytically; the outlines' geometry against hand-worked values on both sides of
//! the axis and on every feature; the minimum DV independent of the step with either vehicle.

use crate::support::fixtures;
use nalgebra::Vector2;
use nosecap::config::{load_vehicle, parse_vehicle};
use nosecap::model::contact::FeatureNames;
use nosecap::model::geometry::Feature;
use nosecap::model::{Case, Conditions, Integrator, Outcome, RunOptions, Vehicle};
use std::path::Path;
use std::process::Command;
use std::sync::Arc;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// The built-in vehicle's text with its outlines replaced: a cap of one point at body
/// (`x1`, `z1`) and a pack diamond (a square turned 45 deg) whose +z1 vertex is at
/// (`xv`, `zv`), half-diagonal `r`; checks from 1e-12 s (a vehicle checked from exactly 0 whose
/// point passes into the pack on an axial withdrawal, as this one's does, is refused).
fn grazing_vehicle(x1: f64, z1: f64, xv: f64, zv: f64, r: f64) -> Vehicle {
    let text = std::fs::read_to_string(root().join("config/vehicles/srb_nose_cap_dist.toml"))
        .unwrap()
        .replace("check_after_s = 0.0195313", "check_after_s = 1e-12");
    let (head, tail) = text.split_at(text.find("[aero]").unwrap());
    let head = head.replace(
        "x1_m = -0.7778748984\n# ZZ1 = +2.505367 ft. READ AS: the listing prints `2.5%5367`; `%` is a slashed zero.\nz1_m = 0.7636358616",
        &format!("x1_m = {x1}\nz1_m = {z1}"),
    );
    let pack = format!(
        "[[pack_outline]]\nname = \"apex\"\nx1_m = {xv}\nz1_m = {zv}\nedge = \"apex_aft\"\n\
         [[pack_outline]]\nname = \"aft\"\nx1_m = {}\nz1_m = {}\nedge = \"aft_low\"\n\
         [[pack_outline]]\nname = \"low\"\nx1_m = {xv}\nz1_m = {}\nedge = \"low_fore\"\n\
         [[pack_outline]]\nname = \"fore\"\nx1_m = {}\nz1_m = {}\nedge = \"fore_apex\"\n\n",
        xv - r,
        zv - r,
        zv - 2.0 * r,
        xv + r,
        zv - r
    );
    let v = parse_vehicle("grazing", &format!("{head}{pack}{tail}")).unwrap();
    assert!(
        v.data.tracked_points[0].x1_m == x1,
        "the point was replaced"
    );
    v
}

/// A case with aerodynamics and gravity off and no pitch rate: every cap point moves on a
/// straight line along the cap axis at DV (the mated frame is the body frame).
fn straight_case(vehicle: Vehicle, integrator: Integrator, step_s: f64, dv: f64) -> Case {
    let mut case = fixtures::case("run0464_proximity");
    case.vehicle = Arc::new(vehicle);
    case.conditions = Conditions {
        angle_of_attack_rad: 0.3,
        dynamic_pressure_pa: 0.0,
        flight_path_angle_rad: 0.0,
        pitch_rate_rad_s: 0.0,
        delta_v_mps: dv,
        air_density_kg_m3: 1.2,
        gravity_mps2: 0.0,
    };
    case.options = RunOptions {
        integrator,
        step_s,
        duration_s: 0.1,
        aero_on: false,
        ..RunOptions::default()
    };
    case
}

#[test]
fn a_pass_that_dips_into_a_pack_corner_between_step_ends_is_found_at_its_instant() {
    // The point at z1 = zv - d moves along +x1 at DV: it is inside the diamond while
    // |x - xv| < d, entering at x = xv - d. With d = 1 mm and DV = 20 m/s it is inside for
    // 0.1 ms, within the step of 0.01 s from 0.05 to 0.06 s (the path moves 0.2 m a step).
    let (x1, dv, d, xv, zv) = (0.1, 20.0, 0.001, 1.2, 0.5);
    let want = (xv - d - x1) / dv;
    assert!(want > 0.05 && want + 2.0 * d / dv < 0.06);
    for integrator in [Integrator::Rk4, Integrator::Legacy] {
        let vehicle = grazing_vehicle(x1, zv - d, xv, zv, 0.3);
        let case = straight_case(vehicle, integrator, 0.01, dv);
        // A step-end check sees nothing: every step end is clear by more than 1 cm.
        let mut sep = case.start().unwrap();
        for out in sep.steps() {
            let out = out.unwrap();
            assert!(
                out.sample.clearance_m > 0.01,
                "{integrator:?} {:?}",
                out.sample
            );
        }
        let s = sep.summary();
        assert_eq!(s.outcome, Outcome::Contact, "{integrator:?} {s:?}");
        let c = s.contact.unwrap();
        assert!(c.located);
        assert!(
            (c.elapsed_s - want).abs() < 1e-6,
            "{integrator:?}: contact at {} s, analytic {want} s",
            c.elapsed_s
        );
        assert_eq!(c.point_name(&case.vehicle), "thruster_post_corner");
        // Entering through the edge aft of the apex, at 45 deg: the normal is out of that edge,
        // the velocity (20 m/s along x) splits evenly.
        assert_eq!(c.pack_feature_name(&case.vehicle), "apex_aft");
        let (x, z) = (c.point_booster.x, c.point_booster.y);
        assert!(
            (x - (xv - d)).abs() < 1e-5 && (z + (zv - d)).abs() < 1e-5,
            "{x} {z}"
        );
        let h = std::f64::consts::FRAC_1_SQRT_2;
        assert!((c.normal_velocity_mps + dv * h).abs() < 1e-4, "{c:?}");
        assert!(
            (c.tangential_velocity_mps.abs() - dv * h).abs() < 1e-4,
            "{c:?}"
        );
        // The effective mass at the point along the normal, by hand: r = (xv - d, zv - d) in
        // the mated (x1, z1) frame from the CG at (want * dv, 0), n = (-1, 1)/sqrt 2.
        let m = case.vehicle.mass_kg();
        let i = case.vehicle.inertia_kg_m2();
        let r = Vector2::new(xv - d - want * dv, zv - d);
        let n = Vector2::new(-h, h);
        let arm = r.perp(&n);
        let m_eff = 1.0 / (1.0 / m + arm * arm / i);
        assert!(
            (c.effective_mass_kg - m_eff).abs() < 1e-6 * m,
            "{c:?} {m_eff}"
        );
        let e = 0.5 * m_eff * (dv * h) * (dv * h);
        assert!((c.impact_energy_j - e).abs() < 1e-3 * e, "{c:?} {e}");
        // The minimum clearance is the dip's depth, not the smallest step-end clearance.
        assert!(
            (s.min_clearance_m + d * h).abs() < 1e-7,
            "{}",
            s.min_clearance_m
        );
    }
    // A path 1 mm outside the apex clears, with the true minimum clearance of 1 mm.
    let vehicle = grazing_vehicle(x1, zv + d, xv, zv, 0.3);
    let s = straight_case(vehicle, Integrator::Rk4, 0.01, dv)
        .run()
        .unwrap();
    assert_eq!(s.outcome, Outcome::Cleared, "{s:?}");
    assert!(
        (s.min_clearance_m - d).abs() < 1e-9,
        "{}",
        s.min_clearance_m
    );
    assert!((s.min_clearance_elapsed_s - (xv - x1) / dv).abs() < 1e-6);
}

/// Hand-worked geometry of the built-in vehicle's outlines: the pack of the report's constants
/// (its trapezoid, the base corners relieved to 2.80 in inside the post corners) and the cap
/// outline of the vehicle file, both sides of the axis, every feature.
#[test]
fn outlines_signed_distances_and_features_by_hand() {
    let v = fixtures::case("run0464_proximity").vehicle;
    let pack = v.envelope.outline();
    // The trapezoid by hand from ZZ2 = 30.2 in, PP = 17.94 deg, FLEN = 64.8 in, XX2 = -25.5 in.
    let (s, c) = 0.3131086f64.sin_cos();
    let base = Vector2::new(-0.6477, 0.7670801016);
    let top = base + Vector2::new(c, -s) * 1.64592;
    // Its base corners relieved: ZZ1 - 2.80 in off the axis, straight forward to the side.
    let relieved = Vector2::new(-0.6477, 0.7636358616 - 2.80 * 0.0254);
    let foot = Vector2::new(base.x + (base.y - relieved.y) / s * c, relieved.y);
    assert_eq!(pack.vertices().len(), 6);
    for side in [1.0, -1.0] {
        let m = |p: Vector2<f64>| Vector2::new(p.x, p.y * side);
        // Outside the side, 1 cm along its outward normal from its middle.
        let mid = (base + top) * 0.5;
        let out = m(mid + Vector2::new(s, c) * 0.01);
        let n = pack.nearest(out);
        assert!((n.distance_m - 0.01).abs() < 1e-12, "{side}: {n:?}");
        let want = if side > 0.0 {
            "side_plus_z1"
        } else {
            "side_minus_z1"
        };
        assert_eq!(pack.feature_name(n.feature), want);
        assert!(!pack.contains(out) && pack.contains(m(mid - Vector2::new(s, c) * 0.01)));
        assert!((pack.signed_distance(m(mid - Vector2::new(s, c) * 0.01)) + 0.01).abs() < 1e-12);
        // Beyond the top corner along the axis: the corner is nearest.
        let corner = m(top) + Vector2::new(0.03, 0.04 * side);
        let n = pack.nearest(corner);
        assert!((n.distance_m - 0.05).abs() < 1e-12, "{n:?}");
        let want = if side > 0.0 {
            "top_corner_plus_z1"
        } else {
            "top_corner_minus_z1"
        };
        assert_eq!(pack.feature_name(n.feature), want);
        // Behind the (relieved) base corner.
        let n = pack.nearest(m(relieved) + Vector2::new(-0.02, 0.0));
        assert!((n.distance_m - 0.02).abs() < 1e-12 && matches!(n.feature, Feature::Vertex(_)));
        // Outside the relief, 1 cm off its middle; DIST's foot is outside the pack by the
        // relief's depth; the side foot is on the side.
        let n = pack.nearest(m((relieved + foot) * 0.5 + Vector2::new(0.0, 0.01)));
        let want = if side > 0.0 {
            "base_relief_plus_z1"
        } else {
            "base_relief_minus_z1"
        };
        assert!((n.distance_m - 0.01).abs() < 1e-12, "{n:?}");
        assert_eq!(pack.feature_name(n.feature), want);
        assert!((pack.signed_distance(m(base)) - (base.y - relieved.y)).abs() < 1e-12);
        let on_side = (foot - base).dot(&Vector2::new(s, c));
        assert!(on_side.abs() < 1e-12, "{on_side}");
    }
    // The top, 2 cm ahead of its middle; the base, 2 cm behind and 2 cm inside it.
    let n = pack.nearest(Vector2::new(top.x + 0.02, 0.0));
    assert!((n.distance_m - 0.02).abs() < 1e-12 && pack.feature_name(n.feature) == "top");
    let n = pack.nearest(Vector2::new(base.x - 0.02, 0.1));
    assert!((n.distance_m - 0.02).abs() < 1e-12 && pack.feature_name(n.feature) == "base");
    assert!((pack.signed_distance(Vector2::new(base.x + 0.02, 0.0)) + 0.02).abs() < 1e-12);

    // The cap outline: every edge, 1 mm either side of its middle (outside the material: +1 mm;
    // inside: -1 mm), named; every vertex is on the outline.
    let cap = &v.cap;
    let vs = cap.vertices();
    assert_eq!(vs.len(), 12);
    for i in 0..vs.len() {
        let (a, b) = (vs[i], vs[(i + 1) % vs.len()]);
        let mid = (a + b) * 0.5;
        let normal = Vector2::new(b.y - a.y, a.x - b.x).normalize();
        let (p, q) = (mid + normal * 0.001, mid - normal * 0.001);
        let (dp, dq) = (cap.signed_distance(p), cap.signed_distance(q));
        assert!(
            (dp.abs() - 0.001).abs() < 1e-12 && (dq.abs() - 0.001).abs() < 1e-12,
            "edge {i}: {dp} {dq}"
        );
        assert!(dp * dq < 0.0, "edge {i}: one side in, one out");
        assert_eq!(cap.contains(p), dp < 0.0);
        let n = cap.nearest(p);
        assert_eq!(n.feature, Feature::Edge(i), "edge {i}");
        assert_eq!(cap.signed_distance(a), 0.0);
    }
    for (name, x, z) in [
        ("thruster_post_corner_plus_z1", -0.7778748984, 0.7636358616),
        (
            "thruster_post_corner_minus_z1",
            -0.7778748984,
            -0.7636358616,
        ),
        ("point_q", -0.6477, 0.863598984),
        ("point_p", -0.6477, -0.863598984),
    ] {
        let i = (0..vs.len()).find(|&i| cap.vertex_name(i) == name).unwrap();
        assert_eq!(vs[i], Vector2::new(x, z), "{name}");
    }
    // The pack's (relieved) base corner against the post's inner face (corner to the inner
    // surface at the base plane), by hand: the face runs from (-0.77787, 0.76364) to
    // (-0.6477, 0.83820).
    let (fa, fb) = (
        Vector2::new(-0.7778748984, 0.7636358616),
        Vector2::new(-0.6477, 0.838198984),
    );
    let u = (fb - fa).normalize();
    let rel = relieved - fa;
    let by_hand = (rel - u * rel.dot(&u)).norm();
    let n = cap.nearest(relieved);
    assert!(
        (n.distance_m - by_hand).abs() < 1e-12,
        "{} {by_hand}",
        n.distance_m
    );
    assert_eq!(cap.feature_name(n.feature), "post_inner_face_plus_z1");
    // The pack sits in the cap's cavity, clear of it, on both sides; the inner surface is
    // 2.80 in radially outside the pack side.
    for p in pack.vertices() {
        assert!(!cap.contains(*p) && cap.signed_distance(*p) > 0.05, "{p:?}");
    }
    let gap = cap.signed_distance((base + top) * 0.5);
    assert!(
        (gap - (0.838198984 - 0.7670801016) * c).abs() < 1e-9,
        "{gap}"
    );
}

/// `nosecap sweep --dcap <deck> --format json`, started (at `step`, or the default 2^-8 s).
fn start_sweep(mode: &str, vehicle: &str, step: Option<&str>) -> std::process::Child {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_nosecap"));
    cmd.current_dir(root())
        .args([
            "sweep",
            "--dcap",
            "config/dcap/run0464.dcap",
            mode,
            "--vehicle",
            vehicle,
            "--format",
            "json",
            // One worker each: the eight sweeps run side by side instead.
            "--threads",
            "1",
        ])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped());
    if let Some(s) = step {
        cmd.args(["--step", s]);
    }
    cmd.spawn().unwrap()
}

/// The minimum DV a sweep started by [`start_sweep`] reports.
fn min_dv(sweep: std::process::Child) -> f64 {
    let out = sweep.wait_with_output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    v["rows"][0]["min_delta_v"]
        .as_f64()
        .unwrap_or_else(|| panic!("{v}"))
}

#[test]
fn minimum_dv_is_independent_of_the_step_with_either_vehicle() {
    // All eight sweeps at once, one thread each (the result does not depend on the thread
    // count): each sweep's bisection is sequential, so one after the other they leave cores
    // idle; side by side the cores stay busy (the 2^-14 s sweeps are most of the time).
    let mut sweeps = Vec::new();
    for vehicle in [
        "config/vehicles/srb_nose_cap.toml",
        "config/vehicles/srb_nose_cap_dist.toml",
    ] {
        load_vehicle(&root().join(vehicle)).unwrap();
        for mode in ["--proximity", "--free-flight"] {
            let default = start_sweep(mode, vehicle, None);
            let fine = start_sweep(mode, vehicle, Some("0.00006103515625"));
            sweeps.push((vehicle, mode, default, fine));
        }
    }
    for (vehicle, mode, default, fine) in sweeps {
        let (default, fine) = (min_dv(default), min_dv(fine));
        assert!(
            (default - fine).abs() <= 0.005,
            "{vehicle} {mode}: {default} m/s at 2^-8 s, {fine} m/s at 2^-14 s"
        );
    }
}
