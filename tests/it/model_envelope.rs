//! The answer across the design envelope (issue 21): seeded random cases over alpha 0-90 deg,
//! q 20-400 lb/ft^2, gamma -30..30 deg, pitch rate -20..20 deg/s, DV 0-35 m/s, both modes, at
//! run 0464's density and gravity, each run 41 x 2^-8 s (a whole number of steps at every step
//! size, so every run ends at the same instant):
//! - step independence: rk4's `min_clearance` at the default step within 1 mm of 2^-14 s and
//!   the same outcome wherever the fine-step minimum is more than 5 mm from zero;
//! - completeness against brute force: the check's trajectory representation (per point, the
//!   cubic Hermite curve through its positions and velocities at the step ends, and at the
//!   knots where rk4 split a step at a table breakpoint, rebuilt here from the printed and knot
//!   states) sampled 256 times per step or piece for every vertex of both outlines; the
//!   check's minimum is never above the sampled minimum by more than 1e-6 m nor below it by more
//!   than the sampling bound (a sampled minimum is above the curve's by at most half a sample
//!   interval times the curve's speed bound there: the signed distance moves no faster than the
//!   point), and every sampled overlap deeper than 1e-6 m is a contact, no later than the
//!   sample;
//! - `nosecap sweep` step independence (5 mm/s) on a 3 x 3 (alpha, q) grid, both modes, with
//!   and without `--margin 0.05`;
//! - the issue's example case, the exact window start of the report's DIST vehicle and its
//!   pre-window overlap, and the refusal of a vehicle checked from t = 0 whose outlines overlap.
//!
//! The CI runs `CASES` cases per property; the ignored `..._large` runs take `LARGE_CASES`.
//! Each prints its case count and worst deviation.

use crate::support::fixtures;
use nalgebra::{Rotation2, Vector2};
use nosecap::config::{load_vehicle, parse_vehicle};
use nosecap::model::contact::FeatureNames;
use nosecap::model::dynamics::{body_to_inertial, idx, inertial_to_body};
use nosecap::model::geometry::Outline;
use nosecap::model::{AeroMode, Case, Conditions, Integrator, RunOptions, Vehicle};
use std::path::Path;
use std::process::Command;
use std::sync::Arc;

/// Cases per property in CI.
const CASES: usize = 200;
/// Cases per property in the ignored larger runs.
const LARGE_CASES: usize = 2000;
/// The default step, s (2^-8).
const STEP_S: f64 = 0.003_906_25;
/// The fine reference step, s (2^-14).
const FINE_S: f64 = 1.0 / 16384.0;
/// Every run's duration: 41 default steps, s.
const DURATION_S: f64 = 41.0 * STEP_S;
/// Brute-force samples per step.
const SAMPLES: usize = 256;
const LB_FT2_PA: f64 = 47.880_258_980_335_84;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// splitmix64: a seeded generator of its own (the test's draws do not move with the crate's).
struct Draws(u64);

impl Draws {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^= z >> 31;
        (z >> 11) as f64 / (1u64 << 53) as f64
    }

    fn within(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
}

/// Case `k` of the envelope for `seed`: run 0464's vehicle, density and gravity, the drawn
/// booster state, DV and mode.
pub(crate) fn envelope_case(seed: u64, k: usize, integrator: Integrator) -> Case {
    let mut d = Draws(seed.wrapping_mul(0x1000_0001).wrapping_add(k as u64));
    let mut case = fixtures::case("run0464_proximity");
    let c = case.conditions;
    case.conditions = Conditions {
        angle_of_attack_rad: d.within(0.0, 90.0).to_radians(),
        dynamic_pressure_pa: d.within(20.0, 400.0) * LB_FT2_PA,
        flight_path_angle_rad: d.within(-30.0, 30.0).to_radians(),
        pitch_rate_rad_s: d.within(-20.0, 20.0).to_radians(),
        delta_v_mps: d.within(0.0, 35.0),
        ..c
    };
    let mode = if d.next() < 0.5 {
        AeroMode::Proximity
    } else {
        AeroMode::FreeFlight
    };
    case.options = RunOptions {
        integrator,
        step_s: STEP_S,
        duration_s: DURATION_S,
        aero_mode: mode,
        aero_on: true,
    };
    case.name = format!("envelope case {k} (seed {seed})");
    case
}

fn with_step(case: &Case, step_s: f64) -> Case {
    let mut c = case.clone();
    c.options.step_s = step_s;
    c
}

/// rk4 at the default step against 2^-14 s over `n` cases: (worst |difference| of the minimum,
/// cases compared for the outcome).
fn step_independence(seed: u64, n: usize) -> (f64, usize) {
    let (mut worst, mut worst_case, mut decided) = (0.0f64, String::new(), 0);
    for k in 0..n {
        let case = envelope_case(seed, k, Integrator::Rk4);
        let coarse = case.run().unwrap();
        let fine = with_step(&case, FINE_S).run().unwrap();
        let diff = (coarse.min_clearance_m - fine.min_clearance_m).abs();
        if diff > worst {
            worst = diff;
            worst_case = format!("{} {:?}", case.name, case.conditions);
        }
        assert!(
            diff <= 1e-3,
            "{}: min_clearance {} at 2^-8 s, {} at 2^-14 s ({:?}, {:?})",
            case.name,
            coarse.min_clearance_m,
            fine.min_clearance_m,
            case.options.aero_mode,
            case.conditions
        );
        if fine.min_clearance_m.abs() > 5e-3 {
            decided += 1;
            assert_eq!(coarse.outcome, fine.outcome, "{}", case.name);
        }
    }
    println!(
        "step independence: {n} rk4 cases (seed {seed}), {decided} with the fine minimum more \
         than 5 mm from zero compared for the outcome; worst |min_clearance(2^-8) - \
         min_clearance(2^-14)| = {worst:.3e} m ({worst_case})"
    );
    (worst, decided)
}

#[test]
fn rk4_minimum_clearance_is_step_independent_across_the_envelope() {
    step_independence(21, CASES);
}

#[test]
#[ignore = "the larger run (2000 cases, some minutes in debug)"]
fn rk4_minimum_clearance_is_step_independent_across_the_envelope_large() {
    step_independence(2100, LARGE_CASES);
}

/// The cap's motion at a printed state, as the check takes it: CG position and velocity
/// relative to the booster (report's frame), attitude and rate.
#[derive(Clone, Copy)]
struct Motion {
    cg: Vector2<f64>,
    rotation: Rotation2<f64>,
    velocity: Vector2<f64>,
    rate: f64,
}

impl Motion {
    fn of(sample: &nosecap::model::Sample) -> Self {
        let y = sample.y;
        Self {
            cg: Vector2::new(y[idx::X], y[idx::Z]),
            rotation: body_to_inertial(y[idx::THETA]),
            velocity: sample.relative_velocity,
            rate: y[idx::THETA_DOT],
        }
    }

    /// omega x r (theta nose-up, Z down).
    fn spin(&self, r: Vector2<f64>) -> Vector2<f64> {
        Vector2::new(r.y, -r.x) * self.rate
    }
}

/// One moving point: a cap vertex in the mated frame, or a pack vertex in the cap's body frame.
#[derive(Clone, Copy)]
enum Point {
    Cap(Vector2<f64>),
    Pack(Vector2<f64>),
}

impl Point {
    /// Position and velocity at `m`; `to_mated` is the report's frame -> mated frame.
    fn at(self, m: &Motion, to_mated: &Rotation2<f64>) -> (Vector2<f64>, Vector2<f64>) {
        match self {
            Point::Cap(b) => {
                let r = m.rotation * b;
                (to_mated * (m.cg + r), to_mated * (m.velocity + m.spin(r)))
            }
            Point::Pack(p) => {
                let r = to_mated.inverse() * p - m.cg;
                let inv = m.rotation.inverse();
                (inv * r, -(inv * (m.velocity + m.spin(r))))
            }
        }
    }
}

/// The cubic Hermite curve through `p0`, `p1` with derivatives `m0`, `m1` per step fraction.
fn hermite(
    p0: Vector2<f64>,
    m0: Vector2<f64>,
    p1: Vector2<f64>,
    m1: Vector2<f64>,
    s: f64,
) -> Vector2<f64> {
    let (s2, s3) = (s * s, s * s * s);
    p0 * (2.0 * s3 - 3.0 * s2 + 1.0)
        + m0 * (s3 - 2.0 * s2 + s)
        + p1 * (3.0 * s2 - 2.0 * s3)
        + m1 * (s3 - s2)
}

/// A bound of the curve's speed (per step fraction) over [0, 1]: its derivative is
/// `a + b s + c s^2`, at most `|a| + |b| + |c|`.
fn speed_bound(p0: Vector2<f64>, m0: Vector2<f64>, p1: Vector2<f64>, m1: Vector2<f64>) -> f64 {
    let a = m0;
    let b = (p1 - p0) * 6.0 - m0 * 4.0 - m1 * 2.0;
    let c = (p0 - p1) * 6.0 + (m0 + m1) * 3.0;
    a.norm() + b.norm() + c.norm()
}

/// The brute-force minimum over a window of the run: (least sampled clearance, when, the
/// sampling bound, the first sampled instant deeper than 1e-6 m inside).
#[derive(Debug, Default)]
struct Brute {
    min: f64,
    at: f64,
    bound: f64,
    first_overlap: Option<f64>,
    /// How deep it is there, m.
    first_depth: f64,
}

/// Sample every point of both outlines along the run's steps (and the pieces of a step split at
/// a table breakpoint), 256 times per step or piece, over [`from_s`, `until_s`] (the part of a
/// step inside it from its exact instants).
fn brute_force(
    vehicle: &Vehicle,
    theta0: f64,
    samples: &[nosecap::model::Sample],
    (from_s, until_s): (f64, f64),
) -> Brute {
    let to_mated = inertial_to_body(theta0);
    let pack = vehicle.envelope.outline();
    let mut points: Vec<(Point, &Outline)> = vehicle
        .cap
        .vertices()
        .iter()
        .map(|b| (Point::Cap(*b), pack))
        .collect();
    if vehicle.cap.is_region() {
        points.extend(
            pack.vertices()
                .iter()
                .map(|p| (Point::Pack(*p), &vehicle.cap)),
        );
    }
    let mut out = Brute {
        min: f64::INFINITY,
        ..Brute::default()
    };
    for pair in samples.windows(2) {
        let (a, b) = (Motion::of(&pair[0]), Motion::of(&pair[1]));
        let t0 = pair[0].elapsed_s;
        // A step, or a piece of one where it was split.
        let h = pair[1].elapsed_s - t0;
        if t0 + h < from_s || t0 >= until_s {
            continue;
        }
        let s_from = ((from_s - t0) / h).max(0.0);
        let s_to = ((until_s - t0) / h).min(1.0);
        for (point, other) in &points {
            let (p0, v0) = point.at(&a, &to_mated);
            let (p1, v1) = point.at(&b, &to_mated);
            let (m0, m1) = (v0 * h, v1 * h);
            let width = s_to - s_from;
            out.bound = out
                .bound
                .max(0.5 * speed_bound(p0, m0, p1, m1) * width / SAMPLES as f64);
            for j in 0..=SAMPLES {
                let s = s_from + width * j as f64 / SAMPLES as f64;
                let d = other.signed_distance(hermite(p0, m0, p1, m1, s));
                if d < out.min {
                    out.min = d;
                    out.at = t0 + s * h;
                }
                if d < -1e-6 {
                    let t = t0 + s * h;
                    if out.first_overlap.is_none_or(|f| t < f) {
                        out.first_overlap = Some(t);
                        out.first_depth = d;
                    }
                }
            }
        }
    }
    out
}

/// A run's printed states (the step ends) and summary.
fn run_samples(case: &Case) -> (Vec<nosecap::model::Sample>, nosecap::model::RunSummary, f64) {
    let mut sep = case.start().unwrap();
    let mut samples = vec![*sep.current()];
    // Step by step (not `Separation::samples`): where rk4 split a step at a table breakpoint,
    // the knots inside it are read before the next step, and its pieces are what the check covers.
    while let Some(out) = sep.step().unwrap() {
        samples.extend(sep.knot_samples());
        samples.push(out.sample);
    }
    let theta0 = sep.theta0_rad();
    (samples, sep.summary(), theta0)
}

/// Completeness over `n` cases per integrator with `vehicle`: (worst excess of the check's
/// minimum over the brute force, worst shortfall below it, the largest sampling bound).
fn completeness(seed: u64, n: usize, vehicle: &Arc<Vehicle>) -> (f64, f64, f64) {
    let (mut above, mut below, mut bound, mut overlaps) = (0.0f64, 0.0f64, 0.0f64, 0);
    let mut knots = 0;
    let c = vehicle.envelope.check_after_s;
    for integrator in [Integrator::Rk4, Integrator::Legacy] {
        for k in 0..n {
            let mut case = envelope_case(seed, k, integrator);
            case.vehicle = vehicle.clone();
            let (samples, s, theta0) = run_samples(&case);
            knots += samples.len() - 1 - s.final_sample.step as usize;
            let end = samples.last().unwrap().elapsed_s;
            let brute = brute_force(&case.vehicle, theta0, &samples, (c, end));
            let name = format!("{} {integrator:?} {:?}", case.name, case.options.aero_mode);
            assert!(
                s.min_clearance_m <= brute.min + 1e-6,
                "{name}: the check's minimum {} at {} s is above the sampled {} at {} s",
                s.min_clearance_m,
                s.min_clearance_elapsed_s,
                brute.min,
                brute.at
            );
            assert!(
                s.min_clearance_m >= brute.min - brute.bound - 1e-9,
                "{name}: the check's minimum {} is below the sampled {} by more than the \
                 sampling bound {}",
                s.min_clearance_m,
                brute.min,
                brute.bound
            );
            above = above.max(s.min_clearance_m - brute.min);
            below = below.max(brute.min - s.min_clearance_m);
            bound = bound.max(brute.bound);
            if let Some(t) = brute.first_overlap {
                overlaps += 1;
                let contact = s.contact.unwrap_or_else(|| {
                    panic!("{name}: sampled overlap at {t} s, no contact reported")
                });
                assert!(
                    contact.elapsed_s <= t + 1e-9,
                    "{name}: contact at {} s, after the sampled overlap at {t} s ({} m deep)",
                    contact.elapsed_s,
                    brute.first_depth
                );
            }
            if c > 0.0 {
                let pre = s.pre_check.expect("a window after 0 has a pre_check");
                let b = brute_force(&case.vehicle, theta0, &samples, (0.0, c.min(end)));
                assert!(
                    pre.min_clearance_m <= b.min + 1e-6
                        && pre.min_clearance_m >= b.min - b.bound - 1e-9,
                    "{name}: pre_check minimum {} against the sampled {} (bound {})",
                    pre.min_clearance_m,
                    b.min,
                    b.bound
                );
                above = above.max(pre.min_clearance_m - b.min);
                below = below.max(b.min - pre.min_clearance_m);
            } else {
                assert!(
                    s.pre_check.is_none(),
                    "{name}: a window from 0 has no pre_check"
                );
            }
        }
    }
    println!(
        "completeness ({}): {} cases x 2 integrators (seed {seed}), {SAMPLES} samples per step \
         for every vertex of both outlines; {overlaps} with a sampled overlap, each reported as \
         a contact no later; the check's minimum above the sampled one by at most {above:.3e} m, \
         below it by at most {below:.3e} m (sampling bound at most {bound:.3e} m); {knots} \
         pieces split off at table breakpoints (rk4), each sampled as its own step",
        vehicle.data.name, n
    );
    (above, below, bound)
}

#[test]
fn the_check_misses_nothing_brute_force_finds_across_the_envelope() {
    completeness(22, CASES / 2, &fixtures::case("run0464_proximity").vehicle);
}

#[test]
fn the_dist_vehicle_window_and_pre_check_miss_nothing_brute_force_finds() {
    let v = load_vehicle(&root().join("config/vehicles/srb_nose_cap_dist.toml")).unwrap();
    completeness(23, CASES / 2, &v);
}

#[test]
#[ignore = "the larger run (2000 cases per integrator and vehicle, some minutes in debug)"]
fn the_check_misses_nothing_brute_force_finds_across_the_envelope_large() {
    completeness(
        2200,
        LARGE_CASES,
        &fixtures::case("run0464_proximity").vehicle,
    );
    let v = load_vehicle(&root().join("config/vehicles/srb_nose_cap_dist.toml")).unwrap();
    completeness(2300, LARGE_CASES, &v);
}

/// One grid point's answer: (alpha deg, q lb/ft^2, free flight 0/1, minimum DV m/s).
type Answer = (f64, f64, f64, f64);

/// `nosecap sweep` over a 3 x 3 (alpha, q) grid across the envelope, both modes, at `step`
/// (default: 2^-8 s), with `margin`: the minimum DVs, in the grid's order.
fn sweep_grid(step: Option<&str>, margin: Option<&str>) -> Vec<Answer> {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_nosecap"));
    cmd.current_dir(root()).args([
        "sweep",
        "--case",
        "config/cases/run0464_proximity.toml",
        "--vary",
        "angle_of_attack_deg=10:90:3",
        "--vary",
        "dynamic_pressure_psf=20:400:3",
        "--vary",
        "free_flight=0:1:2",
        "--duration",
        "0.16015625",
        "--delta-v-range",
        "0:45",
        "--format",
        "json",
    ]);
    if let Some(s) = step {
        cmd.args(["--step", s]);
    }
    if let Some(m) = margin {
        cmd.args(["--margin", m]);
    }
    let out = cmd.output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let field =
        |r: &serde_json::Value, k: &str| r[k].as_f64().unwrap_or_else(|| panic!("{k} in {r}"));
    v["rows"]
        .as_array()
        .unwrap_or_else(|| panic!("{v}"))
        .iter()
        .map(|r| {
            (
                field(r, "angle_of_attack_deg"),
                field(r, "dynamic_pressure_psf"),
                field(r, "free_flight"),
                field(r, "min_delta_v"),
            )
        })
        .collect()
}

/// The sweep's minimum DVs at the default step against `fine`, with and without the 0.05 m
/// margin: every answer within 5 mm/s. (With the afterbody and the margin, an answer set by the
/// thruster post's pass over the pack base near 9 ms, whose clearance rises only about 1 mm per
/// m/s of DV, needs the trajectory to a few micrometres: it moved by up to 39 mm/s before the
/// steps were split at the tables' breakpoints.)
fn sweep_step_independence(fine: &str, name: &str) {
    for margin in [None, Some("0.05")] {
        let (coarse, reference) = (sweep_grid(None, margin), sweep_grid(Some(fine), margin));
        assert_eq!(coarse.len(), 18);
        assert_eq!(reference.len(), 18);
        let mut worst = 0.0f64;
        for (a, b) in coarse.iter().zip(&reference) {
            let d = (a.3 - b.3).abs();
            worst = worst.max(d);
            assert!(
                d <= 0.005,
                "alpha {} q {} lb/ft^2 free_flight {} margin {margin:?}: {} m/s at 2^-8 s, {} \
                 m/s at {name}",
                a.0,
                a.1,
                a.2,
                a.3,
                b.3
            );
        }
        println!(
            "sweep step independence: 3 x 3 (alpha 10..90 deg, q 20..400 lb/ft^2) x both modes, \
             margin {}: worst |min DV(2^-8) - min DV({name})| = {worst:.4} m/s (at most 0.005)",
            margin.unwrap_or("0")
        );
    }
}

#[test]
fn sweep_minimum_dv_is_step_independent_across_the_envelope() {
    // 2^-12 s in CI (a sixteenth of the default step; 2^-14 in the ignored run below).
    sweep_step_independence("0.000244140625", "2^-12 s");
}

#[test]
#[ignore = "the sweeps at 2^-14 s (some minutes in debug)"]
fn sweep_minimum_dv_is_step_independent_across_the_envelope_at_2_14_large() {
    sweep_step_independence("0.00006103515625", "2^-14 s");
}

/// The issue's example: free flight, rk4, alpha 62.0315 deg, q 2309.79 Pa, gamma 4.6446 deg,
/// pitch rate -4.2281 deg/s, DV 28.6805 m/s; before, 0.1477 m at 2^-8 s against 0.1183 m at
/// 2^-14 s (the minimum at the old window's first step end).
#[test]
fn the_issues_example_is_step_independent() {
    let mut case = fixtures::case("run0464_sled");
    case.conditions = Conditions {
        angle_of_attack_rad: 62.0315f64.to_radians(),
        dynamic_pressure_pa: 2309.79,
        flight_path_angle_rad: 4.6446f64.to_radians(),
        pitch_rate_rad_s: (-4.2281f64).to_radians(),
        delta_v_mps: 28.6805,
        ..case.conditions
    };
    case.options.aero_mode = AeroMode::FreeFlight;
    case.options.duration_s = DURATION_S;
    let mut by_step = Vec::new();
    for k in [8, 9, 10, 14] {
        let s = with_step(&case, 2f64.powi(-k)).run().unwrap();
        by_step.push((k, s.min_clearance_m, s.min_clearance_elapsed_s, s.outcome));
    }
    println!("the issue's example, (log2 1/step, min_clearance m, at s, outcome): {by_step:?}");
    let fine = by_step[3].1;
    for (k, m, _, outcome) in &by_step {
        assert!(
            (m - fine).abs() <= 1e-3,
            "2^-{k} s: {m} against {fine} at 2^-14 s"
        );
        assert_eq!(*outcome, by_step[3].3);
    }
}

/// The report's DIST vehicle: its window starts at exactly 0.0195313 s at every step (not at
/// the first step end after it), its minimum lies in the window, the samples before it are not
/// `checking`, and run 0464's pre-window overlap is reported with its features.
#[test]
fn the_dist_vehicle_window_starts_at_its_exact_instant() {
    let v = load_vehicle(&root().join("config/vehicles/srb_nose_cap_dist.toml")).unwrap();
    let c = v.envelope.check_after_s;
    assert_eq!(c, 0.0195313);
    for stem in ["run0464_sled", "run0464_proximity"] {
        let mut case = fixtures::case(stem);
        case.vehicle = v.clone();
        case.options.duration_s = DURATION_S;
        let (samples, s, _) = run_samples(&case);
        for sample in &samples {
            assert_eq!(
                sample.checking,
                sample.elapsed_s >= c,
                "{stem} {}",
                sample.elapsed_s
            );
        }
        assert!(s.min_clearance_elapsed_s >= c, "{stem}: {s:?}");
        let pre = s
            .pre_check
            .expect("the DIST vehicle's window starts after 0");
        assert_eq!(pre.until_s, c);
        assert!(
            pre.elapsed_s < c && pre.min_clearance_m < -1e-3,
            "{stem}: {pre:?}"
        );
        assert_eq!(pre.point_name(&case.vehicle), "thruster_post_corner");
        assert_eq!(pre.pack_feature_name(&case.vehicle), "side_plus_z1");
        // The window's minimum does not move with the step (it starts at the same instant).
        let fine = with_step(&case, FINE_S).run().unwrap();
        assert!(
            (fine.min_clearance_m - s.min_clearance_m).abs() <= 1e-3,
            "{stem}: {} at 2^-8 s, {} at 2^-14 s",
            s.min_clearance_m,
            fine.min_clearance_m
        );
        assert!((fine.pre_check.unwrap().min_clearance_m - pre.min_clearance_m).abs() <= 1e-3);
        println!(
            "DIST vehicle {stem}: pre_check {:.5} m at {:.5} s ({} on {}); window minimum \
             {:.5} m at 2^-8 s, {:.5} m at 2^-14 s",
            pre.min_clearance_m,
            pre.elapsed_s,
            pre.point_name(&case.vehicle),
            pre.pack_feature_name(&case.vehicle),
            s.min_clearance_m,
            fine.min_clearance_m
        );
    }
    // The built-in vehicle is checked from t = 0: no pre_check, every sample checking.
    let case = fixtures::case("run0464_sled");
    let (samples, s, _) = run_samples(&case);
    assert!(s.pre_check.is_none() && samples.iter().all(|x| x.checking));
}

/// A vehicle checked from t = 0 whose outlines overlap at mating or along an axial withdrawal
/// is refused, naming both features and the depth; the built-in vehicle clears a withdrawal.
#[test]
fn a_vehicle_checked_from_zero_whose_outlines_overlap_is_refused() {
    use nosecap::model::vehicle::withdrawal_overlap;
    let builtin = fixtures::case("run0464_proximity").vehicle;
    assert!(withdrawal_overlap(&builtin.cap, builtin.envelope.outline()).is_none());
    let text = std::fs::read_to_string(root().join("config/vehicles/srb_nose_cap.toml")).unwrap();
    // Without its relief (the report's trapezoid), and the report's DIST vehicle, from t = 0:
    // the post corner passes 3.4 mm inside the pack's base corner.
    let (i, j) = (
        text.find("\n[[pack_outline]]").unwrap(),
        text.find("\n# Proximity aerodynamics").unwrap(),
    );
    let trapezoid = format!("{}{}", &text[..i], &text[j..]);
    let dist = std::fs::read_to_string(root().join("config/vehicles/srb_nose_cap_dist.toml"))
        .unwrap()
        .replace("check_after_s = 0.0195313", "check_after_s = 0.0");
    for (name, text, point) in [
        (
            "trapezoid.toml",
            trapezoid.as_str(),
            "thruster_post_corner_plus_z1",
        ),
        ("dist.toml", dist.as_str(), "thruster_post_corner"),
    ] {
        let err = parse_vehicle(name, text).unwrap_err().to_string();
        println!("{err}");
        assert!(err.contains(name), "{err}");
        assert!(err.contains(&format!("cap `{point}`")), "{err}");
        assert!(err.contains("pack `side_plus_z1`"), "{err}");
        assert!(err.contains("overlap by 0.0025 m"), "{err}");
        // The same outlines with a window after the overlap load.
        let later = text.replace("check_after_s = 0.0\n", "check_after_s = 0.0195313\n");
        parse_vehicle(name, &later).unwrap();
    }
    // Overlapping at mating: the pack moved 5 cm out, into the post.
    let moved = text.replace("z1_m = 0.6925158616", "z1_m = 0.8");
    let err = parse_vehicle("moved.toml", &moved).unwrap_err().to_string();
    assert!(
        err.contains("moved.toml") && err.contains("overlap by"),
        "{err}"
    );
}
