//! The node's parameters: one table, [`SPECS`], holds each parameter's name, type,
//! description, range, other rules and how it is read from and written to [`NodeParams`]. The
//! node declares and describes its parameters from it (`ros2 param list/describe`,
//! rqt_reconfigure), `ros2 param get/set`, `-p` and params files go through it, and tests check
//! `config/nosecap.params.yaml` and the README's parameter table against it. Defaults are
//! [`NodeParams::default`]'s (the engine's, [`EngineConfig::with_vehicle`]).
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

/// A parameter's ROS type (`rcl_interfaces/msg/ParameterType`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ParamKind {
    Bool,
    Integer,
    Double,
    String,
}

impl ParamKind {
    /// The type's name as `ros2 param describe` prints it.
    pub fn name(self) -> &'static str {
        match self {
            ParamKind::Bool => "bool",
            ParamKind::Integer => "integer",
            ParamKind::Double => "double",
            ParamKind::String => "string",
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

/// One parameter: the one table the node declares, describes, reads and validates its
/// parameters from.
pub struct ParamSpec {
    pub name: &'static str,
    pub kind: ParamKind,
    pub description: &'static str,
    pub range: ParamRange,
    /// Rules a range cannot express (plain English, `additional_constraints`).
    pub constraints: &'static str,
    pub read_only: bool,
    /// The parameter's value in a [`NodeParams`].
    pub get: fn(&NodeParams) -> ParameterValue,
    /// Apply a value already of type `kind` and within `range`, checking the rules the range
    /// cannot express (those tying it to other parameters too); the error is the rule broken.
    apply: fn(&mut NodeParams, &ParameterValue) -> Result<(), String>,
}

/// The `publish_every` range.
pub const PUBLISH_EVERY_MAX: i64 = 1_000_000;

/// Every declared parameter, in declaration order.
pub const SPECS: [ParamSpec; 9] = [
    ParamSpec {
        name: "time_scale",
        kind: ParamKind::Double,
        description: "pacing: 0 = as fast as possible, 1 = real time, N = N times real time",
        range: ParamRange::Float {
            from: 0.0,
            to: MAX_TIME_SCALE,
            step: 0.0,
        },
        constraints: "",
        read_only: false,
        get: |p| ParameterValue::Double(p.time_scale),
        apply: |p, v| {
            p.time_scale = double(v);
            Ok(())
        },
    },
    ParamSpec {
        name: "step",
        kind: ParamKind::Double,
        description: "integration step, s (default 2^-8)",
        range: ParamRange::Float {
            from: 1.0e-9,
            to: 1.0,
            step: 0.0,
        },
        constraints: "at most 10,000,000 steps per run (duration / step)",
        read_only: false,
        get: |p| ParameterValue::Double(p.engine.step_s),
        apply: |p, v| set_run_length(p, Some(double(v)), None),
    },
    ParamSpec {
        name: "duration",
        kind: ParamKind::Double,
        description: "run length, s, when a command gives 0",
        range: ParamRange::None,
        constraints: "greater than 0; at most 10,000,000 steps per run (duration / step)",
        read_only: false,
        get: |p| ParameterValue::Double(p.engine.duration_s),
        apply: |p, v| set_run_length(p, None, Some(double(v))),
    },
    ParamSpec {
        name: "integrator",
        kind: ParamKind::String,
        description: "rk4 or legacy",
        range: ParamRange::None,
        constraints: "one of: rk4, legacy",
        read_only: false,
        get: |p| ParameterValue::String(p.engine.integrator.name().into()),
        apply: |p, v| {
            p.engine.integrator = string(v).parse::<Integrator>()?;
            Ok(())
        },
    },
    ParamSpec {
        name: "vehicle",
        kind: ParamKind::String,
        description: "vehicle file; empty = the built-in SRB nose cap",
        range: ParamRange::None,
        constraints: "empty, builtin, or a readable vehicle file that validates",
        read_only: false,
        get: |p| ParameterValue::String(p.vehicle_path.clone()),
        apply: |p, v| {
            let s = string(v);
            p.engine.vehicle = crate::config::load_vehicle(std::path::Path::new(s))
                .map_err(|e| format!("cannot load the vehicle: {e}"))?;
            p.vehicle_path = s.to_string();
            Ok(())
        },
    },
    ParamSpec {
        name: "frame_id",
        kind: ParamKind::String,
        description: "booster frame (cap_pose frame, /tf parent)",
        range: ParamRange::None,
        constraints: "a tf2 frame id: not empty, no leading '/', no whitespace; differs from \
                      child_frame_id",
        read_only: false,
        get: |p| ParameterValue::String(p.engine.frames.booster.clone()),
        apply: |p, v| {
            let s = frame_rule(string(v))?;
            if s == p.engine.frames.nose_cap {
                return Err("must differ from child_frame_id".into());
            }
            p.engine.frames.booster = s;
            Ok(())
        },
    },
    ParamSpec {
        name: "child_frame_id",
        kind: ParamKind::String,
        description: "nose-cap frame (/tf child)",
        range: ParamRange::None,
        constraints: "a tf2 frame id: not empty, no leading '/', no whitespace; differs from \
                      frame_id",
        read_only: false,
        get: |p| ParameterValue::String(p.engine.frames.nose_cap.clone()),
        apply: |p, v| {
            let s = frame_rule(string(v))?;
            if s == p.engine.frames.booster {
                return Err("must differ from frame_id".into());
            }
            p.engine.frames.nose_cap = s;
            Ok(())
        },
    },
    ParamSpec {
        name: "publish_every",
        kind: ParamKind::Integer,
        description: "publish every Nth step (events and the last step always)",
        range: ParamRange::Integer {
            from: 1,
            to: PUBLISH_EVERY_MAX,
            step: 1,
        },
        constraints: "",
        read_only: false,
        get: |p| ParameterValue::Integer(p.engine.publish_every as i64),
        apply: |p, v| {
            if let ParameterValue::Integer(i) = v {
                // Within 1..PUBLISH_EVERY_MAX (the range), so it fits.
                p.engine.publish_every = *i as u32;
            }
            Ok(())
        },
    },
    ParamSpec {
        name: "use_sim_time",
        kind: ParamKind::Bool,
        description: "follow /clock",
        range: ParamRange::None,
        constraints: "",
        read_only: false,
        get: |p| ParameterValue::Boolean(p.use_sim_time),
        apply: |p, v| {
            p.use_sim_time = matches!(v, ParameterValue::Boolean(true));
            Ok(())
        },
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

/// The value of a double parameter (checked by [`typed`]).
fn double(v: &ParameterValue) -> f64 {
    match v {
        ParameterValue::Double(d) => *d,
        _ => f64::NAN,
    }
}

/// The value of a string parameter (checked by [`typed`]).
fn string(v: &ParameterValue) -> &str {
    match v {
        ParameterValue::String(s) => s,
        _ => "",
    }
}

/// `v` as a value of `kind` (an integer taken for a double when lenient), or the rule.
fn typed(kind: ParamKind, v: &ParameterValue, typing: Typing) -> Result<ParameterValue, String> {
    match (kind, v, typing) {
        (ParamKind::Double, ParameterValue::Double(_), _)
        | (ParamKind::Integer, ParameterValue::Integer(_), _)
        | (ParamKind::String, ParameterValue::String(_), _)
        | (ParamKind::Bool, ParameterValue::Boolean(_), _) => Ok(v.clone()),
        (ParamKind::Double, ParameterValue::Integer(i), Typing::Lenient) => {
            Ok(ParameterValue::Double(*i as f64))
        }
        (ParamKind::Double, ..) => Err("must be a double (e.g. 1.0)".into()),
        (ParamKind::Integer, ..) => Err("must be an integer (e.g. 1)".into()),
        (ParamKind::String, ..) => Err("must be a string".into()),
        (ParamKind::Bool, ..) => Err("must be a bool (true or false)".into()),
    }
}

/// A range bound as the rules print it: `0`, `1`, `1e6`, `1e-9`.
fn bound(x: f64) -> String {
    let plain = format!("{x}");
    if plain.len() <= 6 {
        plain
    } else {
        format!("{x:e}")
    }
}

/// Whether a typed value lies within `range`, or the rule.
fn in_range(range: ParamRange, v: &ParameterValue) -> Result<(), String> {
    match (range, v) {
        (ParamRange::Float { from, to, .. }, ParameterValue::Double(x))
            if !(x.is_finite() && (from..=to).contains(x)) =>
        {
            Err(format!("must lie within {}..{}", bound(from), bound(to)))
        }
        (ParamRange::Integer { from, to, .. }, ParameterValue::Integer(i))
            if !(from..=to).contains(i) =>
        {
            Err(format!("must lie within {from}..{to}"))
        }
        _ => Ok(()),
    }
}

/// Set step and/or duration together, checking the run they make.
fn set_run_length(
    p: &mut NodeParams,
    step_s: Option<f64>,
    duration_s: Option<f64>,
) -> Result<(), String> {
    let o = RunOptions {
        integrator: p.engine.integrator,
        step_s: step_s.unwrap_or(p.engine.step_s),
        duration_s: duration_s.unwrap_or(p.engine.duration_s),
        ..RunOptions::default()
    };
    o.total_steps().map_err(|e| {
        let e = e.to_string();
        e.split_once(": ").map(|(_, r)| r.to_string()).unwrap_or(e)
    })?;
    p.engine.step_s = o.step_s;
    p.engine.duration_s = o.duration_s;
    Ok(())
}

fn frame_rule(s: &str) -> Result<String, String> {
    if s.is_empty() {
        return Err("a tf frame id must not be empty".into());
    }
    if s.starts_with('/') {
        return Err("a tf2 frame id must not start with '/' (tf2 rejects it)".into());
    }
    if s.chars().any(|c| c.is_whitespace() || c.is_control()) {
        return Err("a tf frame id must not contain whitespace".into());
    }
    Ok(s.to_string())
}

impl NodeParams {
    /// The declared parameters and their current values, as ROS parameter values.
    pub fn to_values(&self) -> Vec<(&'static str, ParameterValue)> {
        SPECS.iter().map(|s| (s.name, (s.get)(self))).collect()
    }

    /// Apply one value, checking its type, range and rules (and the rules that tie it to other
    /// parameters). On error `self` is unchanged.
    pub fn set(
        &mut self,
        name: &str,
        v: &ParameterValue,
        typing: Typing,
    ) -> Result<(), ParamError> {
        let Some(s) = spec(name) else {
            return Err(ParamError {
                name: name.to_string(),
                value: show(v),
                rule: format!(
                    "is not a parameter of this node (known: {})",
                    SPECS.iter().map(|s| s.name).collect::<Vec<_>>().join(", ")
                ),
            });
        };
        let t = typed(s.kind, v, typing).map_err(|r| perr(name, v, r))?;
        in_range(s.range, &t).map_err(|r| perr(name, v, r))?;
        let mut next = self.clone();
        (s.apply)(&mut next, &t).map_err(|r| perr(name, v, r))?;
        *self = next;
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
            if spec(name).is_none() {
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
                typed(ParamKind::String, v, Typing::Lenient).map_err(|r| perr(name, v, r))?;
                let s = frame_rule(string(v)).map_err(|r| perr(name, v, r))?;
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
    fn the_readme_table_is_the_parameter_table() {
        // The README's `### Parameters` table: name, type and default of every parameter, in
        // the table's order.
        let readme = include_str!("../../README.md");
        let section = readme
            .split("\n### Parameters")
            .nth(1)
            .expect("README has a Parameters section");
        let rows: Vec<Vec<&str>> = section
            .lines()
            .skip_while(|l| !l.starts_with('|'))
            .take_while(|l| l.starts_with('|'))
            .skip(2)
            .map(|l| l.trim_matches('|').split('|').map(str::trim).collect())
            .collect();
        let d = NodeParams::default();
        assert_eq!(rows.len(), SPECS.len(), "{rows:?}");
        for (row, s) in rows.iter().zip(&SPECS) {
            assert_eq!(row[0], format!("`{}`", s.name));
            assert_eq!(row[1], s.kind.name(), "{}", s.name);
            let default = row[2].trim_matches('`');
            let ok = match (s.get)(&d) {
                V::Double(x) => default.parse::<f64>() == Ok(x),
                V::Integer(i) => default.parse::<i64>() == Ok(i),
                V::Boolean(b) => default.parse::<bool>() == Ok(b),
                V::String(t) => default == t || (t.is_empty() && default == "\"\""),
                _ => false,
            };
            assert!(ok, "{}: README says {default}", s.name);
        }
    }

    #[test]
    fn types_ranges_and_values_round_trip() {
        // Every parameter takes its own current value back; beyond its range it is refused
        // with the range.
        let mut p = NodeParams::default();
        for s in &SPECS {
            let v = (s.get)(&p);
            p.set(s.name, &v, Typing::Strict).unwrap();
            let beyond = match s.range {
                ParamRange::Float { to, .. } => V::Double(to * 2.0 + 1.0),
                ParamRange::Integer { to, .. } => V::Integer(to + 1),
                ParamRange::None => continue,
            };
            let e = p.check(s.name, &beyond, Typing::Strict).unwrap_err();
            assert!(e.rule.starts_with("must lie within "), "{e}");
        }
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
