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
//!
//! Owns: finding a bag's storage files, recognising their format, merging their topics with
//! `metadata.yaml`, and the one message stream ([`Messages`]) over every file. Each storage
//! format is read by its own module behind one `Storage` and one `Cursor` enum: `mcap`
//! (`rosbag2_storage_mcap`) and `sqlite3` (`rosbag2_storage_sqlite3`).

mod mcap;
mod sqlite3;

use self::mcap::{McapCursor, McapStorage};
use self::sqlite3::{SqliteCursor, SqliteStorage};
use super::compression::{self, CompressionMode};
use super::metadata::BagMetadata;
use super::qos::QosProfile;
use super::BagError;
use std::fs::File;
use std::io::{Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};

const MCAP_MAGIC: &[u8] = b"\x89MCAP0\r\n";
const SQLITE_MAGIC: &[u8] = b"SQLite format 3\0";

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

/// One open storage file of a bag, of either format.
enum Storage {
    Mcap(McapStorage),
    Sqlite(SqliteStorage),
}

/// Where a read of one storage file is; it belongs to the [`Storage`] of the same format.
enum Cursor {
    Mcap(McapCursor),
    Sqlite(SqliteCursor),
}

impl Storage {
    /// The storage file's path.
    fn path(&self) -> &Path {
        match self {
            Storage::Mcap(s) => &s.path,
            Storage::Sqlite(s) => &s.path,
        }
    }

    /// Earliest and latest log time, ns (None without messages).
    fn time_range_ns(&self) -> Result<Option<(u64, u64)>, BagError> {
        match self {
            Storage::Mcap(s) => Ok(s.time_range_ns()),
            Storage::Sqlite(s) => s.time_range_ns(),
        }
    }

    /// A cursor at the file's first message.
    fn cursor(&mut self) -> Result<Cursor, BagError> {
        match self {
            Storage::Mcap(s) => s.cursor().map(Cursor::Mcap),
            Storage::Sqlite(_) => Ok(Cursor::Sqlite(SqliteCursor::default())),
        }
    }

    /// The next message of the file at `cursor`, None at its end.
    fn next(
        &mut self,
        cursor: &mut Cursor,
        warnings: &mut Vec<String>,
    ) -> Result<Option<BagMessage>, BagError> {
        match (self, cursor) {
            (Storage::Mcap(s), Cursor::Mcap(c)) => s.next(c, warnings),
            (Storage::Sqlite(s), Cursor::Sqlite(c)) => s.next(c),
            _ => Ok(None),
        }
    }
}

/// What the storage files and `metadata.yaml` say about the bag, gathered while opening it.
#[derive(Default)]
struct Catalog {
    metadata: Option<BagMetadata>,
    topics: Vec<TopicInfo>,
    warnings: Vec<String>,
}

impl Catalog {
    /// Add a topic found in storage file `file`, or return the one of that name.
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

    /// Fill in what `metadata.yaml` knows and the storage does not (QoS, hash), and warn where
    /// they disagree (`path` names the bag).
    fn merge_metadata(&mut self, path: &Path) {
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
                            path.display(),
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
                            path.display(),
                            tm.name,
                            t.message_count
                        ));
                    }
                }
            }
        }
    }
}

/// An open bag.
pub struct BagReader {
    path: PathBuf,
    kind: StorageKind,
    cat: Catalog,
    storages: Vec<Storage>,
    /// rosbag2 compression (message mode: each message is a zstd frame).
    compression: CompressionMode,
}

impl std::fmt::Debug for BagReader {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("BagReader")
            .field("path", &self.path)
            .field("kind", &self.kind)
            .field("topics", &self.cat.topics)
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
            cat: Catalog {
                metadata,
                topics: Vec::new(),
                warnings,
            },
            storages: Vec::new(),
            compression: CompressionMode::None,
        };
        for (i, f) in files.iter().enumerate() {
            let mut file = File::open(f).map_err(|e| BagError::io(f, e))?;
            let mut head = [0u8; 4];
            let n = read_up_to(&mut file, &mut head).map_err(|e| BagError::io(f, e))?;
            let decompressed = head[..n] == compression::ZSTD_MAGIC;
            if decompressed {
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
                StorageKind::Mcap => Storage::Mcap(McapStorage::open(f, file, &mut reader.cat)?),
                StorageKind::Sqlite3 => {
                    Storage::Sqlite(SqliteStorage::open(f, file, decompressed, &mut reader.cat)?)
                }
            };
            reader.storages.push(storage);
        }
        if let Some(m) = &reader.cat.metadata {
            // From metadata.yaml (checked above) or, for a bare file, its rosbag2 record.
            match CompressionMode::of_metadata(&m.compression_mode, &m.compression_format) {
                Ok(c) => reader.compression = c,
                Err(e) => return Err(BagError::invalid(path, e)),
            }
        }
        if let Some(m) = &reader.cat.metadata {
            if m.storage_identifier != reader.kind.identifier() {
                reader.cat.warnings.push(format!(
                    "{}: metadata.yaml says storage `{}` but the file is {}",
                    path.display(),
                    m.storage_identifier,
                    reader.kind.identifier()
                ));
            }
        }
        reader.cat.merge_metadata(&reader.path);
        Ok(reader)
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
        self.cat.metadata.as_ref()
    }

    /// Topics, in storage order.
    pub fn topics(&self) -> &[TopicInfo] {
        &self.cat.topics
    }

    /// The index of topic `name`.
    pub fn topic(&self, name: &str) -> Option<usize> {
        self.cat.topics.iter().position(|t| t.name == name)
    }

    /// The index of topic `name`, or an error listing the topics there are.
    pub fn require_topic(&self, name: &str) -> Result<usize, BagError> {
        self.topic(name).ok_or_else(|| BagError::UnknownTopic {
            path: self.path.clone(),
            topic: name.to_string(),
            available: if self.cat.topics.is_empty() {
                "no topic at all".into()
            } else {
                self.cat
                    .topics
                    .iter()
                    .map(|t| t.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            },
        })
    }

    /// Warnings found while opening (and, after iterating, while reading).
    pub fn warnings(&self) -> &[String] {
        &self.cat.warnings
    }

    /// Total message count.
    pub fn message_count(&self) -> u64 {
        self.cat.topics.iter().map(|t| t.message_count).sum()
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
            if let Some((a, b)) = s.time_range_ns()? {
                add(a, b);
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
                Err(BagError::format(
                    self.reader.storages[self.storage].path(),
                    format!(
                        "message on {} at {} ns (compression_mode MESSAGE): {e}",
                        self.reader.cat.topics[m.topic].name, m.log_time_ns
                    ),
                ))
            }
        }
    }

    fn start_cursor(&mut self) -> Result<Cursor, BagError> {
        self.reader.storages[self.storage].cursor()
    }

    fn step(&mut self) -> Result<Option<BagMessage>, BagError> {
        let Some(cursor) = self.cursor.as_mut() else {
            return Ok(None);
        };
        self.reader.storages[self.storage].next(cursor, &mut self.reader.cat.warnings)
    }
}
