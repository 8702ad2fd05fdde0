//! Introspection as an rclcpp node offers it: `~/get_type_description`
//! (`type_description_interfaces/srv/GetTypeDescription`, REP-2016, on by default in Jazzy)
//! answered from the definitions nosecap ships ([`crate::msgs`]), and [`serve`], the one way the
//! node serves a service with a plain function (the parameter services are ros2-client's own).
//!
//! A request names a type the node uses (any type in [`crate::msgs`]: nosecap_msgs and the
//! standard types of its endpoints); with a non-empty `type_hash` that must be the type's RIHS01
//! hash. The answer is the full type description (the type and every type it refers to, sorted
//! by name, with default values) and, with `include_type_sources`, the `.msg` text of each (as
//! rcl gives it: encoding `msg`, the file's contents unchanged).

use crate::msgs::{self, dynamic};
use ros2_client::{Message, Node, QosProfile};
use serde::{de::DeserializeOwned, Deserialize, Serialize};

/// `type_description_interfaces` as the service carries it.
pub mod type_description_interfaces {
    use serde::{Deserialize, Serialize};

    /// `type_description_interfaces/msg/FieldType`.
    #[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
    pub struct FieldType {
        pub type_id: u8,
        pub capacity: u64,
        pub string_capacity: u64,
        pub nested_type_name: String,
    }

    /// `type_description_interfaces/msg/Field`.
    #[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
    pub struct Field {
        pub name: String,
        #[serde(rename = "type")]
        pub type_: FieldType,
        pub default_value: String,
    }

    /// `type_description_interfaces/msg/IndividualTypeDescription`.
    #[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
    pub struct IndividualTypeDescription {
        pub type_name: String,
        pub fields: Vec<Field>,
    }

    /// `type_description_interfaces/msg/TypeDescription`.
    #[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
    pub struct TypeDescription {
        pub type_description: IndividualTypeDescription,
        pub referenced_type_descriptions: Vec<IndividualTypeDescription>,
    }

    /// `type_description_interfaces/msg/TypeSource`.
    #[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
    pub struct TypeSource {
        pub type_name: String,
        pub encoding: String,
        pub raw_file_contents: String,
    }

    /// `type_description_interfaces/msg/KeyValue`.
    #[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
    pub struct KeyValue {
        pub key: String,
        pub value: String,
    }
}

use type_description_interfaces::*;

/// `type_description_interfaces/srv/GetTypeDescription` request.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct GetTypeDescriptionRequest {
    pub type_name: String,
    pub type_hash: String,
    pub include_type_sources: bool,
}

/// `type_description_interfaces/srv/GetTypeDescription` response.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct GetTypeDescriptionResponse {
    pub successful: bool,
    pub failure_reason: String,
    pub type_description: TypeDescription,
    pub type_sources: Vec<TypeSource>,
    pub extra_information: Vec<KeyValue>,
}

impl Message for GetTypeDescriptionRequest {}
impl Message for GetTypeDescriptionResponse {}

/// The service name relative to the node.
pub const GET_TYPE_DESCRIPTION: &str = "get_type_description";

fn individual(def: &dynamic::MsgDef, set: &dynamic::TypeSet) -> IndividualTypeDescription {
    let mut fields: Vec<Field> = def
        .fields
        .iter()
        .map(|f| {
            let (type_id, capacity, string_capacity) = dynamic::hash::field_type_id(&f.ty);
            let nested_type_name = match &f.ty.base {
                dynamic::BaseType::Nested { name, .. } => set
                    .resolve(&def.name, name)
                    .map(|d| d.name.clone())
                    .unwrap_or_else(|_| name.clone()),
                _ => String::new(),
            };
            Field {
                name: f.name.clone(),
                type_: FieldType {
                    type_id,
                    capacity,
                    string_capacity,
                    nested_type_name,
                },
                default_value: f.default.clone().unwrap_or_default(),
            }
        })
        .collect();
    if fields.is_empty() {
        // rosidl gives an empty structure one uint8 member.
        fields.push(Field {
            name: dynamic::hash::EMPTY_MESSAGE_FIELD.into(),
            type_: FieldType {
                type_id: 3,
                ..FieldType::default()
            },
            default_value: String::new(),
        });
    }
    IndividualTypeDescription {
        type_name: def.name.clone(),
        fields,
    }
}

/// Answer one request.
pub fn describe(req: &GetTypeDescriptionRequest) -> GetTypeDescriptionResponse {
    let fail = |reason: String| GetTypeDescriptionResponse {
        successful: false,
        failure_reason: reason,
        ..Default::default()
    };
    let set = msgs::type_set();
    let Some(info) = msgs::type_info(&req.type_name) else {
        return fail(format!(
            "type '{}' is not in use by this node (it knows {} message types)",
            req.type_name,
            msgs::every_type_info().count()
        ));
    };
    if !req.type_hash.is_empty() && req.type_hash != info.hash {
        return fail(format!(
            "type hash mismatch for '{}': requested {}, this node uses {}",
            req.type_name, req.type_hash, info.hash
        ));
    }
    let (Some(root), Ok(deps)) = (
        set.get(info.name),
        dynamic::hash::referenced_types(set, info.name),
    ) else {
        return fail(format!("no definition of '{}'", req.type_name));
    };
    let mut referenced = Vec::new();
    let mut sources = vec![TypeSource {
        type_name: root.name.clone(),
        encoding: "msg".into(),
        raw_file_contents: root.text.clone(),
    }];
    for dep in &deps {
        let Some(d) = set.get(dep) else {
            return fail(format!(
                "no definition of '{dep}' ({} refers to it)",
                root.name
            ));
        };
        referenced.push(individual(d, set));
        sources.push(TypeSource {
            type_name: d.name.clone(),
            encoding: "msg".into(),
            raw_file_contents: d.text.clone(),
        });
    }
    GetTypeDescriptionResponse {
        successful: true,
        failure_reason: String::new(),
        type_description: TypeDescription {
            type_description: individual(root, set),
            referenced_type_descriptions: referenced,
        },
        type_sources: if req.include_type_sources {
            sources
        } else {
            Vec::new()
        },
        extra_information: Vec::new(),
    }
}

/// rmw's services default QoS (`rmw_qos_profile_services_default`): reliable, volatile, keep
/// last 10.
pub fn service_qos() -> QosProfile {
    super::qos::services()
}

/// Serve `service` (`pkg/srv/Type`) under the node's name (`~/<relative>`) with `answer`, on
/// a task of its own, until the node drops, in the request/reply mapping of each client
/// ([`super::service::serve`]).
pub fn serve<Req, Resp>(
    node: &mut Node,
    relative: &str,
    service: &str,
    answer: impl Fn(Req) -> Resp + Send + Sync + 'static,
) -> Result<tokio::task::JoinHandle<()>, String>
where
    Req: DeserializeOwned + Send + 'static,
    Resp: Serialize + Send + 'static,
{
    let answer = std::sync::Arc::new(answer);
    super::service::serve(node, relative, service, move |req: Req| {
        let answer = answer.clone();
        async move { answer(req) }
    })
}

/// Serve `~/get_type_description` on `node`.
pub fn serve_type_description(node: &mut Node) -> Result<tokio::task::JoinHandle<()>, String> {
    serve(
        node,
        GET_TYPE_DESCRIPTION,
        "type_description_interfaces/srv/GetTypeDescription",
        |req: GetTypeDescriptionRequest| describe(&req),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn full_description_and_sources_of_a_nosecap_type() {
        let info = msgs::type_info("nosecap_msgs/msg/CapState").unwrap();
        let r = describe(&GetTypeDescriptionRequest {
            type_name: info.name.into(),
            type_hash: info.hash.clone(),
            include_type_sources: true,
        });
        assert!(r.successful, "{}", r.failure_reason);
        let d = &r.type_description;
        assert_eq!(d.type_description.type_name, "nosecap_msgs/msg/CapState");
        let names: Vec<_> = d
            .referenced_type_descriptions
            .iter()
            .map(|t| t.type_name.as_str())
            .collect();
        let mut sorted = names.clone();
        sorted.sort();
        assert_eq!(names, sorted);
        assert!(names.contains(&"std_msgs/msg/Header"));
        assert_eq!(r.type_sources.len(), 1 + names.len());
        assert_eq!(
            r.type_sources[0].raw_file_contents,
            include_str!("../../msg/msg/CapState.msg")
        );
        let no_sources = describe(&GetTypeDescriptionRequest {
            include_type_sources: false,
            ..GetTypeDescriptionRequest {
                type_name: info.name.into(),
                type_hash: String::new(),
                include_type_sources: true,
            }
        });
        assert!(no_sources.successful && no_sources.type_sources.is_empty());
    }

    #[test]
    fn unknown_types_and_wrong_hashes_are_refused_with_the_reason() {
        let r = describe(&GetTypeDescriptionRequest {
            type_name: "example_interfaces/msg/Int32".into(),
            ..Default::default()
        });
        assert!(!r.successful && r.failure_reason.contains("not in use"));
        let r = describe(&GetTypeDescriptionRequest {
            type_name: "nosecap_msgs/msg/CapState".into(),
            type_hash: "RIHS01_00".into(),
            include_type_sources: false,
        });
        assert!(!r.successful && r.failure_reason.contains("mismatch"));
    }
}
