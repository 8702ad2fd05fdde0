//! Decoding CDR by a parsed definition into a generic [`Value`], and printing it as YAML the way
//! `ros2 topic echo` does (PyYAML block style, Python float spelling, `---` between messages is
//! the caller's).

use super::parse::{ArrayKind, BaseType, FieldType, Primitive};
use super::registry::TypeSet;
use super::DynamicError;
use std::fmt::Write as _;

/// A decoded value.
#[derive(Debug, Clone, PartialEq)]
pub enum Value {
    Bool(bool),
    /// Any signed integer field.
    Int(i64),
    /// Any unsigned integer field (`byte`, `char` too).
    UInt(u64),
    Float32(f32),
    Float64(f64),
    String(String),
    /// An array or sequence.
    Array(Vec<Value>),
    /// A message: its fields in definition order.
    Struct(Vec<(String, Value)>),
}

impl Value {
    /// The field `name` of a struct.
    pub fn field(&self, name: &str) -> Option<&Value> {
        match self {
            Value::Struct(fields) => fields.iter().find(|(n, _)| n == name).map(|(_, v)| v),
            _ => None,
        }
    }

    /// The value as f64 when it is a number.
    pub fn as_f64(&self) -> Option<f64> {
        match *self {
            Value::Int(v) => Some(v as f64),
            Value::UInt(v) => Some(v as f64),
            Value::Float32(v) => Some(f64::from(v)),
            Value::Float64(v) => Some(v),
            _ => None,
        }
    }

    /// A JSON rendering (NaN and infinities become strings, as JSON has no such numbers).
    pub fn to_json(&self) -> serde_json::Value {
        use serde_json::Value as J;
        let float = |v: f64| {
            serde_json::Number::from_f64(v)
                .map(J::Number)
                .unwrap_or_else(|| J::String(python_float(v)))
        };
        match self {
            Value::Bool(b) => J::Bool(*b),
            Value::Int(v) => J::from(*v),
            Value::UInt(v) => J::from(*v),
            Value::Float32(v) => float(f64::from(*v)),
            Value::Float64(v) => float(*v),
            Value::String(s) => J::String(s.clone()),
            Value::Array(items) => J::Array(items.iter().map(Value::to_json).collect()),
            Value::Struct(fields) => J::Object(
                fields
                    .iter()
                    .map(|(k, v)| (k.clone(), v.to_json()))
                    .collect(),
            ),
        }
    }
}

/// Most nesting levels followed while decoding (guards against recursive definitions).
const MAX_DEPTH: usize = 64;

struct Reader<'a> {
    data: &'a [u8],
    pos: usize,
    little: bool,
}

impl<'a> Reader<'a> {
    fn align(&mut self, n: usize, field: &str) -> Result<(), DynamicError> {
        let pad = (n - self.pos % n) % n;
        self.take(pad, field).map(|_| ())
    }

    fn take(&mut self, n: usize, field: &str) -> Result<&'a [u8], DynamicError> {
        if self.data.len() - self.pos < n {
            return Err(DynamicError::Eof {
                field: field.to_string(),
                offset: self.pos + 4,
                needed: n - (self.data.len() - self.pos),
            });
        }
        let s = &self.data[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }

    fn bytes<const N: usize>(&mut self, field: &str) -> Result<[u8; N], DynamicError> {
        self.align(N, field)?;
        let mut a = [0u8; N];
        a.copy_from_slice(self.take(N, field)?);
        if !self.little {
            a.reverse();
        }
        Ok(a)
    }

    fn u32(&mut self, field: &str) -> Result<u32, DynamicError> {
        Ok(u32::from_le_bytes(self.bytes::<4>(field)?))
    }

    fn remaining(&self) -> usize {
        self.data.len() - self.pos
    }

    fn primitive(&mut self, p: Primitive, field: &str) -> Result<Value, DynamicError> {
        Ok(match p {
            Primitive::Bool => match self.take(1, field)?[0] {
                0 => Value::Bool(false),
                1 => Value::Bool(true),
                b => {
                    return Err(DynamicError::Invalid {
                        field: field.to_string(),
                        offset: self.pos + 3,
                        what: format!("a bool must be 0 or 1, found {b}"),
                    })
                }
            },
            Primitive::Byte | Primitive::Char | Primitive::UInt8 => {
                Value::UInt(u64::from(self.take(1, field)?[0]))
            }
            Primitive::Int8 => Value::Int(i64::from(self.take(1, field)?[0] as i8)),
            Primitive::Int16 => Value::Int(i64::from(i16::from_le_bytes(self.bytes(field)?))),
            Primitive::UInt16 => Value::UInt(u64::from(u16::from_le_bytes(self.bytes(field)?))),
            Primitive::Int32 => Value::Int(i64::from(i32::from_le_bytes(self.bytes(field)?))),
            Primitive::UInt32 => Value::UInt(u64::from(u32::from_le_bytes(self.bytes(field)?))),
            Primitive::Int64 => Value::Int(i64::from_le_bytes(self.bytes(field)?)),
            Primitive::UInt64 => Value::UInt(u64::from_le_bytes(self.bytes(field)?)),
            Primitive::Float32 => Value::Float32(f32::from_le_bytes(self.bytes(field)?)),
            Primitive::Float64 => Value::Float64(f64::from_le_bytes(self.bytes(field)?)),
        })
    }

    fn string(&mut self, field: &str) -> Result<Value, DynamicError> {
        let len = self.u32(field)? as usize;
        let raw = self.take(len, field)?;
        // The length counts the terminating NUL; tolerate a writer that leaves it out.
        let text = raw.strip_suffix(&[0]).unwrap_or(raw);
        Ok(Value::String(String::from_utf8_lossy(text).into_owned()))
    }
}

/// Decode one message of type `name` from CDR bytes that start with the 4-byte encapsulation
/// header. Never panics on malformed input; trailing padding is allowed.
pub fn decode_value(set: &TypeSet, name: &str, bytes: &[u8]) -> Result<Value, DynamicError> {
    decode_value_counted(set, name, bytes).map(|(v, _)| v)
}

/// Like [`decode_value`], also returning how many payload bytes (after the header) were used.
pub fn decode_value_counted(
    set: &TypeSet,
    name: &str,
    bytes: &[u8],
) -> Result<(Value, usize), DynamicError> {
    let little = super::super::encapsulation(bytes).map_err(DynamicError::Cdr)?;
    let mut r = Reader {
        data: &bytes[4..],
        pos: 0,
        little,
    };
    let def = set.get(name).ok_or_else(|| DynamicError::Missing {
        type_name: name.to_string(),
        missing: name.to_string(),
    })?;
    let v = decode_struct(set, &def.name, &mut r, "", 0)?;
    Ok((v, r.pos))
}

fn path(prefix: &str, name: &str) -> String {
    if prefix.is_empty() {
        name.to_string()
    } else {
        format!("{prefix}.{name}")
    }
}

fn decode_struct(
    set: &TypeSet,
    name: &str,
    r: &mut Reader<'_>,
    prefix: &str,
    depth: usize,
) -> Result<Value, DynamicError> {
    if depth > MAX_DEPTH {
        return Err(DynamicError::Invalid {
            field: prefix.to_string(),
            offset: r.pos + 4,
            what: format!("nesting deeper than {MAX_DEPTH} levels (recursive definition?)"),
        });
    }
    let def = set.get(name).ok_or_else(|| DynamicError::Missing {
        type_name: prefix.to_string(),
        missing: name.to_string(),
    })?;
    if def.fields.is_empty() {
        // rosidl's placeholder member of an empty message.
        let p = path(prefix, super::hash::EMPTY_MESSAGE_FIELD);
        r.take(1, &p)?;
        return Ok(Value::Struct(Vec::new()));
    }
    let mut out = Vec::with_capacity(def.fields.len());
    for f in &def.fields {
        let p = path(prefix, &f.name);
        let v = decode_field(set, &def.name, &f.ty, r, &p, depth)?;
        out.push((f.name.clone(), v));
    }
    Ok(Value::Struct(out))
}

/// Smallest wire size of one element: a bound on how many elements the remaining bytes hold.
fn min_element_size(base: &BaseType) -> usize {
    match base {
        BaseType::Primitive(p) => p.size(),
        BaseType::String { .. } | BaseType::WString { .. } => 4,
        BaseType::Nested { .. } => 1,
    }
}

fn decode_field(
    set: &TypeSet,
    owner: &str,
    ty: &FieldType,
    r: &mut Reader<'_>,
    field: &str,
    depth: usize,
) -> Result<Value, DynamicError> {
    let count = match ty.array {
        ArrayKind::Single => return decode_element(set, owner, &ty.base, r, field, depth),
        ArrayKind::Fixed(n) => n as usize,
        ArrayKind::Bounded(_) | ArrayKind::Unbounded => {
            let n = r.u32(field)? as usize;
            if let ArrayKind::Bounded(max) = ty.array {
                if n as u64 > max {
                    return Err(DynamicError::Invalid {
                        field: field.to_string(),
                        offset: r.pos,
                        what: format!("sequence of {n} elements exceeds its bound {max}"),
                    });
                }
            }
            n
        }
    };
    if count.saturating_mul(min_element_size(&ty.base)) > r.remaining() {
        return Err(DynamicError::Eof {
            field: field.to_string(),
            offset: r.pos + 4,
            needed: count.saturating_mul(min_element_size(&ty.base)) - r.remaining(),
        });
    }
    let mut items = Vec::with_capacity(count);
    for i in 0..count {
        let p = format!("{field}[{i}]");
        items.push(decode_element(set, owner, &ty.base, r, &p, depth)?);
    }
    Ok(Value::Array(items))
}

fn decode_element(
    set: &TypeSet,
    owner: &str,
    base: &BaseType,
    r: &mut Reader<'_>,
    field: &str,
    depth: usize,
) -> Result<Value, DynamicError> {
    match base {
        BaseType::Primitive(p) => r.primitive(*p, field),
        BaseType::String { .. } => r.string(field),
        BaseType::WString { .. } => Err(DynamicError::Invalid {
            field: field.to_string(),
            offset: r.pos + 4,
            what: "wstring fields are not supported".into(),
        }),
        BaseType::Nested { name, .. } => {
            let def = set.resolve(owner, name)?;
            decode_struct(set, &def.name, r, field, depth + 1)
        }
    }
}

/// A float spelled as Python's `repr` then PyYAML spell it (`1.0`, `0.1`, `1.0e-05`, `.nan`).
pub fn python_float(v: f64) -> String {
    if v.is_nan() {
        return ".nan".into();
    }
    if v.is_infinite() {
        return if v > 0.0 {
            ".inf".into()
        } else {
            "-.inf".into()
        };
    }
    if v == 0.0 {
        return if v.is_sign_negative() {
            "-0.0".into()
        } else {
            "0.0".into()
        };
    }
    // Shortest round-trip digits and exponent, e.g. "1.2345e-7".
    let e = format!("{v:e}");
    let (mantissa, exp) = e.split_once('e').unwrap_or((&e, "0"));
    let exp: i32 = exp.parse().unwrap_or(0);
    let negative = mantissa.starts_with('-');
    let digits: String = mantissa.chars().filter(|c| c.is_ascii_digit()).collect();
    let sign = if negative { "-" } else { "" };
    if (-4..16).contains(&exp) {
        // Positional, as Python's repr for 1e-4 <= |v| < 1e16.
        let point = exp + 1; // digits before the decimal point
        let s = if point <= 0 {
            format!("0.{}{}", "0".repeat((-point) as usize), digits)
        } else if point as usize >= digits.len() {
            format!("{}{}.0", digits, "0".repeat(point as usize - digits.len()))
        } else {
            format!(
                "{}.{}",
                &digits[..point as usize],
                &digits[point as usize..]
            )
        };
        format!("{sign}{s}")
    } else {
        // Python: d[.ddd]e+XX; PyYAML adds ".0" when there is no point.
        let m = if digits.len() > 1 {
            format!("{}.{}", &digits[..1], &digits[1..])
        } else {
            format!("{digits}.0")
        };
        let es = if exp < 0 { '-' } else { '+' };
        format!("{sign}{m}e{es}{:02}", exp.abs())
    }
}

/// A float32 as Python prints the double it becomes (`rclpy` stores float32 fields as doubles).
fn python_float32(v: f32) -> String {
    python_float(f64::from(v))
}

/// Quote a string as PyYAML's `yaml.dump` would for a scalar (plain when unambiguous, else
/// single-quoted).
fn yaml_string(s: &str) -> String {
    if s.chars().any(|c| c.is_control()) {
        // Double-quoted with escapes, as PyYAML does for line breaks and control characters
        // (a JSON string is a valid YAML double-quoted scalar).
        return serde_json::to_string(s).unwrap_or_else(|_| "''".into());
    }
    let needs_quotes = s.is_empty()
        || s != s.trim()
        || s.contains(": ")
        || s.contains(" #")
        || s.ends_with(':')
        || s.contains('\n')
        || s.starts_with(|c: char| "-?:,[]{}#&*!|>'\"%@`".contains(c))
        || s.chars().any(|c| c.is_control())
        || matches!(
            s.to_ascii_lowercase().as_str(),
            "true" | "false" | "yes" | "no" | "on" | "off" | "null" | "~" | "y" | "n"
        )
        || s.parse::<f64>().is_ok()
        || s.starts_with('.') && s[1..].parse::<f64>().is_ok();
    if needs_quotes {
        format!("'{}'", s.replace('\'', "''"))
    } else {
        s.to_string()
    }
}

fn scalar(v: &Value) -> Option<String> {
    Some(match v {
        Value::Bool(b) => if *b { "true" } else { "false" }.to_string(),
        Value::Int(i) => i.to_string(),
        Value::UInt(u) => u.to_string(),
        Value::Float32(f) => python_float32(*f),
        Value::Float64(f) => python_float(*f),
        Value::String(s) => yaml_string(s),
        Value::Array(a) if a.is_empty() => "[]".to_string(),
        Value::Struct(f) if f.is_empty() => "{}".to_string(),
        _ => return None,
    })
}

fn write_yaml(out: &mut String, v: &Value, indent: usize) {
    let pad = " ".repeat(indent);
    match v {
        Value::Struct(fields) => {
            for (name, value) in fields {
                match scalar(value) {
                    Some(s) => {
                        let _ = writeln!(out, "{pad}{name}: {s}");
                    }
                    None => {
                        let _ = writeln!(out, "{pad}{name}:");
                        // PyYAML does not indent a sequence under its mapping key.
                        let child = if matches!(value, Value::Array(_)) {
                            indent
                        } else {
                            indent + 2
                        };
                        write_yaml(out, value, child);
                    }
                }
            }
        }
        Value::Array(items) => {
            for item in items {
                match scalar(item) {
                    Some(s) => {
                        let _ = writeln!(out, "{pad}- {s}");
                    }
                    None => {
                        // First line after "- ", the rest indented by two.
                        let mut inner = String::new();
                        write_yaml(&mut inner, item, indent + 2);
                        let body = inner.trim_start_matches(' ');
                        let _ = write!(out, "{pad}- {body}");
                    }
                }
            }
        }
        other => {
            if let Some(s) = scalar(other) {
                let _ = writeln!(out, "{pad}{s}");
            }
        }
    }
}

/// The message as `ros2 topic echo` prints it (without the `---` line that follows each).
pub fn to_yaml(v: &Value) -> String {
    let mut out = String::new();
    write_yaml(&mut out, v, 0);
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn floats_are_spelled_as_python_and_pyyaml_do() {
        let cases = [
            (1.0, "1.0"),
            (0.1, "0.1"),
            (-2.5, "-2.5"),
            (1e-5, "1.0e-05"),
            (1.5e-7, "1.5e-07"),
            (0.0001, "0.0001"),
            (123456789.0, "123456789.0"),
            (1e16, "1.0e+16"),
            (1.2345678901234567e20, "1.2345678901234567e+20"),
            (0.00390625, "0.00390625"),
            (f64::NAN, ".nan"),
            (f64::NEG_INFINITY, "-.inf"),
            (-0.0, "-0.0"),
        ];
        for (v, s) in cases {
            assert_eq!(python_float(v), s, "{v}");
        }
        assert_eq!(python_float32(0.1), "0.10000000149011612");
    }

    #[test]
    fn yaml_strings_read_back_unchanged() {
        for s in [
            "",
            "booster",
            "true",
            "No",
            "null",
            "~",
            "1.5",
            "-3",
            ".inf",
            "a: b",
            "#x",
            "x #y",
            "it's",
            " lead",
            "trail ",
            "- item",
            "[a]",
            "{b}",
            "a\tb",
            "line\nbreak",
            "*ref",
            "&anchor",
            "!tag",
            "%",
            "@",
            "`",
            "e\u{301}",
            "0x1F",
            "1e3",
            "key:",
        ] {
            let v = Value::Struct(vec![("s".into(), Value::String(s.into()))]);
            let yaml = to_yaml(&v);
            let back: std::collections::BTreeMap<String, String> =
                serde_yaml_ng::from_str(&yaml).unwrap_or_else(|e| panic!("{s:?}: {e}: {yaml}"));
            assert_eq!(back["s"], s, "{yaml}");
        }
    }

    #[test]
    fn yaml_layout_matches_ros2_topic_echo() {
        let v = Value::Struct(vec![
            (
                "header".into(),
                Value::Struct(vec![
                    (
                        "stamp".into(),
                        Value::Struct(vec![
                            ("sec".into(), Value::Int(1)),
                            ("nanosec".into(), Value::UInt(5)),
                        ]),
                    ),
                    ("frame_id".into(), Value::String(String::new())),
                ]),
            ),
            (
                "points".into(),
                Value::Array(vec![Value::Struct(vec![
                    ("x".into(), Value::Float64(1.0)),
                    ("y".into(), Value::Float64(2.0)),
                ])]),
            ),
            (
                "data".into(),
                Value::Array(vec![Value::UInt(1), Value::UInt(2)]),
            ),
            ("empty".into(), Value::Array(vec![])),
            ("text".into(), Value::String("booster".into())),
        ]);
        assert_eq!(
            to_yaml(&v),
            "header:\n  stamp:\n    sec: 1\n    nanosec: 5\n  frame_id: ''\npoints:\n- x: 1.0\n  \
             y: 2.0\ndata:\n- 1\n- 2\nempty: []\ntext: booster\n"
        );
    }
}
