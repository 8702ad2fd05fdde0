//! The node's parameters: names, types, defaults, descriptions and validation rules, and their
//! conversion from ROS parameter values (command line, params files, `ros2 param set`).
//!
//! | name | type | default | rule |
//! |---|---|---|---|
//! | `time_scale` | double | 1.0 | 0 = as fast as possible, 1 = real time, N = N times faster; 0..1e6 |
//! | `step` | double | 0.00390625 (2^-8 s) | integration step, s; 1e-9..1 |
//! | `duration` | double | 0.16 | default run length, s (a command may give its own); > 0 |
//! | `integrator` | string | `rk4` | `rk4` or `legacy` |
//! | `vehicle` | string | `""` | vehicle file path; empty (or `builtin`) = the built-in SRB nose cap |
//! | `frame_id` | string | `booster` | frame of `cap_pose`, parent of `/tf` |
//! | `child_frame_id` | string | `nose_cap` | the cap's tf frame |
//! | `publish_every` | integer | 1 | publish every Nth step (the last step and events always); >= 1 |
//! | `use_sim_time` | bool | false | follow `/clock` (rosgraph_msgs/msg/Clock) |
//!
//! Changes made while a separation runs apply from the next separation.

use crate::engine::EngineConfig;
use crate::model::{Integrator, RunOptions};
use ros2_client::ParameterValue;
use std::collections::BTreeMap;

/// Largest accepted `time_scale`.
pub const MAX_TIME_SCALE: f64 = 1.0e6;

/// The node's settings, validated: the engine's (`step`, `duration`, `integrator`, `vehicle`,
/// `frame_id`, `child_frame_id`, `publish_every`) and the node's own pacing and clock.
#[derive(Debug, Clone)]
pub struct NodeParams {
    pub time_scale: f64,
    /// The `vehicle` parameter as given.
    pub vehicle_path: String,
    pub use_sim_time: bool,
    /// Step, duration, integrator, vehicle, frames, publish_every.
    pub engine: EngineConfig,
}

impl Default for NodeParams {
    fn default() -> Self {
        Self {
            time_scale: 1.0,
            vehicle_path: String::new(),
            use_sim_time: false,
            engine: EngineConfig::with_vehicle(crate::config::builtin_vehicle()),
        }
    }
}

/// A numeric parameter's range, as `rcl_interfaces/msg/ParameterDescriptor` states it
/// (`step` 0 = any value in the range).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ParamRange {
    None,
    Float { from: f64, to: f64, step: f64 },
    Integer { from: i64, to: i64, step: i64 },
}

/// One parameter's declaration: the one table the node declares, validates and describes its
/// parameters from (`ros2 param describe`, rqt_reconfigure).
pub struct ParamSpec {
    pub name: &'static str,
    pub description: &'static str,
    pub range: ParamRange,
    /// Rules a range cannot express (plain English, `additional_constraints`).
    pub constraints: &'static str,
    pub read_only: bool,
}

/// The `publish_every` range.
pub const PUBLISH_EVERY_MAX: i64 = 1_000_000;

/// Every declared parameter.
pub const SPECS: [ParamSpec; 9] = [
    ParamSpec {
        name: "time_scale",
        description: "pacing: 0 = as fast as possible, 1 = real time, N = N times real time",
        range: ParamRange::Float {
            from: 0.0,
            to: MAX_TIME_SCALE,
            step: 0.0,
        },
        constraints: "",
        read_only: false,
    },
    ParamSpec {
        name: "step",
        description: "integration step, s (default 2^-8)",
        range: ParamRange::Float {
            from: 1.0e-9,
            to: 1.0,
            step: 0.0,
        },
        constraints: "at most 10,000,000 steps per run (duration / step)",
        read_only: false,
    },
    ParamSpec {
        name: "duration",
        description: "run length, s, when a command gives 0",
        range: ParamRange::None,
        constraints: "greater than 0; at most 10,000,000 steps per run (duration / step)",
        read_only: false,
    },
    ParamSpec {
        name: "integrator",
        description: "rk4 or legacy",
        range: ParamRange::None,
        constraints: "one of: rk4, legacy",
        read_only: false,
    },
    ParamSpec {
        name: "vehicle",
        description: "vehicle file; empty = the built-in SRB nose cap",
        range: ParamRange::None,
        constraints: "empty, builtin, or a readable vehicle file that validates",
        read_only: false,
    },
    ParamSpec {
        name: "frame_id",
        description: "booster frame (cap_pose frame, /tf parent)",
        range: ParamRange::None,
        constraints: "a tf2 frame id: not empty, no leading '/', no whitespace; differs from \
                      child_frame_id",
        read_only: false,
    },
    ParamSpec {
        name: "child_frame_id",
        description: "nose-cap frame (/tf child)",
        range: ParamRange::None,
        constraints: "a tf2 frame id: not empty, no leading '/', no whitespace; differs from \
                      frame_id",
        read_only: false,
    },
    ParamSpec {
        name: "publish_every",
        description: "publish every Nth step (events and the last step always)",
        range: ParamRange::Integer {
            from: 1,
            to: PUBLISH_EVERY_MAX,
            step: 1,
        },
        constraints: "",
        read_only: false,
    },
    ParamSpec {
        name: "use_sim_time",
        description: "follow /clock",
        range: ParamRange::None,
        constraints: "",
        read_only: false,
    },
];

/// The declaration of `name`.
pub fn spec(name: &str) -> Option<&'static ParamSpec> {
    SPECS.iter().find(|s| s.name == name)
}

/// The parameter descriptors `describe_parameters` answers, from [`SPECS`].
pub fn descriptors() -> Vec<ros2_client::ParameterDescriptor> {
    use ros2_client::{parameters::ParameterType, NumericRange, ParameterDescriptor};
    SPECS
        .iter()
        .map(|s| ParameterDescriptor {
            name: s.name.to_string(),
            // Replaced by the type of the current value when described.
            param_type: ParameterType::NotSet,
            description: s.description.to_string(),
            additional_constraints: s.constraints.to_string(),
            read_only: s.read_only,
            dynamic_typing: false,
            range: match s.range {
                ParamRange::None => NumericRange::NotSpecified,
                ParamRange::Float { from, to, step } => NumericRange::FloatingPointRange {
                    from_value: from,
                    to_value: to,
                    step,
                },
                ParamRange::Integer { from, to, step } => NumericRange::IntegerRange {
                    from_value: from,
                    to_value: to,
                    step,
                },
            },
        })
        .collect()
}

/// A parameter value that breaks its rule. The message names the parameter, the value and the
/// rule, and where the value came from when known.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("parameter '{name}' = {value}: {rule}")]
pub struct ParamError {
    pub name: String,
    pub value: String,
    pub rule: String,
}

fn show(v: &ParameterValue) -> String {
    match v {
        ParameterValue::String(s) => format!("'{s}'"),
        ParameterValue::Double(d) => format!("{d}"),
        ParameterValue::Integer(i) => format!("{i}"),
        ParameterValue::Boolean(b) => format!("{b}"),
        other => format!("{other:?}"),
    }
}

fn perr(name: &str, v: &ParameterValue, rule: impl Into<String>) -> ParamError {
    ParamError {
        name: name.to_string(),
        value: show(v),
        rule: rule.into(),
    }
}

/// How strictly types are matched.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Typing {
    /// Command line and params files: an integer is accepted for a double (`-p time_scale:=0`).
    Lenient,
    /// `ros2 param set`: the declared type only (as rclcpp).
    Strict,
}

fn as_f64(name: &str, v: &ParameterValue, typing: Typing) -> Result<f64, ParamError> {
    match (v, typing) {
        (ParameterValue::Double(d), _) => Ok(*d),
        (ParameterValue::Integer(i), Typing::Lenient) => Ok(*i as f64),
        _ => Err(perr(name, v, "must be a double (e.g. 1.0)")),
    }
}

fn as_str<'a>(name: &str, v: &'a ParameterValue) -> Result<&'a str, ParamError> {
    match v {
        ParameterValue::String(s) => Ok(s),
        _ => Err(perr(name, v, "must be a string")),
    }
}

fn frame_rule(name: &str, v: &ParameterValue) -> Result<String, ParamError> {
    let s = as_str(name, v)?;
    if s.is_empty() {
        return Err(perr(name, v, "a tf frame id must not be empty"));
    }
    if s.starts_with('/') {
        return Err(perr(
            name,
            v,
            "a tf2 frame id must not start with '/' (tf2 rejects it)",
        ));
    }
    if s.chars().any(|c| c.is_whitespace() || c.is_control()) {
        return Err(perr(name, v, "a tf frame id must not contain whitespace"));
    }
    Ok(s.to_string())
}

impl NodeParams {
    /// The declared parameters and their current values, as ROS parameter values.
    pub fn to_values(&self) -> Vec<(&'static str, ParameterValue)> {
        vec![
            ("time_scale", ParameterValue::Double(self.time_scale)),
            ("step", ParameterValue::Double(self.engine.step_s)),
            ("duration", ParameterValue::Double(self.engine.duration_s)),
            (
                "integrator",
                ParameterValue::String(self.engine.integrator.name().into()),
            ),
            ("vehicle", ParameterValue::String(self.vehicle_path.clone())),
            (
                "frame_id",
                ParameterValue::String(self.engine.frames.booster.clone()),
            ),
            (
                "child_frame_id",
                ParameterValue::String(self.engine.frames.nose_cap.clone()),
            ),
            (
                "publish_every",
                ParameterValue::Integer(self.engine.publish_every as i64),
            ),
            ("use_sim_time", ParameterValue::Boolean(self.use_sim_time)),
        ]
    }

    /// Apply one value, checking its rule (and the rules that tie it to other parameters).
    /// On error `self` is unchanged.
    pub fn set(
        &mut self,
        name: &str,
        v: &ParameterValue,
        typing: Typing,
    ) -> Result<(), ParamError> {
        match name {
            "time_scale" => {
                let x = as_f64(name, v, typing)?;
                if !(x.is_finite() && (0.0..=MAX_TIME_SCALE).contains(&x)) {
                    return Err(perr(
                        name,
                        v,
                        "must lie within 0..1e6 (0 = as fast as possible, 1 = real time)",
                    ));
                }
                self.time_scale = x;
            }
            "step" | "duration" => {
                let x = as_f64(name, v, typing)?;
                let mut o = RunOptions {
                    integrator: self.engine.integrator,
                    step_s: self.engine.step_s,
                    duration_s: self.engine.duration_s,
                    ..RunOptions::default()
                };
                if name == "step" {
                    o.step_s = x;
                } else {
                    o.duration_s = x;
                }
                o.total_steps().map_err(|e| {
                    perr(
                        name,
                        v,
                        e.to_string()
                            .split_once(": ")
                            .map(|(_, r)| r.to_string())
                            .unwrap_or_else(|| e.to_string()),
                    )
                })?;
                self.engine.step_s = o.step_s;
                self.engine.duration_s = o.duration_s;
            }
            "integrator" => {
                let s = as_str(name, v)?;
                self.engine.integrator = s.parse::<Integrator>().map_err(|e| perr(name, v, e))?;
            }
            "vehicle" => {
                let s = as_str(name, v)?;
                let vehicle = crate::config::load_vehicle(std::path::Path::new(s))
                    .map_err(|e| perr(name, v, format!("cannot load the vehicle: {e}")))?;
                self.engine.vehicle = vehicle;
                self.vehicle_path = s.to_string();
            }
            "frame_id" => {
                let s = frame_rule(name, v)?;
                if s == self.engine.frames.nose_cap {
                    return Err(perr(name, v, "must differ from child_frame_id"));
                }
                self.engine.frames.booster = s;
            }
            "child_frame_id" => {
                let s = frame_rule(name, v)?;
                if s == self.engine.frames.booster {
                    return Err(perr(name, v, "must differ from frame_id"));
                }
                self.engine.frames.nose_cap = s;
            }
            "publish_every" => match v {
                ParameterValue::Integer(i) if (1..=PUBLISH_EVERY_MAX).contains(i) => {
                    self.engine.publish_every = *i as u32
                }
                ParameterValue::Integer(_) => {
                    return Err(perr(name, v, "must lie within 1..1000000"))
                }
                _ => return Err(perr(name, v, "must be an integer (e.g. 1)")),
            },
            "use_sim_time" => match v {
                ParameterValue::Boolean(b) => self.use_sim_time = *b,
                _ => return Err(perr(name, v, "must be a bool (true or false)")),
            },
            other => {
                return Err(ParamError {
                    name: other.to_string(),
                    value: show(v),
                    rule: format!(
                        "is not a parameter of this node (known: {})",
                        SPECS.map(|s| s.name).join(", ")
                    ),
                })
            }
        }
        Ok(())
    }

    /// Check a value without applying it.
    pub fn check(&self, name: &str, v: &ParameterValue, typing: Typing) -> Result<(), ParamError> {
        self.clone().set(name, v, typing)
    }

    /// Defaults with `overrides` applied (command line and params files). Names the node does
    /// not declare are returned separately (rclcpp ignores them unless it allows undeclared
    /// parameters).
    pub fn from_overrides(
        overrides: &BTreeMap<String, ParameterValue>,
    ) -> Result<(Self, Vec<String>), ParamError> {
        let mut p = Self::default();
        let mut unknown = Vec::new();
        // Frames are applied together so that their cross rule sees both final values.
        let mut deferred = Vec::new();
        for (name, v) in overrides {
            if !SPECS.iter().any(|s| s.name == name) {
                unknown.push(name.clone());
                continue;
            }
            if name == "frame_id" || name == "child_frame_id" {
                deferred.push((name, v));
                continue;
            }
            p.set(name, v, Typing::Lenient)?;
        }
        if !deferred.is_empty() {
            for (name, v) in &deferred {
                let s = frame_rule(name, v)?;
                if name.as_str() == "frame_id" {
                    p.engine.frames.booster = s;
                } else {
                    p.engine.frames.nose_cap = s;
                }
            }
            if p.engine.frames.booster == p.engine.frames.nose_cap {
                return Err(ParamError {
                    name: "child_frame_id".into(),
                    value: format!("'{}'", p.engine.frames.nose_cap),
                    rule: "must differ from frame_id".into(),
                });
            }
        }
        Ok((p, unknown))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ParameterValue as V;

    #[test]
    fn defaults_are_the_report_run() {
        let p = NodeParams::default();
        assert_eq!(p.engine.step_s, 0.00390625);
        assert_eq!(p.engine.duration_s, 0.16);
        assert_eq!(p.engine.integrator, Integrator::Rk4);
        assert_eq!(
            (
                p.engine.frames.booster.as_str(),
                p.engine.frames.nose_cap.as_str()
            ),
            ("booster", "nose_cap")
        );
        assert_eq!(p.to_values().len(), SPECS.len());
    }

    #[test]
    fn overrides_apply_with_lenient_numbers() {
        let m: BTreeMap<String, V> = [
            ("time_scale".to_string(), V::Integer(0)),
            ("integrator".to_string(), V::String("legacy".into())),
            ("frame_id".to_string(), V::String("nose_cap".into())),
            ("child_frame_id".to_string(), V::String("cap".into())),
            ("other_node_thing".to_string(), V::Integer(3)),
        ]
        .into_iter()
        .collect();
        let (p, unknown) = NodeParams::from_overrides(&m).unwrap();
        assert_eq!(p.time_scale, 0.0);
        assert_eq!(p.engine.integrator, Integrator::Legacy);
        assert_eq!(p.engine.frames.booster, "nose_cap");
        assert_eq!(unknown, ["other_node_thing"]);
    }

    #[test]
    fn the_shipped_params_file_gives_the_defaults() {
        let text = include_str!("../../config/nosecap.params.yaml");
        let o =
            crate::ros::params_file::parse_params_text(text, "config/nosecap.params.yaml").unwrap();
        let m = o.for_node("/any/nosecap");
        assert_eq!(m.len(), SPECS.len(), "every parameter is documented there");
        let (p, unknown) = NodeParams::from_overrides(&m).unwrap();
        assert!(unknown.is_empty());
        let d = NodeParams::default();
        assert_eq!(
            format!("{:?}", p.to_values()),
            format!("{:?}", d.to_values())
        );
    }

    #[test]
    fn bad_values_are_refused_with_the_rule() {
        let p = NodeParams::default();
        for (name, v, why) in [
            ("time_scale", V::Double(-1.0), "0..1e6"),
            ("time_scale", V::Double(f64::NAN), "0..1e6"),
            ("time_scale", V::String("fast".into()), "must be a double"),
            ("step", V::Double(0.0), "1e-9..1"),
            ("step", V::Double(2.0), "1e-9..1"),
            ("duration", V::Double(-0.1), "greater than zero"),
            ("duration", V::Double(1e6), "10 000 000 steps"),
            ("integrator", V::String("euler".into()), "'rk4' or 'legacy'"),
            ("vehicle", V::String("/no/such.toml".into()), "cannot load"),
            ("frame_id", V::String("".into()), "empty"),
            ("frame_id", V::String("/booster".into()), "'/'"),
            ("frame_id", V::String("nose_cap".into()), "differ"),
            ("child_frame_id", V::String("booster".into()), "differ"),
            ("publish_every", V::Integer(0), "1..1000000"),
            ("publish_every", V::Double(1.0), "integer"),
            ("use_sim_time", V::Integer(1), "bool"),
            ("nope", V::Integer(1), "not a parameter"),
        ] {
            let e = p.check(name, &v, Typing::Lenient).unwrap_err().to_string();
            assert!(e.starts_with(&format!("parameter '{name}' = ")), "{e}");
            assert!(e.contains(why), "{name}: {e}");
        }
        // Strict typing (the parameter services) refuses an integer for a double.
        assert!(p
            .check("time_scale", &V::Integer(2), Typing::Strict)
            .is_err());
        assert!(p
            .check("time_scale", &V::Integer(2), Typing::Lenient)
            .is_ok());
    }
}
