//! The model against analytic solutions, convergence rates and symmetries (issue 2).

use nosecap::config::builtin_case;
use nosecap::model::aero::{AeroData, Curve};
use nosecap::model::dynamics::idx;
use nosecap::model::vehicle::Vehicle;
use nosecap::model::{Case, Integrator, Sample};
use std::sync::Arc;

fn run_samples(case: &Case) -> Vec<Sample> {
    let mut sep = case.start().unwrap();
    sep.samples().collect::<Result<_, _>>().unwrap()
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}

/// Run 0464 with the forces switched off and gravity as given.
fn vacuum(gravity: f64, pitch_rate: f64) -> Case {
    let mut c = builtin_case("run0464_proximity").unwrap();
    c.options.aero_on = false;
    c.conditions.gravity_mps2 = gravity;
    c.conditions.pitch_rate_rad_s = pitch_rate;
    c.conditions.flight_path_angle_rad = -0.3;
    c
}

#[test]
fn analytic_no_forces_is_a_straight_line_and_a_linear_attitude() {
    for rate in [0.0, 0.8] {
        let case = vacuum(0.0, rate);
        let samples = run_samples(&case);
        // The cap keeps its initial inertial velocity; relative to the booster that is DV along
        // the mated axis, so in the booster frame x = DV t, z = 0, theta = rate t.
        let dv = case.conditions.delta_v_mps;
        for s in &samples[1..] {
            let t = s.elapsed_s;
            assert!(
                rel(s.booster.x_m, dv * t) < 1e-9,
                "x at {t}: {}",
                s.booster.x_m
            );
            assert!(
                s.booster.z_m.abs() < 1e-9 * dv * t,
                "z at {t}: {}",
                s.booster.z_m
            );
            assert!(
                (s.booster.theta_rad - rate * t).abs() <= 1e-9 * (rate * t).max(1e-300) + 1e-15
            );
            assert!(rel(s.booster.vx_mps, dv) < 1e-9);
        }
    }
}

#[test]
fn analytic_no_aerodynamics_is_the_ballistic_parabola() {
    let g = 9.81456;
    for rate in [0.0, 0.8] {
        let case = vacuum(g, rate);
        let theta0 = case.conditions.angle_of_attack_rad + case.conditions.flight_path_angle_rad;
        let dv = case.conditions.delta_v_mps;
        for s in &run_samples(&case)[1..] {
            let t = s.elapsed_s;
            // The report's frame (X forward, Z down): DV along the mated axis plus g t^2 / 2 downward.
            let x = dv * theta0.cos() * t;
            let z = -dv * theta0.sin() * t + 0.5 * g * t * t;
            assert!(
                rel(s.y[idx::X], x) < 1e-9,
                "X at {t}: {} vs {x}",
                s.y[idx::X]
            );
            assert!(
                rel(s.y[idx::Z], z) < 1e-9,
                "Z at {t}: {} vs {z}",
                s.y[idx::Z]
            );
        }
    }
}

/// A vehicle whose aerodynamics are smooth functions of alpha (CN, CM linear and odd, CA
/// constant) and independent of dX/D, so RK4's order is not masked by table kinks.
fn smooth_case(integrator: Integrator, step: f64) -> Case {
    let mut c = builtin_case("run0464_proximity").unwrap();
    let mut data = c.vehicle.data.clone();
    let curve = |v: [f64; 2]| {
        vec![Curve {
            separation_ratio: 1.0,
            values: v.to_vec(),
        }]
    };
    data.aero = Arc::new(AeroData {
        alpha_deg: vec![0.0, 180.0],
        normal_force: curve([0.0, 1.8]),
        axial_force: curve([0.4, 0.4]),
        pitching_moment: curve([0.0, -0.2]),
    });
    c.vehicle = Arc::new(Vehicle::new(data).unwrap());
    c.options.integrator = integrator;
    c.options.step_s = step;
    c.options.duration_s = 0.125;
    c.conditions.angle_of_attack_rad = 0.6;
    c
}

fn final_error(integrator: Integrator, step: f64, reference: &Sample) -> f64 {
    let s = smooth_case(integrator, step).run().unwrap().final_sample;
    assert_eq!(s.elapsed_s, reference.elapsed_s);
    ((s.y[idx::X] - reference.y[idx::X]).powi(2) + (s.y[idx::Z] - reference.y[idx::Z]).powi(2))
        .sqrt()
}

#[test]
fn convergence_rk4_is_fourth_order_and_legacy_first_order_in_position() {
    let reference = smooth_case(Integrator::Rk4, 2f64.powi(-14))
        .run()
        .unwrap()
        .final_sample;
    let steps: Vec<f64> = (5..=8).map(|k| 2f64.powi(-k)).collect();
    let rk4: Vec<f64> = steps
        .iter()
        .map(|&h| final_error(Integrator::Rk4, h, &reference))
        .collect();
    for w in rk4.windows(2) {
        let ratio = w[0] / w[1];
        assert!(
            (13.0..19.0).contains(&ratio),
            "rk4 error ratio {ratio} ({rk4:?})"
        );
    }
    let legacy: Vec<f64> = steps
        .iter()
        .map(|&h| final_error(Integrator::Legacy, h, &reference))
        .collect();
    for w in legacy.windows(2) {
        let ratio = w[0] / w[1];
        assert!(
            (1.7..2.3).contains(&ratio),
            "legacy error ratio {ratio} ({legacy:?})"
        );
    }
    println!("step, rk4 position error (m), legacy position error (m)");
    for ((h, a), b) in steps.iter().zip(&rk4).zip(&legacy) {
        println!("{h}, {a:.3e}, {b:.3e}");
    }
}

#[test]
fn symmetry_alpha_mirrors_the_trajectory_without_gravity() {
    for integrator in [Integrator::Rk4, Integrator::Legacy] {
        let mut up = builtin_case("run0464_proximity").unwrap();
        up.conditions.gravity_mps2 = 0.0;
        up.conditions.pitch_rate_rad_s = 0.3;
        up.options.integrator = integrator;
        let mut down = up.clone();
        down.conditions.angle_of_attack_rad = -up.conditions.angle_of_attack_rad;
        down.conditions.pitch_rate_rad_s = -up.conditions.pitch_rate_rad_s;
        let (a, b) = (run_samples(&up), run_samples(&down));
        for (p, q) in a.iter().zip(&b) {
            let scale = 1e-12 * (1.0 + p.booster.x_m.abs() + p.booster.z_m.abs());
            assert!((p.booster.x_m - q.booster.x_m).abs() < scale);
            assert!((p.booster.z_m + q.booster.z_m).abs() < scale);
            assert!((p.booster.theta_rad + q.booster.theta_rad).abs() < 1e-12);
            assert!((p.forces.alpha_rad + q.forces.alpha_rad).abs() < 1e-12);
        }
    }
}

#[test]
fn analytic_tables_are_exact_at_the_seed_breakpoints() {
    let v = builtin_case("run0464_proximity").unwrap().vehicle;
    let aero = &v.aero;
    let data = aero.data();
    use nosecap::model::AeroMode::Proximity;
    for (i, &a) in data.alpha_deg.iter().enumerate() {
        for curve in &data.normal_force {
            let c = aero.coefficients(a.to_radians(), curve.separation_ratio, Proximity);
            assert!(
                (c.cn - curve.values[i]).abs() < 1e-12,
                "CN({a}, {})",
                curve.separation_ratio
            );
        }
        for curve in &data.axial_force {
            let c = aero.coefficients(-a.to_radians(), curve.separation_ratio, Proximity);
            assert!((c.ca - curve.values[i]).abs() < 1e-12, "CA(-{a})");
        }
        for curve in &data.pitching_moment {
            let c = aero.coefficients(-a.to_radians(), curve.separation_ratio, Proximity);
            assert!((c.cm + curve.values[i]).abs() < 1e-12, "CM(-{a})");
        }
    }
    // Halfway between CN's 0.05 and 0.1 curves at 60 deg: (1.16 + 1.02) / 2.
    let c = aero.coefficients(60f64.to_radians(), 0.075, Proximity);
    assert!((c.cn - 1.09).abs() < 1e-12, "{}", c.cn);
    // Halfway in alpha on the 1.0 curve: (0.80 + 0.82) / 2 at 37.5 deg.
    let c = aero.coefficients(37.5f64.to_radians(), 1.0, Proximity);
    assert!((c.cn - 0.81).abs() < 1e-12, "{}", c.cn);
}

/// With the built-in vehicle's tables (CN, CA, CM linear between 15 deg alpha breakpoints and
/// between the dX/D curves), `rk4` is still fourth order: each step is split where |alpha| or
/// the axial separation crosses a breakpoint (`model::breakpoints`). Unsplit, a step across a
/// kink is of lower order and the error depends on where the kink falls (at alpha 50 deg,
/// 400 lb/ft^2, DV 40 m/s with the afterbody, the position error at 2^-8 s was 5.2e-4 m, against
/// 1.5e-7 m split). Run 0464 and that case, 2^-8..2^-11 s against 2^-14 s.
#[test]
fn convergence_rk4_is_fourth_order_through_the_tables_breakpoints() {
    let mut far = builtin_case("run0464_proximity").unwrap();
    far.conditions.angle_of_attack_rad = 50f64.to_radians();
    far.conditions.dynamic_pressure_pa = 400.0 * nosecap::model::units::PA_PER_PSF;
    far.conditions.delta_v_mps = 40.0;
    for (name, case) in [
        ("run 0464", builtin_case("run0464_proximity").unwrap()),
        ("alpha 50 deg, q 400 lb/ft^2, DV 40 m/s", far),
    ] {
        let at = |k: i32| {
            let mut c = case.clone();
            c.options.step_s = 2f64.powi(-k);
            c.options.duration_s = 0.15625;
            c.run().unwrap().final_sample
        };
        let reference = at(14);
        let errors: Vec<f64> = (8..=11)
            .map(|k| {
                let s = at(k);
                assert_eq!(s.elapsed_s, reference.elapsed_s);
                (s.y[idx::X] - reference.y[idx::X]).hypot(s.y[idx::Z] - reference.y[idx::Z])
            })
            .collect();
        let order = (errors[0] / errors[3]).log2() / 3.0;
        println!("{name}: rk4 position error at 2^-8..2^-11 s {errors:?} m, order {order:.2}");
        assert!(errors[0] < 1e-6, "{name}: {errors:?}");
        assert!(order > 3.4, "{name}: observed order {order} ({errors:?})");
    }
}
