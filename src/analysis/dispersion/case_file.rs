//! A case written out as a case file (and its vehicle file) that `nosecap simulate --case`
//! runs exactly; the case file of a dispersion run with contact.

use super::campaign::{Campaign, RunRecord};
use crate::analysis::AnalysisError;
use crate::config::case::{AtmosphereFile, CaseFile, ConditionsFile, PressureFile, RunFile};
use crate::model::Case;
use std::path::{Path, PathBuf};

/// Write `case` as a case file `DIR/STEM.toml` with its vehicle `DIR/STEM.vehicle.toml`, so that
/// `nosecap simulate --case DIR/STEM.toml` runs exactly this case. `header` lines become
/// comments at the top. Returns the case file's path.
pub fn write_case_file(
    case: &Case,
    dir: &Path,
    stem: &str,
    header: &[String],
) -> Result<PathBuf, AnalysisError> {
    std::fs::create_dir_all(dir).map_err(|e| AnalysisError::io(dir, e))?;
    let vehicle_name = format!("{stem}.vehicle.toml");
    let c = &case.conditions;
    let file = CaseFile {
        name: case.name.clone(),
        vehicle: vehicle_name.clone(),
        aero_mode: case.options.aero_mode,
        conditions: ConditionsFile {
            angle_of_attack_deg: c.angle_of_attack_rad.to_degrees(),
            dynamic_pressure_pa: c.dynamic_pressure_pa,
            flight_path_angle_deg: c.flight_path_angle_rad.to_degrees(),
            pitch_rate_deg_s: c.pitch_rate_rad_s.to_degrees(),
            delta_v_mps: c.delta_v_mps,
        },
        atmosphere: AtmosphereFile {
            altitude_m: None,
            air_density_kg_m3: Some(c.air_density_kg_m3),
            gravity_mps2: Some(c.gravity_mps2),
        },
        pressure: Some(PressureFile {
            separation_m: case.pressure.x().to_vec(),
            pressure_difference_pa: case.pressure.y().to_vec(),
        }),
        run: RunFile {
            integrator: case.options.integrator,
            step_s: case.options.step_s,
            duration_s: case.options.duration_s,
        },
    };
    let ser = |e: toml::ser::Error| AnalysisError::Check(format!("writing a case file: {e}"));
    let mut text: String = header.iter().map(|l| format!("# {l}\n")).collect();
    text.push_str(&toml::to_string(&file).map_err(ser)?);
    let vehicle_text = format!(
        "# The vehicle of {}.toml (SI, as the model ran it).\n{}",
        stem,
        toml::to_string(&case.vehicle.data).map_err(ser)?
    );
    let path = dir.join(format!("{stem}.toml"));
    let vpath = dir.join(vehicle_name);
    std::fs::write(&vpath, vehicle_text).map_err(|e| AnalysisError::io(&vpath, e))?;
    std::fs::write(&path, text).map_err(|e| AnalysisError::io(&path, e))?;
    Ok(path)
}

/// Write the case file of a run with contact into `dir` (`run-NNNNNN.toml`).
pub fn write_failed_case(
    campaign: &Campaign,
    rec: &RunRecord,
    dir: &Path,
) -> Result<PathBuf, AnalysisError> {
    let mut header = vec![
        format!(
            "Dispersion run {} of seed {} ({} runs): {:?}, minimum clearance {} m.",
            rec.run, campaign.seed, campaign.runs, rec.summary.outcome, rec.summary.min_clearance_m
        ),
        format!(
            "Re-run alone: nosecap simulate --case {}",
            dir.join(format!("run-{:06}.toml", rec.run)).display()
        ),
        "Drawn inputs:".to_string(),
    ];
    for ((p, _), v) in campaign.spec.parameters.iter().zip(&rec.drawn) {
        header.push(format!("  {} = {v}", p.name));
    }
    let case = campaign.run_case(rec.run)?.case;
    write_case_file(&case, dir, &format!("run-{:06}", rec.run), &header)
}
