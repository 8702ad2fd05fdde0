//! ROS 2 parameter overrides as rcl keeps them: the params-file YAML of `rcl_yaml_param_parser`
//! (`--params-file FILE`) and `-p name:=value` rules, gathered in one ordered store
//! ([`ParamOverrides`], rcl's `rcl_params_t`) and resolved for one node the way rclcpp's
//! `parameter_map_from` does.
//!
//! The file format: `node_key: {ros__parameters: {...}}`. Keys above `ros__parameters` join with
//! `/` into the node name (a leading `/` is implied); `/**` matches any namespace depth and `/*`
//! one name. Under `ros__parameters`, nested mappings become dotted names (`a: {b: 1}` is `a.b`).
//!
//! Scalars are typed as rcl types them: quoted or `!!str` -> string; `true/false/yes/no/on/off`
//! (and `y/n`, capitalised forms) -> bool; an integer as C's `strtol(.., 0)` reads it (so `0x1f`
//! and `017` octal) -> integer; a float as `strtod` reads it, plus `.nan` and `.inf` -> double;
//! anything else -> string. A sequence must hold one type (`[1, 2.5]` is an error).

use ros2_client::ParameterValue;
use std::collections::BTreeMap;
use yaml_rust2::parser::{Event, MarkedEventReceiver, Parser, Tag};
use yaml_rust2::scanner::{Marker, TScalarStyle};

/// The wildcard node key every node matches.
pub const WILDCARD_ALL: &str = "/**";

/// A params file or `-p` value that could not be read. The message names the source (file path
/// or `-p` rule), the line, the key and the rule broken.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{source_name}{}: {message}", line.map(|l| format!(":{l}")).unwrap_or_default())]
pub struct ParamsError {
    /// The file path, or `-p <rule>`.
    pub source_name: String,
    /// 1-based line, where known.
    pub line: Option<usize>,
    pub message: String,
}

/// Parameter overrides in the order rcl gathers them: one entry per node key in order of first
/// appearance; a later value for the same node key and name replaces the earlier one in place.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ParamOverrides {
    nodes: Vec<(String, Vec<Override>)>,
}

/// One override: parameter name, value, and where it came from (`file:line`, `-p rule`).
type Override = (String, ParameterValue, String);

impl ParamOverrides {
    /// Set `name` for node key `node` (rcl's `rcl_yaml_param_parser` insertion rule).
    pub fn insert(&mut self, node: &str, name: &str, value: ParameterValue) {
        self.insert_from(node, name, value, "");
    }

    /// As [`ParamOverrides::insert`], remembering where the value came from (`file:line` or
    /// `-p rule`) for error messages.
    pub fn insert_from(&mut self, node: &str, name: &str, value: ParameterValue, source: &str) {
        let node = normalise_node_key(node);
        let idx = match self.nodes.iter().position(|(n, _)| *n == node) {
            Some(i) => i,
            None => {
                self.nodes.push((node, Vec::new()));
                self.nodes.len() - 1
            }
        };
        let params = &mut self.nodes[idx].1;
        match params.iter_mut().find(|(n, _, _)| n == name) {
            Some(slot) => {
                slot.1 = value;
                slot.2 = source.to_string();
            }
            None => params.push((name.to_string(), value, source.to_string())),
        }
    }

    /// Merge the overrides of one parsed source (a file, a `-p` rule) after those already held.
    pub fn extend(&mut self, other: ParamOverrides) {
        for (node, params) in other.nodes {
            for (name, value, source) in params {
                self.insert_from(&node, &name, value, &source);
            }
        }
    }

    /// Node keys in order.
    pub fn node_keys(&self) -> impl Iterator<Item = &str> {
        self.nodes.iter().map(|(n, _)| n.as_str())
    }

    /// Whether no override is held.
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// The values that apply to the node whose fully qualified name is `node_fqn`: every
    /// matching node key in order, later keys overriding earlier ones (rclcpp's
    /// `parameter_map_from`).
    pub fn for_node(&self, node_fqn: &str) -> BTreeMap<String, ParameterValue> {
        let mut out = BTreeMap::new();
        for (key, params) in &self.nodes {
            if node_key_matches(key, node_fqn) {
                for (name, value, _) in params {
                    out.insert(name.clone(), value.clone());
                }
            }
        }
        out
    }

    /// Where the value [`ParamOverrides::for_node`] gives for `name` came from (`file:line`
    /// or `-p rule`), if known.
    pub fn source_for(&self, node_fqn: &str, name: &str) -> Option<String> {
        let mut found = None;
        for (key, params) in &self.nodes {
            if node_key_matches(key, node_fqn) {
                if let Some((_, _, src)) = params.iter().find(|(n, _, _)| n == name) {
                    found = Some(src.clone());
                }
            }
        }
        found.filter(|s| !s.is_empty())
    }
}

fn normalise_node_key(node: &str) -> String {
    if node.starts_with('/') {
        node.to_string()
    } else {
        format!("/{node}")
    }
}

/// Whether a params-file node key (with `/**` and `/*` wildcards) matches a node's fully
/// qualified name. rclcpp turns `/**` into `(/\w+)*` and `/*` into `(/\w+)`.
pub fn node_key_matches(key: &str, node_fqn: &str) -> bool {
    let key = normalise_node_key(key);
    let pattern: Vec<&str> = key.split('/').skip(1).collect();
    let name: Vec<&str> = node_fqn
        .split('/')
        .skip(1)
        .filter(|s| !s.is_empty())
        .collect();
    fn go(p: &[&str], n: &[&str]) -> bool {
        match p.split_first() {
            None => n.is_empty(),
            Some((&"**", rest)) => (0..=n.len()).any(|k| go(rest, &n[k..])),
            Some((&"*", rest)) => !n.is_empty() && go(rest, &n[1..]),
            Some((tok, rest)) => n.first() == Some(tok) && go(rest, &n[1..]),
        }
    }
    go(&pattern, &name)
}

/// A YAML tree with the scalar styles and tags rcl's typing needs.
#[derive(Debug, Clone)]
enum Yaml {
    Map(Vec<(Scalar, Yaml)>, usize),
    Seq(Vec<Yaml>, usize),
    Scalar(Scalar),
}

#[derive(Debug, Clone)]
struct Scalar {
    text: String,
    style: TScalarStyle,
    tag: Option<Tag>,
    line: usize,
}

impl Yaml {
    fn line(&self) -> usize {
        match self {
            Yaml::Map(_, l) | Yaml::Seq(_, l) => *l,
            Yaml::Scalar(s) => s.line,
        }
    }
}

#[derive(Default)]
struct TreeBuilder {
    stack: Vec<Frame>,
    docs: Vec<Yaml>,
    error: Option<(usize, String)>,
}

enum Frame {
    Map(Vec<(Scalar, Yaml)>, Option<Scalar>, usize),
    Seq(Vec<Yaml>, usize),
}

impl TreeBuilder {
    fn push_value(&mut self, v: Yaml) {
        match self.stack.last_mut() {
            None => self.docs.push(v),
            Some(Frame::Seq(items, _)) => items.push(v),
            Some(Frame::Map(entries, key, _)) => match key.take() {
                None => match v {
                    Yaml::Scalar(s) => *key = Some(s),
                    other => {
                        self.error.get_or_insert((
                            other.line(),
                            "a mapping key must be a plain name, not a mapping or sequence".into(),
                        ));
                    }
                },
                Some(k) => entries.push((k, v)),
            },
        }
    }
}

impl MarkedEventReceiver for TreeBuilder {
    fn on_event(&mut self, ev: Event, mark: Marker) {
        let line = mark.line();
        match ev {
            Event::Scalar(text, style, _, tag) => self.push_value(Yaml::Scalar(Scalar {
                text,
                style,
                tag,
                line,
            })),
            Event::SequenceStart(..) => self.stack.push(Frame::Seq(Vec::new(), line)),
            Event::MappingStart(..) => self.stack.push(Frame::Map(Vec::new(), None, line)),
            Event::SequenceEnd => {
                if let Some(Frame::Seq(items, l)) = self.stack.pop() {
                    self.push_value(Yaml::Seq(items, l));
                }
            }
            Event::MappingEnd => {
                if let Some(Frame::Map(entries, _, l)) = self.stack.pop() {
                    self.push_value(Yaml::Map(entries, l));
                }
            }
            Event::Alias(_) => {
                self.error.get_or_insert((
                    line,
                    "YAML aliases (*name) are not supported in ROS params files".into(),
                ));
            }
            _ => {}
        }
    }
}

fn parse_tree(text: &str, source_name: &str) -> Result<Vec<Yaml>, ParamsError> {
    let mut builder = TreeBuilder::default();
    let mut parser = Parser::new_from_str(text);
    parser.load(&mut builder, true).map_err(|e| ParamsError {
        source_name: source_name.to_string(),
        line: Some(e.marker().line()),
        message: format!("not valid YAML: {}", e.info()),
    })?;
    if let Some((line, message)) = builder.error {
        return Err(ParamsError {
            source_name: source_name.to_string(),
            line: Some(line),
            message,
        });
    }
    Ok(builder.docs)
}

/// The kind of a typed scalar, for the one-type-per-sequence rule.
fn kind_name(v: &ParameterValue) -> &'static str {
    match v {
        ParameterValue::Boolean(_) => "bool",
        ParameterValue::Integer(_) => "integer",
        ParameterValue::Double(_) => "double",
        ParameterValue::String(_) => "string",
        _ => "array",
    }
}

const TRUE_WORDS: [&str; 11] = [
    "Y", "y", "yes", "Yes", "YES", "true", "True", "TRUE", "on", "On", "ON",
];
const FALSE_WORDS: [&str; 11] = [
    "N", "n", "no", "No", "NO", "false", "False", "FALSE", "off", "Off", "OFF",
];

/// C `strtol(s, &end, 0)` over the whole string: sign, then `0x` hex, `0` octal or decimal.
fn c_strtol_whole(s: &str) -> Option<i64> {
    let t = s.trim_start();
    let (neg, body) = match t.as_bytes().first() {
        Some(b'-') => (true, &t[1..]),
        Some(b'+') => (false, &t[1..]),
        _ => (false, t),
    };
    let (radix, digits) = if let Some(h) = body.strip_prefix("0x").or(body.strip_prefix("0X")) {
        (16, h)
    } else if body.len() > 1 && body.starts_with('0') {
        (8, &body[1..])
    } else {
        (10, body)
    };
    if digits.is_empty() || !digits.chars().all(|c| c.is_digit(radix)) {
        return None;
    }
    let magnitude = i128::from_str_radix(digits, radix).ok()?;
    let v = if neg { -magnitude } else { magnitude };
    i64::try_from(v).ok()
}

/// C `strtod` over the whole string (decimal forms, `inf`, `nan`), plus YAML's `.nan`/`.inf`.
fn c_strtod_whole(s: &str) -> Option<f64> {
    match s {
        ".nan" | ".NaN" | ".NAN" => return Some(f64::NAN),
        ".inf" | ".Inf" | ".INF" | "+.inf" | "+.Inf" | "+.INF" => return Some(f64::INFINITY),
        "-.inf" | "-.Inf" | "-.INF" => return Some(f64::NEG_INFINITY),
        _ => {}
    }
    let t = s.trim_start();
    if t.is_empty() {
        return None;
    }
    t.parse::<f64>().ok()
}

/// Type one scalar as rcl does.
fn typed_scalar(s: &Scalar) -> ParameterValue {
    let quoted = matches!(
        s.style,
        TScalarStyle::SingleQuoted | TScalarStyle::DoubleQuoted
    );
    let str_tag = s
        .tag
        .as_ref()
        .is_some_and(|t| t.suffix == "str" && (t.handle == "!!" || t.handle.contains("yaml.org")));
    if quoted || str_tag || matches!(s.style, TScalarStyle::Literal | TScalarStyle::Folded) {
        return ParameterValue::String(s.text.clone());
    }
    let v = s.text.as_str();
    if TRUE_WORDS.contains(&v) {
        return ParameterValue::Boolean(true);
    }
    if FALSE_WORDS.contains(&v) {
        return ParameterValue::Boolean(false);
    }
    if let Some(i) = c_strtol_whole(v) {
        return ParameterValue::Integer(i);
    }
    if let Some(d) = c_strtod_whole(v) {
        return ParameterValue::Double(d);
    }
    ParameterValue::String(v.to_string())
}

fn err(source_name: &str, line: usize, message: String) -> ParamsError {
    ParamsError {
        source_name: source_name.to_string(),
        line: Some(line),
        message,
    }
}

/// Type a parameter's YAML value: a scalar or a sequence of scalars of one type.
fn typed_value(v: &Yaml, name: &str, source_name: &str) -> Result<ParameterValue, ParamsError> {
    match v {
        Yaml::Scalar(s) => {
            if s.text.is_empty() && s.style == TScalarStyle::Plain && s.tag.is_none() {
                return Err(err(
                    source_name,
                    s.line,
                    format!("parameter '{name}' has no value (write a value, or quote '' for an empty string)"),
                ));
            }
            Ok(typed_scalar(s))
        }
        Yaml::Seq(items, line) => {
            let mut values = Vec::with_capacity(items.len());
            for item in items {
                match item {
                    Yaml::Scalar(s) => values.push(typed_scalar(s)),
                    other => {
                        return Err(err(
                            source_name,
                            other.line(),
                            format!("parameter '{name}': a sequence may hold only scalars"),
                        ))
                    }
                }
            }
            let Some(first) = values.first() else {
                return Err(err(
                    source_name,
                    *line,
                    format!("parameter '{name}': an empty sequence has no type; give at least one element"),
                ));
            };
            let kind = kind_name(first);
            if let Some(bad) = values.iter().find(|v| kind_name(v) != kind) {
                return Err(err(
                    source_name,
                    *line,
                    format!(
                        "parameter '{name}': a sequence must hold one type, but a {} follows a {kind} ({:?})",
                        kind_name(bad),
                        bad
                    ),
                ));
            }
            Ok(match first {
                ParameterValue::Boolean(_) => ParameterValue::BooleanArray(
                    values
                        .into_iter()
                        .map(|v| matches!(v, ParameterValue::Boolean(true)))
                        .collect(),
                ),
                ParameterValue::Integer(_) => ParameterValue::IntegerArray(
                    values
                        .into_iter()
                        .filter_map(|v| match v {
                            ParameterValue::Integer(i) => Some(i),
                            _ => None,
                        })
                        .collect(),
                ),
                ParameterValue::Double(_) => ParameterValue::DoubleArray(
                    values
                        .into_iter()
                        .filter_map(|v| match v {
                            ParameterValue::Double(d) => Some(d),
                            _ => None,
                        })
                        .collect(),
                ),
                _ => ParameterValue::StringArray(
                    values
                        .into_iter()
                        .filter_map(|v| match v {
                            ParameterValue::String(s) => Some(s),
                            _ => None,
                        })
                        .collect(),
                ),
            })
        }
        Yaml::Map(_, line) => Err(err(
            source_name,
            *line,
            format!("parameter '{name}': internal error, a mapping is not a value"),
        )),
    }
}

fn walk_params(
    map: &[(Scalar, Yaml)],
    prefix: &str,
    node: &str,
    source_name: &str,
    out: &mut ParamOverrides,
) -> Result<(), ParamsError> {
    for (key, value) in map {
        if key.text.is_empty() {
            return Err(err(source_name, key.line, "empty parameter name".into()));
        }
        let name = if prefix.is_empty() {
            key.text.clone()
        } else {
            format!("{prefix}.{}", key.text)
        };
        match value {
            Yaml::Map(entries, _) => walk_params(entries, &name, node, source_name, out)?,
            other => out.insert_from(
                node,
                &name,
                typed_value(other, &name, source_name)?,
                &format!("{source_name}:{}", key.line),
            ),
        }
    }
    Ok(())
}

fn walk_nodes(
    map: &[(Scalar, Yaml)],
    node: &str,
    source_name: &str,
    out: &mut ParamOverrides,
) -> Result<(), ParamsError> {
    for (key, value) in map {
        if key.text == "ros__parameters" {
            if node.is_empty() {
                return Err(err(
                    source_name,
                    key.line,
                    "'ros__parameters' needs a node name above it (e.g. '/**:' or 'nosecap:')"
                        .into(),
                ));
            }
            match value {
                Yaml::Map(entries, _) => walk_params(entries, "", node, source_name, out)?,
                other => {
                    return Err(err(
                        source_name,
                        other.line(),
                        format!("'ros__parameters' of node '{node}' must be a mapping of parameter names to values"),
                    ))
                }
            }
        } else {
            if key.text.is_empty() {
                return Err(err(source_name, key.line, "empty node name key".into()));
            }
            let joined = if node.is_empty() {
                key.text.clone()
            } else {
                format!("{}/{}", node, key.text.trim_start_matches('/'))
            };
            match value {
                Yaml::Map(entries, _) => walk_nodes(entries, &joined, source_name, out)?,
                other => {
                    return Err(err(
                        source_name,
                        other.line(),
                        format!(
                            "key '{joined}' must hold a mapping: the ROS params format is \
                             'node_name: {{ros__parameters: {{name: value}}}}'"
                        ),
                    ))
                }
            }
        }
    }
    Ok(())
}

/// Parse the text of a ROS 2 params file; `source_name` (its path) is used in errors.
pub fn parse_params_text(text: &str, source_name: &str) -> Result<ParamOverrides, ParamsError> {
    let docs = parse_tree(text, source_name)?;
    let mut out = ParamOverrides::default();
    for doc in &docs {
        match doc {
            Yaml::Map(entries, _) => walk_nodes(entries, "", source_name, &mut out)?,
            Yaml::Scalar(s) if s.text.is_empty() => {}
            other => {
                return Err(err(
                    source_name,
                    other.line(),
                    "the top level of a params file must be a mapping of node names".into(),
                ))
            }
        }
    }
    Ok(out)
}

/// Read and parse a params file.
pub fn load_params_file(path: &str) -> Result<ParamOverrides, ParamsError> {
    let text = std::fs::read_to_string(path).map_err(|e| ParamsError {
        source_name: path.to_string(),
        line: None,
        message: format!("cannot read params file: {e}"),
    })?;
    parse_params_text(&text, path)
}

/// Parse the value of a `-p name:=value` rule (a YAML scalar or flow sequence).
pub fn parse_param_value(
    value: &str,
    name: &str,
    rule: &str,
) -> Result<ParameterValue, ParamsError> {
    let source_name = format!("-p {rule}");
    let docs = parse_tree(value, &source_name)?;
    match docs.as_slice() {
        [] => Err(ParamsError {
            source_name,
            line: None,
            message: format!("parameter '{name}' has no value"),
        }),
        [doc @ (Yaml::Scalar(_) | Yaml::Seq(..))] => typed_value(doc, name, &source_name),
        _ => Err(ParamsError {
            source_name,
            line: None,
            message: format!(
                "parameter '{name}': the value must be a YAML scalar or a [flow, sequence], not a mapping"
            ),
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ParameterValue as V;

    fn parse(text: &str) -> ParamOverrides {
        parse_params_text(text, "test.yaml").unwrap()
    }

    #[test]
    fn scalars_are_typed_as_rcl_types_them() {
        let o = parse(
            r#"
/**:
  ros__parameters:
    b1: true
    b2: "Yes"
    b3: off
    b4: Y
    i1: 42
    i2: -0x1f
    i3: 017
    d1: 2.5
    d2: 1e3
    d3: .nan
    d4: -.inf
    s1: hello
    s2: "42"
    s3: !!str 2.5
    s4: '1e3'
    big: 99999999999999999999
"#,
        );
        let m = o.for_node("/nosecap");
        assert_eq!(m["b1"], V::Boolean(true));
        assert_eq!(m["b2"], V::String("Yes".into()));
        assert_eq!(m["b3"], V::Boolean(false));
        assert_eq!(m["b4"], V::Boolean(true));
        assert_eq!(m["i1"], V::Integer(42));
        assert_eq!(m["i2"], V::Integer(-31));
        assert_eq!(m["i3"], V::Integer(15));
        assert_eq!(m["d1"], V::Double(2.5));
        assert_eq!(m["d2"], V::Double(1000.0));
        assert!(matches!(m["d3"], V::Double(d) if d.is_nan()));
        assert_eq!(m["d4"], V::Double(f64::NEG_INFINITY));
        assert_eq!(m["s1"], V::String("hello".into()));
        assert_eq!(m["s2"], V::String("42".into()));
        assert_eq!(m["s3"], V::String("2.5".into()));
        assert_eq!(m["s4"], V::String("1e3".into()));
        assert_eq!(m["big"], V::Double(1e20));
    }

    #[test]
    fn nested_dicts_become_dotted_names_and_node_keys_join() {
        let o = parse(
            r#"
ns:
  nosecap:
    ros__parameters:
      a:
        b:
          c: 1
      x: [1, 2, 3]
      y: [true, false]
      z: [a, "b"]
      w: [0.5, 1.5]
"#,
        );
        assert_eq!(o.node_keys().collect::<Vec<_>>(), ["/ns/nosecap"]);
        let m = o.for_node("/ns/nosecap");
        assert_eq!(m["a.b.c"], V::Integer(1));
        assert_eq!(m["x"], V::IntegerArray(vec![1, 2, 3]));
        assert_eq!(m["y"], V::BooleanArray(vec![true, false]));
        assert_eq!(m["z"], V::StringArray(vec!["a".into(), "b".into()]));
        assert_eq!(m["w"], V::DoubleArray(vec![0.5, 1.5]));
        assert!(o.for_node("/nosecap").is_empty());
    }

    #[test]
    fn launch_ros_temporary_file_form_is_read() {
        // launch_ros writes each parameter dict under one key '/ns/name'.
        let o = parse("/sim/cap:\n  ros__parameters:\n    time_scale: 0.0\n");
        assert_eq!(o.for_node("/sim/cap")["time_scale"], V::Double(0.0));
        assert!(o.for_node("/cap").is_empty());
    }

    #[test]
    fn wildcards_match_as_rclcpp() {
        assert!(node_key_matches("/**", "/nosecap"));
        assert!(node_key_matches("/**", "/a/b/nosecap"));
        assert!(node_key_matches("/*", "/nosecap"));
        assert!(!node_key_matches("/*", "/a/nosecap"));
        assert!(node_key_matches("/**/nosecap", "/nosecap"));
        assert!(node_key_matches("/**/nosecap", "/a/b/nosecap"));
        assert!(!node_key_matches("/**/nosecap", "/a/b/other"));
        assert!(node_key_matches("/a/*", "/a/nosecap"));
        assert!(node_key_matches("nosecap", "/nosecap"));
        assert!(!node_key_matches("/nosecap", "/ns/nosecap"));
    }

    #[test]
    fn later_values_override_earlier_and_key_order_decides() {
        let mut o = parse("/**:\n  ros__parameters:\n    a: 1\n    b: 1\n");
        o.extend(parse("/nosecap:\n  ros__parameters:\n    a: 2\n"));
        o.extend(parse("/**:\n  ros__parameters:\n    b: 3\n"));
        let m = o.for_node("/nosecap");
        // '/**' came first, so '/nosecap' overrides it; the later '/**' value of b replaced
        // the earlier one in place.
        assert_eq!(m["a"], V::Integer(2));
        assert_eq!(m["b"], V::Integer(3));
    }

    #[test]
    fn errors_name_file_line_and_rule() {
        let e =
            parse_params_text("/**:\n  ros__parameters:\n    x: [1, 2.5]\n", "p.yaml").unwrap_err();
        assert_eq!(e.line, Some(3));
        assert!(e.to_string().starts_with("p.yaml:3:"), "{e}");
        assert!(e.to_string().contains("one type"), "{e}");

        let e = parse_params_text("ros__parameters:\n  a: 1\n", "p.yaml").unwrap_err();
        assert!(e.to_string().contains("needs a node name"), "{e}");

        let e = parse_params_text("/**:\n  ros__parameters: 5\n", "p.yaml").unwrap_err();
        assert!(e.to_string().contains("must be a mapping"), "{e}");

        let e = parse_params_text("/**:\n  ros__parameters:\n    a:\n", "p.yaml").unwrap_err();
        assert!(e.to_string().contains("'a' has no value"), "{e}");

        let e = parse_params_text("/**: [1, 2]\n", "p.yaml").unwrap_err();
        assert!(e.to_string().contains("must hold a mapping"), "{e}");

        let e = parse_params_text("/**:\n  ros__parameters:\n    a: [1\n", "p.yaml").unwrap_err();
        assert!(e.to_string().contains("not valid YAML"), "{e}");

        let e = load_params_file("/nonexistent/params.yaml").unwrap_err();
        assert!(
            e.to_string()
                .contains("/nonexistent/params.yaml: cannot read"),
            "{e}"
        );
    }

    #[test]
    fn command_line_values_are_yaml_scalars() {
        assert_eq!(parse_param_value("0", "t", "t:=0").unwrap(), V::Integer(0));
        assert_eq!(
            parse_param_value("0.5", "t", "t:=0.5").unwrap(),
            V::Double(0.5)
        );
        assert_eq!(
            parse_param_value("true", "t", "t:=true").unwrap(),
            V::Boolean(true)
        );
        assert_eq!(
            parse_param_value("'true'", "t", "t:='true'").unwrap(),
            V::String("true".into())
        );
        assert_eq!(
            parse_param_value("[1, 2]", "t", "t:=[1, 2]").unwrap(),
            V::IntegerArray(vec![1, 2])
        );
        assert_eq!(
            parse_param_value("booster", "f", "f:=booster").unwrap(),
            V::String("booster".into())
        );
        let e = parse_param_value("{a: 1}", "t", "t:={a: 1}").unwrap_err();
        assert!(e.to_string().starts_with("-p t:={a: 1}"), "{e}");
    }

    proptest::proptest! {
        /// Any text is either read or refused with an error naming the source: never a panic.
        #[test]
        fn arbitrary_text_never_panics(text in "\\PC{0,200}") {
            if let Err(e) = parse_params_text(&text, "fuzz.yaml") {
                proptest::prop_assert!(e.to_string().starts_with("fuzz.yaml"));
            }
        }

        /// Text shaped like a params file, with arbitrary keys and scalars.
        #[test]
        fn params_shaped_text_never_panics(
            node in "[/*a-z_]{0,8}",
            key in "[a-z_.]{0,8}",
            value in "[ -~]{0,16}",
        ) {
            let text = format!("{node}:\n  ros__parameters:\n    {key}: {value}\n");
            let _ = parse_params_text(&text, "fuzz.yaml");
            let _ = parse_param_value(&value, "p", "p:=v");
        }
    }
}
