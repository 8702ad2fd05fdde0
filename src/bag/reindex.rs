//! `nosecap bag reindex DIR`: rebuild `metadata.yaml` of a bag directory from its storage
//! files, as `ros2 bag reindex` does (`rosbag2_cpp::Reindexer`): the files named
//! `<anything>_<N>.<ext>` in order of N, their topics (type, offered QoS and type hash from the
//! MCAP channels), message counts and times.
//!
//! Where this goes beyond the Jazzy reindexer: file-mode compressed files (`NAME_N.mcap.zstd`,
//! which the Reindexer's pattern skips) are taken and make the bag `compression_mode: FILE`;
//! a message-mode bag is recognised from the files' `rosbag2` records (or, without one, from
//! zstd frames where CDR should be); `files` lists every file with its own start, duration and
//! count (the Reindexer leaves it empty); the bag's duration is the last message's time minus
//! the first's (the Reindexer adds the files' durations, which counts gaps between files as
//! nothing and overlaps twice).

use super::compression::{self, CompressionMode};
use super::metadata::{
    BagMetadata, FileInformation, TopicInformation, TopicMetadata, METADATA_VERSION, NO_START_NS,
};
use super::reader::BagReader;
use super::BagError;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// What reindexing found and wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct ReindexReport {
    /// The storage files taken, in order.
    pub files: Vec<PathBuf>,
    /// The metadata written to `metadata.yaml`.
    pub metadata: BagMetadata,
    /// What could be read but looked wrong (each names its file).
    pub warnings: Vec<String>,
}

/// The split index of a storage file name `<anything>_<N>.<ext>` (optionally `.zstd` after),
/// and whether it is zstd-compressed.
pub fn storage_file_index(name: &str) -> Option<(u64, bool)> {
    let (name, zstd) = match name.strip_suffix(".zstd") {
        Some(n) => (n, true),
        None => (name, false),
    };
    let (stem, ext) = name.rsplit_once('.')?;
    if ext.is_empty() || !ext.bytes().all(|b| b.is_ascii_alphanumeric()) {
        return None;
    }
    let (head, digits) = stem.rsplit_once('_')?;
    if head.is_empty() || digits.is_empty() || !digits.bytes().all(|b| b.is_ascii_digit()) {
        return None;
    }
    Some((digits.parse().ok()?, zstd))
}

/// Rebuild `dir/metadata.yaml` from the storage files in `dir` (an existing one is replaced).
pub fn reindex(dir: &Path) -> Result<ReindexReport, BagError> {
    if !dir.is_dir() {
        return Err(BagError::invalid(
            dir,
            "not a directory: reindex rebuilds the metadata.yaml of a bag directory",
        ));
    }
    let mut found: Vec<(u64, bool, PathBuf)> = std::fs::read_dir(dir)
        .map_err(|e| BagError::io(dir, e))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_file())
        .filter_map(|p| {
            let name = p.file_name()?.to_str()?.to_string();
            let (i, z) = storage_file_index(&name)?;
            Some((i, z, p))
        })
        .collect();
    found.sort();
    if found.is_empty() {
        return Err(BagError::invalid(
            dir,
            "no storage file named <name>_<N>.<ext> (e.g. bag_0.mcap, bag_0.mcap.zstd) to reindex",
        ));
    }
    if let Some(w) = found.windows(2).find(|w| w[0].0 == w[1].0) {
        return Err(BagError::invalid(
            dir,
            format!(
                "{} and {} have the same split index {}; keep one",
                w[0].2.display(),
                w[1].2.display(),
                w[0].0
            ),
        ));
    }
    let zstd_files = found.iter().filter(|f| f.1).count();
    if zstd_files != 0 && zstd_files != found.len() {
        return Err(BagError::invalid(
            dir,
            format!(
                "{zstd_files} of {} storage files are zstd-compressed (file mode) and the others not; a bag is compressed throughout or not at all",
                found.len()
            ),
        ));
    }

    let mut warnings = Vec::new();
    let mut storage_identifier = String::new();
    let mut topics: BTreeMap<String, TopicInformation> = BTreeMap::new();
    let mut files = Vec::new();
    let mut relative = Vec::new();
    let mut range: Option<(u64, u64)> = None;
    let mut message_mode = false;
    let mut latest_start: Option<u64> = None;
    let mut custom_data = BTreeMap::new();
    let mut ros_distro = String::new();
    for (_, zstd, path) in &found {
        let mut r = BagReader::open(path)?;
        warnings.extend(r.warnings().iter().cloned());
        let kind = r.kind().identifier();
        if storage_identifier.is_empty() {
            storage_identifier = kind.to_string();
        } else if storage_identifier != kind {
            return Err(BagError::invalid(
                path,
                format!("is {kind} storage, the files before it {storage_identifier}"),
            ));
        }
        let file_range = r.time_range_ns()?;
        let record = r.metadata().cloned();
        if let Some(m) = &record {
            if CompressionMode::from_metadata(&m.compression_mode) == Some(CompressionMode::Message)
            {
                message_mode = true;
            }
            let start = file_range.map(|x| x.0).unwrap_or(0);
            if latest_start.is_none_or(|s| start >= s) {
                latest_start = Some(start);
                if !m.custom_data.is_empty() {
                    custom_data = m.custom_data.clone();
                }
                if !m.ros_distro.is_empty() {
                    ros_distro = m.ros_distro.clone();
                }
            }
        }
        if record.is_none() && !message_mode {
            // No record to say so: message mode shows as zstd frames where CDR should be.
            if let Some(Ok(m)) = r.messages().next() {
                message_mode = m.data.starts_with(&compression::ZSTD_MAGIC);
            }
        }
        let count = r.message_count();
        for t in r.topics() {
            let e = topics
                .entry(t.name.clone())
                .or_insert_with(|| TopicInformation {
                    topic: TopicMetadata {
                        name: t.name.clone(),
                        type_name: t.type_name.clone(),
                        serialization_format: t.serialization_format.clone(),
                        offered_qos_profiles: t.qos.clone(),
                        type_description_hash: t.type_hash.clone(),
                    },
                    message_count: 0,
                });
            e.message_count += t.message_count;
            if e.topic.type_name.is_empty() {
                e.topic.type_name = t.type_name.clone();
            } else if !t.type_name.is_empty() && e.topic.type_name != t.type_name {
                warnings.push(format!(
                    "{}: topic {} has type {} here and {} in an earlier file; kept the first",
                    path.display(),
                    t.name,
                    t.type_name,
                    e.topic.type_name
                ));
            }
            if e.topic.offered_qos_profiles.is_empty() {
                e.topic.offered_qos_profiles = t.qos.clone();
            }
            if e.topic.type_description_hash.is_empty() {
                e.topic.type_description_hash = t.type_hash.clone();
            }
        }
        let name = path
            .file_name()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        let own = if *zstd {
            name.strip_suffix(".zstd").unwrap_or(&name).to_string()
        } else {
            name.clone()
        };
        let (start, duration) = match file_range {
            Some((a, b)) => {
                range = Some(match range {
                    None => (a, b),
                    Some((x, y)) => (x.min(a), y.max(b)),
                });
                (a, b - a)
            }
            None => (NO_START_NS, 0),
        };
        files.push(FileInformation {
            path: own,
            starting_time_ns: start,
            duration_ns: duration,
            message_count: count,
        });
        relative.push(name);
    }
    let mode = if zstd_files > 0 {
        CompressionMode::File
    } else if message_mode {
        CompressionMode::Message
    } else {
        CompressionMode::None
    };
    let topics: Vec<TopicInformation> = topics.into_values().collect();
    let metadata = BagMetadata {
        version: METADATA_VERSION,
        storage_identifier,
        duration_ns: range.map(|(a, b)| b - a).unwrap_or(0),
        starting_time_ns: range.map(|(a, _)| a).unwrap_or(NO_START_NS),
        message_count: topics.iter().map(|t| t.message_count).sum(),
        topics,
        compression_format: if mode == CompressionMode::None {
            String::new()
        } else {
            compression::FORMAT_ZSTD.into()
        },
        compression_mode: mode.metadata_value().into(),
        relative_file_paths: relative,
        files,
        custom_data,
        ros_distro,
    };
    let path = dir.join("metadata.yaml");
    let tmp = dir.join(".metadata.yaml.tmp");
    std::fs::write(&tmp, metadata.to_file_text()).map_err(|e| BagError::io(&tmp, e))?;
    std::fs::rename(&tmp, &path).map_err(|e| BagError::io(&path, e))?;
    Ok(ReindexReport {
        files: found.into_iter().map(|f| f.2).collect(),
        metadata,
        warnings,
    })
}

#[cfg(test)]
mod tests {
    use super::storage_file_index;

    #[test]
    fn storage_file_names_as_the_reindexer_matches_them() {
        assert_eq!(storage_file_index("bag_0.mcap"), Some((0, false)));
        assert_eq!(storage_file_index("my_bag_12.db3"), Some((12, false)));
        assert_eq!(storage_file_index("bag_3.mcap.zstd"), Some((3, true)));
        for bad in [
            "metadata.yaml",
            "bag.mcap",
            "_0.mcap",
            "bag_x.mcap",
            "bag_0.",
            "bag_0",
            ".metadata.yaml.tmp",
        ] {
            assert_eq!(storage_file_index(bad), None, "{bad}");
        }
    }
}
