//! The grammar of ROS 2 message definitions (`.msg` text, the rosidl_adapter rules): one
//! definition parsed into a [`MsgDef`], and the rules of package, type, field and constant
//! names. The set of definitions that refer to one another is [`super::registry`].

use super::DynamicError;

/// A primitive (non-string) field type of the `.msg` language.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Primitive {
    Bool,
    /// `byte`: an octet (IDL `octet`).
    Byte,
    /// `char`: an unsigned 8-bit integer (IDL `uint8`).
    Char,
    Int8,
    UInt8,
    Int16,
    UInt16,
    Int32,
    UInt32,
    Int64,
    UInt64,
    Float32,
    Float64,
}

impl Primitive {
    /// The `.msg` spelling.
    pub fn msg_name(self) -> &'static str {
        match self {
            Primitive::Bool => "bool",
            Primitive::Byte => "byte",
            Primitive::Char => "char",
            Primitive::Int8 => "int8",
            Primitive::UInt8 => "uint8",
            Primitive::Int16 => "int16",
            Primitive::UInt16 => "uint16",
            Primitive::Int32 => "int32",
            Primitive::UInt32 => "uint32",
            Primitive::Int64 => "int64",
            Primitive::UInt64 => "uint64",
            Primitive::Float32 => "float32",
            Primitive::Float64 => "float64",
        }
    }

    fn from_msg_name(s: &str) -> Option<Self> {
        Some(match s {
            "bool" => Primitive::Bool,
            "byte" => Primitive::Byte,
            "char" => Primitive::Char,
            "int8" => Primitive::Int8,
            "uint8" => Primitive::UInt8,
            "int16" => Primitive::Int16,
            "uint16" => Primitive::UInt16,
            "int32" => Primitive::Int32,
            "uint32" => Primitive::UInt32,
            "int64" => Primitive::Int64,
            "uint64" => Primitive::UInt64,
            "float32" => Primitive::Float32,
            "float64" => Primitive::Float64,
            _ => return None,
        })
    }

    /// Size on the wire, bytes (also its CDR alignment).
    pub fn size(self) -> usize {
        match self {
            Primitive::Bool
            | Primitive::Byte
            | Primitive::Char
            | Primitive::Int8
            | Primitive::UInt8 => 1,
            Primitive::Int16 | Primitive::UInt16 => 2,
            Primitive::Int32 | Primitive::UInt32 | Primitive::Float32 => 4,
            Primitive::Int64 | Primitive::UInt64 | Primitive::Float64 => 8,
        }
    }
}

/// The element type of a field.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub enum BaseType {
    Primitive(Primitive),
    /// `string` or `string<=N` (`bound` = N).
    String {
        bound: Option<u64>,
    },
    /// `wstring` or `wstring<=N`.
    WString {
        bound: Option<u64>,
    },
    /// Another message, by its full name `pkg/msg/Type`.
    Nested {
        name: String,
        /// The name as rosbag2 records the dependency: as written when it has a package,
        /// else `<package of the referring message>/<Type>`.
        written: String,
    },
}

/// Whether and how a field is an array.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ArrayKind {
    Single,
    /// `T[N]`: exactly N elements, no length on the wire.
    Fixed(u64),
    /// `T[<=N]`: at most N elements, length-prefixed.
    Bounded(u64),
    /// `T[]`: length-prefixed.
    Unbounded,
}

/// A field's full type.
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct FieldType {
    pub base: BaseType,
    pub array: ArrayKind,
}

/// One field of a message.
#[derive(Debug, Clone, PartialEq)]
pub struct Field {
    pub name: String,
    pub ty: FieldType,
    /// The default value as written, if any (excluded from the type hash, as rosidl does).
    pub default: Option<String>,
}

/// One constant of a message (`TYPE NAME=VALUE`).
#[derive(Debug, Clone, PartialEq)]
pub struct Constant {
    pub name: String,
    pub ty: BaseType,
    pub value: String,
}

/// A parsed message definition.
#[derive(Debug, Clone, PartialEq)]
pub struct MsgDef {
    /// Full name, `pkg/msg/Type`.
    pub name: String,
    pub fields: Vec<Field>,
    pub constants: Vec<Constant>,
    /// The definition text it was parsed from, unchanged.
    pub text: String,
}

impl MsgDef {
    /// The package name.
    pub fn package(&self) -> &str {
        self.name.split('/').next().unwrap_or("")
    }

    /// The dependencies as rosbag2 names them (sorted, each once).
    pub fn written_dependencies(&self) -> std::collections::BTreeSet<String> {
        self.fields
            .iter()
            .filter_map(|f| match &f.ty.base {
                BaseType::Nested { written, .. } => Some(written.clone()),
                _ => None,
            })
            .collect()
    }
}

/// A full name `pkg/msg/Type` from `pkg/Type` or `pkg/msg/Type`.
pub fn normalize_type_name(name: &str) -> Result<String, DynamicError> {
    let parts: Vec<&str> = name.trim().split('/').collect();
    let (pkg, ty) = match parts.as_slice() {
        [pkg, ty] => (*pkg, *ty),
        [pkg, "msg", ty] => (*pkg, *ty),
        [_, kind @ ("srv" | "action"), _] => {
            return Err(DynamicError::Parse {
                type_name: name.to_string(),
                line: 0,
                message: format!("a {kind} type is not a message type (`pkg/msg/Type`)"),
            })
        }
        _ => {
            return Err(DynamicError::Parse {
                type_name: name.to_string(),
                line: 0,
                message: "a message type name must be `pkg/Type` or `pkg/msg/Type`".into(),
            })
        }
    };
    if !is_valid_package_name(pkg) || !is_valid_type_name(ty) {
        return Err(DynamicError::Parse {
            type_name: name.to_string(),
            line: 0,
            message: "a message type name must be `pkg/Type` or `pkg/msg/Type` with a lower-case \
                      package and a CamelCase type"
                .into(),
        });
    }
    Ok(format!("{pkg}/msg/{ty}"))
}

fn is_valid_package_name(s: &str) -> bool {
    let mut chars = s.chars();
    matches!(chars.next(), Some(c) if c.is_ascii_lowercase())
        && chars.all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_')
}

/// rosidl_adapter's message-name rule: `[A-Z][A-Za-z0-9]*`.
fn is_valid_type_name(s: &str) -> bool {
    let mut chars = s.chars();
    matches!(chars.next(), Some(c) if c.is_ascii_uppercase())
        && chars.all(|c| c.is_ascii_alphanumeric())
}

/// rosidl_adapter's field-name rule: `[a-z][a-z0-9_]*`, no `__`, no trailing `_`.
fn is_valid_field_name(s: &str) -> bool {
    is_valid_package_name(s) && !s.contains("__") && !s.ends_with('_')
}

/// rosidl_adapter's constant-name rule: `[A-Z]([A-Z0-9_]?[A-Z0-9]+)*`.
fn is_valid_constant_name(s: &str) -> bool {
    let b = s.as_bytes();
    if b.is_empty() || !b[0].is_ascii_uppercase() || s.ends_with('_') || s.contains("__") {
        return false;
    }
    b.iter()
        .all(|c| c.is_ascii_uppercase() || c.is_ascii_digit() || *c == b'_')
}

fn parse_bound(s: &str) -> Option<u64> {
    s.trim().parse::<u64>().ok().filter(|n| *n > 0)
}

/// Parse one `.msg` definition. `full_name` is `pkg/msg/Type` (or `pkg/Type`); bare nested type
/// names resolve to that package.
pub fn parse_msg(full_name: &str, text: &str) -> Result<MsgDef, DynamicError> {
    let name = normalize_type_name(full_name)?;
    let package = name.split('/').next().unwrap_or("").to_string();
    let mut def = MsgDef {
        name: name.clone(),
        fields: Vec::new(),
        constants: Vec::new(),
        text: text.to_string(),
    };
    for (i, raw) in text.lines().enumerate() {
        let line_no = i + 1;
        let err = |message: String| DynamicError::Parse {
            type_name: name.clone(),
            line: line_no,
            message,
        };
        let line = raw.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        if line == "---" {
            return Err(err(
                "`---` separates a service's request and response: a service definition is not \
                 a message definition"
                    .into(),
            ));
        }
        let (ty_str, rest) = match line.find(char::is_whitespace) {
            Some(i) => (&line[..i], line[i..].trim_start()),
            None => return Err(err(format!("`{line}` has a type but no name"))),
        };
        // The name runs to whitespace, `=` or `#`.
        let name_end = rest
            .find(|c: char| c.is_whitespace() || c == '=' || c == '#')
            .unwrap_or(rest.len());
        let field_name = &rest[..name_end];
        let after = rest[name_end..].trim_start();
        if let Some(value) = after.strip_prefix('=') {
            // A constant: the value runs to the end of the line (a comment ends non-string values).
            let ty = parse_type(ty_str, &package).map_err(err)?;
            if ty.array != ArrayKind::Single || matches!(ty.base, BaseType::Nested { .. }) {
                return Err(err(format!(
                    "constant `{field_name}` must have a primitive or string type, not `{ty_str}`"
                )));
            }
            if !is_valid_constant_name(field_name) {
                return Err(err(format!(
                    "constant name `{field_name}` must be upper case (A-Z, 0-9, single _)"
                )));
            }
            let value = if matches!(ty.base, BaseType::String { .. } | BaseType::WString { .. }) {
                value.trim().to_string()
            } else {
                strip_comment(value).trim().to_string()
            };
            if value.is_empty() {
                return Err(err(format!("constant `{field_name}` has no value")));
            }
            def.constants.push(Constant {
                name: field_name.to_string(),
                ty: ty.base,
                value,
            });
        } else {
            let ty = parse_type(ty_str, &package).map_err(err)?;
            if !is_valid_field_name(field_name) {
                return Err(err(format!(
                    "field name `{field_name}` must be lower case (a-z, 0-9, _; no `__`, no trailing `_`)"
                )));
            }
            if def.fields.iter().any(|f| f.name == field_name) {
                return Err(err(format!("field `{field_name}` is defined twice")));
            }
            let default =
                if matches!(ty.base, BaseType::String { .. } | BaseType::WString { .. }) {
                    after
                } else {
                    strip_comment(after)
                }
                .trim();
            let default = if default.is_empty() || default.starts_with('#') {
                None
            } else {
                Some(default.to_string())
            };
            if default.is_some() && matches!(ty.base, BaseType::Nested { .. }) {
                return Err(err(format!(
                    "field `{field_name}` of a message type cannot have a default value"
                )));
            }
            def.fields.push(Field {
                name: field_name.to_string(),
                ty,
                default,
            });
        }
    }
    Ok(def)
}

fn strip_comment(s: &str) -> &str {
    match s.find('#') {
        Some(i) => &s[..i],
        None => s,
    }
}

fn parse_type(s: &str, package: &str) -> Result<FieldType, String> {
    let (base_str, array) = match s.strip_suffix(']') {
        Some(head) => {
            let open = head
                .rfind('[')
                .ok_or_else(|| format!("type `{s}` has `]` without `[`"))?;
            let inner = &head[open + 1..];
            let array = if inner.is_empty() {
                ArrayKind::Unbounded
            } else if let Some(n) = inner.strip_prefix("<=") {
                ArrayKind::Bounded(
                    parse_bound(n).ok_or_else(|| format!("bad array bound in `{s}`"))?,
                )
            } else {
                ArrayKind::Fixed(
                    parse_bound(inner).ok_or_else(|| format!("bad array size in `{s}`"))?,
                )
            };
            (&head[..open], array)
        }
        None => (s, ArrayKind::Single),
    };
    let base = if let Some(p) = Primitive::from_msg_name(base_str) {
        BaseType::Primitive(p)
    } else if base_str == "string" {
        BaseType::String { bound: None }
    } else if base_str == "wstring" {
        BaseType::WString { bound: None }
    } else if let Some(n) = base_str.strip_prefix("string<=") {
        BaseType::String {
            bound: Some(parse_bound(n).ok_or_else(|| format!("bad string bound in `{s}`"))?),
        }
    } else if let Some(n) = base_str.strip_prefix("wstring<=") {
        BaseType::WString {
            bound: Some(parse_bound(n).ok_or_else(|| format!("bad string bound in `{s}`"))?),
        }
    } else {
        let written = if base_str.contains('/') {
            base_str.to_string()
        } else {
            format!("{package}/{base_str}")
        };
        let name = normalize_type_name(&written)
            .map_err(|_| format!("unknown type `{base_str}` (not a primitive, not `pkg/Type`)"))?;
        BaseType::Nested { name, written }
    };
    Ok(FieldType { base, array })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_fields_constants_defaults_and_arrays() {
        let text = "# comment\nuint8 A=1 # c\nstring S=\"x # y\"\nint32[3] fixed [1, 2, 3]\n\
                    string<=5[<=2] names\nPoint p\nfloat64 x 0.5 # d\ngeometry_msgs/msg/Vector3[] v\n";
        let d = parse_msg("pkg/msg/T", text).unwrap();
        assert_eq!(d.constants.len(), 2);
        assert_eq!(d.constants[0].value, "1");
        assert_eq!(d.constants[1].value, "\"x # y\"");
        assert_eq!(d.fields.len(), 5);
        assert_eq!(d.fields[0].ty.array, ArrayKind::Fixed(3));
        assert_eq!(d.fields[0].default.as_deref(), Some("[1, 2, 3]"));
        assert_eq!(
            d.fields[1].ty,
            FieldType {
                base: BaseType::String { bound: Some(5) },
                array: ArrayKind::Bounded(2)
            }
        );
        assert_eq!(
            d.fields[2].ty.base,
            BaseType::Nested {
                name: "pkg/msg/Point".into(),
                written: "pkg/Point".into()
            }
        );
        assert_eq!(d.fields[3].default.as_deref(), Some("0.5"));
        assert_eq!(
            d.fields[4].ty.base,
            BaseType::Nested {
                name: "geometry_msgs/msg/Vector3".into(),
                written: "geometry_msgs/msg/Vector3".into()
            }
        );
    }

    #[test]
    fn bad_definitions_name_the_line_and_rule() {
        let e = parse_msg("pkg/T", "float64 x\nfloat65 y\n")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("pkg/msg/T") && e.contains("line 2") && e.contains("float65"),
            "{e}"
        );
        let e = parse_msg("pkg/T", "float64 BadName\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("lower case"), "{e}");
        let e = parse_msg("pkg/T", "float64 x\nfloat64 x\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("twice"), "{e}");
        let e = parse_msg("pkg/T", "int32[0] x\n").unwrap_err().to_string();
        assert!(e.contains("array size"), "{e}");
        assert!(parse_msg("Bad/T", "int32 x\n").is_err());
    }
}
