//! Out-of-range physics (issue 6): any accepted input runs to the end with finite outputs, any
//! refused input is refused with a reason, and a tumbling cap stays well defined. The batch run
//! (`Case::run`, no per-step samples) and the stepper (`Separation::step`, what the node and
//! replay drive) give the same summary, bit for bit, whatever the input.

use nosecap::config::builtin_case;
use nosecap::model::{AeroMode, Case, Integrator, ModelError};
use proptest::prelude::*;

fn run_all(case: &Case) -> Result<(), ModelError> {
    let mut sep = case.start()?;
    for out in sep.steps() {
        let s = out?.sample;
        let values = [
            s.booster.x_m,
            s.booster.z_m,
            s.booster.theta_rad,
            s.clearance_m,
            s.forces.alpha_rad,
            s.forces.moment_nm,
            s.forces.normal_n,
            s.forces.axial_n,
        ];
        assert!(
            values.iter().all(|v| v.is_finite()),
            "non-finite sample {s:?}"
        );
        assert!(s.forces.alpha_rad.abs() <= std::f64::consts::PI);
    }
    let summary = sep.summary();
    assert!(summary.min_clearance_m.is_finite());
    assert_eq!(
        case.run()?,
        summary,
        "the batch run and the stepper disagree"
    );
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn any_input_runs_or_is_refused_with_a_reason(
        alpha in prop_oneof![-4.0..4.0f64, Just(f64::NAN), Just(f64::INFINITY)],
        q in prop_oneof![-10.0..2.0e6f64, Just(0.0), Just(f64::NAN)],
        gamma in -2.0..2.0f64,
        rate in prop_oneof![-120.0..120.0f64, Just(f64::NEG_INFINITY)],
        dv in prop_oneof![-10.0..1200.0f64, Just(0.0)],
        rho in prop_oneof![0.0..12.0f64, Just(1e-9), Just(f64::NAN)],
        g in prop_oneof![-1.0..120.0f64, Just(0.0)],
        free in any::<bool>(),
        legacy in any::<bool>(),
    ) {
        let mut c = builtin_case("run0464_proximity").unwrap();
        c.conditions.angle_of_attack_rad = alpha;
        c.conditions.dynamic_pressure_pa = q;
        c.conditions.flight_path_angle_rad = gamma;
        c.conditions.pitch_rate_rad_s = rate;
        c.conditions.delta_v_mps = dv;
        c.conditions.air_density_kg_m3 = rho;
        c.conditions.gravity_mps2 = g;
        if free { c.options.aero_mode = AeroMode::FreeFlight; }
        if legacy { c.options.integrator = Integrator::Legacy; }
        match run_all(&c) {
            Ok(()) => prop_assert!(c.conditions.validate().is_ok()),
            Err(ModelError::InvalidValue { field, rule, .. }) => {
                prop_assert!(!field.is_empty() && !rule.is_empty());
            }
            Err(e) => prop_assert!(false, "unexpected error {e}"),
        }
    }
}

#[test]
fn a_tumbling_cap_passes_360_degrees_with_finite_outputs() {
    let mut c = builtin_case("run0464_sled").unwrap();
    c.conditions.pitch_rate_rad_s = 60.0;
    c.options.duration_s = 0.25;
    let summary = c.run().unwrap();
    assert!(summary.final_sample.booster.theta_rad.abs() > 2.0 * std::f64::consts::PI);
    run_all(&c).unwrap();
}

#[test]
fn the_cap_driven_back_into_the_booster_clamps_the_ratio_and_counts_it() {
    // No DV at zero angle of attack: the cap's axial drag (the booster feels none in the model)
    // pushes it back behind its mated position, dX/D < 0, below the smallest curve. The clamp is
    // counted, not silent.
    let mut c = builtin_case("run0464_proximity").unwrap();
    c.conditions.delta_v_mps = 0.0;
    c.conditions.angle_of_attack_rad = 0.0;
    let s = c.run().unwrap();
    assert!(s.clamps.separation_ratio > 0, "{:?}", s.clamps);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    /// The contact check's running bounds (the speed and witness-line bounds of each point,
    /// kept as keys against the summed travel) only pass over points that cannot change what
    /// the check finds: with them off, every point bounded on its step's lines and searched at
    /// every step, the summary is the same, bit for bit (the contact, its instant and features,
    /// the minimum clearance and when).
    #[test]
    fn the_running_bounds_change_no_contact_and_no_minimum(
        dv in 0.0..45.0f64,
        alpha in 60.0..100.0f64,
        rate in -2.0..2.0f64,
        step_log2 in 7u32..10,
        free in any::<bool>(),
        legacy in any::<bool>(),
        single_corner in any::<bool>(),
    ) {
        let mut c = builtin_case("run0464_proximity").unwrap();
        c.conditions.delta_v_mps = dv;
        c.conditions.angle_of_attack_rad = alpha.to_radians();
        c.conditions.pitch_rate_rad_s = rate;
        c.options.step_s = 0.5f64.powi(step_log2 as i32);
        if free { c.options.aero_mode = AeroMode::FreeFlight; }
        if legacy { c.options.integrator = Integrator::Legacy; }
        if single_corner {
            let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("config/vehicles/srb_nose_cap_dist.toml");
            c.vehicle = nosecap::config::load_vehicle(&path).unwrap();
        }
        let bounded = c.run().unwrap();
        let every_point = c.run_without_running_bounds().unwrap();
        prop_assert_eq!(bounded, every_point);
    }
}
