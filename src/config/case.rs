//! Case files: the project's own format for one separation (TOML, SI; angles in degrees where
//! the key says `_deg`). See `config/cases/run0464_proximity.toml` for a commented example.

use super::{builtin_vehicle, load_vehicle, parse_toml, read_text, ConfigError};
use crate::model::atmosphere;
use crate::model::tables::Table1;
use crate::model::{AeroMode, Case, Conditions, Integrator, ModelError, RunOptions};
use serde::{Deserialize, Serialize};
use std::path::Path;
use std::sync::Arc;

/// The built-in cases: run 0464 with the afterbody present and as flown on the sled.
pub const BUILTIN_CASES: [(&str, &str); 2] = [
    (
        "run0464_proximity",
        include_str!("../../config/cases/run0464_proximity.toml"),
    ),
    (
        "run0464_sled",
        include_str!("../../config/cases/run0464_sled.toml"),
    ),
];

/// A case file as written.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CaseFile {
    pub name: String,
    /// "builtin" or a vehicle file path relative to the case file.
    #[serde(default = "builtin_name")]
    pub vehicle: String,
    #[serde(default)]
    pub aero_mode: AeroMode,
    pub conditions: ConditionsFile,
    pub atmosphere: AtmosphereFile,
    #[serde(default)]
    pub pressure: Option<PressureFile>,
    #[serde(default)]
    pub run: RunFile,
}

fn builtin_name() -> String {
    "builtin".into()
}

/// `[conditions]`: the state of the mated booster and cap at separation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConditionsFile {
    pub angle_of_attack_deg: f64,
    pub dynamic_pressure_pa: f64,
    #[serde(default)]
    pub flight_path_angle_deg: f64,
    #[serde(default)]
    pub pitch_rate_deg_s: f64,
    pub delta_v_mps: f64,
}

/// `[atmosphere]`: the altitude, or density and gravity (each given value wins over altitude).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields)]
pub struct AtmosphereFile {
    pub altitude_m: Option<f64>,
    pub air_density_kg_m3: Option<f64>,
    pub gravity_mps2: Option<f64>,
}

/// `[pressure]`: internal-pressure difference versus axial separation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PressureFile {
    pub separation_m: Vec<f64>,
    pub pressure_difference_pa: Vec<f64>,
}

/// `[run]`: integration options.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunFile {
    #[serde(default)]
    pub integrator: Integrator,
    #[serde(default = "default_step")]
    pub step_s: f64,
    #[serde(default = "default_duration")]
    pub duration_s: f64,
}

fn default_step() -> f64 {
    crate::model::separation::DEFAULT_STEP_S
}

fn default_duration() -> f64 {
    crate::model::separation::DEFAULT_DURATION_S
}

impl Default for RunFile {
    fn default() -> Self {
        Self {
            integrator: Integrator::default(),
            step_s: default_step(),
            duration_s: default_duration(),
        }
    }
}

/// Density and gravity from given values or from the altitude; `field` names for errors.
pub fn resolve_atmosphere(
    altitude_m: Option<f64>,
    density: Option<f64>,
    gravity: Option<f64>,
) -> Result<(f64, f64), ModelError> {
    let density = match (density, altitude_m) {
        (Some(d), _) => d,
        (None, Some(h)) => atmosphere::standard_air(h)?.density_kg_m3,
        (None, None) => {
            return Err(ModelError::InvalidValue {
                field: "air_density".into(),
                value: f64::NAN,
                rule: "is missing: give air_density_kg_m3 or altitude_m",
            })
        }
    };
    let gravity = match (gravity, altitude_m) {
        (Some(g), _) => g,
        (None, Some(h)) => atmosphere::gravity(h)?,
        (None, None) => {
            return Err(ModelError::InvalidValue {
                field: "gravity".into(),
                value: f64::NAN,
                rule: "is missing: give gravity_mps2 or altitude_m",
            })
        }
    };
    Ok((density, gravity))
}

/// Map a model field name to the case-file key and the value in the file's units.
fn file_key(field: &str, value: f64) -> (String, f64) {
    let (key, v) = match field {
        "angle_of_attack" => ("conditions.angle_of_attack_deg", value.to_degrees()),
        "dynamic_pressure" => ("conditions.dynamic_pressure_pa", value),
        "flight_path_angle" => ("conditions.flight_path_angle_deg", value.to_degrees()),
        "pitch_rate" => ("conditions.pitch_rate_deg_s", value.to_degrees()),
        "delta_v" => ("conditions.delta_v_mps", value),
        "air_density" => ("atmosphere.air_density_kg_m3", value),
        "gravity" => ("atmosphere.gravity_mps2", value),
        "altitude" => ("atmosphere.altitude_m", value),
        "step" => ("run.step_s", value),
        "duration" => ("run.duration_s", value),
        other => return (other.to_string(), value),
    };
    (key.to_string(), v)
}

fn case_error(path: &str, e: ModelError) -> ConfigError {
    match e {
        ModelError::InvalidValue { field, value, rule } => {
            let (key, v) = file_key(&field, value);
            ConfigError::invalid(path, format!("{key} = {v}: {rule}"))
        }
        other => ConfigError::model(path, other),
    }
}

/// Parse a case from text. `path` names it in errors; `base` resolves a relative vehicle path.
pub fn parse_case(path: &str, text: &str, base: Option<&Path>) -> Result<Case, ConfigError> {
    let file: CaseFile = parse_toml(path, text)?;
    let vehicle = if file.vehicle == "builtin" {
        builtin_vehicle()
    } else {
        let p = Path::new(&file.vehicle);
        let full = match base {
            Some(b) if p.is_relative() => b.join(p),
            _ => p.to_path_buf(),
        };
        load_vehicle(&full)?
    };
    let a = &file.atmosphere;
    let (density, gravity) = resolve_atmosphere(a.altitude_m, a.air_density_kg_m3, a.gravity_mps2)
        .map_err(|e| case_error(path, e))?;
    let c = &file.conditions;
    let conditions = Conditions {
        angle_of_attack_rad: c.angle_of_attack_deg.to_radians(),
        dynamic_pressure_pa: c.dynamic_pressure_pa,
        flight_path_angle_rad: c.flight_path_angle_deg.to_radians(),
        pitch_rate_rad_s: c.pitch_rate_deg_s.to_radians(),
        delta_v_mps: c.delta_v_mps,
        air_density_kg_m3: density,
        gravity_mps2: gravity,
    };
    conditions.validate().map_err(|e| case_error(path, e))?;
    let pressure = match &file.pressure {
        Some(p) => Table1::new(
            "pressure",
            p.separation_m.clone(),
            p.pressure_difference_pa.clone(),
        )
        .map_err(|e| ConfigError::model(path, e))?,
        None => Table1::zero(),
    };
    let options = RunOptions {
        integrator: file.run.integrator,
        step_s: file.run.step_s,
        duration_s: file.run.duration_s,
        aero_mode: file.aero_mode,
        aero_on: true,
    };
    options.total_steps().map_err(|e| case_error(path, e))?;
    Ok(Case {
        name: file.name,
        vehicle,
        pressure: Arc::new(pressure),
        conditions,
        options,
    })
}

/// Load a case file.
pub fn load_case(path: &Path) -> Result<Case, ConfigError> {
    let text = read_text(path)?;
    parse_case(&path.display().to_string(), &text, path.parent())
}

/// A built-in case by name (`run0464_proximity`, `run0464_sled`).
pub fn builtin_case(name: &str) -> Option<Case> {
    BUILTIN_CASES
        .iter()
        .find(|(n, _)| *n == name)
        // The built-in files are part of the program and are checked by the test suite.
        .map(|(n, text)| parse_case(n, text, None).expect("built-in case is valid"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtin_cases_load() {
        let p = builtin_case("run0464_proximity").unwrap();
        let s = builtin_case("run0464_sled").unwrap();
        assert_eq!(p.options.aero_mode, AeroMode::Proximity);
        assert_eq!(s.options.aero_mode, AeroMode::FreeFlight);
        assert!((p.conditions.angle_of_attack_rad.to_degrees() - 80.0).abs() < 1e-12);
    }

    #[test]
    fn bad_case_values_name_the_key_in_file_units() {
        let text = BUILTIN_CASES[0].1;
        let bad = text.replace("angle_of_attack_deg = 80.0", "angle_of_attack_deg = 200.0");
        let e = parse_case("c.toml", &bad, None).unwrap_err().to_string();
        assert!(
            e.starts_with("c.toml: conditions.angle_of_attack_deg = 200"),
            "{e}"
        );
        let bad = text.replace("delta_v_mps = 23.1648", "delta_v_mps = nan");
        let e = parse_case("c.toml", &bad, None).unwrap_err().to_string();
        assert!(e.contains("conditions.delta_v_mps = NaN"), "{e}");
        let bad = text.replace("gravity_mps2 = 9.81456", "");
        let e = parse_case("c.toml", &bad, None).unwrap_err().to_string();
        assert!(
            e.contains("atmosphere.gravity_mps2") && e.contains("missing"),
            "{e}"
        );
        let bad = text.replace(
            "separation_m = [0.0, 0.127,",
            "separation_m = [0.0, -0.127,",
        );
        let e = parse_case("c.toml", &bad, None).unwrap_err().to_string();
        assert!(
            e.contains("table pressure") && e.contains("ascending"),
            "{e}"
        );
        let bad = text.replace("step_s = 0.00390625", "step_s = 0.0");
        let e = parse_case("c.toml", &bad, None).unwrap_err().to_string();
        assert!(e.contains("run.step_s = 0"), "{e}");
    }

    #[test]
    fn altitude_gives_standard_density_and_gravity() {
        let text = BUILTIN_CASES[0]
            .1
            .replace("air_density_kg_m3 = 1.2255708292", "altitude_m = 11000.0")
            .replace("gravity_mps2 = 9.81456", "");
        let c = parse_case("c.toml", &text, None).unwrap();
        let air = atmosphere::standard_air(11_000.0).unwrap();
        assert_eq!(c.conditions.air_density_kg_m3, air.density_kg_m3);
        assert_eq!(
            c.conditions.gravity_mps2,
            atmosphere::gravity(11_000.0).unwrap()
        );
    }
}
