//! The type registry: a set of message definitions that refer to one another, built from
//! `.msg`, `.srv` (request, response, event and the service itself) and `.action` texts (goal,
//! result, feedback and the messages and services rosidl derives from them) or from the
//! concatenated MCAP `ros2msg` schema form; what decoding and hashing a type look up. The
//! grammar of one definition is [`super::parse`].

use super::parse::{
    normalize_type_name, parse_msg, ArrayKind, BaseType, Field, FieldType, MsgDef, Primitive,
};
use super::DynamicError;
use std::collections::BTreeMap;

/// A set of message definitions that refer to one another: what decoding or hashing a type
/// needs.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TypeSet {
    defs: BTreeMap<String, MsgDef>,
}

/// The separator line rosbag2 puts between definitions in an MCAP `ros2msg` schema.
pub const SCHEMA_SEPARATOR: &str =
    "================================================================================";

impl TypeSet {
    pub fn new() -> Self {
        Self::default()
    }

    /// Add (or replace) a definition.
    pub fn insert(&mut self, def: MsgDef) {
        self.defs.insert(def.name.clone(), def);
    }

    /// Parse and add one `.msg` text.
    pub fn add_msg(&mut self, full_name: &str, text: &str) -> Result<&MsgDef, DynamicError> {
        let def = parse_msg(full_name, text)?;
        let name = def.name.clone();
        self.insert(def);
        Ok(&self.defs[&name])
    }

    /// Parse and add one `.srv` text as rosidl describes a service `pkg/srv/Name`: the
    /// messages `Name_Request` and `Name_Response` (the text before and after the `---`
    /// line), `Name_Event` (`service_msgs/msg/ServiceEventInfo info`, `Name_Request[<=1]
    /// request`, `Name_Response[<=1] response`) and the service itself (`request_message`,
    /// `response_message`, `event_message`), all named `pkg/srv/...`.
    pub fn add_srv(&mut self, full_name: &str, text: &str) -> Result<(), DynamicError> {
        let parts: Vec<&str> = full_name.split('/').collect();
        let [pkg, "srv", name] = parts.as_slice() else {
            return Err(DynamicError::Parse {
                type_name: full_name.to_string(),
                line: 0,
                message: "a service type name must be `pkg/srv/Type`".into(),
            });
        };
        let mut request_text = String::new();
        let mut response_text = String::new();
        let mut after = false;
        for line in text.split_inclusive('\n') {
            if !after && line.trim_end() == "---" {
                after = true;
            } else if after {
                response_text.push_str(line);
            } else {
                request_text.push_str(line);
            }
        }
        if !after {
            return Err(DynamicError::Parse {
                type_name: full_name.to_string(),
                line: 0,
                message: "a service definition needs a `---` line between request and response"
                    .into(),
            });
        }
        let srv_name = |suffix: &str| format!("{pkg}/srv/{name}{suffix}");
        for (suffix, body) in [("_Request", &request_text), ("_Response", &response_text)] {
            // Parsed under a message name (`_` is not allowed in one), then renamed.
            let placeholder = format!("{pkg}/msg/{name}{}", &suffix[1..]);
            let mut def = parse_msg(&placeholder, body)?;
            def.name = srv_name(suffix);
            self.insert(def);
        }
        self.insert_service_defs(full_name, text);
        Ok(())
    }

    /// Parse and add one `.action` text as rosidl describes an action `pkg/action/Name`
    /// (rosidl_parser's `Action`): `Name_Goal`, `Name_Result`, `Name_Feedback` (the three
    /// sections between `---` lines); the services `Name_SendGoal` (request
    /// `unique_identifier_msgs/msg/UUID goal_id`, `Name_Goal goal`; response `bool accepted`,
    /// `builtin_interfaces/msg/Time stamp`) and `Name_GetResult` (request `goal_id`; response
    /// `int8 status`, `Name_Result result`), each with its request, response and event
    /// messages; `Name_FeedbackMessage` (`goal_id`, `Name_Feedback feedback`); and the action
    /// itself (`goal`, `result`, `feedback`, `send_goal_service`, `get_result_service`,
    /// `feedback_message`), all named `pkg/action/...`.
    pub fn add_action(&mut self, full_name: &str, text: &str) -> Result<(), DynamicError> {
        let parts: Vec<&str> = full_name.split('/').collect();
        let [pkg, "action", name] = parts.as_slice() else {
            return Err(DynamicError::Parse {
                type_name: full_name.to_string(),
                line: 0,
                message: "an action type name must be `pkg/action/Type`".into(),
            });
        };
        let mut sections = vec![String::new()];
        for line in text.split_inclusive('\n') {
            if line.trim_end() == "---" {
                sections.push(String::new());
            } else if let Some(last) = sections.last_mut() {
                last.push_str(line);
            }
        }
        if sections.len() != 3 {
            return Err(DynamicError::Parse {
                type_name: full_name.to_string(),
                line: 0,
                message: format!(
                    "an action definition has three sections (goal, result, feedback) between `---` lines, not {}",
                    sections.len()
                ),
            });
        }
        let nested = |n: &str| BaseType::Nested {
            written: n.to_string(),
            name: n.to_string(),
        };
        let field = |fname: &str, base: BaseType| Field {
            name: fname.to_string(),
            ty: FieldType {
                base,
                array: ArrayKind::Single,
            },
            default: None,
        };
        let act = |suffix: &str| format!("{full_name}{suffix}");
        for (suffix, body) in ["_Goal", "_Result", "_Feedback"].iter().zip(&sections) {
            let placeholder = format!("{pkg}/msg/{name}{}", &suffix[1..]);
            let mut def = parse_msg(&placeholder, body)?;
            def.name = act(suffix);
            self.insert(def);
        }
        let uuid = "unique_identifier_msgs/msg/UUID";
        let msg = |n: String, fields: Vec<Field>| MsgDef {
            name: n,
            fields,
            constants: Vec::new(),
            text: String::new(),
        };
        self.insert(msg(
            act("_SendGoal_Request"),
            vec![
                field("goal_id", nested(uuid)),
                field("goal", nested(&act("_Goal"))),
            ],
        ));
        self.insert(msg(
            act("_SendGoal_Response"),
            vec![
                field("accepted", BaseType::Primitive(Primitive::Bool)),
                field("stamp", nested("builtin_interfaces/msg/Time")),
            ],
        ));
        self.insert_service_defs(&act("_SendGoal"), "");
        self.insert(msg(
            act("_GetResult_Request"),
            vec![field("goal_id", nested(uuid))],
        ));
        self.insert(msg(
            act("_GetResult_Response"),
            vec![
                field("status", BaseType::Primitive(Primitive::Int8)),
                field("result", nested(&act("_Result"))),
            ],
        ));
        self.insert_service_defs(&act("_GetResult"), "");
        self.insert(msg(
            act("_FeedbackMessage"),
            vec![
                field("goal_id", nested(uuid)),
                field("feedback", nested(&act("_Feedback"))),
            ],
        ));
        let mut action = msg(
            full_name.to_string(),
            vec![
                field("goal", nested(&act("_Goal"))),
                field("result", nested(&act("_Result"))),
                field("feedback", nested(&act("_Feedback"))),
                field("send_goal_service", nested(&act("_SendGoal"))),
                field("get_result_service", nested(&act("_GetResult"))),
                field("feedback_message", nested(&act("_FeedbackMessage"))),
            ],
        );
        action.text = text.to_string();
        self.insert(action);
        Ok(())
    }

    /// Add the event message and the service description of service `full_name`, whose
    /// `_Request` and `_Response` messages are in the set.
    fn insert_service_defs(&mut self, full_name: &str, text: &str) {
        let nested = |n: String| BaseType::Nested {
            written: n.clone(),
            name: n,
        };
        let field = |fname: &str, base: BaseType, array: ArrayKind| Field {
            name: fname.to_string(),
            ty: FieldType { base, array },
            default: None,
        };
        let srv_name = |suffix: &str| format!("{full_name}{suffix}");
        let event = MsgDef {
            name: srv_name("_Event"),
            fields: vec![
                field(
                    "info",
                    nested("service_msgs/msg/ServiceEventInfo".into()),
                    ArrayKind::Single,
                ),
                field(
                    "request",
                    nested(srv_name("_Request")),
                    ArrayKind::Bounded(1),
                ),
                field(
                    "response",
                    nested(srv_name("_Response")),
                    ArrayKind::Bounded(1),
                ),
            ],
            constants: Vec::new(),
            text: String::new(),
        };
        self.insert(event);
        let service = MsgDef {
            name: full_name.to_string(),
            fields: vec![
                field(
                    "request_message",
                    nested(srv_name("_Request")),
                    ArrayKind::Single,
                ),
                field(
                    "response_message",
                    nested(srv_name("_Response")),
                    ArrayKind::Single,
                ),
                field(
                    "event_message",
                    nested(srv_name("_Event")),
                    ArrayKind::Single,
                ),
            ],
            constants: Vec::new(),
            text: text.to_string(),
        };
        self.insert(service);
    }

    /// Parse an MCAP `ros2msg` schema (root text, then for each dependency
    /// `"\n" + "="*80 + "\nMSG: pkg/Type\n" + text`) whose root type is `root_name`. Returns the
    /// set and the root's full name; each definition keeps its text exactly, so
    /// [`TypeSet::schema_text`] gives the schema back.
    pub fn from_schema(root_name: &str, text: &str) -> Result<(Self, String), DynamicError> {
        let mut set = TypeSet::new();
        let root = normalize_type_name(root_name)?;
        let delimiter = format!("\n{SCHEMA_SEPARATOR}\n");
        // A schema whose root text is empty starts with the separator line itself.
        let text = if text.starts_with(&delimiter[1..]) {
            format!("\n{text}")
        } else {
            text.to_string()
        };
        let mut sections = text.split(delimiter.as_str());
        set.add_msg(&root, sections.next().unwrap_or(""))?;
        for section in sections {
            let (header, body) = section.split_once('\n').unwrap_or((section, ""));
            let Some(dep) = header.trim().strip_prefix("MSG:") else {
                return Err(DynamicError::Parse {
                    type_name: root.clone(),
                    line: 0,
                    message: format!(
                        "schema section starts with `{}` instead of `MSG: pkg/Type` (only \
                         ros2msg schemas are understood)",
                        header.trim()
                    ),
                });
            };
            let name = normalize_type_name(dep.trim())?;
            set.add_msg(&name, body)?;
        }
        Ok((set, root))
    }

    /// The `ros2msg` schema of `root` as rosbag2_storage_mcap writes it: the root's text, then
    /// depth first, each dependency once in sorted order of its name as written,
    /// `"\n" + "="*80 + "\nMSG: " + name + "\n"` and its text.
    pub fn schema_text(&self, root: &str) -> Result<String, DynamicError> {
        fn append(
            set: &TypeSet,
            def: &MsgDef,
            seen: &mut std::collections::BTreeSet<String>,
            out: &mut String,
            depth: usize,
        ) -> Result<(), DynamicError> {
            if depth > 32 {
                return Err(DynamicError::Parse {
                    type_name: def.name.clone(),
                    line: 0,
                    message: "definitions nest deeper than 32 levels (recursive?)".into(),
                });
            }
            out.push_str(&def.text);
            for dep in def.written_dependencies() {
                if seen.insert(dep.clone()) {
                    out.push('\n');
                    out.push_str(SCHEMA_SEPARATOR);
                    out.push_str("\nMSG: ");
                    out.push_str(&dep);
                    out.push('\n');
                    let full = normalize_type_name(&dep)?;
                    let d = set.resolve(&def.name, &full)?;
                    append(set, d, seen, out, depth + 1)?;
                }
            }
            Ok(())
        }
        let def = self.get(root).ok_or_else(|| DynamicError::Missing {
            type_name: root.to_string(),
            missing: root.to_string(),
        })?;
        let mut out = String::new();
        append(
            self,
            def,
            &mut std::collections::BTreeSet::new(),
            &mut out,
            0,
        )?;
        Ok(out)
    }

    /// The definition of `name` (`pkg/msg/Type` or `pkg/Type`).
    pub fn get(&self, name: &str) -> Option<&MsgDef> {
        self.defs.get(name).or_else(|| {
            normalize_type_name(name)
                .ok()
                .and_then(|n| self.defs.get(&n))
        })
    }

    /// Resolve a nested reference made from `from`, with the ROS 1 style bare `Header` as a
    /// fallback to `std_msgs/msg/Header` (found in some recorded schemas).
    pub fn resolve(&self, from: &str, nested: &str) -> Result<&MsgDef, DynamicError> {
        if let Some(d) = self.defs.get(nested) {
            return Ok(d);
        }
        if nested.ends_with("/msg/Header") {
            if let Some(d) = self.defs.get("std_msgs/msg/Header") {
                return Ok(d);
            }
        }
        Err(DynamicError::Missing {
            type_name: from.to_string(),
            missing: nested.to_string(),
        })
    }

    /// Every definition, by full name.
    pub fn iter(&self) -> impl Iterator<Item = &MsgDef> {
        self.defs.values()
    }

    pub fn len(&self) -> usize {
        self.defs.len()
    }

    pub fn is_empty(&self) -> bool {
        self.defs.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn schema_form_splits_on_the_separator() {
        let schema = format!(
            "std_msgs/Header header\n\n{SCHEMA_SEPARATOR}\nMSG: std_msgs/Header\n\
             builtin_interfaces/Time stamp\nstring frame_id\n\n{SCHEMA_SEPARATOR}\n\
             MSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n"
        );
        let (set, root) = TypeSet::from_schema("pkg/msg/Stamped", &schema).unwrap();
        assert_eq!(root, "pkg/msg/Stamped");
        assert_eq!(set.len(), 3);
        assert_eq!(set.get("builtin_interfaces/Time").unwrap().fields.len(), 2);
    }
}
