//! The ROS 2 command line as rcl reads it (`rcl/src/rcl/arguments.c`): ROS arguments run from
//! `--ros-args` to a bare `--` or the end of the line; there may be several such blocks (launch_ros
//! appends a trailing bare `--ros-args`). Inside a block:
//!
//! - `-r/--remap [node:]from:=to` (`__node:=`/`__name:=`, `__ns:=/absolute`, topic rules),
//! - `-p/--param [node:]name:=VALUE` (VALUE a YAML scalar or flow sequence),
//! - `--params-file FILE`,
//! - `--log-level [logger:=]LEVEL`, `--log-file-name NAME`,
//! - `-e/--enclave PATH`,
//! - `--enable-`/`--disable-` `stdout-logs`, `rosout-logs`, `external-lib-logs`.
//!
//! Anything else inside a block is an error naming it (rclcpp's `UnknownROSArgsError`).
//! Arguments outside the blocks are returned untouched for the program.

use super::log::Severity;
use super::names::validate_topic_name;
pub use super::names::{RemapKind, RemapRule};
use super::params_file::{load_params_file, parse_param_value, ParamOverrides, ParamsError};

/// Everything the ROS arguments said.
#[derive(Debug, Clone, PartialEq)]
pub struct RosArgs {
    /// Remap rules in command-line order (the first matching rule wins).
    pub remaps: Vec<RemapRule>,
    /// Parameter overrides from `--params-file` and `-p`, in command-line order.
    pub params: ParamOverrides,
    /// The params files named, in order.
    pub params_files: Vec<String>,
    /// `--log-level LEVEL`: the default level.
    pub log_level: Option<Severity>,
    /// `--log-level logger:=LEVEL` rules.
    pub logger_levels: Vec<(String, Severity)>,
    pub log_file_name: Option<String>,
    pub enclave: Option<String>,
    pub stdout_logs: bool,
    pub rosout_logs: bool,
    pub external_lib_logs: bool,
}

impl Default for RosArgs {
    fn default() -> Self {
        Self {
            remaps: Vec::new(),
            params: ParamOverrides::default(),
            params_files: Vec::new(),
            log_level: None,
            logger_levels: Vec::new(),
            log_file_name: None,
            enclave: None,
            stdout_logs: true,
            rosout_logs: true,
            external_lib_logs: true,
        }
    }
}

impl RosArgs {
    /// The level for `logger` (a rule naming it exactly, else the default level).
    pub fn level_for(&self, logger: &str) -> Option<Severity> {
        self.logger_levels
            .iter()
            .rev()
            .find(|(name, _)| name == logger)
            .map(|(_, l)| *l)
            .or(self.log_level)
    }
}

/// The command line split into ROS arguments and the program's own.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ParsedArgs {
    pub ros: RosArgs,
    /// Arguments outside `--ros-args` blocks, in order.
    pub user: Vec<String>,
}

/// A command line rcl would refuse.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ArgsError {
    #[error("unknown ROS argument(s) {}: a --ros-args block accepts -r/--remap, -p/--param, \
             --params-file, --log-level, --log-file-name, -e/--enclave and \
             --enable-/--disable- stdout-logs, rosout-logs, external-lib-logs (end the block with --)",
            .0.iter().map(|a| format!("'{a}'")).collect::<Vec<_>>().join(", "))]
    Unknown(Vec<String>),
    #[error("ROS argument {flag} needs a value after it ({what})")]
    MissingValue { flag: String, what: &'static str },
    #[error("bad remap rule '{rule}': {reason}")]
    BadRemap { rule: String, reason: String },
    #[error("bad parameter rule '{rule}': {reason}")]
    BadParam { rule: String, reason: String },
    #[error("bad log level '{value}': {reason}")]
    BadLogLevel { value: String, reason: String },
    #[error("{0}")]
    Params(#[from] ParamsError),
}

fn valid_token(s: &str) -> bool {
    !s.is_empty() && s.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
}

/// Parse one remap rule (`[node:]from:=to`).
pub fn parse_remap_rule(rule: &str) -> Result<RemapRule, ArgsError> {
    let bad = |reason: &str| ArgsError::BadRemap {
        rule: rule.to_string(),
        reason: reason.to_string(),
    };
    let Some((lhs, to)) = rule.split_once(":=") else {
        return Err(bad(
            "a rule is 'from:=to' (with an optional 'node:' prefix)",
        ));
    };
    let (node, from) = match lhs.split_once(':') {
        Some((node, from)) => {
            if !valid_token(node) {
                return Err(bad(
                    "the node-name prefix must be a plain name (letters, digits, '_')",
                ));
            }
            (Some(node.to_string()), from)
        }
        None => (None, lhs),
    };
    if from.is_empty() || to.is_empty() {
        return Err(bad("both sides of ':=' must be non-empty"));
    }
    let kind = match from {
        "__node" | "__name" => {
            if !valid_token(to) {
                return Err(bad(
                    "a node name may hold only letters, digits and '_' and must not be empty",
                ));
            }
            if to.starts_with(|c: char| c.is_ascii_digit()) {
                return Err(bad("a node name must not start with a digit"));
            }
            RemapKind::NodeName(to.to_string())
        }
        "__ns" => {
            if !to.starts_with('/') {
                return Err(bad("a namespace must be absolute (start with '/')"));
            }
            if to != "/" {
                validate_topic_name(to).map_err(|e| bad(&e))?;
                if to.contains(['~', '{']) {
                    return Err(bad("a namespace must not use '~' or substitutions"));
                }
            }
            RemapKind::Namespace(to.to_string())
        }
        _ if from.starts_with("__") => {
            return Err(bad(
                "unknown special name (only __node, __name and __ns can be remapped)",
            ))
        }
        _ => {
            validate_topic_name(from).map_err(|e| bad(&format!("match side: {e}")))?;
            validate_topic_name(to).map_err(|e| bad(&format!("replacement side: {e}")))?;
            RemapKind::Topic {
                from: from.to_string(),
                to: to.to_string(),
            }
        }
    };
    Ok(RemapRule { node, kind })
}

/// Parse one parameter rule (`[node:]name:=value`) into overrides.
pub fn parse_param_rule(rule: &str) -> Result<ParamOverrides, ArgsError> {
    let bad = |reason: String| ArgsError::BadParam {
        rule: rule.to_string(),
        reason,
    };
    let Some((lhs, value)) = rule.split_once(":=") else {
        return Err(bad(
            "a rule is 'name:=value' (with an optional 'node:' prefix)".into(),
        ));
    };
    let (node, name) = match lhs.split_once(':') {
        Some((node, name)) => {
            let node_ok = !node.is_empty()
                && node
                    .chars()
                    .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '/' || c == '*');
            if !node_ok {
                return Err(bad(format!("'{node}' is not a node name")));
            }
            (node.to_string(), name)
        }
        None => ("/**".to_string(), lhs),
    };
    if name.is_empty()
        || !name
            .split('.')
            .all(|t| !t.is_empty() && t.chars().all(|c| c.is_ascii_alphanumeric() || c == '_'))
    {
        return Err(bad(format!(
            "'{name}' is not a parameter name (tokens of letters, digits and '_' joined by '.')"
        )));
    }
    if value.is_empty() {
        return Err(bad(
            "the value is empty (quote '' for an empty string)".into()
        ));
    }
    let value = parse_param_value(value, name, rule)?;
    let mut out = ParamOverrides::default();
    out.insert_from(&node, name, value, &format!("-p {rule}"));
    Ok(out)
}

fn parse_log_level(value: &str) -> Result<(Option<String>, Severity), ArgsError> {
    let (logger, level) = match value.split_once(":=") {
        Some((logger, level)) => {
            if logger.is_empty() {
                return Err(ArgsError::BadLogLevel {
                    value: value.into(),
                    reason: "the logger name before ':=' is empty".into(),
                });
            }
            (Some(logger.to_string()), level)
        }
        None => (None, value),
    };
    let severity = level
        .parse::<Severity>()
        .map_err(|reason| ArgsError::BadLogLevel {
            value: value.into(),
            reason,
        })?;
    Ok((logger, severity))
}

/// Split `args` (without the program name) into ROS arguments and the program's own, reading
/// params files as rcl does (at parse time, in order).
pub fn parse(args: &[String]) -> Result<ParsedArgs, ArgsError> {
    let mut out = ParsedArgs::default();
    let mut unknown = Vec::new();
    let mut in_block = false;
    let mut i = 0;
    let value_of = |i: usize, flag: &str, what: &'static str| -> Result<String, ArgsError> {
        args.get(i + 1).cloned().ok_or(ArgsError::MissingValue {
            flag: flag.to_string(),
            what,
        })
    };
    while i < args.len() {
        let a = args[i].as_str();
        if a == "--ros-args" {
            in_block = true;
            i += 1;
            continue;
        }
        if !in_block {
            out.user.push(a.to_string());
            i += 1;
            continue;
        }
        let ros = &mut out.ros;
        match a {
            "--" => in_block = false,
            "-r" | "--remap" => {
                let rule = value_of(i, a, "a remap rule from:=to")?;
                ros.remaps.push(parse_remap_rule(&rule)?);
                i += 1;
            }
            "-p" | "--param" => {
                let rule = value_of(i, a, "a parameter rule name:=value")?;
                ros.params.extend(parse_param_rule(&rule)?);
                i += 1;
            }
            "--params-file" => {
                let path = value_of(i, a, "the path of a params YAML file")?;
                ros.params.extend(load_params_file(&path)?);
                ros.params_files.push(path);
                i += 1;
            }
            "--log-level" => {
                let v = value_of(i, a, "a level, or logger:=level")?;
                match parse_log_level(&v)? {
                    (None, level) => ros.log_level = Some(level),
                    (Some(logger), level) => ros.logger_levels.push((logger, level)),
                }
                i += 1;
            }
            "--log-file-name" => {
                ros.log_file_name = Some(value_of(i, a, "a log file name")?);
                i += 1;
            }
            "-e" | "--enclave" => {
                ros.enclave = Some(value_of(i, a, "an enclave path")?);
                i += 1;
            }
            "--enable-stdout-logs" => ros.stdout_logs = true,
            "--disable-stdout-logs" => ros.stdout_logs = false,
            "--enable-rosout-logs" => ros.rosout_logs = true,
            "--disable-rosout-logs" => ros.rosout_logs = false,
            "--enable-external-lib-logs" => ros.external_lib_logs = true,
            "--disable-external-lib-logs" => ros.external_lib_logs = false,
            other => unknown.push(other.to_string()),
        }
        i += 1;
    }
    if !unknown.is_empty() {
        return Err(ArgsError::Unknown(unknown));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use ros2_client::ParameterValue as V;
    use std::io::Write;

    fn argv(s: &str) -> Vec<String> {
        s.split_whitespace().map(str::to_string).collect()
    }

    #[test]
    fn blocks_trailing_ros_args_and_user_args() {
        let p = parse(&argv(
            "--verbose --ros-args -r __node:=cap -- extra --ros-args -r __ns:=/sim --ros-args",
        ))
        .unwrap();
        assert_eq!(p.user, ["--verbose", "extra"]);
        assert_eq!(
            p.ros.remaps,
            vec![
                RemapRule {
                    node: None,
                    kind: RemapKind::NodeName("cap".into())
                },
                RemapRule {
                    node: None,
                    kind: RemapKind::Namespace("/sim".into())
                },
            ]
        );
        // A bare trailing --ros-args (as launch_ros appends) is fine.
        assert_eq!(parse(&argv("--ros-args")).unwrap(), ParsedArgs::default());
    }

    #[test]
    fn remap_rules() {
        let r = parse_remap_rule("nosecap:cap_pose:=/pose").unwrap();
        assert_eq!(r.node.as_deref(), Some("nosecap"));
        assert_eq!(
            r.kind,
            RemapKind::Topic {
                from: "cap_pose".into(),
                to: "/pose".into()
            }
        );
        assert_eq!(
            parse_remap_rule("__name:=n2").unwrap().kind,
            RemapKind::NodeName("n2".into())
        );
        assert_eq!(
            parse_remap_rule("__ns:=/").unwrap().kind,
            RemapKind::Namespace("/".into())
        );
        for (bad, why) in [
            ("cap_pose", "from:=to"),
            (":=x", "non-empty"),
            ("a:=", "non-empty"),
            ("__ns:=sim", "absolute"),
            ("__node:=a/b", "letters"),
            ("__node:=1a", "digit"),
            ("__foo:=x", "special"),
            ("a-b:=c", "match side"),
            ("a:=b//c", "replacement side"),
            ("n-1:a:=b", "node-name prefix"),
        ] {
            let e = parse_remap_rule(bad).unwrap_err().to_string();
            assert!(e.contains(why) && e.contains(bad), "{bad}: {e}");
        }
    }

    #[test]
    fn param_rules_and_files_in_order() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("p.yaml");
        let mut f = std::fs::File::create(&path).unwrap();
        writeln!(
            f,
            "/**:\n  ros__parameters:\n    time_scale: 2.0\n    frame_id: base"
        )
        .unwrap();
        let path = path.to_str().unwrap().to_string();
        let args = vec![
            "--ros-args".to_string(),
            "-p".into(),
            "time_scale:=1.0".into(),
            "--params-file".into(),
            path.clone(),
            "--param".into(),
            "frame_id:=booster2".into(),
            "-p".into(),
            "other:x:=5".into(),
        ];
        let p = parse(&args).unwrap();
        assert_eq!(p.ros.params_files, [path]);
        let m = p.ros.params.for_node("/nosecap");
        assert_eq!(m["time_scale"], V::Double(2.0));
        assert_eq!(m["frame_id"], V::String("booster2".into()));
        assert!(!m.contains_key("x"));
        assert_eq!(p.ros.params.for_node("/other")["x"], V::Integer(5));

        for (bad, why) in [
            ("time_scale", "name:=value"),
            ("a..b:=1", "not a parameter name"),
            ("a:=", "empty"),
            ("-x:y:=1", "not a node name"),
        ] {
            let e = parse_param_rule(bad).unwrap_err().to_string();
            assert!(e.contains(why) && e.contains(bad), "{bad}: {e}");
        }
        let e = parse(&argv("--ros-args --params-file /no/such.yaml")).unwrap_err();
        assert!(e.to_string().contains("/no/such.yaml"), "{e}");
    }

    #[test]
    fn log_levels_enclave_and_switches() {
        let p = parse(&argv(
            "--ros-args --log-level debug --log-level nosecap:=WARN -e /enc \
             --disable-stdout-logs --disable-rosout-logs --disable-external-lib-logs \
             --enable-stdout-logs --log-file-name f",
        ))
        .unwrap();
        assert_eq!(p.ros.log_level, Some(Severity::Debug));
        assert_eq!(p.ros.level_for("nosecap"), Some(Severity::Warn));
        assert_eq!(p.ros.level_for("other"), Some(Severity::Debug));
        assert_eq!(p.ros.enclave.as_deref(), Some("/enc"));
        assert!(p.ros.stdout_logs && !p.ros.rosout_logs && !p.ros.external_lib_logs);
        assert_eq!(p.ros.log_file_name.as_deref(), Some("f"));
        let e = parse(&argv("--ros-args --log-level loud")).unwrap_err();
        assert!(e.to_string().contains("'loud'"), "{e}");
    }

    #[test]
    fn unknown_and_missing_values_are_errors_naming_the_flag() {
        let e = parse(&argv("--ros-args --foo -r a:=b bar")).unwrap_err();
        assert_eq!(e, ArgsError::Unknown(vec!["--foo".into(), "bar".into()]));
        assert!(e.to_string().contains("'--foo', 'bar'"), "{e}");
        for flag in [
            "-r",
            "--remap",
            "-p",
            "--param",
            "--params-file",
            "--log-level",
            "-e",
        ] {
            let e = parse(&argv(&format!("--ros-args {flag}"))).unwrap_err();
            assert!(
                matches!(&e, ArgsError::MissingValue { flag: f, .. } if f == flag),
                "{flag}: {e}"
            );
        }
        // After '--' the block is over: '--foo' belongs to the program.
        assert_eq!(parse(&argv("--ros-args -- --foo")).unwrap().user, ["--foo"]);
    }

    proptest::proptest! {
        /// Any command line is parsed or refused with an error: never a panic.
        #[test]
        fn arbitrary_command_lines_never_panic(
            argv in proptest::collection::vec(
                proptest::prop_oneof![
                    proptest::strategy::Just("--ros-args".to_string()),
                    proptest::strategy::Just("-r".to_string()),
                    proptest::strategy::Just("-p".to_string()),
                    proptest::strategy::Just("--log-level".to_string()),
                    proptest::strategy::Just("--".to_string()),
                    "[a-z_:=/~{}*.0-9-]{0,12}",
                ],
                0..8,
            )
        ) {
            let _ = parse(&argv);
        }
    }
}
