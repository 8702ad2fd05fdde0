//! A YAML emitter that lays out a document the way yaml-cpp's emitter does (block style, two
//! spaces, sequences indented under their key, `~` for null, no final newline), so that
//! `metadata.yaml`, the MCAP `serialized_metadata` and the channel `offered_qos_profiles` read
//! byte for byte like the ones rosbag2 writes. Reading YAML goes through `serde_yaml_ng`.

/// A YAML node.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum Yaml {
    Null,
    Bool(bool),
    /// An integer, written as is.
    Int(i128),
    Str(String),
    Map(Vec<(String, Yaml)>),
    Seq(Vec<Yaml>),
}

impl Yaml {
    pub fn str(s: impl Into<String>) -> Self {
        Yaml::Str(s.into())
    }

    pub fn int(v: i128) -> Self {
        Yaml::Int(v)
    }

    pub fn map(entries: Vec<(&str, Yaml)>) -> Self {
        Yaml::Map(
            entries
                .into_iter()
                .map(|(k, v)| (k.to_string(), v))
                .collect(),
        )
    }

    /// The document text, without a final newline (as `YAML::Dump` and `operator<<`).
    pub fn dump(&self) -> String {
        let mut lines = Vec::new();
        match self {
            Yaml::Map(m) if !m.is_empty() => emit_map(m, 0, &mut lines, None),
            Yaml::Seq(s) if !s.is_empty() => emit_seq(s, 0, &mut lines),
            other => lines.push(scalar(other)),
        }
        lines.join("\n")
    }
}

fn pad(n: usize) -> String {
    " ".repeat(n)
}

/// A scalar or an empty collection on one line.
fn scalar(v: &Yaml) -> String {
    match v {
        Yaml::Null => "~".into(),
        Yaml::Bool(b) => if *b { "true" } else { "false" }.into(),
        Yaml::Int(i) => i.to_string(),
        Yaml::Str(s) => string(s),
        Yaml::Map(_) => "{}".into(),
        Yaml::Seq(_) => "[]".into(),
    }
}

fn is_block(v: &Yaml) -> bool {
    matches!(v, Yaml::Map(m) if !m.is_empty()) || matches!(v, Yaml::Seq(s) if !s.is_empty())
}

/// `first` replaces the indentation of the first line (the `- ` of a sequence item).
fn emit_map(m: &[(String, Yaml)], indent: usize, out: &mut Vec<String>, first: Option<String>) {
    let mut first = first;
    for (k, v) in m {
        let lead = first.take().unwrap_or_else(|| pad(indent));
        if is_block(v) {
            out.push(format!("{lead}{}:", string(k)));
            match v {
                Yaml::Map(inner) => emit_map(inner, indent + 2, out, None),
                Yaml::Seq(items) => emit_seq(items, indent + 2, out),
                _ => unreachable!("is_block"),
            }
        } else {
            out.push(format!("{lead}{}: {}", string(k), scalar(v)));
        }
    }
}

fn emit_seq(items: &[Yaml], indent: usize, out: &mut Vec<String>) {
    for item in items {
        let lead = format!("{}- ", pad(indent));
        match item {
            Yaml::Map(m) if !m.is_empty() => emit_map(m, indent + 2, out, Some(lead)),
            Yaml::Seq(s) if !s.is_empty() => {
                out.push(format!("{}-", pad(indent)));
                emit_seq(s, indent + 2, out);
            }
            other => out.push(format!("{lead}{}", scalar(other))),
        }
    }
}

/// A string scalar: plain where yaml-cpp writes it plain, else double-quoted with escapes.
fn string(s: &str) -> String {
    if is_plain(s) {
        s.to_string()
    } else {
        let mut q = String::with_capacity(s.len() + 2);
        q.push('"');
        for c in s.chars() {
            match c {
                '"' => q.push_str("\\\""),
                '\\' => q.push_str("\\\\"),
                '\n' => q.push_str("\\n"),
                '\t' => q.push_str("\\t"),
                '\r' => q.push_str("\\r"),
                c if (c as u32) < 0x20 => q.push_str(&format!("\\x{:02x}", c as u32)),
                c => q.push(c),
            }
        }
        q.push('"');
        q
    }
}

fn is_plain(s: &str) -> bool {
    const RESERVED: [&str; 22] = [
        "~", "null", "Null", "NULL", "y", "Y", "yes", "Yes", "YES", "n", "N", "no", "No", "NO",
        "true", "True", "TRUE", "false", "False", "FALSE", "on", "off",
    ];
    if s.is_empty() || RESERVED.contains(&s) || matches!(s, "On" | "ON" | "Off" | "OFF") {
        return false;
    }
    let first = s.as_bytes()[0];
    if b"-?:,[]{}#&*!|>'\"%@` ".contains(&first) {
        return false;
    }
    s.bytes()
        .all(|b| b.is_ascii_alphanumeric() || b"_/.-+=()<>;^$~ ".contains(&b))
        && !s.ends_with(' ')
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn layout_matches_yaml_cpp() {
        // The shape of rosbag2's own metadata.yaml (rosbag2_tests/resources/mcap/cdr_test).
        let doc = Yaml::map(vec![(
            "rosbag2_bagfile_information",
            Yaml::map(vec![
                ("version", Yaml::int(9)),
                (
                    "topics_with_message_count",
                    Yaml::Seq(vec![Yaml::map(vec![
                        (
                            "topic_metadata",
                            Yaml::map(vec![
                                ("name", Yaml::str("/array_topic")),
                                ("type_description_hash", Yaml::str("")),
                            ]),
                        ),
                        ("message_count", Yaml::int(4)),
                    ])]),
                ),
                (
                    "relative_file_paths",
                    Yaml::Seq(vec![Yaml::str("cdr_test_0.mcap")]),
                ),
                ("custom_data", Yaml::Null),
                ("ros_distro", Yaml::str("jazzy")),
            ]),
        )]);
        assert_eq!(
            doc.dump(),
            "rosbag2_bagfile_information:\n  version: 9\n  topics_with_message_count:\n    - topic_metadata:\n        name: /array_topic\n        type_description_hash: \"\"\n      message_count: 4\n  relative_file_paths:\n    - cdr_test_0.mcap\n  custom_data: ~\n  ros_distro: jazzy"
        );
    }

    #[test]
    fn quotes_what_would_misread() {
        assert_eq!(string("true"), "\"true\"");
        assert_eq!(string("a: b"), "\"a: b\"");
        assert_eq!(string("line\nnext"), "\"line\\nnext\"");
        assert_eq!(string("/cap_pose"), "/cap_pose");
    }
}
