//! Reading and validating vehicle files, case files and NOSECAP's DCAP decks, and NOSECAP's
//! printout. Every error names the file, the line or field, the value and the rule broken.
//! (Scenario files, which speak of the node's topics, are [`crate::pipeline::scenario`].)
//!
//! - [`case`]: the project's case files (TOML, SI) and the built-in run 0464 cases.
//! - [`dcap`]: NOSECAP's DCAP deck (Table 1 format, British units).
//! - [`report`]: NOSECAP's printout (Table 3 mnemonics, British units).

pub mod case;
pub mod dcap;
pub mod report;

use crate::model::vehicle::VehicleData;
use crate::model::{ModelError, Vehicle};
use std::path::Path;
use std::sync::Arc;

pub use case::{builtin_case, load_case, parse_case, BUILTIN_CASES};
pub use dcap::{load_dcap, parse_dcap};

/// A file that could not be read, parsed or validated.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    #[error("{path}: cannot read: {error}")]
    Io { path: String, error: std::io::Error },
    #[error("{path}: {message}")]
    Invalid { path: String, message: String },
}

impl ConfigError {
    pub(crate) fn invalid(path: &str, message: impl Into<String>) -> Self {
        ConfigError::Invalid {
            path: path.to_string(),
            message: message.into(),
        }
    }

    pub(crate) fn model(path: &str, e: ModelError) -> Self {
        Self::invalid(path, e.to_string())
    }
}

/// Read a whole text file, naming it in the error.
pub(crate) fn read_text(path: &Path) -> Result<String, ConfigError> {
    std::fs::read_to_string(path).map_err(|error| ConfigError::Io {
        path: path.display().to_string(),
        error,
    })
}

/// Parse TOML into `T`, naming the file and the line in the error.
pub(crate) fn parse_toml<T: serde::de::DeserializeOwned>(
    path: &str,
    text: &str,
) -> Result<T, ConfigError> {
    toml::from_str(text).map_err(|e| {
        let line = e
            .span()
            .map(|s| {
                format!(
                    "line {}: ",
                    text[..s.start.min(text.len())].lines().count().max(1)
                )
            })
            .unwrap_or_default();
        ConfigError::invalid(path, format!("{line}{}", e.message()))
    })
}

/// The built-in vehicle (the SRB nose cap), shared.
pub fn builtin_vehicle() -> Arc<Vehicle> {
    static VEHICLE: std::sync::OnceLock<Arc<Vehicle>> = std::sync::OnceLock::new();
    VEHICLE
        .get_or_init(|| Arc::new(Vehicle::srb_nose_cap()))
        .clone()
}

/// Parse and validate vehicle data from text; `path` names it in errors.
pub fn parse_vehicle(path: &str, text: &str) -> Result<Vehicle, ConfigError> {
    let data: VehicleData = parse_toml(path, text)?;
    Vehicle::new(data).map_err(|e| ConfigError::model(path, e))
}

/// Load a vehicle file; `builtin` (or an empty name) is the built-in SRB nose cap.
pub fn load_vehicle(path: &Path) -> Result<Arc<Vehicle>, ConfigError> {
    let name = path.to_string_lossy();
    if name.is_empty() || name == "builtin" {
        return Ok(builtin_vehicle());
    }
    let text = read_text(path)?;
    Ok(Arc::new(parse_vehicle(&name, &text)?))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::vehicle::BUILTIN_SRB_NOSE_CAP;

    #[test]
    fn builtin_vehicle_parses_through_the_public_path() {
        let v = parse_vehicle("builtin", BUILTIN_SRB_NOSE_CAP).unwrap();
        assert_eq!(v, *builtin_vehicle());
    }

    #[test]
    fn bad_vehicle_values_name_file_field_and_rule() {
        let text = BUILTIN_SRB_NOSE_CAP.replace("mass_kg = 135.9680398", "mass_kg = -1.0");
        let e = parse_vehicle("v.toml", &text).unwrap_err().to_string();
        assert!(e.starts_with("v.toml: mass_properties.mass_kg = -1"), "{e}");
        assert!(e.contains("greater than zero"), "{e}");
        let text = BUILTIN_SRB_NOSE_CAP.replace("0.0, 15.0, 30.0, 45.0", "0.0, 30.0, 15.0, 45.0");
        let e = parse_vehicle("v.toml", &text).unwrap_err().to_string();
        assert!(
            e.contains("aero alpha_deg") && e.contains("strictly ascending"),
            "{e}"
        );
        let text = BUILTIN_SRB_NOSE_CAP.replace("mass_kg = 135.9680398", "mass_kg = nan");
        let e = parse_vehicle("v.toml", &text).unwrap_err().to_string();
        assert!(e.contains("mass_kg = NaN"), "{e}");
        let text = BUILTIN_SRB_NOSE_CAP.replace("[geometry]", "[geometry]\nwingspan_m = 3");
        let e = parse_vehicle("v.toml", &text).unwrap_err().to_string();
        assert!(e.contains("line ") && e.contains("wingspan_m"), "{e}");
    }
}
