//! NOSECAP's printout: the input block, then per step the Table 3 mnemonics in British units,
//! E15.6 as the Fortran FORMAT statements print them, and DISTIN between the steps where the
//! envelope is crossed. A reader of the memorandum should recognise it.

use crate::model::contact::FeatureNames;
use crate::model::units::*;
use crate::model::{Case, CrossingEvent, Sample};
use std::fmt::Write;

/// Fortran `E15.6`: `   0.123456E+02` (right-justified in 15 columns).
pub fn e15_6(v: f64) -> String {
    if !v.is_finite() {
        return format!("{:>15}", if v.is_nan() { "NaN" } else { "Infinity" });
    }
    if v == 0.0 {
        return format!("{:>15}", "0.000000E+00");
    }
    let mut exp = v.abs().log10().floor() as i32 + 1;
    let mut mant = v.abs() / 10f64.powi(exp);
    // Rounding to six digits may carry to 1.000000.
    if (mant * 1e6).round() >= 1e6 {
        mant /= 10.0;
        exp += 1;
    }
    let sign = if v < 0.0 { "-" } else { "" };
    let e_sign = if exp < 0 { '-' } else { '+' };
    format!(
        "{:>15}",
        format!(
            "{sign}0.{:06}E{e_sign}{:02}",
            (mant * 1e6).round() as i64,
            exp.abs()
        )
    )
}

/// Builds the printout of one run.
pub struct LegacyReport {
    out: String,
    /// The report's C1P, ft (a vehicle constant).
    c1p_ft: f64,
}

impl LegacyReport {
    /// Start with the input block (the deck's values, British units).
    pub fn new(case: &Case) -> Self {
        let mut out = String::new();
        let v = &case.vehicle.data;
        let g = &v.geometry;
        let c = &case.conditions;
        let line = |out: &mut String, vals: &[f64]| {
            for x in vals {
                out.push_str(&e15_6(*x));
            }
            out.push('\n');
        };
        let _ = writeln!(out, " NOSE CAP SEPARATION STUDIES   {}", case.name);
        let a01: Vec<f64> = case.pressure.x().iter().map(|x| x / M_PER_IN).collect();
        let dpr: Vec<f64> = case.pressure.y().iter().map(|y| y / PA_PER_PSI).collect();
        for chunk in a01.chunks(6) {
            line(&mut out, chunk);
        }
        for chunk in dpr.chunks(6) {
            line(&mut out, chunk);
        }
        let grav = c.gravity_mps2 / M_PER_FT;
        line(
            &mut out,
            &[
                grav,
                c.air_density_kg_m3 / KG_M3_PER_SLUG_FT3,
                g.length_m / M_PER_IN,
            ],
        );
        line(
            &mut out,
            &[g.cp_fraction_from_nose, g.reference_diameter_m / M_PER_IN],
        );
        line(
            &mut out,
            &[
                v.mass_properties.pitch_inertia_kg_m2 / KG_M2_PER_SLUG_FT2,
                c.angle_of_attack_rad.to_degrees(),
                c.dynamic_pressure_pa / PA_PER_PSF,
                c.flight_path_angle_rad.to_degrees(),
                c.pitch_rate_rad_s.to_degrees(),
                c.delta_v_mps / M_PER_FT,
            ],
        );
        line(
            &mut out,
            &[
                v.mass_properties.mass_kg / KG_PER_SLUG * grav,
                g.cg_fraction_from_nose,
                0.0,
                0.0,
                g.reference_area_m2 / (M_PER_FT * M_PER_FT),
            ],
        );
        line(
            &mut out,
            &[g.base_offset_m / M_PER_FT, g.base_half_width_m / M_PER_FT],
        );
        let _ = writeln!(
            out,
            " INTEGRATOR {}   AERODYNAMICS {}",
            case.options.integrator.name(),
            match case.options.aero_mode {
                crate::model::AeroMode::Proximity => "PROXIMITY (AFTERBODY PRESENT)",
                crate::model::AeroMode::FreeFlight => "FREE FLIGHT (SLED, XCHK=1)",
            }
        );
        Self {
            out,
            c1p_ft: case.vehicle.c1p_m() / M_PER_FT,
        }
    }

    /// One step's block.
    pub fn step(&mut self, s: &Sample, booster_w_mps: f64, step_s: f64) {
        use crate::model::dynamics::idx;
        let f = &s.forces;
        let c1p_ft = self.c1p_ft;
        let o = &mut self.out;
        let ft = |m: f64| m / M_PER_FT;
        let lb = |n: f64| n / N_PER_LBF;
        let _ = writeln!(o, "\n\n TIME   {}", e15_6(s.elapsed_s));
        let _ = writeln!(o, " ALPHA   {}", e15_6(f.alpha_rad.to_degrees()));
        let _ = writeln!(
            o,
            " FN   {}  FA   {}",
            e15_6(lb(f.normal_n)),
            e15_6(lb(f.axial_n))
        );
        let _ = writeln!(o, " MOMENT   {}", e15_6(f.moment_nm / NM_PER_FT_LBF));
        let _ = writeln!(
            o,
            " U    {}  W    {}  THD   {}  FLIGHT PATH ANGLE = {}",
            e15_6(ft(s.relative_velocity.x)),
            e15_6(ft(s.relative_velocity.y)),
            e15_6(s.y[idx::THETA_DOT].to_degrees()),
            e15_6(s.flight_path_angle_rad.to_degrees())
        );
        let _ = writeln!(o, " UEL   {}", e15_6(ft(s.relative_velocity.norm())));
        let _ = writeln!(o, " XCM={}", e15_6(f.coefficients.cm));
        let _ = writeln!(
            o,
            "  AA={} XM1={} C1P={}  U1={}  W1={}  CN={}",
            e15_6(lb(f.q_area_n)),
            e15_6(f.aero_moment_nm / NM_PER_FT_LBF),
            e15_6(c1p_ft),
            e15_6(ft(s.y[idx::U1])),
            e15_6(ft(s.y[idx::W1])),
            e15_6(f.coefficients.cn)
        );
        let _ = writeln!(
            o,
            " XCG  {}  ZCG  {}  TH1   {}  FP   {}",
            e15_6(ft(s.y[idx::X])),
            e15_6(ft(s.y[idx::Z])),
            e15_6(s.y[idx::THETA].to_degrees()),
            e15_6(lb(f.pressure_n))
        );
        let _ = writeln!(
            o,
            " XQ   {}  ZQ   {}",
            e15_6(ft(s.point_q.x)),
            e15_6(ft(s.point_q.y))
        );
        let _ = writeln!(
            o,
            " XP   {}  ZP   {}",
            e15_6(ft(s.point_p.x)),
            e15_6(ft(s.point_p.y))
        );
        let _ = writeln!(
            o,
            " W1B= {}          DELTT={}",
            e15_6(ft(booster_w_mps)),
            e15_6(step_s)
        );
    }

    /// DISTIN, printed between the steps where the envelope is crossed (inches).
    pub fn crossing(&mut self, e: &CrossingEvent) {
        let _ = writeln!(
            self.out,
            "\n\n\n DISTIN   {}\n\n",
            e15_6(e.distance_up_pack_m / M_PER_IN)
        );
    }

    /// Append a free-text line (the closing summary).
    pub fn line(&mut self, text: &str) {
        self.out.push_str(text);
        self.out.push('\n');
    }

    /// The printout.
    pub fn finish(self) -> String {
        self.out
    }
}

/// The JSON summary of a run (the `simulate --format json` contract): `outcome`,
/// `envelope_crossing` (null or {elapsed, distance_up_pack}), `contact` (null or {elapsed,
/// distance_up_pack, point, point_name, pack_feature, relative_speed, normal, normal_velocity,
/// tangential_velocity, effective_mass, impact_energy, located}), `min_clearance`, `final`
/// {elapsed, x, z, theta, theta_dot}; SI, booster frame.
pub fn summary_json(case: &Case, s: &crate::model::RunSummary) -> serde_json::Value {
    use crate::model::dynamics::idx;
    use serde_json::json;
    let f = &s.final_sample;
    let points = &case.vehicle.data.tracked_points;
    json!({
        "case": case.name,
        "integrator": case.options.integrator.name(),
        "aero_mode": case.options.aero_mode,
        "step": case.options.step_s,
        "duration": case.options.duration_s,
        "delta_v": case.conditions.delta_v_mps,
        "outcome": s.outcome,
        "envelope_crossing": s.crossing.map(|c| json!({
            "elapsed": c.elapsed_s,
            "distance_up_pack": c.distance_up_pack_m,
            "point_name": points[c.point_index].name,
            "located": c.located,
        })),
        "contact": s.contact.map(|c| json!({
            "elapsed": c.elapsed_s,
            "distance_up_pack": c.distance_up_pack_m,
            "point": {"x": c.point_booster.x, "y": 0.0, "z": c.point_booster.y},
            "point_name": c.point_name(&case.vehicle),
            "pack_feature": c.pack_feature_name(&case.vehicle),
            "relative_speed": c.relative_speed_mps,
            "normal": {"x": c.normal_booster.x, "y": 0.0, "z": c.normal_booster.y},
            "normal_velocity": c.normal_velocity_mps,
            "tangential_velocity": c.tangential_velocity_mps,
            "effective_mass": c.effective_mass_kg,
            "impact_energy": c.impact_energy_j,
            "located": c.located,
        })),
        "min_clearance": s.min_clearance_m,
        "min_clearance_elapsed": s.min_clearance_elapsed_s,
        "pre_check": s.pre_check.map(|p| json!({
            "until": p.until_s,
            "min_clearance": p.min_clearance_m,
            "elapsed": p.elapsed_s,
            "point_name": p.point_name(&case.vehicle),
            "pack_feature": p.pack_feature_name(&case.vehicle),
        })),
        "final": {
            "elapsed": f.elapsed_s,
            "x": f.booster.x_m,
            "z": f.booster.z_m,
            "theta": f.booster.theta_rad,
            "theta_dot": f.y[idx::THETA_DOT],
        },
        "clamped": s.clamps,
    })
}

/// One line: outcome, DISTIN and minimum clearance, in the report's units and SI.
pub fn summary_line(case: &Case, s: &crate::model::RunSummary) -> String {
    let distin = match s.crossing {
        Some(c) => format!(
            "DISTIN {:.4} in ({:.4} m) at t = {:.6} s",
            c.distance_up_pack_m / M_PER_IN,
            c.distance_up_pack_m,
            c.elapsed_s
        ),
        None => "no envelope crossing".to_string(),
    };
    let clamps = s.clamps;
    let clamp_note = if clamps.alpha + clamps.separation_ratio + clamps.pressure > 0 {
        format!(
            "; clamped table look-ups: alpha {}, dX/D {}, pressure {}",
            clamps.alpha, clamps.separation_ratio, clamps.pressure
        )
    } else {
        String::new()
    };
    format!(
        " {}: {} ({} side length {:.1} in); minimum clearance {:.4} m at t = {:.6} s{}",
        case.name,
        match s.outcome {
            crate::model::Outcome::Cleared => "CLEARED",
            crate::model::Outcome::Contact => "CONTACT",
        },
        distin,
        case.vehicle.data.envelope.side_length_m / M_PER_IN,
        s.min_clearance_m,
        s.min_clearance_elapsed_s,
        clamp_note
    )
}

/// Columns of the CSV time history (SI; positions and velocities in the booster frame).
pub const CSV_COLUMNS: &[&str] = &[
    "elapsed_s",
    "x_m",
    "z_m",
    "theta_rad",
    "theta_dot_rad_s",
    "vx_mps",
    "vz_mps",
    "alpha_rad",
    "cn",
    "ca",
    "cm",
    "normal_force_n",
    "axial_force_n",
    "pressure_force_n",
    "moment_nm",
    "separation_ratio",
    "axial_separation_m",
    "clearance_m",
    "corner_along_m",
    "corner_across_m",
    "u1_mps",
    "w1_mps",
    "checking",
];

/// The CSV time history. The last column, `checking`, is 1 inside the contact check's window
/// and 0 before it (rows whose clearance is tracked, not checked).
pub fn csv(samples: &[Sample]) -> String {
    use crate::model::dynamics::idx;
    let mut out = CSV_COLUMNS.join(",");
    out.push('\n');
    for s in samples {
        let f = &s.forces;
        let b = &s.booster;
        let row = [
            s.elapsed_s,
            b.x_m,
            b.z_m,
            b.theta_rad,
            s.y[idx::THETA_DOT],
            b.vx_mps,
            b.vz_mps,
            f.alpha_rad,
            f.coefficients.cn,
            f.coefficients.ca,
            f.coefficients.cm,
            f.normal_n,
            f.axial_n,
            f.pressure_n,
            f.moment_nm,
            f.separation_ratio,
            f.axial_separation_m,
            s.clearance_m,
            s.corner.along_m,
            s.corner.across_m,
            s.y[idx::U1],
            s.y[idx::W1],
        ];
        let cells: Vec<String> = row.iter().map(|v| format!("{v:.12e}")).collect();
        out.push_str(&cells.join(","));
        out.push_str(if s.checking { ",1\n" } else { ",0\n" });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::e15_6;

    #[test]
    fn e15_6_matches_fortran() {
        assert_eq!(e15_6(12.345678), "   0.123457E+02");
        assert_eq!(e15_6(-0.00390625), "  -0.390625E-02");
        assert_eq!(e15_6(0.0), "   0.000000E+00");
        assert_eq!(e15_6(999999.7), "   0.100000E+07");
        assert_eq!(e15_6(1.0), "   0.100000E+01");
    }
}
