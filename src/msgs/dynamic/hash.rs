//! RIHS01 type hashes (REP-2011/REP-2016), computed as `rosidl_generator_type_description` does:
//! the SHA-256 of a JSON form of the type description (the type and every type it refers to,
//! sorted by name; constants and default values excluded), serialised like Python's
//! `json.dumps(..., separators=(', ', ': '), sort_keys=False, ensure_ascii=True)`.

use super::parse::{ArrayKind, BaseType, FieldType, MsgDef, Primitive};
use super::registry::TypeSet;
use super::DynamicError;
use sha2::{Digest, Sha256};
use std::collections::BTreeSet;
use std::fmt::Write as _;

/// The field rosidl adds to a message that has none.
pub const EMPTY_MESSAGE_FIELD: &str = "structure_needs_at_least_one_member";

/// `type_description_interfaces/msg/FieldType` id of an element type.
fn element_type_id(base: &BaseType) -> u8 {
    match base {
        BaseType::Nested { .. } => 1,
        BaseType::Primitive(p) => match p {
            Primitive::Int8 => 2,
            // `char` is `uint8` in the IDL rosidl generates from a .msg.
            Primitive::UInt8 | Primitive::Char => 3,
            Primitive::Int16 => 4,
            Primitive::UInt16 => 5,
            Primitive::Int32 => 6,
            Primitive::UInt32 => 7,
            Primitive::Int64 => 8,
            Primitive::UInt64 => 9,
            Primitive::Float32 => 10,
            Primitive::Float64 => 11,
            Primitive::Bool => 15,
            Primitive::Byte => 16,
        },
        BaseType::String { bound: None } => 17,
        BaseType::WString { bound: None } => 18,
        BaseType::String { bound: Some(_) } => 21,
        BaseType::WString { bound: Some(_) } => 22,
    }
}

/// The FieldType id, capacity and string capacity of a field type.
pub fn field_type_id(ty: &FieldType) -> (u8, u64, u64) {
    let id = element_type_id(&ty.base);
    let (offset, capacity) = match ty.array {
        ArrayKind::Single => (0, 0),
        ArrayKind::Fixed(n) => (48, n),
        ArrayKind::Bounded(n) => (96, n),
        ArrayKind::Unbounded => (144, 0),
    };
    let string_capacity = match ty.base {
        BaseType::String { bound: Some(n) } | BaseType::WString { bound: Some(n) } => n,
        _ => 0,
    };
    (id + offset, capacity, string_capacity)
}

fn json_str(out: &mut String, s: &str) {
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            '\n' => out.push_str("\\n"),
            '\r' => out.push_str("\\r"),
            '\t' => out.push_str("\\t"),
            c if (c as u32) < 0x20 || (c as u32) > 0x7e => {
                let mut buf = [0u16; 2];
                for unit in c.encode_utf16(&mut buf) {
                    let _ = write!(out, "\\u{unit:04x}");
                }
            }
            c => out.push(c),
        }
    }
    out.push('"');
}

fn individual_json(out: &mut String, def: &MsgDef, set: &TypeSet) -> Result<(), DynamicError> {
    out.push_str("{\"type_name\": ");
    json_str(out, &def.name);
    out.push_str(", \"fields\": [");
    if def.fields.is_empty() {
        // rosidl gives an empty structure one uint8 member.
        let _ = write!(
            out,
            "{{\"name\": \"{EMPTY_MESSAGE_FIELD}\", \"type\": {{\"type_id\": 3, \"capacity\": 0, \
             \"string_capacity\": 0, \"nested_type_name\": \"\"}}}}"
        );
    }
    for (i, f) in def.fields.iter().enumerate() {
        if i > 0 {
            out.push_str(", ");
        }
        let (id, capacity, string_capacity) = field_type_id(&f.ty);
        let nested = match &f.ty.base {
            BaseType::Nested { name, .. } => set.resolve(&def.name, name)?.name.as_str(),
            _ => "",
        };
        out.push_str("{\"name\": ");
        json_str(out, &f.name);
        let _ = write!(
            out,
            ", \"type\": {{\"type_id\": {id}, \"capacity\": {capacity}, \"string_capacity\": \
             {string_capacity}, \"nested_type_name\": "
        );
        json_str(out, nested);
        out.push_str("}}");
    }
    out.push_str("]}");
    Ok(())
}

/// Every type `name` refers to, directly or not (full names, sorted).
pub fn referenced_types(set: &TypeSet, name: &str) -> Result<BTreeSet<String>, DynamicError> {
    let root = set.get(name).ok_or_else(|| DynamicError::Missing {
        type_name: name.to_string(),
        missing: name.to_string(),
    })?;
    let mut seen = BTreeSet::new();
    let mut queue = vec![root];
    while let Some(def) = queue.pop() {
        for f in &def.fields {
            if let BaseType::Nested { name: nested, .. } = &f.ty.base {
                let dep = set.resolve(&def.name, nested)?;
                if seen.insert(dep.name.clone()) {
                    queue.push(dep);
                }
            }
        }
    }
    Ok(seen)
}

/// The hashed JSON text of the type description of `name` (without default values).
pub fn type_description_json(set: &TypeSet, name: &str) -> Result<String, DynamicError> {
    let root = set.get(name).ok_or_else(|| DynamicError::Missing {
        type_name: name.to_string(),
        missing: name.to_string(),
    })?;
    let mut out = String::with_capacity(1024);
    out.push_str("{\"type_description\": ");
    individual_json(&mut out, root, set)?;
    out.push_str(", \"referenced_type_descriptions\": [");
    for (i, dep) in referenced_types(set, &root.name)?.iter().enumerate() {
        if i > 0 {
            out.push_str(", ");
        }
        let def = set.get(dep).ok_or_else(|| DynamicError::Missing {
            type_name: root.name.clone(),
            missing: dep.clone(),
        })?;
        individual_json(&mut out, def, set)?;
    }
    out.push_str("]}");
    Ok(out)
}

/// The RIHS01 hash of `name`: `RIHS01_` + 64 lower-case hex digits.
pub fn rihs01(set: &TypeSet, name: &str) -> Result<String, DynamicError> {
    let json = type_description_json(set, name)?;
    let digest = Sha256::digest(json.as_bytes());
    Ok(format!("RIHS01_{}", crate::msgs::hex(&digest)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn type_ids_follow_field_type_msg() {
        use super::super::parse::parse_msg;
        let d = parse_msg(
            "p/T",
            "float64 a\nstring<=4 b\nint8[3] c\nuint16[<=2] d\nbyte[] e\nchar f\nwstring g\nT2[] h\n",
        )
        .unwrap();
        let ids: Vec<_> = d.fields.iter().map(|f| field_type_id(&f.ty)).collect();
        assert_eq!(
            ids,
            vec![
                (11, 0, 0),
                (21, 0, 4),
                (50, 3, 0),
                (101, 2, 0),
                (160, 0, 0),
                (3, 0, 0),
                (18, 0, 0),
                (145, 0, 0)
            ]
        );
    }

    #[test]
    fn json_matches_python_json_dumps_layout() {
        let mut set = TypeSet::new();
        set.add_msg("builtin_interfaces/msg/Time", "int32 sec\nuint32 nanosec\n")
            .unwrap();
        let json = type_description_json(&set, "builtin_interfaces/msg/Time").unwrap();
        assert_eq!(
            json,
            "{\"type_description\": {\"type_name\": \"builtin_interfaces/msg/Time\", \"fields\": \
             [{\"name\": \"sec\", \"type\": {\"type_id\": 6, \"capacity\": 0, \"string_capacity\": \
             0, \"nested_type_name\": \"\"}}, {\"name\": \"nanosec\", \"type\": {\"type_id\": 7, \
             \"capacity\": 0, \"string_capacity\": 0, \"nested_type_name\": \"\"}}]}, \
             \"referenced_type_descriptions\": []}"
        );
    }
}
