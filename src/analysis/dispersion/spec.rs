//! The dispersion spec: the inputs a campaign draws, each with its distribution about the
//! case's nominal value, and the confidences of its statements (TOML; the built-in one is
//! `config/dispersions/default.toml`).

use crate::analysis::params::{Param, Quantity};
use crate::analysis::AnalysisError;
use serde::{Deserialize, Serialize};
use serde_json::{json, Map, Value};
use std::collections::BTreeMap;
use std::path::Path;

/// The built-in spec (`config/dispersions/default.toml`).
pub const DEFAULT_SPEC: &str = include_str!("../../../config/dispersions/default.toml");

/// How one parameter is distributed around its nominal value.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "distribution", rename_all = "snake_case", deny_unknown_fields)]
pub enum Distribution {
    /// Normal with 1-sigma `sigma`, redrawn beyond +-`truncate_sigma` sigma.
    Normal {
        sigma: f64,
        #[serde(default = "default_truncate")]
        truncate_sigma: f64,
        #[serde(default)]
        relative: bool,
    },
    /// Uniform within +-`half_width`.
    Uniform {
        half_width: f64,
        #[serde(default)]
        relative: bool,
    },
}

fn default_truncate() -> f64 {
    3.0
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SpecFile {
    #[serde(default = "default_confidence")]
    confidence: f64,
    #[serde(default = "default_success_confidence")]
    success_confidence: f64,
    #[serde(default)]
    parameters: BTreeMap<String, Distribution>,
}

pub(super) fn default_confidence() -> f64 {
    0.95
}

pub(super) fn default_success_confidence() -> f64 {
    0.90
}

/// A validated dispersion spec.
#[derive(Debug, Clone, PartialEq)]
pub struct Spec {
    /// Two-sided confidence of the interval on the contact probability.
    pub confidence: f64,
    /// One-sided confidence of the success statement.
    pub success_confidence: f64,
    /// The dispersed parameters, sorted by name.
    pub parameters: Vec<(Param, Distribution)>,
}

impl Spec {
    /// Parse a spec; `path` names it in errors.
    pub fn parse(path: &str, text: &str) -> Result<Self, AnalysisError> {
        let file: SpecFile = crate::config::parse_toml(path, text)
            .map_err(|e| AnalysisError::input(e.to_string()))?;
        let bad = |msg: String| AnalysisError::input(format!("{path}: {msg}"));
        for (key, v) in [
            ("confidence", file.confidence),
            ("success_confidence", file.success_confidence),
        ] {
            if !(v > 0.0 && v < 1.0) {
                return Err(bad(format!(
                    "{key} = {v}: must lie strictly between 0 and 1"
                )));
            }
        }
        let mut parameters: Vec<(Param, Distribution)> = Vec::new();
        for (name, dist) in file.parameters {
            let param = Param::parse(&name).map_err(|e| bad(format!("parameters.{name}: {e}")))?;
            match param.quantity {
                Quantity::Altitude => {
                    return Err(bad(format!(
                        "parameters.{name}: a case holds density and gravity, not an altitude: \
                         disperse air_density_kg_m3 and gravity_mps2"
                    )))
                }
                Quantity::FreeFlight => {
                    return Err(bad(format!(
                        "parameters.{name}: the aerodynamic mode is not a continuous input: \
                         run one campaign per mode (--free-flight / --proximity)"
                    )))
                }
                _ => {}
            }
            if let Some((other, _)) = parameters
                .iter()
                .find(|(p, _)| p.quantity == param.quantity)
            {
                return Err(bad(format!(
                    "parameters.{name} and parameters.{} are the same input",
                    other.name
                )));
            }
            let check = |field: &str, v: f64, positive: bool| {
                let ok = v.is_finite() && if positive { v > 0.0 } else { v >= 0.0 };
                if ok {
                    Ok(())
                } else {
                    Err(bad(format!(
                        "parameters.{name}.{field} = {v}: must be a finite number {}",
                        if positive {
                            "greater than zero"
                        } else {
                            "zero or more"
                        }
                    )))
                }
            };
            match &dist {
                Distribution::Normal {
                    sigma,
                    truncate_sigma,
                    ..
                } => {
                    check("sigma", *sigma, false)?;
                    check("truncate_sigma", *truncate_sigma, true)?;
                    if *truncate_sigma < 0.5 {
                        return Err(bad(format!(
                            "parameters.{name}.truncate_sigma = {truncate_sigma}: must be at \
                             least 0.5 (draws beyond it are drawn again)"
                        )));
                    }
                }
                Distribution::Uniform { half_width, .. } => {
                    check("half_width", *half_width, false)?
                }
            }
            parameters.push((param, dist));
        }
        Ok(Self {
            confidence: file.confidence,
            success_confidence: file.success_confidence,
            parameters,
        })
    }

    /// The built-in spec.
    pub fn builtin() -> Self {
        // The built-in file is part of the program and is checked by the test suite.
        Self::parse("config/dispersions/default.toml", DEFAULT_SPEC)
            .expect("built-in dispersion spec is valid")
    }

    /// Load a spec file.
    pub fn load(path: &Path) -> Result<Self, AnalysisError> {
        let text = std::fs::read_to_string(path).map_err(|e| AnalysisError::io(path, e))?;
        Self::parse(&path.display().to_string(), &text)
    }

    /// The spec as JSON (as written in outputs, and compared when shards merge).
    pub fn to_json(&self) -> Value {
        let mut params = Map::new();
        for (p, d) in &self.parameters {
            params.insert(p.name.clone(), json!(d));
        }
        json!({
            "confidence": self.confidence,
            "success_confidence": self.success_confidence,
            "parameters": params,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtin_spec_parses_and_bad_specs_name_the_key() {
        let s = Spec::builtin();
        assert_eq!(s.parameters.len(), 10);
        assert_eq!(s.confidence, 0.95);
        for (text, want) in [
            ("[parameters.mass_kg]\ndistribution = \"normal\"\nsigma = -1\n", "sigma = -1"),
            ("[parameters.wingspan]\ndistribution = \"normal\"\nsigma = 1\n", "wingspan"),
            ("[parameters.mass_kg]\ndistribution = \"cauchy\"\n", "cauchy"),
            ("confidence = 1.5\n", "confidence = 1.5"),
            ("[parameters.altitude_m]\ndistribution = \"uniform\"\nhalf_width = 1\n", "altitude"),
            (
                "[parameters.mass]\ndistribution = \"normal\"\nsigma = 1\n[parameters.mass_kg]\ndistribution = \"normal\"\nsigma = 1\n",
                "same input",
            ),
        ] {
            let e = Spec::parse("s.toml", text).unwrap_err().to_string();
            assert!(e.starts_with("s.toml: ") && e.contains(want), "{want}: {e}");
        }
    }
}
