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
    builtin_interfaces, geometry_msgs, rosgraph_msgs, sensor_msgs, std_msgs, tf2_msgs,
    visualization_msgs,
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
    ($( $name:literal => $path:literal ),* $(,)?) => {
        /// Every message definition nosecap knows: (`pkg/msg/Type`, `.msg` text).
        pub const DEFINITIONS: &[(&str, &str)] = &[ $( ($name, include_str!($path)) ),* ];
    };
}

definitions! {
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
    "nosecap_msgs/msg/BoosterState" => "../../msg/msg/BoosterState.msg",
    "nosecap_msgs/msg/SeparationCommand" => "../../msg/msg/SeparationCommand.msg",
    "nosecap_msgs/msg/ClearanceStatus" => "../../msg/msg/ClearanceStatus.msg",
    "nosecap_msgs/msg/ContactEvent" => "../../msg/msg/ContactEvent.msg",
    "nosecap_msgs/msg/CapState" => "../../msg/msg/CapState.msg",
}

struct Registry {
    set: dynamic::TypeSet,
    infos: BTreeMap<&'static str, TypeInfo>,
}

/// The DDS type name ROS 2 uses for `pkg/msg/Type`: `pkg::msg::dds_::Type_`.
pub fn dds_type_name(ros_name: &str) -> String {
    let mut parts: Vec<&str> = ros_name.split('/').collect();
    let ty = parts.pop().unwrap_or("");
    format!("{}::dds_::{ty}_", parts.join("::"))
}

fn build_registry() -> Result<Registry, dynamic::DynamicError> {
    let mut set = dynamic::TypeSet::new();
    for (name, text) in DEFINITIONS {
        set.add_msg(name, text)?;
    }
    let mut infos = BTreeMap::new();
    for (name, _) in DEFINITIONS {
        infos.insert(
            *name,
            TypeInfo {
                name,
                dds_name: dds_type_name(name),
                schema_text: set.schema_text(name)?,
                hash: dynamic::rihs01(&set, name)?,
            },
        );
    }
    Ok(Registry { set, infos })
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

/// Every known type's [`TypeInfo`], sorted by name.
pub fn all_type_infos() -> impl Iterator<Item = &'static TypeInfo> {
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
