//! rosbag2 bags: writing them as ROS 2 Jazzy does (a bag directory with `metadata.yaml`
//! version 9 and MCAP files as `rosbag2_storage_mcap` writes them), reading Jazzy MCAP bags
//! (a directory or a bare `.mcap`) and Humble-era sqlite3 bags (`.db3`), recovering the file a
//! killed writer left, and the live [`Recorder`] the node records with.
//!
//! Owns: the bag container formats (metadata YAML, QoS YAML, MCAP layout, sqlite3 schema). It
//! does not know the message types: a topic is described by a [`TopicSpec`] (type name, the
//! `ros2msg` schema text with every nested definition, the RIHS01 hash, the offered QoS), and
//! messages are CDR bytes. Also rosbag2's zstd compression (file and message mode), splitting
//! and `reindex`. Message types, CDR and hashes come from [`crate::msgs`].

pub mod compression;
pub mod humble;
pub mod metadata;
pub mod qos;
pub mod reader;
pub mod recover;
pub mod reindex;
pub mod writer;
pub(crate) mod yaml;

pub use metadata::{BagMetadata, FileInformation, TopicInformation, TopicMetadata};
pub use qos::{Durability, History, Liveliness, QosDuration, QosProfile, Reliability};
pub use reader::{BagMessage, BagReader, StorageKind, TopicInfo};
pub use recover::{recover, RecoverReport};
pub use writer::{BagSummary, BagWriter, Recorder, TopicId, WriterOptions};

use std::path::{Path, PathBuf};

/// What a topic of a bag carries: its name, type, schema, hash and offered QoS.
#[derive(Debug, Clone, PartialEq)]
pub struct TopicSpec {
    /// Fully qualified topic name (`/cap_pose`).
    pub name: String,
    /// `pkg/msg/Type`.
    pub type_name: String,
    /// Schema encoding: `ros2msg` (or `ros2idl`, or empty when unknown).
    pub schema_encoding: String,
    /// The schema text: the root `.msg` then each dependency once behind an 80-`=` separator
    /// and a `MSG: pkg/msg/Type` line.
    pub schema_text: String,
    /// `RIHS01_<hex>`, or empty when unknown.
    pub type_hash: String,
    /// Offered QoS profiles (usually one: the publisher's).
    pub qos: Vec<QosProfile>,
}

impl TopicSpec {
    /// The spec of topic `name` carrying message type `M`, offered with `qos`.
    pub fn of<M: crate::msgs::RosMessage>(name: &str, qos: QosProfile) -> Self {
        Self::from_type_info(name, M::type_info(), qos)
    }

    /// The spec of topic `name` carrying the type `info` describes.
    pub fn from_type_info(name: &str, info: &crate::msgs::TypeInfo, qos: QosProfile) -> Self {
        Self {
            name: name.to_string(),
            type_name: info.name.to_string(),
            schema_encoding: "ros2msg".into(),
            schema_text: info.schema_text.clone(),
            type_hash: info.hash.clone(),
            qos: vec![qos],
        }
    }
}

impl writer::MessageType for crate::msgs::TypeInfo {
    fn type_name(&self) -> &str {
        self.name
    }
    fn schema_text(&self) -> &str {
        &self.schema_text
    }
    fn type_hash(&self) -> &str {
        &self.hash
    }
}

/// Errors of reading and writing bags. Each names the file and what is wrong with it.
#[derive(Debug, thiserror::Error)]
pub enum BagError {
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    #[error("{}{what}: {message}", file.as_ref().map(|p| format!("{}: ", p.display())).unwrap_or_default())]
    Metadata {
        file: Option<PathBuf>,
        what: String,
        message: String,
    },
    #[error("{}: {message}", path.display())]
    Format { path: PathBuf, message: String },
    #[error("{}: the file ends before the MCAP footer (the writer was killed or the file is truncated); `nosecap bag recover {} OUT` rebuilds a complete bag up to the last whole chunk", path.display(), path.display())]
    Truncated { path: PathBuf },
    #[error("{}: the file is empty", path.display())]
    Empty { path: PathBuf },
    #[error("{}: {message}", path.display())]
    Sqlite { path: PathBuf, message: String },
    #[error("{}: no topic `{topic}` in the bag (it has: {available})", path.display())]
    UnknownTopic {
        path: PathBuf,
        topic: String,
        available: String,
    },
    #[error("{}: writing failed ({message}); the bag keeps every chunk written before, and no further message is recorded", path.display())]
    WriteFailed { path: PathBuf, message: String },
    #[error("{}: {message}", path.display())]
    Invalid { path: PathBuf, message: String },
}

impl BagError {
    pub(crate) fn io(path: &Path, source: std::io::Error) -> Self {
        BagError::Io {
            path: path.to_path_buf(),
            source,
        }
    }

    pub(crate) fn metadata(what: impl Into<String>, message: impl Into<String>) -> Self {
        BagError::Metadata {
            file: None,
            what: what.into(),
            message: message.into(),
        }
    }

    pub(crate) fn format(path: &Path, message: impl Into<String>) -> Self {
        BagError::Format {
            path: path.to_path_buf(),
            message: message.into(),
        }
    }

    pub(crate) fn invalid(path: &Path, message: impl Into<String>) -> Self {
        BagError::Invalid {
            path: path.to_path_buf(),
            message: message.into(),
        }
    }

    /// Attach the file a metadata error was found in.
    pub(crate) fn in_file(self, path: &Path) -> Self {
        match self {
            BagError::Metadata {
                file: None,
                what,
                message,
            } => BagError::Metadata {
                file: Some(path.to_path_buf()),
                what,
                message,
            },
            other => other,
        }
    }
}

/// The text of an MCAP error and its causes (the crate's I/O variant hides its cause).
pub(crate) fn mcap_error_text(e: &mcap::McapError) -> String {
    let mut s = e.to_string();
    let mut src = std::error::Error::source(e);
    while let Some(c) = src {
        s.push_str(": ");
        s.push_str(&c.to_string());
        src = c.source();
    }
    s
}
