//! `metadata.yaml`: the rosbag2 bag description (`rosbag2_storage::BagMetadata`).
//!
//! Written as Jazzy writes it (version 9, key order of `rosbag2_storage/yaml.hpp`); read for
//! versions 1 to 9 (Humble writes 5, Iron 8), the fields each version introduced being optional
//! before it.

use super::qos::{parse_profiles, profiles_to_string, profiles_to_yaml, QosProfile};
use super::yaml::Yaml;
use super::BagError;
use std::collections::BTreeMap;
use std::path::Path;

/// The metadata version Jazzy writes.
pub const METADATA_VERSION: u32 = 9;
/// The newest version read.
pub const NEWEST_VERSION: u32 = 9;
/// The `ros_distro` written.
pub const ROS_DISTRO: &str = "jazzy";
/// `starting_time` of a bag with no message (rosbag2 starts from `nanoseconds::max()`).
pub const NO_START_NS: u64 = i64::MAX as u64;

/// One topic of the bag (`rosbag2_storage::TopicMetadata`).
#[derive(Debug, Clone, PartialEq)]
pub struct TopicMetadata {
    /// Fully qualified topic name.
    pub name: String,
    /// `pkg/msg/Type`.
    pub type_name: String,
    /// `cdr`.
    pub serialization_format: String,
    pub offered_qos_profiles: Vec<QosProfile>,
    /// `RIHS01_<sha256 hex>`, or empty when unknown.
    pub type_description_hash: String,
}

/// A topic and its message count.
#[derive(Debug, Clone, PartialEq)]
pub struct TopicInformation {
    pub topic: TopicMetadata,
    pub message_count: u64,
}

/// One storage file.
#[derive(Debug, Clone, PartialEq)]
pub struct FileInformation {
    /// Path relative to the bag directory.
    pub path: String,
    /// Earliest receive time, ns since the epoch.
    pub starting_time_ns: u64,
    /// Latest minus earliest receive time, ns.
    pub duration_ns: u64,
    pub message_count: u64,
}

/// The whole `rosbag2_bagfile_information`.
#[derive(Debug, Clone, PartialEq)]
pub struct BagMetadata {
    pub version: u32,
    /// `mcap` or `sqlite3`.
    pub storage_identifier: String,
    /// Latest minus earliest receive time, ns.
    pub duration_ns: u64,
    /// Earliest receive time, ns since the epoch ([`NO_START_NS`] when there is no message).
    pub starting_time_ns: u64,
    pub message_count: u64,
    pub topics: Vec<TopicInformation>,
    /// File or message compression (`zstd`), empty for none; MCAP chunk compression is not this.
    pub compression_format: String,
    pub compression_mode: String,
    pub relative_file_paths: Vec<String>,
    pub files: Vec<FileInformation>,
    pub custom_data: BTreeMap<String, String>,
    pub ros_distro: String,
}

impl BagMetadata {
    /// A new, empty Jazzy MCAP bag description for storage file `file`.
    pub fn new_mcap(file: &str) -> Self {
        Self {
            version: METADATA_VERSION,
            storage_identifier: "mcap".into(),
            duration_ns: 0,
            starting_time_ns: NO_START_NS,
            message_count: 0,
            topics: Vec::new(),
            compression_format: String::new(),
            compression_mode: String::new(),
            relative_file_paths: vec![file.into()],
            files: vec![FileInformation {
                path: file.into(),
                starting_time_ns: NO_START_NS,
                duration_ns: 0,
                message_count: 0,
            }],
            custom_data: BTreeMap::new(),
            ros_distro: ROS_DISTRO.into(),
        }
    }

    /// The `BagMetadata` node (the MCAP `serialized_metadata` is its dump).
    fn node(&self) -> Yaml {
        let v = self.version;
        let start = |ns: u64| Yaml::map(vec![("nanoseconds_since_epoch", Yaml::int(ns as i128))]);
        let dur = |ns: u64| Yaml::map(vec![("nanoseconds", Yaml::int(ns as i128))]);
        let topics = self
            .topics
            .iter()
            .map(|t| {
                let qos = if v >= 9 {
                    profiles_to_yaml(&t.topic.offered_qos_profiles, v)
                } else {
                    Yaml::str(profiles_to_string(&t.topic.offered_qos_profiles, v))
                };
                let mut tm = vec![
                    ("name", Yaml::str(&t.topic.name)),
                    ("type", Yaml::str(&t.topic.type_name)),
                    (
                        "serialization_format",
                        Yaml::str(&t.topic.serialization_format),
                    ),
                    ("offered_qos_profiles", qos),
                ];
                if v >= 7 {
                    tm.push((
                        "type_description_hash",
                        Yaml::str(&t.topic.type_description_hash),
                    ));
                }
                Yaml::map(vec![
                    ("topic_metadata", Yaml::map(tm)),
                    ("message_count", Yaml::int(t.message_count as i128)),
                ])
            })
            .collect();
        let files = self
            .files
            .iter()
            .map(|f| {
                Yaml::map(vec![
                    ("path", Yaml::str(&f.path)),
                    ("starting_time", start(f.starting_time_ns)),
                    ("duration", dur(f.duration_ns)),
                    ("message_count", Yaml::int(f.message_count as i128)),
                ])
            })
            .collect();
        let custom = if self.custom_data.is_empty() {
            Yaml::Null
        } else {
            Yaml::Map(
                self.custom_data
                    .iter()
                    .map(|(k, v)| (k.clone(), Yaml::str(v)))
                    .collect(),
            )
        };
        // Key order of rosbag2_storage's encoder; the fields a version introduced only from it.
        let mut node = vec![
            ("version", Yaml::int(v as i128)),
            ("storage_identifier", Yaml::str(&self.storage_identifier)),
            ("duration", dur(self.duration_ns)),
            ("starting_time", start(self.starting_time_ns)),
            ("message_count", Yaml::int(self.message_count as i128)),
            ("topics_with_message_count", Yaml::Seq(topics)),
            ("compression_format", Yaml::str(&self.compression_format)),
            ("compression_mode", Yaml::str(&self.compression_mode)),
            (
                "relative_file_paths",
                Yaml::Seq(self.relative_file_paths.iter().map(Yaml::str).collect()),
            ),
        ];
        if v >= 5 {
            node.push(("files", Yaml::Seq(files)));
        }
        if v >= 6 {
            node.push(("custom_data", custom));
        }
        if v >= 8 {
            node.push(("ros_distro", Yaml::str(&self.ros_distro)));
        }
        Yaml::map(node)
    }

    /// The text of `metadata.yaml`.
    pub fn to_file_text(&self) -> String {
        Yaml::Map(vec![("rosbag2_bagfile_information".into(), self.node())]).dump()
    }

    /// The MCAP `rosbag2` metadata record's `serialized_metadata`.
    pub fn to_serialized(&self) -> String {
        self.node().dump()
    }

    /// Read `metadata.yaml` of bag directory `dir`.
    pub fn read_dir(dir: &Path) -> Result<Self, BagError> {
        let path = dir.join("metadata.yaml");
        let text = std::fs::read_to_string(&path).map_err(|e| BagError::io(&path, e))?;
        Self::parse_file_text(&text).map_err(|e| e.in_file(&path))
    }

    /// Parse the text of a `metadata.yaml`.
    pub fn parse_file_text(text: &str) -> Result<Self, BagError> {
        let doc: serde_yaml_ng::Value = serde_yaml_ng::from_str(text)
            .map_err(|e| BagError::metadata("metadata.yaml", format!("not valid YAML: {e}")))?;
        let info = doc.get("rosbag2_bagfile_information").ok_or_else(|| {
            BagError::metadata(
                "metadata.yaml",
                "no `rosbag2_bagfile_information` key: not a rosbag2 metadata file",
            )
        })?;
        Self::parse_node(info)
    }

    /// Parse a `serialized_metadata` text (the `BagMetadata` node alone).
    pub fn parse_serialized(text: &str) -> Result<Self, BagError> {
        let doc: serde_yaml_ng::Value = serde_yaml_ng::from_str(text).map_err(|e| {
            BagError::metadata("serialized_metadata", format!("not valid YAML: {e}"))
        })?;
        Self::parse_node(&doc)
    }

    fn parse_node(n: &serde_yaml_ng::Value) -> Result<Self, BagError> {
        let version = req_u64(n, "version", "version")?;
        if version == 0 || version > NEWEST_VERSION as u64 {
            return Err(BagError::metadata(
                "version",
                format!("metadata version {version} is not supported (1 to {NEWEST_VERSION})"),
            ));
        }
        let version = version as u32;
        let topics_node = n
            .get("topics_with_message_count")
            .ok_or_else(|| BagError::metadata("topics_with_message_count", "missing"))?;
        let mut topics = Vec::new();
        if let Some(seq) = topics_node.as_sequence() {
            for (i, t) in seq.iter().enumerate() {
                let what = format!("topics_with_message_count[{i}]");
                let tm = t
                    .get("topic_metadata")
                    .ok_or_else(|| BagError::metadata(&what, "no `topic_metadata`"))?;
                let name = req_str(tm, "name", &what)?;
                let qos_what = format!("offered_qos_profiles of topic {name}");
                let qos = match tm.get("offered_qos_profiles") {
                    Some(v) if version >= 4 => parse_profiles(v, &qos_what)?,
                    _ => Vec::new(),
                };
                topics.push(TopicInformation {
                    topic: TopicMetadata {
                        type_name: req_str(tm, "type", &what)?,
                        serialization_format: req_str(tm, "serialization_format", &what)?,
                        offered_qos_profiles: qos,
                        type_description_hash: opt_str(tm, "type_description_hash"),
                        name,
                    },
                    message_count: req_u64(t, "message_count", &what)?,
                });
            }
        } else if !topics_node.is_null() {
            return Err(BagError::metadata(
                "topics_with_message_count",
                "must be a list",
            ));
        }
        let files = match n.get("files").and_then(|f| f.as_sequence()) {
            Some(seq) => seq
                .iter()
                .enumerate()
                .map(|(i, f)| {
                    let what = format!("files[{i}]");
                    Ok(FileInformation {
                        path: req_str(f, "path", &what)?,
                        starting_time_ns: nested_u64(
                            f,
                            "starting_time",
                            "nanoseconds_since_epoch",
                            &what,
                        )?,
                        duration_ns: nested_u64(f, "duration", "nanoseconds", &what)?,
                        message_count: req_u64(f, "message_count", &what)?,
                    })
                })
                .collect::<Result<Vec<_>, BagError>>()?,
            None => Vec::new(),
        };
        let relative_file_paths = n
            .get("relative_file_paths")
            .and_then(|v| v.as_sequence())
            .ok_or_else(|| BagError::metadata("relative_file_paths", "missing or not a list"))?
            .iter()
            .map(|p| {
                p.as_str().map(str::to_string).ok_or_else(|| {
                    BagError::metadata("relative_file_paths", "entries must be strings")
                })
            })
            .collect::<Result<Vec<_>, _>>()?;
        let custom_data = match n.get("custom_data").and_then(|c| c.as_mapping()) {
            Some(m) => m
                .iter()
                .map(|(k, v)| {
                    (
                        scalar_text(k).unwrap_or_default(),
                        scalar_text(v).unwrap_or_default(),
                    )
                })
                .collect(),
            None => BTreeMap::new(),
        };
        Ok(Self {
            version,
            storage_identifier: req_str(n, "storage_identifier", "storage_identifier")?,
            duration_ns: nested_u64(n, "duration", "nanoseconds", "duration")?,
            starting_time_ns: nested_u64(
                n,
                "starting_time",
                "nanoseconds_since_epoch",
                "starting_time",
            )?,
            message_count: req_u64(n, "message_count", "message_count")?,
            topics,
            compression_format: opt_str(n, "compression_format"),
            compression_mode: opt_str(n, "compression_mode"),
            relative_file_paths,
            files,
            custom_data,
            ros_distro: opt_str(n, "ros_distro"),
        })
    }
}

fn scalar_text(v: &serde_yaml_ng::Value) -> Option<String> {
    match v {
        serde_yaml_ng::Value::String(s) => Some(s.clone()),
        serde_yaml_ng::Value::Number(n) => Some(n.to_string()),
        serde_yaml_ng::Value::Bool(b) => Some(b.to_string()),
        _ => None,
    }
}

fn req_str(n: &serde_yaml_ng::Value, key: &str, what: &str) -> Result<String, BagError> {
    n.get(key)
        .and_then(scalar_text)
        .ok_or_else(|| BagError::metadata(what, format!("`{key}` is missing or not a string")))
}

fn opt_str(n: &serde_yaml_ng::Value, key: &str) -> String {
    n.get(key).and_then(scalar_text).unwrap_or_default()
}

fn req_u64(n: &serde_yaml_ng::Value, key: &str, what: &str) -> Result<u64, BagError> {
    n.get(key).and_then(|v| v.as_u64()).ok_or_else(|| {
        BagError::metadata(
            what,
            format!("`{key}` is missing or not a non-negative integer"),
        )
    })
}

fn nested_u64(n: &serde_yaml_ng::Value, key: &str, sub: &str, what: &str) -> Result<u64, BagError> {
    n.get(key)
        .and_then(|v| v.get(sub))
        .and_then(|v| v.as_u64())
        .ok_or_else(|| {
            BagError::metadata(
                what,
                format!("`{key}.{sub}` is missing or not a non-negative integer"),
            )
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> BagMetadata {
        let mut m = BagMetadata::new_mcap("run_0.mcap");
        m.starting_time_ns = 1_700_000_000_000_000_000;
        m.duration_ns = 160_000_000;
        m.message_count = 3;
        m.files[0].starting_time_ns = m.starting_time_ns;
        m.files[0].duration_ns = m.duration_ns;
        m.files[0].message_count = 3;
        m.topics.push(TopicInformation {
            topic: TopicMetadata {
                name: "/cap_pose".into(),
                type_name: "geometry_msgs/msg/PoseStamped".into(),
                serialization_format: "cdr".into(),
                offered_qos_profiles: vec![QosProfile::default_reliable()],
                type_description_hash: "RIHS01_abc".into(),
            },
            message_count: 3,
        });
        m
    }

    #[test]
    fn round_trips_and_keeps_jazzy_layout() {
        let m = sample();
        let text = m.to_file_text();
        assert!(text.starts_with("rosbag2_bagfile_information:\n  version: 9\n  storage_identifier: mcap\n  duration:\n    nanoseconds: 160000000\n"), "{text}");
        assert!(text.contains("        offered_qos_profiles:\n          - history: keep_last\n            depth: 10\n"), "{text}");
        assert!(
            text.ends_with("  custom_data: ~\n  ros_distro: jazzy"),
            "{text}"
        );
        assert_eq!(BagMetadata::parse_file_text(&text).unwrap(), m);
        assert_eq!(
            BagMetadata::parse_serialized(&m.to_serialized()).unwrap(),
            m
        );
    }

    #[test]
    fn reads_a_humble_v5_file() {
        // From rosbag2's humble branch, rosbag2_tests/resources/cdr_test/metadata.yaml (version 4
        // there; the shape of version 5 adds `files`).
        let text = "rosbag2_bagfile_information:\n  version: 5\n  storage_identifier: sqlite3\n  relative_file_paths:\n    - cdr_test_0.db3\n  duration:\n    nanoseconds: 151137181\n  starting_time:\n    nanoseconds_since_epoch: 1586406456763032325\n  message_count: 7\n  topics_with_message_count:\n    - topic_metadata:\n        name: /test_topic\n        type: test_msgs/msg/BasicTypes\n        serialization_format: cdr\n        offered_qos_profiles: \"- history: 3\\n  depth: 0\\n  reliability: 1\\n  durability: 2\\n  deadline:\\n    sec: 0\\n    nsec: 0\\n  lifespan:\\n    sec: 0\\n    nsec: 0\\n  liveliness: 1\\n  liveliness_lease_duration:\\n    sec: 0\\n    nsec: 0\\n  avoid_ros_namespace_conventions: false\"\n      message_count: 3\n  compression_format: \"\"\n  compression_mode: \"\"";
        let m = BagMetadata::parse_file_text(text).unwrap();
        assert_eq!(m.version, 5);
        assert_eq!(m.storage_identifier, "sqlite3");
        assert_eq!(m.topics[0].topic.offered_qos_profiles.len(), 1);
        assert_eq!(m.topics[0].topic.type_description_hash, "");
    }

    #[test]
    fn newer_version_is_refused_by_name() {
        let text = sample().to_file_text().replace("version: 9", "version: 10");
        let e = BagMetadata::parse_file_text(&text).unwrap_err().to_string();
        assert!(e.contains("version 10"), "{e}");
    }
}
