//! Reading rosbag2 bags: a bag directory (`metadata.yaml` and its storage files), a bare
//! `.mcap` file, or a bare `.db3` file (the sqlite3 storage, Humble's default, schema versions
//! 2 to 4). Messages stream in log-time order with memory bounded by one chunk (MCAP) or one
//! page of rows (sqlite3), whatever the bag's length. Split bags are read file after file;
//! rosbag2's zstd compression is undone as [`super::compression`] describes (a file-mode file,
//! recognised by its zstd magic, is decompressed into an unlinked temporary file first).
//!
//! Bad input never panics: an empty, truncated (no footer) or corrupt file, a metadata file that
//! does not parse, or storage that disagrees with `metadata.yaml` is an error naming the file,
//! or a warning (see [`BagReader::warnings`]) where reading can go on.

use super::compression::{self, CompressionMode};
use super::metadata::BagMetadata;
use super::qos::{parse_profiles_str, QosProfile};
use super::{mcap_error_text, BagError};
use mcap::sans_io::indexed_reader::{IndexedReadEvent, IndexedReader, IndexedReaderOptions};
use mcap::sans_io::linear_reader::{LinearReadEvent, LinearReader};
use mcap::sans_io::summary_reader::{SummaryReadEvent, SummaryReader, SummaryReaderOptions};
use std::collections::HashMap;
use std::fs::File;
use std::io::{Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};

const MCAP_MAGIC: &[u8] = b"\x89MCAP0\r\n";
const SQLITE_MAGIC: &[u8] = b"SQLite format 3\0";
/// Rows fetched from sqlite3 per query.
const SQLITE_PAGE: i64 = 4096;

/// Which storage a file uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StorageKind {
    Mcap,
    Sqlite3,
}

impl StorageKind {
    /// rosbag2's storage identifier.
    pub fn identifier(self) -> &'static str {
        match self {
            StorageKind::Mcap => "mcap",
            StorageKind::Sqlite3 => "sqlite3",
        }
    }
}

/// A topic of the bag.
#[derive(Debug, Clone, PartialEq)]
pub struct TopicInfo {
    pub name: String,
    /// `pkg/msg/Type`.
    pub type_name: String,
    /// `cdr` for every bag this reads.
    pub serialization_format: String,
    pub qos: Vec<QosProfile>,
    /// `RIHS01_<hex>` or empty.
    pub type_hash: String,
    /// Schema encoding and text when the storage carries one (MCAP; sqlite3 from Jazzy on).
    pub schema: Option<(String, String)>,
    pub message_count: u64,
}

/// One message: the index of its topic in [`BagReader::topics`], its times and its CDR bytes.
#[derive(Debug, Clone, PartialEq)]
pub struct BagMessage {
    pub topic: usize,
    /// Receive time, ns.
    pub log_time_ns: u64,
    /// Send time, ns (the receive time for sqlite3, which stores only one).
    pub publish_time_ns: u64,
    pub data: Vec<u8>,
}

struct McapStorage {
    path: PathBuf,
    /// The storage file, or the decompressed copy of a file-mode one.
    file: File,
    summary: mcap::Summary,
    channel_topic: HashMap<u16, usize>,
}

struct SqliteStorage {
    path: PathBuf,
    conn: rusqlite::Connection,
    id_topic: HashMap<i64, usize>,
    /// The decompressed copy of a file-mode database (removed when dropped).
    _decompressed: Option<tempfile::TempPath>,
}

enum Storage {
    Mcap(McapStorage),
    Sqlite(SqliteStorage),
}

/// An open bag.
pub struct BagReader {
    path: PathBuf,
    kind: StorageKind,
    metadata: Option<BagMetadata>,
    topics: Vec<TopicInfo>,
    storages: Vec<Storage>,
    /// rosbag2 compression (message mode: each message is a zstd frame).
    compression: CompressionMode,
    warnings: Vec<String>,
}

impl std::fmt::Debug for BagReader {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("BagReader")
            .field("path", &self.path)
            .field("kind", &self.kind)
            .field("topics", &self.topics)
            .finish()
    }
}

/// The storage kind of the file open as `f` (`path` names it in errors).
fn sniff(f: &mut File, path: &Path) -> Result<StorageKind, BagError> {
    let len = f.metadata().map_err(|e| BagError::io(path, e))?.len();
    if len == 0 {
        return Err(BagError::Empty {
            path: path.to_path_buf(),
        });
    }
    let mut head = [0u8; 16];
    let n = read_up_to(f, &mut head).map_err(|e| BagError::io(path, e))?;
    f.seek(SeekFrom::Start(0))
        .map_err(|e| BagError::io(path, e))?;
    let head = &head[..n];
    if head.starts_with(MCAP_MAGIC) {
        Ok(StorageKind::Mcap)
    } else if head.starts_with(SQLITE_MAGIC) {
        Ok(StorageKind::Sqlite3)
    } else if MCAP_MAGIC.starts_with(head) {
        Err(BagError::Truncated {
            path: path.to_path_buf(),
        })
    } else {
        Err(BagError::format(
            path,
            "neither an MCAP file (no MCAP magic) nor a sqlite3 database: not a rosbag2 storage file",
        ))
    }
}

fn read_up_to(f: &mut File, buf: &mut [u8]) -> std::io::Result<usize> {
    let mut n = 0;
    while n < buf.len() {
        match f.read(&mut buf[n..])? {
            0 => break,
            k => n += k,
        }
    }
    Ok(n)
}

impl BagReader {
    /// Open a bag directory, a `.mcap` file or a `.db3` file.
    pub fn open(path: &Path) -> Result<Self, BagError> {
        let meta = std::fs::metadata(path).map_err(|e| BagError::io(path, e))?;
        let mut warnings = Vec::new();
        let (metadata, files) = if meta.is_dir() {
            if path.join("metadata.yaml").exists() {
                let m = BagMetadata::read_dir(path)?;
                if m.relative_file_paths.is_empty() {
                    return Err(BagError::invalid(
                        &path.join("metadata.yaml"),
                        "relative_file_paths is empty: the bag names no storage file",
                    ));
                }
                if let Err(e) =
                    CompressionMode::of_metadata(&m.compression_mode, &m.compression_format)
                {
                    return Err(BagError::invalid(&path.join("metadata.yaml"), e));
                }
                let files = m
                    .relative_file_paths
                    .iter()
                    .map(|p| {
                        // rosbag2 before Iron stored paths with the bag directory in front.
                        let name = Path::new(p).file_name().map(PathBuf::from);
                        let direct = path.join(p);
                        match name {
                            Some(n) if !direct.exists() => path.join(n),
                            _ => direct,
                        }
                    })
                    .collect::<Vec<_>>();
                if let Some(missing) = files.iter().find(|f| !f.exists()) {
                    return Err(BagError::invalid(
                        &path.join("metadata.yaml"),
                        format!(
                            "names storage file {} which does not exist",
                            missing.display()
                        ),
                    ));
                }
                (Some(m), files)
            } else {
                let mut found: Vec<PathBuf> = std::fs::read_dir(path)
                    .map_err(|e| BagError::io(path, e))?
                    .filter_map(|e| e.ok().map(|e| e.path()))
                    .filter(|p| {
                        let name = p.file_name().and_then(|e| e.to_str()).unwrap_or("");
                        [".mcap", ".db3", ".mcap.zstd", ".db3.zstd"]
                            .iter()
                            .any(|x| name.ends_with(x))
                    })
                    .collect();
                found.sort();
                if found.is_empty() {
                    return Err(BagError::invalid(
                        path,
                        "not a bag: no metadata.yaml and no .mcap or .db3 file (compressed or not)",
                    ));
                }
                warnings.push(format!(
                    "{}: no metadata.yaml; reading {} directly",
                    path.display(),
                    found
                        .iter()
                        .map(|p| p.display().to_string())
                        .collect::<Vec<_>>()
                        .join(", ")
                ));
                (None, found)
            }
        } else {
            (None, vec![path.to_path_buf()])
        };

        let mut reader = BagReader {
            path: path.to_path_buf(),
            kind: StorageKind::Mcap,
            metadata,
            topics: Vec::new(),
            storages: Vec::new(),
            compression: CompressionMode::None,
            warnings,
        };
        for (i, f) in files.iter().enumerate() {
            let mut file = File::open(f).map_err(|e| BagError::io(f, e))?;
            let mut head = [0u8; 4];
            let n = read_up_to(&mut file, &mut head).map_err(|e| BagError::io(f, e))?;
            let mut decompressed = None;
            if head[..n] == compression::ZSTD_MAGIC {
                // A file-mode storage file.
                file = compression::decompress_file(f)?;
            } else {
                file.seek(SeekFrom::Start(0))
                    .map_err(|e| BagError::io(f, e))?;
            }
            let kind = sniff(&mut file, f)?;
            if i == 0 {
                reader.kind = kind;
            } else if kind != reader.kind {
                return Err(BagError::invalid(
                    f,
                    "storage files of one bag mix MCAP and sqlite3",
                ));
            }
            let storage = match kind {
                StorageKind::Mcap => Storage::Mcap(reader.open_mcap(f, file)?),
                StorageKind::Sqlite3 => {
                    let real = if head[..n] == compression::ZSTD_MAGIC {
                        // sqlite3 opens files by name: the copy gets one.
                        let tmp = tempfile::NamedTempFile::new().map_err(|e| {
                            BagError::invalid(f, format!("no temporary file ({e})"))
                        })?;
                        let mut out = tmp.reopen().map_err(|e| BagError::io(f, e))?;
                        std::io::copy(&mut file, &mut out).map_err(|e| BagError::io(f, e))?;
                        decompressed = Some(tmp.into_temp_path());
                        decompressed.as_deref().map(Path::to_path_buf)
                    } else {
                        None
                    };
                    drop(file);
                    let mut q = reader.open_sqlite(f, real.as_deref().unwrap_or(f))?;
                    q._decompressed = decompressed;
                    Storage::Sqlite(q)
                }
            };
            reader.storages.push(storage);
        }
        if let Some(m) = &reader.metadata {
            // From metadata.yaml (checked above) or, for a bare file, its rosbag2 record.
            match CompressionMode::of_metadata(&m.compression_mode, &m.compression_format) {
                Ok(c) => reader.compression = c,
                Err(e) => return Err(BagError::invalid(path, e)),
            }
        }
        if let Some(m) = &reader.metadata {
            if m.storage_identifier != reader.kind.identifier() {
                reader.warnings.push(format!(
                    "{}: metadata.yaml says storage `{}` but the file is {}",
                    path.display(),
                    m.storage_identifier,
                    reader.kind.identifier()
                ));
            }
        }
        reader.merge_metadata();
        Ok(reader)
    }

    /// Add a topic found in storage, or return the one of that name.
    fn topic_index(&mut self, info: TopicInfo, file: &Path) -> usize {
        if let Some(i) = self.topics.iter().position(|t| t.name == info.name) {
            let have = &mut self.topics[i];
            if have.type_name != info.type_name {
                self.warnings.push(format!(
                    "{}: topic {} has type {} here and {} in an earlier file",
                    file.display(),
                    info.name,
                    info.type_name,
                    have.type_name
                ));
            }
            have.message_count += info.message_count;
            if have.schema.is_none() {
                have.schema = info.schema;
            }
            i
        } else {
            self.topics.push(info);
            self.topics.len() - 1
        }
    }

    /// `path` names the storage file, open (or decompressed) as `file`.
    fn open_mcap(&mut self, path: &Path, mut file: File) -> Result<McapStorage, BagError> {
        let size = file.metadata().map_err(|e| BagError::io(path, e))?.len();
        // A file without the closing magic was never finished.
        let mut tail = [0u8; 8];
        if size < 16 || {
            file.seek(SeekFrom::Start(size - 8))
                .map_err(|e| BagError::io(path, e))?;
            file.read_exact(&mut tail)
                .map_err(|e| BagError::io(path, e))?;
            tail != MCAP_MAGIC
        } {
            return Err(BagError::Truncated {
                path: path.to_path_buf(),
            });
        }
        file.seek(SeekFrom::Start(0))
            .map_err(|e| BagError::io(path, e))?;
        let mut sr =
            SummaryReader::new_with_options(SummaryReaderOptions::default().with_file_size(size));
        while let Some(ev) = sr.next_event() {
            let ev = ev.map_err(|e| {
                BagError::format(
                    path,
                    format!("corrupt MCAP summary: {}", mcap_error_text(&e)),
                )
            })?;
            match ev {
                SummaryReadEvent::ReadRequest(n) => {
                    let got = file.read(sr.insert(n)).map_err(|e| BagError::io(path, e))?;
                    sr.notify_read(got);
                }
                SummaryReadEvent::SeekRequest(to) => {
                    let pos = file.seek(to).map_err(|e| BagError::io(path, e))?;
                    sr.notify_seeked(pos);
                }
            }
        }
        let summary = sr.finish().ok_or_else(|| {
            BagError::format(
                path,
                "the MCAP file has no summary section (no channel list or index); `nosecap bag recover` rebuilds one",
            )
        })?;
        // The header's profile.
        let mut head = vec![0u8; 4096.min(size as usize)];
        file.seek(SeekFrom::Start(0))
            .map_err(|e| BagError::io(path, e))?;
        file.read_exact(&mut head)
            .map_err(|e| BagError::io(path, e))?;
        if let Some(profile) = header_profile(&head) {
            if profile != "ros2" {
                self.warnings.push(format!(
                    "{}: MCAP profile is `{profile}`, not `ros2`: not written by rosbag2",
                    path.display()
                ));
            }
        }
        // The rosbag2 metadata record (the last one, written at close).
        let mut serialized = None;
        for idx in summary
            .metadata_indexes
            .iter()
            .filter(|m| m.name == "rosbag2")
        {
            match read_metadata_record(&mut file, idx) {
                Ok(Some(s)) => serialized = Some(s),
                Ok(None) => {}
                Err(m) => self
                    .warnings
                    .push(format!("{}: rosbag2 metadata record: {m}", path.display())),
            }
        }
        if self.metadata.is_none() {
            if let Some(s) = serialized {
                match BagMetadata::parse_serialized(&s) {
                    Ok(m) => self.metadata = Some(m),
                    Err(e) => self.warnings.push(format!(
                        "{}: rosbag2 serialized_metadata: {e}",
                        path.display()
                    )),
                }
            }
        }
        let counts = summary
            .stats
            .as_ref()
            .map(|s| s.channel_message_counts.clone())
            .unwrap_or_default();
        let mut channels: Vec<_> = summary.channels.values().cloned().collect();
        channels.sort_by_key(|c| c.id);
        let mut channel_topic = HashMap::new();
        for ch in channels {
            if ch.message_encoding != "cdr" {
                self.warnings.push(format!(
                    "{}: topic {} has message encoding `{}`, not cdr; skipped",
                    path.display(),
                    ch.topic,
                    ch.message_encoding
                ));
                continue;
            }
            let qos = match ch.metadata.get("offered_qos_profiles") {
                Some(s) => match parse_profiles_str(
                    s,
                    &format!("offered_qos_profiles of channel {}", ch.topic),
                ) {
                    Ok(q) => q,
                    Err(e) => {
                        self.warnings.push(format!("{}: {e}", path.display()));
                        Vec::new()
                    }
                },
                None => Vec::new(),
            };
            let (type_name, schema) = match &ch.schema {
                Some(s) => (
                    s.name.clone(),
                    Some((
                        s.encoding.clone(),
                        String::from_utf8_lossy(&s.data).into_owned(),
                    )),
                ),
                None => (String::new(), None),
            };
            let info = TopicInfo {
                name: ch.topic.clone(),
                type_name,
                serialization_format: ch.message_encoding.clone(),
                qos,
                type_hash: ch
                    .metadata
                    .get("topic_type_hash")
                    .cloned()
                    .unwrap_or_default(),
                schema,
                message_count: counts.get(&ch.id).copied().unwrap_or(0),
            };
            let i = self.topic_index(info, path);
            channel_topic.insert(ch.id, i);
        }
        Ok(McapStorage {
            path: path.to_path_buf(),
            file,
            summary,
            channel_topic,
        })
    }

    /// `path` names the storage file, `real` is the database to open (the same, or the
    /// decompressed copy).
    fn open_sqlite(&mut self, path: &Path, real: &Path) -> Result<SqliteStorage, BagError> {
        use rusqlite::OpenFlags;
        let err = |e: rusqlite::Error| BagError::Sqlite {
            path: path.to_path_buf(),
            message: format!("not a readable rosbag2 sqlite3 database: {e}"),
        };
        let conn = rusqlite::Connection::open_with_flags(
            real,
            OpenFlags::SQLITE_OPEN_READ_ONLY | OpenFlags::SQLITE_OPEN_NO_MUTEX,
        )
        .map_err(err)?;
        let columns = |table: &str| -> Result<Vec<String>, BagError> {
            let mut st = conn
                .prepare(&format!("PRAGMA table_info({table})"))
                .map_err(err)?;
            let cols = st
                .query_map([], |r| r.get::<_, String>(1))
                .map_err(err)?
                .collect::<Result<Vec<_>, _>>()
                .map_err(err)?;
            Ok(cols)
        };
        let topic_cols = columns("topics")?;
        let message_cols = columns("messages")?;
        for (table, cols, need) in [
            (
                "topics",
                &topic_cols,
                &["id", "name", "type", "serialization_format"][..],
            ),
            (
                "messages",
                &message_cols,
                &["id", "topic_id", "timestamp", "data"][..],
            ),
        ] {
            if cols.is_empty() {
                return Err(BagError::Sqlite {
                    path: path.to_path_buf(),
                    message: format!("no `{table}` table: not a rosbag2 sqlite3 bag"),
                });
            }
            if let Some(c) = need.iter().find(|c| !cols.iter().any(|x| x == *c)) {
                return Err(BagError::Sqlite {
                    path: path.to_path_buf(),
                    message: format!(
                        "table `{table}` has no column `{c}`: not a rosbag2 sqlite3 bag"
                    ),
                });
            }
        }
        let has_qos = topic_cols.iter().any(|c| c == "offered_qos_profiles");
        let has_hash = topic_cols.iter().any(|c| c == "type_description_hash");
        let sql = format!(
            "SELECT id, name, type, serialization_format, {}, {} FROM topics ORDER BY id",
            if has_qos {
                "offered_qos_profiles"
            } else {
                "''"
            },
            if has_hash {
                "type_description_hash"
            } else {
                "''"
            },
        );
        let rows: Vec<(i64, String, String, String, String, String)> = {
            let mut st = conn.prepare(&sql).map_err(err)?;
            let r = st
                .query_map([], |r| {
                    Ok((
                        r.get(0)?,
                        r.get(1)?,
                        r.get(2)?,
                        r.get(3)?,
                        r.get(4)?,
                        r.get(5)?,
                    ))
                })
                .map_err(err)?
                .collect::<Result<Vec<_>, _>>()
                .map_err(err)?;
            r
        };
        let counts: HashMap<i64, u64> = {
            let mut st = conn
                .prepare("SELECT topic_id, COUNT(*) FROM messages GROUP BY topic_id")
                .map_err(err)?;
            let r = st
                .query_map([], |r| {
                    Ok((r.get::<_, i64>(0)?, r.get::<_, i64>(1)? as u64))
                })
                .map_err(err)?
                .collect::<Result<HashMap<_, _>, _>>()
                .map_err(err)?;
            r
        };
        // Jazzy's sqlite3 storage (schema 4) keeps the message definitions.
        let mut defs: HashMap<String, (String, String)> = HashMap::new();
        if !columns("message_definitions")?.is_empty() {
            let mut st = conn
                .prepare("SELECT topic_type, encoding, encoded_message_definition FROM message_definitions")
                .map_err(err)?;
            let r = st
                .query_map([], |r| {
                    Ok((
                        r.get::<_, String>(0)?,
                        r.get::<_, String>(1)?,
                        r.get::<_, String>(2)?,
                    ))
                })
                .map_err(err)?;
            for row in r {
                let (t, e, d) = row.map_err(err)?;
                if !e.is_empty() && !d.is_empty() {
                    defs.insert(t, (e, d));
                }
            }
        }
        let mut id_topic = HashMap::new();
        for (id, name, type_name, format, qos, hash) in rows {
            if format != "cdr" {
                self.warnings.push(format!(
                    "{}: topic {name} has serialization format `{format}`, not cdr; skipped",
                    path.display()
                ));
                continue;
            }
            let qos =
                match parse_profiles_str(&qos, &format!("offered_qos_profiles of topic {name}")) {
                    Ok(q) => q,
                    Err(e) => {
                        self.warnings.push(format!("{}: {e}", path.display()));
                        Vec::new()
                    }
                };
            let info = TopicInfo {
                schema: defs.get(&type_name).cloned(),
                name,
                type_name,
                serialization_format: format,
                qos,
                type_hash: hash,
                message_count: counts.get(&id).copied().unwrap_or(0),
            };
            let i = self.topic_index(info, path);
            id_topic.insert(id, i);
        }
        Ok(SqliteStorage {
            path: path.to_path_buf(),
            conn,
            id_topic,
            _decompressed: None,
        })
    }

    /// Fill in what `metadata.yaml` knows and the storage does not (QoS, hash), and warn where
    /// they disagree.
    fn merge_metadata(&mut self) {
        let Some(m) = &self.metadata else { return };
        for t in &m.topics {
            let tm = &t.topic;
            match self.topics.iter_mut().find(|x| x.name == tm.name) {
                Some(x) => {
                    if x.type_name.is_empty() {
                        x.type_name = tm.type_name.clone();
                    } else if x.type_name != tm.type_name {
                        self.warnings.push(format!(
                            "{}: metadata says topic {} is {}, the storage says {}",
                            self.path.display(),
                            tm.name,
                            tm.type_name,
                            x.type_name
                        ));
                    }
                    if x.qos.is_empty() {
                        x.qos = tm.offered_qos_profiles.clone();
                    }
                    if x.type_hash.is_empty() {
                        x.type_hash = tm.type_description_hash.clone();
                    }
                }
                None => {
                    if t.message_count > 0 {
                        self.warnings.push(format!(
                            "{}: metadata lists topic {} with {} messages, not found in storage",
                            self.path.display(),
                            tm.name,
                            t.message_count
                        ));
                    }
                }
            }
        }
    }

    /// The path opened.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The storage kind.
    pub fn kind(&self) -> StorageKind {
        self.kind
    }

    /// rosbag2 compression of the bag (messages are returned decompressed).
    pub fn compression(&self) -> CompressionMode {
        self.compression
    }

    /// The bag's metadata (`metadata.yaml`, else the MCAP `rosbag2` record), if any.
    pub fn metadata(&self) -> Option<&BagMetadata> {
        self.metadata.as_ref()
    }

    /// Topics, in storage order.
    pub fn topics(&self) -> &[TopicInfo] {
        &self.topics
    }

    /// The index of topic `name`.
    pub fn topic(&self, name: &str) -> Option<usize> {
        self.topics.iter().position(|t| t.name == name)
    }

    /// The index of topic `name`, or an error listing the topics there are.
    pub fn require_topic(&self, name: &str) -> Result<usize, BagError> {
        self.topic(name).ok_or_else(|| BagError::UnknownTopic {
            path: self.path.clone(),
            topic: name.to_string(),
            available: if self.topics.is_empty() {
                "no topic at all".into()
            } else {
                self.topics
                    .iter()
                    .map(|t| t.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            },
        })
    }

    /// Warnings found while opening (and, after iterating, while reading).
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }

    /// Total message count.
    pub fn message_count(&self) -> u64 {
        self.topics.iter().map(|t| t.message_count).sum()
    }

    /// Earliest and latest log time, ns, from the index (None without messages).
    pub fn time_range_ns(&mut self) -> Result<Option<(u64, u64)>, BagError> {
        let mut range: Option<(u64, u64)> = None;
        let mut add = |a: u64, b: u64| {
            range = Some(match range {
                None => (a, b),
                Some((x, y)) => (x.min(a), y.max(b)),
            })
        };
        for s in &self.storages {
            match s {
                Storage::Mcap(m) => {
                    if let Some(st) = &m.summary.stats {
                        if st.message_count > 0 {
                            add(st.message_start_time, st.message_end_time);
                        }
                    }
                }
                Storage::Sqlite(q) => {
                    let r: (Option<i64>, Option<i64>) = q
                        .conn
                        .query_row(
                            "SELECT MIN(timestamp), MAX(timestamp) FROM messages",
                            [],
                            |r| Ok((r.get(0)?, r.get(1)?)),
                        )
                        .map_err(|e| BagError::Sqlite {
                            path: q.path.clone(),
                            message: e.to_string(),
                        })?;
                    if let (Some(a), Some(b)) = r {
                        add(a.max(0) as u64, b.max(0) as u64);
                    }
                }
            }
        }
        Ok(range)
    }

    /// Stream every message in log-time order (file by file for split bags).
    pub fn messages(&mut self) -> Messages<'_> {
        Messages {
            reader: self,
            storage: 0,
            cursor: None,
            done: false,
        }
    }
}

fn header_profile(head: &[u8]) -> Option<String> {
    // magic(8) opcode(1)=0x01 len(8) profile(u32 len + bytes)
    let rest = head.get(8..)?;
    if *rest.first()? != 0x01 {
        return None;
    }
    let body = rest.get(9..)?;
    let n = u32::from_le_bytes(body.get(..4)?.try_into().ok()?) as usize;
    let s = body.get(4..4 + n)?;
    Some(String::from_utf8_lossy(s).into_owned())
}

fn read_metadata_record(
    file: &mut File,
    idx: &mcap::records::MetadataIndex,
) -> Result<Option<String>, String> {
    if idx.length > 64 * 1024 * 1024 || idx.length < 9 {
        return Err(format!("implausible length {}", idx.length));
    }
    let mut buf = vec![0u8; idx.length as usize];
    file.seek(SeekFrom::Start(idx.offset))
        .and_then(|_| file.read_exact(&mut buf))
        .map_err(|e| e.to_string())?;
    match mcap::parse_record(buf[0], &buf[9..]) {
        Ok(mcap::records::Record::Metadata(m)) => {
            Ok(m.metadata.get("serialized_metadata").cloned())
        }
        Ok(_) => Err("the index does not point at a metadata record".into()),
        Err(e) => Err(mcap_error_text(&e)),
    }
}

enum Cursor {
    Indexed {
        reader: Box<IndexedReader>,
        /// Chunk start offset of each compressed-data offset, to check the chunk's CRC.
        crc_of: HashMap<u64, (u64, u64)>,
        buf: Vec<u8>,
    },
    Linear {
        reader: Box<LinearReader>,
        last_time: u64,
        warned: bool,
    },
    Sqlite {
        page: std::collections::VecDeque<BagMessage>,
        after: Option<(i64, i64)>,
        exhausted: bool,
    },
}

/// The message stream of [`BagReader::messages`]. After an error it ends.
pub struct Messages<'a> {
    reader: &'a mut BagReader,
    storage: usize,
    cursor: Option<Cursor>,
    done: bool,
}

impl Iterator for Messages<'_> {
    type Item = Result<BagMessage, BagError>;

    fn next(&mut self) -> Option<Self::Item> {
        while !self.done {
            if self.storage >= self.reader.storages.len() {
                self.done = true;
                return None;
            }
            if self.cursor.is_none() {
                match self.start_cursor() {
                    Ok(c) => self.cursor = Some(c),
                    Err(e) => {
                        self.done = true;
                        return Some(Err(e));
                    }
                }
            }
            match self.step() {
                Ok(Some(m)) if self.reader.compression == CompressionMode::Message => {
                    return Some(self.decompressed(m));
                }
                Ok(Some(m)) => return Some(Ok(m)),
                Ok(None) => {
                    self.cursor = None;
                    self.storage += 1;
                }
                Err(e) => {
                    self.done = true;
                    return Some(Err(e));
                }
            }
        }
        None
    }
}

impl Messages<'_> {
    /// A message-mode message with its CDR bytes restored.
    fn decompressed(&mut self, mut m: BagMessage) -> Result<BagMessage, BagError> {
        match compression::decompress_message(&m.data) {
            Ok(d) => {
                m.data = d;
                Ok(m)
            }
            Err(e) => {
                self.done = true;
                let path = match &self.reader.storages[self.storage] {
                    Storage::Mcap(s) => &s.path,
                    Storage::Sqlite(s) => &s.path,
                };
                Err(BagError::format(
                    path,
                    format!(
                        "message on {} at {} ns (compression_mode MESSAGE): {e}",
                        self.reader.topics[m.topic].name, m.log_time_ns
                    ),
                ))
            }
        }
    }

    fn start_cursor(&mut self) -> Result<Cursor, BagError> {
        match &mut self.reader.storages[self.storage] {
            Storage::Mcap(m) => {
                let has_index = !m.summary.chunk_indexes.is_empty();
                let unindexed = m
                    .summary
                    .stats
                    .as_ref()
                    .is_some_and(|s| s.message_count > 0 && s.chunk_count == 0);
                if has_index && !unindexed {
                    let reader = IndexedReader::new_with_options(
                        &m.summary,
                        IndexedReaderOptions::new()
                            .with_order(mcap::sans_io::indexed_reader::ReadOrder::LogTime),
                    )
                    .map_err(|e| {
                        BagError::format(
                            &m.path,
                            format!("corrupt MCAP index: {}", mcap_error_text(&e)),
                        )
                    })?;
                    let crc_of = m
                        .summary
                        .chunk_indexes
                        .iter()
                        .filter_map(|c| {
                            c.compressed_data_offset()
                                .ok()
                                .map(|o| (o, (c.chunk_start_offset, c.chunk_length)))
                        })
                        .collect();
                    Ok(Cursor::Indexed {
                        reader: Box::new(reader),
                        crc_of,
                        buf: Vec::new(),
                    })
                } else {
                    m.file
                        .seek(SeekFrom::Start(0))
                        .map_err(|e| BagError::io(&m.path, e))?;
                    let size = m.file.metadata().map(|x| x.len()).unwrap_or(u64::MAX);
                    Ok(Cursor::Linear {
                        reader: Box::new(LinearReader::new_with_options(
                            mcap::sans_io::linear_reader::LinearReaderOptions::default()
                                .with_record_length_limit(size.min(usize::MAX as u64 / 2) as usize),
                        )),
                        last_time: 0,
                        warned: false,
                    })
                }
            }
            Storage::Sqlite(_) => Ok(Cursor::Sqlite {
                page: Default::default(),
                after: None,
                exhausted: false,
            }),
        }
    }

    fn step(&mut self) -> Result<Option<BagMessage>, BagError> {
        let storage = &mut self.reader.storages[self.storage];
        let warnings = &mut self.reader.warnings;
        let Some(cursor) = self.cursor.as_mut() else {
            return Ok(None);
        };
        match (storage, cursor) {
            (
                Storage::Mcap(m),
                Cursor::Indexed {
                    reader,
                    crc_of,
                    buf,
                },
            ) => loop {
                let Some(ev) = reader.next_event() else {
                    return Ok(None);
                };
                match ev.map_err(|e| {
                    BagError::format(
                        &m.path,
                        format!("corrupt MCAP chunk: {}", mcap_error_text(&e)),
                    )
                })? {
                    IndexedReadEvent::ReadChunkRequest { offset, length } => {
                        let Some(&(start, len)) = crc_of.get(&offset) else {
                            return Err(BagError::format(
                                &m.path,
                                "corrupt MCAP index: unknown chunk",
                            ));
                        };
                        read_chunk(&mut m.file, &m.path, start, len, offset, length, buf)?;
                        let data_at = (offset - start) as usize;
                        reader
                            .insert_chunk_record_data(offset, &buf[data_at..data_at + length])
                            .map_err(|e| {
                                BagError::format(
                                    &m.path,
                                    format!(
                                        "corrupt MCAP chunk at byte {start}: {}",
                                        mcap_error_text(&e)
                                    ),
                                )
                            })?;
                    }
                    IndexedReadEvent::Message { header, data } => {
                        let Some(&topic) = m.channel_topic.get(&header.channel_id) else {
                            continue;
                        };
                        return Ok(Some(BagMessage {
                            topic,
                            log_time_ns: header.log_time,
                            publish_time_ns: header.publish_time,
                            data: data.to_vec(),
                        }));
                    }
                }
            },
            (
                Storage::Mcap(m),
                Cursor::Linear {
                    reader,
                    last_time,
                    warned,
                },
            ) => loop {
                let Some(ev) = reader.next_event() else {
                    return Ok(None);
                };
                match ev.map_err(|e| {
                    BagError::format(
                        &m.path,
                        format!("corrupt MCAP data: {}", mcap_error_text(&e)),
                    )
                })? {
                    LinearReadEvent::ReadRequest(n) => {
                        let got = m
                            .file
                            .read(reader.insert(n))
                            .map_err(|e| BagError::io(&m.path, e))?;
                        reader.notify_read(got);
                    }
                    LinearReadEvent::Record { opcode, data } => {
                        if opcode != mcap::records::op::MESSAGE {
                            continue;
                        }
                        let rec = mcap::parse_record(opcode, data).map_err(|e| {
                            BagError::format(
                                &m.path,
                                format!("corrupt MCAP message: {}", mcap_error_text(&e)),
                            )
                        })?;
                        if let mcap::records::Record::Message { header, data } = rec {
                            let Some(&topic) = m.channel_topic.get(&header.channel_id) else {
                                continue;
                            };
                            if header.log_time < *last_time && !*warned {
                                *warned = true;
                                warnings.push(format!(
                                    "{}: messages of this unindexed MCAP are not in time order; read in file order",
                                    m.path.display()
                                ));
                            }
                            *last_time = header.log_time;
                            return Ok(Some(BagMessage {
                                topic,
                                log_time_ns: header.log_time,
                                publish_time_ns: header.publish_time,
                                data: data.into_owned(),
                            }));
                        }
                    }
                }
            },
            (
                Storage::Sqlite(q),
                Cursor::Sqlite {
                    page,
                    after,
                    exhausted,
                },
            ) => loop {
                if let Some(m) = page.pop_front() {
                    return Ok(Some(m));
                }
                if *exhausted {
                    return Ok(None);
                }
                let err = |e: rusqlite::Error| BagError::Sqlite {
                    path: q.path.clone(),
                    message: format!("reading messages: {e}"),
                };
                let (t0, id0) = after.unwrap_or((i64::MIN, i64::MIN));
                let mut st = q
                    .conn
                    .prepare_cached(
                        "SELECT id, topic_id, timestamp, data FROM messages \
                         WHERE timestamp > ?1 OR (timestamp = ?1 AND id > ?2) \
                         ORDER BY timestamp, id LIMIT ?3",
                    )
                    .map_err(err)?;
                let mut rows = st
                    .query(rusqlite::params![t0, id0, SQLITE_PAGE])
                    .map_err(err)?;
                let mut n = 0;
                while let Some(r) = rows.next().map_err(err)? {
                    n += 1;
                    let id: i64 = r.get(0).map_err(err)?;
                    let topic_id: i64 = r.get(1).map_err(err)?;
                    let t: i64 = r.get(2).map_err(err)?;
                    *after = Some((t, id));
                    let Some(&topic) = q.id_topic.get(&topic_id) else {
                        continue;
                    };
                    let data: Vec<u8> = r.get(3).map_err(err)?;
                    page.push_back(BagMessage {
                        topic,
                        log_time_ns: t.max(0) as u64,
                        publish_time_ns: t.max(0) as u64,
                        data,
                    });
                }
                if n < SQLITE_PAGE {
                    *exhausted = true;
                }
            },
            _ => Ok(None),
        }
    }
}

/// Read a whole chunk record into `buf` and check its CRC (when the writer stored one and the
/// chunk is uncompressed; compressed chunks are checked by their decompressor).
fn read_chunk(
    file: &mut File,
    path: &Path,
    start: u64,
    len: u64,
    data_offset: u64,
    data_len: usize,
    buf: &mut Vec<u8>,
) -> Result<(), BagError> {
    if len > 1 << 32 || data_offset < start || data_offset - start + data_len as u64 > len {
        return Err(BagError::format(
            path,
            format!("corrupt MCAP index: chunk at byte {start} has length {len}"),
        ));
    }
    buf.resize(len as usize, 0);
    file.seek(SeekFrom::Start(start))
        .and_then(|_| file.read_exact(buf))
        .map_err(|e| {
            if e.kind() == std::io::ErrorKind::UnexpectedEof {
                BagError::format(
                    path,
                    format!("the chunk at byte {start} runs past the end of the file"),
                )
            } else {
                BagError::io(path, e)
            }
        })?;
    if buf.len() < 41 || buf[0] != mcap::records::op::CHUNK {
        return Err(BagError::format(
            path,
            format!("corrupt MCAP index: no chunk at byte {start}"),
        ));
    }
    // opcode(1) len(8) start(8) end(8) uncompressed_size(8) crc(4) compression(4+n)
    let crc = u32::from_le_bytes(buf[33..37].try_into().unwrap_or_default());
    let clen = u32::from_le_bytes(buf[37..41].try_into().unwrap_or_default()) as usize;
    let uncompressed = clen == 0;
    if crc != 0 && uncompressed {
        let at = (data_offset - start) as usize;
        let got = crc32fast::hash(&buf[at..at + data_len]);
        if got != crc {
            return Err(BagError::format(
                path,
                format!(
                    "corrupt MCAP chunk at byte {start}: CRC {got:08x}, the chunk says {crc:08x}"
                ),
            ));
        }
    }
    Ok(())
}
