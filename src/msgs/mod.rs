//! The ROS 2 messages of nosecap: the `nosecap_msgs` interface package (defined once, in
//! `msg/msg/*.msg`) and the standard Jazzy messages the node publishes or reads, as Rust types
//! with serde; CDR encoding and decoding shared by live DDS and bags; and, per type, the
//! [`TypeInfo`] a bag or a DDS endpoint needs (ROS and DDS names, the MCAP `ros2msg` schema text,
//! the RIHS01 type hash), computed from the definition text by [`dynamic`].
//!
//! - [`builtin_interfaces`], [`std_msgs`], [`geometry_msgs`], [`sensor_msgs`], [`tf2_msgs`],
//!   [`visualization_msgs`], [`rosgraph_msgs`]: standard types (Jazzy definitions kept in
//!   `src/msgs/defs/`).
//! - [`nosecap_msgs`]: BoosterState, SeparationCommand, ClearanceStatus, ContactEvent, CapState.
//! - [`outputs`]: the mapping from the stepper's outputs to the node's output messages.
//! - [`dynamic`]: definitions, CDR and hashes known only at run time.
//!
//! Field order in every Rust type is the `.msg` order (CDR is positional); a test parses the
//! definitions and checks every type against them.

pub mod dynamic;
pub mod nosecap_msgs;
pub mod outputs;
mod standard;

pub use standard::{
    builtin_interfaces, diagnostic_msgs, geometry_msgs, lifecycle_msgs, rosgraph_msgs, sensor_msgs,
    std_msgs, tf2_msgs, visualization_msgs,
};

use serde::{de::DeserializeOwned, Serialize};
use std::collections::BTreeMap;
use std::sync::LazyLock;

/// The encapsulation header of little-endian plain CDR (what nosecap writes).
pub const CDR_LE_HEADER: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

/// CDR encoding and decoding errors.
#[derive(Debug, thiserror::Error)]
pub enum CdrError {
    #[error("CDR message is {len} bytes long, shorter than its 4-byte encapsulation header")]
    TooShort { len: usize },
    #[error(
        "unsupported CDR encapsulation {0:02x} {1:02x} (expected 00 01, little-endian plain CDR, \
         or 00 00, big-endian)"
    )]
    Encapsulation(u8, u8),
    #[error("cannot decode {type_name} from {len} bytes of CDR: {source}")]
    Decode {
        type_name: &'static str,
        len: usize,
        #[source]
        source: cdr_encoding::Error,
    },
    #[error("cannot encode {type_name} as CDR: {source}")]
    Encode {
        type_name: &'static str,
        #[source]
        source: cdr_encoding::Error,
    },
}

/// Bytes as lower-case hexadecimal (the RIHS01 type hashes; the analysis's SHA-256 digests of
/// cases and campaigns).
pub(crate) fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// Check the encapsulation header; true for little-endian.
pub(crate) fn encapsulation(bytes: &[u8]) -> Result<bool, CdrError> {
    if bytes.len() < 4 {
        return Err(CdrError::TooShort { len: bytes.len() });
    }
    match (bytes[0], bytes[1]) {
        (0x00, 0x01) => Ok(true),
        (0x00, 0x00) => Ok(false),
        (a, b) => Err(CdrError::Encapsulation(a, b)),
    }
}

/// Encode as little-endian CDR with the 4-byte encapsulation header `00 01 00 00`.
pub fn try_encode<T: Serialize>(msg: &T) -> Result<Vec<u8>, CdrError> {
    let mut out = Vec::with_capacity(64);
    out.extend_from_slice(&CDR_LE_HEADER);
    cdr_encoding::to_writer::<T, byteorder::LittleEndian, _>(&mut out, msg).map_err(|source| {
        CdrError::Encode {
            type_name: std::any::type_name::<T>(),
            source,
        }
    })?;
    Ok(out)
}

/// Encode as little-endian CDR with the 4-byte encapsulation header `00 01 00 00`.
///
/// # Panics
/// Only for a type serde cannot express in CDR (a sequence of unknown length, a map of unknown
/// size); never for the message types of this module.
pub fn encode<T: Serialize>(msg: &T) -> Vec<u8> {
    match try_encode(msg) {
        Ok(v) => v,
        Err(e) => panic!("{e}"),
    }
}

/// Decode CDR (with its encapsulation header, either byte order). Never panics on malformed
/// input; trailing bytes (alignment padding) are ignored.
pub fn decode<T: DeserializeOwned>(bytes: &[u8]) -> Result<T, CdrError> {
    let little = encapsulation(bytes)?;
    let body = &bytes[4..];
    let result = if little {
        cdr_encoding::from_bytes::<T, byteorder::LittleEndian>(body)
    } else {
        cdr_encoding::from_bytes::<T, byteorder::BigEndian>(body)
    };
    result.map(|(v, _)| v).map_err(|source| CdrError::Decode {
        type_name: std::any::type_name::<T>(),
        len: bytes.len(),
        source,
    })
}

/// What a bag or a DDS endpoint needs to know about a message type.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct TypeInfo {
    /// ROS name, e.g. `nosecap_msgs/msg/CapState`.
    pub name: &'static str,
    /// DDS type name, e.g. `nosecap_msgs::msg::dds_::CapState_`.
    pub dds_name: String,
    /// The `ros2msg` schema text as rosbag2_storage_mcap writes it: the type's `.msg` text, then
    /// for each dependency once (depth first, sorted) `"\n" + "="*80 + "\nMSG: pkg/Type\n"` and
    /// its text.
    pub schema_text: String,
    /// The REP-2016 type hash, `RIHS01_<64 hex digits>`.
    pub hash: String,
}

/// A message type with its ROS identity.
pub trait RosMessage: Serialize + DeserializeOwned + Clone + Send + 'static {
    /// ROS name, e.g. `geometry_msgs/msg/PoseStamped`.
    const TYPE_NAME: &'static str;

    /// Names, schema text and hash of this type.
    fn type_info() -> &'static TypeInfo {
        match type_info(Self::TYPE_NAME) {
            Some(t) => t,
            // Unreachable: every implementation is registered (checked by the tests).
            None => panic!("{} is not registered in msgs::DEFINITIONS", Self::TYPE_NAME),
        }
    }
}

macro_rules! definitions {
    ($list:ident, $doc:literal, $( $name:literal => $path:literal ),* $(,)?) => {
        #[doc = $doc]
        pub const $list: &[(&str, &str)] = &[ $( ($name, include_str!($path)) ),* ];
    };
}

definitions! {
    DEFINITIONS,
    "Every message definition nosecap has a Rust type for: (`pkg/msg/Type`, `.msg` text).",
    "builtin_interfaces/msg/Time" => "defs/builtin_interfaces/msg/Time.msg",
    "builtin_interfaces/msg/Duration" => "defs/builtin_interfaces/msg/Duration.msg",
    "std_msgs/msg/Header" => "defs/std_msgs/msg/Header.msg",
    "std_msgs/msg/ColorRGBA" => "defs/std_msgs/msg/ColorRGBA.msg",
    "geometry_msgs/msg/Point" => "defs/geometry_msgs/msg/Point.msg",
    "geometry_msgs/msg/Vector3" => "defs/geometry_msgs/msg/Vector3.msg",
    "geometry_msgs/msg/Quaternion" => "defs/geometry_msgs/msg/Quaternion.msg",
    "geometry_msgs/msg/Pose" => "defs/geometry_msgs/msg/Pose.msg",
    "geometry_msgs/msg/PoseStamped" => "defs/geometry_msgs/msg/PoseStamped.msg",
    "geometry_msgs/msg/Transform" => "defs/geometry_msgs/msg/Transform.msg",
    "geometry_msgs/msg/TransformStamped" => "defs/geometry_msgs/msg/TransformStamped.msg",
    "sensor_msgs/msg/CompressedImage" => "defs/sensor_msgs/msg/CompressedImage.msg",
    "tf2_msgs/msg/TFMessage" => "defs/tf2_msgs/msg/TFMessage.msg",
    "visualization_msgs/msg/UVCoordinate" => "defs/visualization_msgs/msg/UVCoordinate.msg",
    "visualization_msgs/msg/MeshFile" => "defs/visualization_msgs/msg/MeshFile.msg",
    "visualization_msgs/msg/Marker" => "defs/visualization_msgs/msg/Marker.msg",
    "visualization_msgs/msg/MarkerArray" => "defs/visualization_msgs/msg/MarkerArray.msg",
    "rosgraph_msgs/msg/Clock" => "defs/rosgraph_msgs/msg/Clock.msg",
    "diagnostic_msgs/msg/KeyValue" => "defs/diagnostic_msgs/msg/KeyValue.msg",
    "diagnostic_msgs/msg/DiagnosticStatus" => "defs/diagnostic_msgs/msg/DiagnosticStatus.msg",
    "diagnostic_msgs/msg/DiagnosticArray" => "defs/diagnostic_msgs/msg/DiagnosticArray.msg",
    "lifecycle_msgs/msg/State" => "defs/lifecycle_msgs/msg/State.msg",
    "lifecycle_msgs/msg/Transition" => "defs/lifecycle_msgs/msg/Transition.msg",
    "lifecycle_msgs/msg/TransitionDescription" => "defs/lifecycle_msgs/msg/TransitionDescription.msg",
    "lifecycle_msgs/msg/TransitionEvent" => "defs/lifecycle_msgs/msg/TransitionEvent.msg",
    "nosecap_msgs/msg/BoosterState" => "../../msg/msg/BoosterState.msg",
    "nosecap_msgs/msg/SeparationCommand" => "../../msg/msg/SeparationCommand.msg",
    "nosecap_msgs/msg/ClearanceStatus" => "../../msg/msg/ClearanceStatus.msg",
    "nosecap_msgs/msg/ContactEvent" => "../../msg/msg/ContactEvent.msg",
    "nosecap_msgs/msg/CapState" => "../../msg/msg/CapState.msg",
}

definitions! {
    ENDPOINT_DEFINITIONS,
    "The messages of the endpoints ros2-client makes for the node (rosout, parameter events \
     and services, ROS discovery) and of the services' requests and responses: known for their \
     hashes and descriptions; their Rust types are ros2-client's or the services'.",
    "action_msgs/msg/GoalInfo" => "defs/action_msgs/msg/GoalInfo.msg",
    "action_msgs/msg/GoalStatus" => "defs/action_msgs/msg/GoalStatus.msg",
    "action_msgs/msg/GoalStatusArray" => "defs/action_msgs/msg/GoalStatusArray.msg",
    "unique_identifier_msgs/msg/UUID" => "defs/unique_identifier_msgs/msg/UUID.msg",
    "rcl_interfaces/msg/FloatingPointRange" => "defs/rcl_interfaces/msg/FloatingPointRange.msg",
    "rcl_interfaces/msg/IntegerRange" => "defs/rcl_interfaces/msg/IntegerRange.msg",
    "rcl_interfaces/msg/ListParametersResult" => "defs/rcl_interfaces/msg/ListParametersResult.msg",
    "rcl_interfaces/msg/Log" => "defs/rcl_interfaces/msg/Log.msg",
    "rcl_interfaces/msg/Parameter" => "defs/rcl_interfaces/msg/Parameter.msg",
    "rcl_interfaces/msg/ParameterDescriptor" => "defs/rcl_interfaces/msg/ParameterDescriptor.msg",
    "rcl_interfaces/msg/ParameterEvent" => "defs/rcl_interfaces/msg/ParameterEvent.msg",
    "rcl_interfaces/msg/ParameterType" => "defs/rcl_interfaces/msg/ParameterType.msg",
    "rcl_interfaces/msg/ParameterValue" => "defs/rcl_interfaces/msg/ParameterValue.msg",
    "rcl_interfaces/msg/SetParametersResult" => "defs/rcl_interfaces/msg/SetParametersResult.msg",
    "rmw_dds_common/msg/Gid" => "defs/rmw_dds_common/msg/Gid.msg",
    "rmw_dds_common/msg/NodeEntitiesInfo" => "defs/rmw_dds_common/msg/NodeEntitiesInfo.msg",
    "rmw_dds_common/msg/ParticipantEntitiesInfo" => "defs/rmw_dds_common/msg/ParticipantEntitiesInfo.msg",
    "service_msgs/msg/ServiceEventInfo" => "defs/service_msgs/msg/ServiceEventInfo.msg",
    "type_description_interfaces/msg/Field" => "defs/type_description_interfaces/msg/Field.msg",
    "type_description_interfaces/msg/FieldType" => "defs/type_description_interfaces/msg/FieldType.msg",
    "type_description_interfaces/msg/IndividualTypeDescription" => "defs/type_description_interfaces/msg/IndividualTypeDescription.msg",
    "type_description_interfaces/msg/KeyValue" => "defs/type_description_interfaces/msg/KeyValue.msg",
    "type_description_interfaces/msg/TypeDescription" => "defs/type_description_interfaces/msg/TypeDescription.msg",
    "type_description_interfaces/msg/TypeSource" => "defs/type_description_interfaces/msg/TypeSource.msg",
}

/// Every service definition nosecap knows (the node's own and the parameter services
/// ros2-client serves): (`pkg/srv/Type`, `.srv` text).
pub const SERVICE_DEFINITIONS: &[(&str, &str)] = &[
    (
        "action_msgs/srv/CancelGoal",
        include_str!("defs/action_msgs/srv/CancelGoal.srv"),
    ),
    (
        "lifecycle_msgs/srv/ChangeState",
        include_str!("defs/lifecycle_msgs/srv/ChangeState.srv"),
    ),
    (
        "lifecycle_msgs/srv/GetAvailableStates",
        include_str!("defs/lifecycle_msgs/srv/GetAvailableStates.srv"),
    ),
    (
        "lifecycle_msgs/srv/GetAvailableTransitions",
        include_str!("defs/lifecycle_msgs/srv/GetAvailableTransitions.srv"),
    ),
    (
        "lifecycle_msgs/srv/GetState",
        include_str!("defs/lifecycle_msgs/srv/GetState.srv"),
    ),
    (
        "rcl_interfaces/srv/DescribeParameters",
        include_str!("defs/rcl_interfaces/srv/DescribeParameters.srv"),
    ),
    (
        "rcl_interfaces/srv/GetParameterTypes",
        include_str!("defs/rcl_interfaces/srv/GetParameterTypes.srv"),
    ),
    (
        "rcl_interfaces/srv/GetParameters",
        include_str!("defs/rcl_interfaces/srv/GetParameters.srv"),
    ),
    (
        "rcl_interfaces/srv/ListParameters",
        include_str!("defs/rcl_interfaces/srv/ListParameters.srv"),
    ),
    (
        "rcl_interfaces/srv/SetParameters",
        include_str!("defs/rcl_interfaces/srv/SetParameters.srv"),
    ),
    (
        "rcl_interfaces/srv/SetParametersAtomically",
        include_str!("defs/rcl_interfaces/srv/SetParametersAtomically.srv"),
    ),
    (
        "type_description_interfaces/srv/GetTypeDescription",
        include_str!("defs/type_description_interfaces/srv/GetTypeDescription.srv"),
    ),
];

/// Every action definition nosecap knows: (`pkg/action/Type`, `.action` text).
pub const ACTION_DEFINITIONS: &[(&str, &str)] = &[(
    "nosecap_msgs/action/Separate",
    include_str!("../../msg/action/Separate.action"),
)];

/// What an action's endpoints need to know about its type: the REP-2016 hashes rosidl gives
/// the action and the parts its topics and services carry.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ActionInfo {
    /// ROS name, e.g. `nosecap_msgs/action/Separate`.
    pub name: &'static str,
    /// The action type's hash.
    pub hash: String,
    /// `Name_SendGoal` (announced on the `send_goal` request and reply topics).
    pub send_goal_hash: String,
    /// `Name_GetResult` (the `get_result` topics).
    pub get_result_hash: String,
    /// `Name_FeedbackMessage` (the `feedback` topic).
    pub feedback_message_hash: String,
    /// `Name_Goal`, `Name_Result`, `Name_Feedback`.
    pub goal_hash: String,
    pub result_hash: String,
    pub feedback_hash: String,
}

/// What a service endpoint needs to know about a service type.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ServiceInfo {
    /// ROS name, e.g. `rcl_interfaces/srv/GetParameters`.
    pub name: &'static str,
    /// DDS type names of the request and response topics
    /// (`rcl_interfaces::srv::dds_::GetParameters_Request_`, `..._Response_`).
    pub request_dds_name: String,
    pub response_dds_name: String,
    /// The REP-2016 hash of the service type (what the rmws announce on both topics).
    pub hash: String,
}

struct Registry {
    set: dynamic::TypeSet,
    infos: BTreeMap<&'static str, TypeInfo>,
    services: BTreeMap<&'static str, ServiceInfo>,
    actions: BTreeMap<&'static str, ActionInfo>,
    /// Type hash by DDS type name (messages, and service request/response types).
    by_dds_name: BTreeMap<String, String>,
}

/// The DDS type name ROS 2 uses for `pkg/msg/Type`: `pkg::msg::dds_::Type_`.
pub fn dds_type_name(ros_name: &str) -> String {
    let mut parts: Vec<&str> = ros_name.split('/').collect();
    let ty = parts.pop().unwrap_or("");
    format!("{}::dds_::{ty}_", parts.join("::"))
}

fn build_registry() -> Result<Registry, dynamic::DynamicError> {
    let mut set = dynamic::TypeSet::new();
    for (name, text) in DEFINITIONS.iter().chain(ENDPOINT_DEFINITIONS) {
        set.add_msg(name, text)?;
    }
    for (name, text) in SERVICE_DEFINITIONS {
        set.add_srv(name, text)?;
    }
    for (name, text) in ACTION_DEFINITIONS {
        set.add_action(name, text)?;
    }
    let mut infos = BTreeMap::new();
    let mut by_dds_name = BTreeMap::new();
    for (name, _) in DEFINITIONS.iter().chain(ENDPOINT_DEFINITIONS) {
        let info = TypeInfo {
            name,
            dds_name: dds_type_name(name),
            schema_text: set.schema_text(name)?,
            hash: dynamic::rihs01(&set, name)?,
        };
        by_dds_name.insert(info.dds_name.clone(), info.hash.clone());
        infos.insert(*name, info);
    }
    let mut services = BTreeMap::new();
    for (name, _) in SERVICE_DEFINITIONS {
        let info = ServiceInfo {
            name,
            request_dds_name: dds_type_name(&format!("{name}_Request")),
            response_dds_name: dds_type_name(&format!("{name}_Response")),
            hash: dynamic::rihs01(&set, name)?,
        };
        by_dds_name.insert(info.request_dds_name.clone(), info.hash.clone());
        by_dds_name.insert(info.response_dds_name.clone(), info.hash.clone());
        services.insert(*name, info);
    }
    let mut actions = BTreeMap::new();
    for (name, _) in ACTION_DEFINITIONS {
        let part = |suffix: &str| dynamic::rihs01(&set, &format!("{name}{suffix}"));
        let info = ActionInfo {
            name,
            hash: dynamic::rihs01(&set, name)?,
            send_goal_hash: part("_SendGoal")?,
            get_result_hash: part("_GetResult")?,
            feedback_message_hash: part("_FeedbackMessage")?,
            goal_hash: part("_Goal")?,
            result_hash: part("_Result")?,
            feedback_hash: part("_Feedback")?,
        };
        // The rmws announce each service topic with its service's hash, the feedback topic
        // with the FeedbackMessage's.
        for (suffix, hash) in [
            ("_SendGoal_Request", &info.send_goal_hash),
            ("_SendGoal_Response", &info.send_goal_hash),
            ("_GetResult_Request", &info.get_result_hash),
            ("_GetResult_Response", &info.get_result_hash),
            ("_FeedbackMessage", &info.feedback_message_hash),
        ] {
            by_dds_name.insert(dds_type_name(&format!("{name}{suffix}")), hash.clone());
        }
        actions.insert(*name, info);
    }
    Ok(Registry {
        set,
        infos,
        services,
        actions,
        by_dds_name,
    })
}

static REGISTRY: LazyLock<Registry> = LazyLock::new(|| match build_registry() {
    Ok(r) => r,
    // Unreachable for the definitions shipped in the binary (checked by the tests).
    Err(e) => panic!("built-in message definitions are invalid: {e}"),
});

/// The [`TypeInfo`] of a known type, by ROS name `pkg/msg/Type`.
pub fn type_info(name: &str) -> Option<&'static TypeInfo> {
    REGISTRY.infos.get(name)
}

/// The [`ServiceInfo`] of a known service type, by ROS name `pkg/srv/Type`.
pub fn service_info(name: &str) -> Option<&'static ServiceInfo> {
    REGISTRY.services.get(name)
}

/// The [`ActionInfo`] of a known action type, by ROS name `pkg/action/Type`.
pub fn action_info(name: &str) -> Option<&'static ActionInfo> {
    REGISTRY.actions.get(name)
}

/// Every known action type's [`ActionInfo`], sorted by name.
pub fn all_action_infos() -> impl Iterator<Item = &'static ActionInfo> {
    REGISTRY.actions.values()
}

/// Every known service type's [`ServiceInfo`], sorted by name.
pub fn all_service_infos() -> impl Iterator<Item = &'static ServiceInfo> {
    REGISTRY.services.values()
}

/// The RIHS01 type hash of a DDS type name (`pkg::msg::dds_::Type_`, or a service's
/// `pkg::srv::dds_::Type_Request_` / `_Response_`, which carry the service's hash as the rmws
/// announce it); `None` for a type nosecap does not know.
pub fn type_hash_of_dds_name(dds_name: &str) -> Option<&'static str> {
    REGISTRY.by_dds_name.get(dds_name).map(String::as_str)
}

/// The [`TypeInfo`] of every type in [`DEFINITIONS`] (those with a Rust type here), sorted by
/// name.
pub fn all_type_infos() -> impl Iterator<Item = &'static TypeInfo> {
    REGISTRY
        .infos
        .values()
        .filter(|t| DEFINITIONS.iter().any(|(n, _)| *n == t.name))
}

/// The [`TypeInfo`] of every known message type ([`DEFINITIONS`] and
/// [`ENDPOINT_DEFINITIONS`]), sorted by name.
pub fn every_type_info() -> impl Iterator<Item = &'static TypeInfo> {
    REGISTRY.infos.values()
}

/// The parsed definitions of every known type (for dynamic decoding of nosecap's own types).
pub fn type_set() -> &'static dynamic::TypeSet {
    &REGISTRY.set
}

/// Implement [`RosMessage`] for a type.
macro_rules! ros_message {
    ($ty:ty, $name:literal) => {
        impl $crate::msgs::RosMessage for $ty {
            const TYPE_NAME: &'static str = $name;
        }
    };
}
pub(crate) use ros_message;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_definition_has_a_type_info() {
        assert_eq!(all_type_infos().count(), DEFINITIONS.len());
        assert_eq!(
            every_type_info().count(),
            DEFINITIONS.len() + ENDPOINT_DEFINITIONS.len()
        );
        let info = type_info("nosecap_msgs/msg/CapState").unwrap();
        assert_eq!(info.dds_name, "nosecap_msgs::msg::dds_::CapState_");
        assert!(info.hash.starts_with("RIHS01_") && info.hash.len() == 7 + 64);
    }

    #[test]
    fn decode_rejects_short_and_foreign_encapsulations() {
        let e = decode::<std_msgs::Header>(&[0, 1]).unwrap_err().to_string();
        assert!(e.contains("shorter than its 4-byte"), "{e}");
        let e = decode::<std_msgs::Header>(&[0, 3, 0, 0, 0, 0, 0, 0])
            .unwrap_err()
            .to_string();
        assert!(e.contains("00 03"), "{e}");
    }
}
