//! Writing a bag as ROS 2 Humble's `ros2 bag record` does by default: a directory `NAME/` with
//! `metadata.yaml` version 5 (QoS profiles as a string of rmw enum integers, no type hashes) and
//! `NAME_0.db3`, a sqlite3 database with Humble's schema (version 3: tables `schema`,
//! `metadata`, `topics` with `offered_qos_profiles`, `messages`, and index `timestamp_idx`, as
//! `rosbag2_storage_default_plugins/sqlite/sqlite_storage.cpp` creates them). Used to make the
//! Humble-era test inputs; nosecap writes Jazzy MCAP bags otherwise.

use super::metadata::{BagMetadata, FileInformation, TopicInformation, TopicMetadata, NO_START_NS};
use super::qos::profiles_to_string;
use super::writer::BagSummary;
use super::{BagError, TopicSpec};
use std::path::{Path, PathBuf};

/// Humble's `BagMetadata::version`.
pub const HUMBLE_METADATA_VERSION: u32 = 5;
/// Humble's sqlite3 schema version.
pub const HUMBLE_DB_SCHEMA_VERSION: i64 = 3;
/// Rows written per transaction.
const BATCH: u64 = 10_000;

/// A Humble sqlite3 bag being written.
pub struct HumbleWriter {
    dir: PathBuf,
    file: PathBuf,
    conn: rusqlite::Connection,
    topics: Vec<(TopicSpec, u64)>,
    range: Option<(u64, u64)>,
    pending: u64,
}

impl HumbleWriter {
    /// Create bag directory `dir` (which must not exist) with `topics` (ids 1.. in order).
    pub fn create(dir: &Path, topics: &[TopicSpec]) -> Result<Self, BagError> {
        if dir.exists() {
            return Err(BagError::invalid(
                dir,
                "already exists; a bag is written into a new directory",
            ));
        }
        std::fs::create_dir_all(dir).map_err(|e| BagError::io(dir, e))?;
        let base = dir
            .file_name()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "bag".into());
        let file = dir.join(format!("{base}_0.db3"));
        let e = |file: &Path| {
            let file = file.to_path_buf();
            move |e: rusqlite::Error| BagError::Sqlite {
                path: file.clone(),
                message: e.to_string(),
            }
        };
        let conn = rusqlite::Connection::open(&file).map_err(e(&file))?;
        conn.execute_batch(
            "CREATE TABLE schema(schema_version INTEGER PRIMARY KEY,ros_distro TEXT NOT NULL);\
             CREATE TABLE metadata(id INTEGER PRIMARY KEY,metadata_version INTEGER NOT NULL,metadata TEXT NOT NULL);\
             CREATE TABLE topics(id INTEGER PRIMARY KEY,name TEXT NOT NULL,type TEXT NOT NULL,serialization_format TEXT NOT NULL,offered_qos_profiles TEXT NOT NULL);\
             CREATE TABLE messages(id INTEGER PRIMARY KEY,topic_id INTEGER NOT NULL,timestamp INTEGER NOT NULL, data BLOB NOT NULL);\
             CREATE INDEX timestamp_idx ON messages (timestamp ASC);",
        )
        .map_err(e(&file))?;
        conn.execute(
            "INSERT INTO schema (schema_version, ros_distro) VALUES (?, ?)",
            rusqlite::params![HUMBLE_DB_SCHEMA_VERSION, "humble"],
        )
        .map_err(e(&file))?;
        for (i, t) in topics.iter().enumerate() {
            conn.execute(
                "INSERT INTO topics (id, name, type, serialization_format, offered_qos_profiles) VALUES (?, ?, ?, ?, ?)",
                rusqlite::params![
                    i as i64 + 1,
                    t.name,
                    t.type_name,
                    "cdr",
                    profiles_to_string(&t.qos, 8)
                ],
            )
            .map_err(e(&file))?;
        }
        conn.execute_batch("BEGIN TRANSACTION;").map_err(e(&file))?;
        Ok(Self {
            dir: dir.to_path_buf(),
            file,
            conn,
            topics: topics.iter().map(|t| (t.clone(), 0)).collect(),
            range: None,
            pending: 0,
        })
    }

    fn err(&self) -> impl Fn(rusqlite::Error) -> BagError + '_ {
        move |e| BagError::Sqlite {
            path: self.file.clone(),
            message: e.to_string(),
        }
    }

    /// Write one message on topic index `topic` (0-based) at receive time `t_ns`.
    pub fn write(&mut self, topic: usize, t_ns: u64, data: &[u8]) -> Result<(), BagError> {
        if topic >= self.topics.len() {
            return Err(BagError::invalid(&self.file, format!("no topic {topic}")));
        }
        self.conn
            .prepare_cached("INSERT INTO messages (timestamp, topic_id, data) VALUES (?, ?, ?)")
            .and_then(|mut st| st.execute(rusqlite::params![t_ns as i64, topic as i64 + 1, data]))
            .map_err(self.err())?;
        self.topics[topic].1 += 1;
        self.range = Some(
            self.range
                .map_or((t_ns, t_ns), |(a, b)| (a.min(t_ns), b.max(t_ns))),
        );
        self.pending += 1;
        if self.pending >= BATCH {
            self.pending = 0;
            self.conn
                .execute_batch("COMMIT; BEGIN TRANSACTION;")
                .map_err(self.err())?;
        }
        Ok(())
    }

    /// Commit and write `metadata.yaml` (version 5).
    pub fn finish(self) -> Result<BagSummary, BagError> {
        self.conn.execute_batch("COMMIT;").map_err(self.err())?;
        let name = self
            .file
            .file_name()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default();
        let count: u64 = self.topics.iter().map(|t| t.1).sum();
        let (start, dur) = self.range.map_or((NO_START_NS, 0), |(a, b)| (a, b - a));
        let m = BagMetadata {
            version: HUMBLE_METADATA_VERSION,
            storage_identifier: "sqlite3".into(),
            duration_ns: dur,
            starting_time_ns: start,
            message_count: count,
            topics: self
                .topics
                .iter()
                .map(|(t, n)| TopicInformation {
                    topic: TopicMetadata {
                        name: t.name.clone(),
                        type_name: t.type_name.clone(),
                        serialization_format: "cdr".into(),
                        offered_qos_profiles: t.qos.clone(),
                        type_description_hash: String::new(),
                    },
                    message_count: *n,
                })
                .collect(),
            compression_format: String::new(),
            compression_mode: String::new(),
            relative_file_paths: vec![name.clone()],
            files: vec![FileInformation {
                path: name,
                starting_time_ns: start,
                duration_ns: dur,
                message_count: count,
            }],
            custom_data: Default::default(),
            ros_distro: String::new(),
        };
        let path = self.dir.join("metadata.yaml");
        std::fs::write(&path, m.to_file_text()).map_err(|e| BagError::io(&path, e))?;
        Ok(BagSummary {
            dir: self.dir.clone(),
            files: vec![self.file.clone()],
            message_count: count,
            topics: self
                .topics
                .iter()
                .map(|(t, n)| (t.name.clone(), *n))
                .collect(),
            time_range_ns: self.range,
        })
    }
}
