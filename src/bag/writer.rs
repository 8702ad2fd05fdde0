//! Writing a bag as ROS 2 Jazzy's `ros2 bag record` does: a directory `NAME/` holding
//! `metadata.yaml` (version 9) and `NAME_0.mcap`, the MCAP as `rosbag2_storage_mcap` writes it
//! (profile `ros2`, `ros2msg` schemas, `cdr` channels with `offered_qos_profiles` and
//! `topic_type_hash` metadata, a `rosbag2` metadata record at open and at close, log time =
//! receive time, publish time = send time, chunked and indexed, zstd chunks optional).
//!
//! Splitting as `SequentialWriter` does it (`--max-bag-size`, `--max-bag-duration`): before a
//! message is written, the open file is closed and `NAME_<i+1>.mcap` opened (with every schema
//! and channel again) when the file has reached the size limit or the message's receive time is
//! more than the duration limit after the file's first message. `metadata.yaml` lists every file
//! with its own start, duration and message count. rosbag2's compression (file or message mode,
//! zstd) as [`super::compression`] describes.
//!
//! Crash behaviour: chunks are closed and handed to the operating system every
//! [`WriterOptions::chunk_size_bytes`] of message data and, when set, every
//! [`WriterOptions::flush_interval`], so a killed writer leaves whole chunks on disk (see
//! [`mod@super::recover`]). A write error (disk full) is reported once with its cause; the writer
//! then refuses further messages and leaves what was already flushed untouched.

use super::compression::{self, CompressionMode};
use super::metadata::{BagMetadata, FileInformation, TopicInformation, TopicMetadata, NO_START_NS};
use super::qos::{profiles_to_string, QosProfile};
use super::{mcap_error_text, BagError, TopicSpec};
use std::collections::{BTreeMap, HashMap};
use std::fs::File;
use std::io::{BufWriter, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// The smallest `max_bag_size` rosbag2's MCAP plugin accepts
/// (`MCAPStorage::get_minimum_split_file_size`).
pub const MIN_SPLIT_SIZE_BYTES: u64 = 1024;

/// Chunk compression.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Compression {
    /// No compression (rosbag2's default).
    #[default]
    None,
    /// zstd chunks (rosbag2's `zstd_fast` preset).
    Zstd,
}

/// How a bag is written.
#[derive(Debug, Clone, PartialEq)]
pub struct WriterOptions {
    /// MCAP chunk compression (a storage setting; not rosbag2's `compression_mode`).
    pub compression: Compression,
    /// rosbag2's own compression (`--compression-mode`, always zstd).
    pub compression_mode: CompressionMode,
    /// Split when a storage file reaches this many bytes (`--max-bag-size`; 0: never; at
    /// least [`MIN_SPLIT_SIZE_BYTES`]). The open chunk counts with its uncompressed size.
    pub max_bag_size: u64,
    /// Split when a message is received more than this long after the file's first message
    /// (`--max-bag-duration`, whole seconds in `ros2 bag record`; None: never).
    pub max_bag_duration: Option<Duration>,
    /// Uncompressed message bytes per chunk (rosbag2's MCAP default is 768 KiB).
    pub chunk_size_bytes: u64,
    /// Close the open chunk when this long has passed since the last one (live recording).
    pub flush_interval: Option<Duration>,
    /// `custom_data` of `metadata.yaml`.
    pub custom_data: BTreeMap<String, String>,
}

impl Default for WriterOptions {
    fn default() -> Self {
        Self {
            compression: Compression::None,
            compression_mode: CompressionMode::None,
            max_bag_size: 0,
            max_bag_duration: None,
            chunk_size_bytes: 768 * 1024,
            flush_interval: None,
            custom_data: BTreeMap::new(),
        }
    }
}

/// A topic added to a writer.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct TopicId(usize);

struct TopicState {
    spec: TopicSpec,
    /// Its channel in the open file.
    channel_id: u16,
    count: u64,
}

/// A file position counter around the output, for `max_bag_size`: `end`, shared with the
/// writer, is the end of what was written so far, the file's size.
struct Counting<W> {
    inner: W,
    pos: u64,
    end: Arc<AtomicU64>,
}

impl<W> Counting<W> {
    fn moved_to(&mut self, pos: u64) {
        self.pos = pos;
        self.end.fetch_max(pos, Ordering::Relaxed);
    }
}

impl<W: Write> Write for Counting<W> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let n = self.inner.write(buf)?;
        self.moved_to(self.pos + n as u64);
        Ok(n)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.inner.flush()
    }
}

impl<W: Seek> Seek for Counting<W> {
    fn seek(&mut self, to: SeekFrom) -> std::io::Result<u64> {
        let pos = self.inner.seek(to)?;
        self.moved_to(pos);
        Ok(pos)
    }
}

type McapOut = mcap::Writer<Counting<BufWriter<File>>>;

/// What a finished bag holds.
#[derive(Debug, Clone, PartialEq)]
pub struct BagSummary {
    /// The bag directory.
    pub dir: PathBuf,
    /// The storage files, in order, under their final names (`NAME_i.mcap`, or
    /// `NAME_i.mcap.zstd` in file mode).
    pub files: Vec<PathBuf>,
    pub message_count: u64,
    /// Message count per topic, in the order the topics were added.
    pub topics: Vec<(String, u64)>,
    /// Earliest and latest log time, ns (None without messages).
    pub time_range_ns: Option<(u64, u64)>,
}

/// A bag being written.
pub struct BagWriter {
    dir: PathBuf,
    /// The open storage file.
    file: PathBuf,
    mcap: Option<McapOut>,
    /// Bytes of the open file written so far.
    file_size: Arc<AtomicU64>,
    options: WriterOptions,
    topics: Vec<TopicState>,
    by_name: HashMap<String, usize>,
    range: Option<(u64, u64)>,
    chunk_bytes: u64,
    last_flush: Instant,
    failed: Option<String>,
    metadata: BagMetadata,
}

impl std::fmt::Debug for BagWriter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("BagWriter")
            .field("file", &self.file)
            .field("topics", &self.topics.len())
            .field("failed", &self.failed)
            .finish()
    }
}

/// `NAME_<index>.mcap` for bag directory `NAME` (the pattern `ros2 bag reindex` accepts).
pub fn storage_file_name_at(dir: &Path, index: usize) -> String {
    let base = dir
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "bag".into());
    format!("{base}_{index}.mcap")
}

/// `NAME_0.mcap` for bag directory `NAME`.
pub fn storage_file_name(dir: &Path) -> String {
    storage_file_name_at(dir, 0)
}

impl BagWriter {
    /// Create bag directory `dir` (which must not exist, as with `ros2 bag record -o`).
    pub fn create(dir: &Path, options: WriterOptions) -> Result<Self, BagError> {
        if dir.exists() {
            return Err(BagError::invalid(
                dir,
                "already exists; a bag is written into a new directory (remove it or choose another -o)",
            ));
        }
        if options.max_bag_size != 0 && options.max_bag_size < MIN_SPLIT_SIZE_BYTES {
            return Err(BagError::invalid(
                dir,
                format!(
                    "--max-bag-size {}: invalid bag splitting size; give 0 (no splitting) or at least {MIN_SPLIT_SIZE_BYTES} bytes (the MCAP storage's minimum)",
                    options.max_bag_size
                ),
            ));
        }
        if options.max_bag_duration.is_some_and(|d| d.is_zero()) {
            return Err(BagError::invalid(
                dir,
                "--max-bag-duration 0 s: give a positive duration, or none for no splitting",
            ));
        }
        std::fs::create_dir_all(dir).map_err(|e| BagError::io(dir, e))?;
        let name = storage_file_name(dir);
        let file = dir.join(&name);
        let file_size = Arc::new(AtomicU64::new(0));
        let mcap = Self::open_mcap(&file, &options, &file_size)?;
        let mut metadata = BagMetadata::new_mcap(&name);
        metadata.custom_data = options.custom_data.clone();
        if options.compression_mode != CompressionMode::None {
            metadata.compression_format = compression::FORMAT_ZSTD.into();
            metadata.compression_mode = options.compression_mode.metadata_value().into();
        }
        let mut w = Self {
            dir: dir.to_path_buf(),
            file,
            mcap: Some(mcap),
            file_size,
            options,
            topics: Vec::new(),
            by_name: HashMap::new(),
            range: None,
            chunk_bytes: 0,
            last_flush: Instant::now(),
            failed: None,
            metadata,
        };
        // rosbag2's SequentialWriter stores the metadata once at open and again at close.
        w.write_metadata_record()?;
        Ok(w)
    }

    fn open_mcap(
        file: &Path,
        options: &WriterOptions,
        size: &Arc<AtomicU64>,
    ) -> Result<McapOut, BagError> {
        size.store(0, Ordering::Relaxed);
        let f = File::options()
            .write(true)
            .create_new(true)
            .open(file)
            .map_err(|e| BagError::io(file, e))?;
        let mut opts = mcap::WriteOptions::new()
            .profile("ros2")
            .library(format!("nosecap-{}", env!("CARGO_PKG_VERSION")))
            .chunk_size(None)
            .compression(match options.compression {
                Compression::None => None,
                Compression::Zstd => Some(mcap::Compression::Zstd),
            });
        if options.compression == Compression::Zstd {
            opts = opts.compression_threads(0).compression_level(1);
        }
        opts.create(Counting {
            inner: BufWriter::with_capacity(256 * 1024, f),
            pos: 0,
            end: size.clone(),
        })
        .map_err(|e| BagError::WriteFailed {
            path: file.to_path_buf(),
            message: mcap_error_text(&e),
        })
    }

    /// The bag directory.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The storage file being written.
    pub fn file(&self) -> &Path {
        &self.file
    }

    /// Why writing failed, once it has (the writer then refuses every message).
    pub fn failure(&self) -> Option<&str> {
        self.failed.as_deref()
    }

    /// Topics added so far.
    pub fn topics(&self) -> impl Iterator<Item = &TopicSpec> {
        self.topics.iter().map(|t| &t.spec)
    }

    /// The id of a topic already added.
    pub fn topic_id(&self, name: &str) -> Option<TopicId> {
        self.by_name.get(name).map(|&i| TopicId(i))
    }

    fn fail(&mut self, message: String) -> BagError {
        if self.failed.is_none() {
            self.failed = Some(message.clone());
        }
        BagError::WriteFailed {
            path: self.file.clone(),
            message,
        }
    }

    fn check_ok(&self) -> Result<(), BagError> {
        match &self.failed {
            Some(m) => Err(BagError::WriteFailed {
                path: self.file.clone(),
                message: format!("an earlier write failed: {m}"),
            }),
            None => Ok(()),
        }
    }

    fn mcap(&mut self) -> Result<&mut McapOut, BagError> {
        self.check_ok()?;
        match self.mcap.as_mut() {
            Some(m) => Ok(m),
            None => Err(BagError::invalid(&self.file, "the bag is already closed")),
        }
    }

    /// Add a topic. Adding the same topic again returns its id; the same name with another
    /// type is refused.
    pub fn add_topic(&mut self, spec: TopicSpec) -> Result<TopicId, BagError> {
        if let Some(&i) = self.by_name.get(&spec.name) {
            let have = &self.topics[i].spec;
            if have.type_name != spec.type_name {
                return Err(BagError::invalid(
                    &self.file,
                    format!(
                        "topic {} is already recorded with type {}, not {}",
                        spec.name, have.type_name, spec.type_name
                    ),
                ));
            }
            return Ok(TopicId(i));
        }
        if spec.name.is_empty() || !spec.name.starts_with('/') {
            return Err(BagError::invalid(
                &self.file,
                format!(
                    "topic name `{}` must be fully qualified (start with /)",
                    spec.name
                ),
            ));
        }
        let channel_id = self.register(&spec)?;
        let i = self.topics.len();
        self.by_name.insert(spec.name.clone(), i);
        self.topics.push(TopicState {
            spec,
            channel_id,
            count: 0,
        });
        Ok(TopicId(i))
    }

    /// The schema and channel of `spec` in the open file.
    fn register(&mut self, spec: &TopicSpec) -> Result<u16, BagError> {
        let mcap = self.mcap()?;
        let schema_id = if spec.schema_encoding.is_empty() {
            Ok(0)
        } else {
            mcap.add_schema(
                &spec.type_name,
                &spec.schema_encoding,
                spec.schema_text.as_bytes(),
            )
        };
        let schema_id = schema_id
            .map_err(|e| mcap_error_text(&e))
            .map_err(|m| self.fail(m))?;
        let mut meta = BTreeMap::new();
        meta.insert(
            "offered_qos_profiles".to_string(),
            profiles_to_string(&spec.qos, super::metadata::METADATA_VERSION),
        );
        meta.insert("topic_type_hash".to_string(), spec.type_hash.clone());
        let mcap = self.mcap()?;
        let channel_id = mcap.add_channel(schema_id, &spec.name, "cdr", &meta);
        channel_id
            .map_err(|e| mcap_error_text(&e))
            .map_err(|m| self.fail(m))
    }

    /// Whether the message received at `log_time_ns` starts a new file
    /// (`SequentialWriter::should_split_bagfile`).
    fn should_split(&self, log_time_ns: u64) -> bool {
        if self.mcap.is_none() {
            return false;
        }
        let Some(last) = self.metadata.files.last() else {
            return false;
        };
        if last.message_count == 0 {
            return false;
        }
        let by_size = self.options.max_bag_size != 0
            && self.file_size.load(Ordering::Relaxed) + self.chunk_bytes
                >= self.options.max_bag_size;
        let by_time = self.options.max_bag_duration.is_some_and(|d| {
            log_time_ns.saturating_sub(last.starting_time_ns) > d.as_nanos() as u64
        });
        by_size || by_time
    }

    /// Close the open file and open `NAME_<i+1>.mcap` with every topic registered again.
    fn split(&mut self) -> Result<(), BagError> {
        self.close_file()?;
        let index = self.metadata.files.len();
        let name = storage_file_name_at(&self.dir, index);
        self.file = self.dir.join(&name);
        let mcap = match Self::open_mcap(&self.file, &self.options, &self.file_size) {
            Ok(m) => m,
            Err(e) => {
                self.fail(e.to_string());
                return Err(e);
            }
        };
        self.mcap = Some(mcap);
        self.metadata.relative_file_paths.push(name.clone());
        self.metadata.files.push(FileInformation {
            path: name,
            starting_time_ns: NO_START_NS,
            duration_ns: 0,
            message_count: 0,
        });
        for i in 0..self.topics.len() {
            let spec = self.topics[i].spec.clone();
            self.topics[i].channel_id = self.register(&spec)?;
        }
        self.write_metadata_record()
    }

    /// Write one message: `log_time_ns` the receive time, `publish_time_ns` the send time, `data`
    /// the CDR bytes (with their 4-byte encapsulation header).
    pub fn write(
        &mut self,
        topic: TopicId,
        log_time_ns: u64,
        publish_time_ns: u64,
        data: &[u8],
    ) -> Result<(), BagError> {
        let compress = self.options.compression_mode == CompressionMode::Message;
        self.write_as(topic, log_time_ns, publish_time_ns, data, compress)
    }

    /// Write a message's bytes as the storage keeps them: in message mode `data` is already
    /// its zstd frame (what `nosecap bag recover` copies from a message-mode file).
    pub fn write_stored(
        &mut self,
        topic: TopicId,
        log_time_ns: u64,
        publish_time_ns: u64,
        data: &[u8],
    ) -> Result<(), BagError> {
        self.write_as(topic, log_time_ns, publish_time_ns, data, false)
    }

    fn write_as(
        &mut self,
        topic: TopicId,
        log_time_ns: u64,
        publish_time_ns: u64,
        data: &[u8],
        compress: bool,
    ) -> Result<(), BagError> {
        if topic.0 >= self.topics.len() {
            return Err(BagError::invalid(&self.file, "unknown topic id"));
        }
        self.check_ok()?;
        if self.should_split(log_time_ns) {
            self.split()?;
        }
        let compressed;
        let data = if compress {
            compressed = match compression::compress_message(data) {
                Ok(z) => z,
                Err(e) => return Err(self.fail(format!("zstd: {e}"))),
            };
            &compressed[..]
        } else {
            data
        };
        let state = &self.topics[topic.0];
        let header = mcap::records::MessageHeader {
            channel_id: state.channel_id,
            sequence: (state.count & 0xFFFF_FFFF) as u32,
            log_time: log_time_ns,
            publish_time: publish_time_ns,
        };
        let mcap = self.mcap()?;
        if let Err(e) = mcap.write_to_known_channel(&header, data) {
            return Err(self.fail(mcap_error_text(&e)));
        }
        self.topics[topic.0].count += 1;
        self.range = Some(match self.range {
            None => (log_time_ns, log_time_ns),
            Some((a, b)) => (a.min(log_time_ns), b.max(log_time_ns)),
        });
        if let Some(f) = self.metadata.files.last_mut() {
            let end = if f.message_count == 0 {
                log_time_ns
            } else {
                (f.starting_time_ns + f.duration_ns).max(log_time_ns)
            };
            f.starting_time_ns = f.starting_time_ns.min(log_time_ns);
            f.duration_ns = end - f.starting_time_ns;
            f.message_count += 1;
        }
        self.chunk_bytes += 31 + data.len() as u64;
        let due = self.chunk_bytes >= self.options.chunk_size_bytes
            || self
                .options
                .flush_interval
                .is_some_and(|d| self.last_flush.elapsed() >= d);
        if due {
            self.flush()?;
        }
        Ok(())
    }

    /// Close the open chunk and hand everything written to the operating system.
    pub fn flush(&mut self) -> Result<(), BagError> {
        self.last_flush = Instant::now();
        if self.chunk_bytes == 0 {
            return self.check_ok();
        }
        self.chunk_bytes = 0;
        let mcap = self.mcap()?;
        if let Err(e) = mcap.flush() {
            return Err(self.fail(mcap_error_text(&e)));
        }
        Ok(())
    }

    fn update_metadata(&mut self) {
        let m = &mut self.metadata;
        let count: u64 = self.topics.iter().map(|t| t.count).sum();
        m.message_count = count;
        m.topics = self
            .topics
            .iter()
            .map(|t| TopicInformation {
                topic: TopicMetadata {
                    name: t.spec.name.clone(),
                    type_name: t.spec.type_name.clone(),
                    serialization_format: "cdr".into(),
                    offered_qos_profiles: t.spec.qos.clone(),
                    type_description_hash: t.spec.type_hash.clone(),
                },
                message_count: t.count,
            })
            .collect();
        if let Some((a, b)) = self.range {
            m.starting_time_ns = a;
            m.duration_ns = b - a;
        }
    }

    fn write_metadata_record(&mut self) -> Result<(), BagError> {
        self.update_metadata();
        let record = mcap::records::Metadata {
            name: "rosbag2".into(),
            metadata: BTreeMap::from([(
                "serialized_metadata".to_string(),
                self.metadata.to_serialized(),
            )]),
        };
        let mcap = self.mcap()?;
        if let Err(e) = mcap.write_metadata(&record) {
            return Err(self.fail(mcap_error_text(&e)));
        }
        self.chunk_bytes = 0;
        Ok(())
    }

    /// Close the open file: its closing `rosbag2` record, summary and footer, then (file mode)
    /// its compression.
    fn close_file(&mut self) -> Result<(), BagError> {
        self.write_metadata_record()?;
        let mut mcap = self
            .mcap
            .take()
            .ok_or_else(|| BagError::invalid(&self.file, "the bag is already closed"))?;
        self.chunk_bytes = 0;
        if let Err(e) = mcap.finish() {
            let m = mcap_error_text(&e);
            // Drop would try to finish again; the stream is already failed, so that is a no-op.
            drop(mcap);
            return Err(self.fail(m));
        }
        let buf = mcap.into_inner().inner;
        let file = buf
            .into_inner()
            .map_err(|e| e.into_error())
            .map_err(|e| self.fail(e.to_string()))?;
        file.sync_all().map_err(|e| self.fail(e.to_string()))?;
        drop(file);
        if self.options.compression_mode == CompressionMode::File {
            let z = match compression::compress_file(&self.file) {
                Ok(z) => z,
                Err(e) => {
                    self.fail(e.to_string());
                    return Err(e);
                }
            };
            let name = z
                .file_name()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default();
            if let Some(p) = self.metadata.relative_file_paths.last_mut() {
                *p = name;
            }
            self.file = z;
        }
        Ok(())
    }

    /// Finish the bag: the closing `rosbag2` metadata record, the MCAP summary and footer, and
    /// `metadata.yaml`.
    pub fn finish(mut self) -> Result<BagSummary, BagError> {
        self.finish_inner()
    }

    fn finish_inner(&mut self) -> Result<BagSummary, BagError> {
        self.close_file()?;
        let text = self.metadata.to_file_text();
        let path = self.dir.join("metadata.yaml");
        let tmp = self.dir.join(".metadata.yaml.tmp");
        std::fs::write(&tmp, text).map_err(|e| self.fail(format!("metadata.yaml: {e}")))?;
        std::fs::rename(&tmp, &path).map_err(|e| self.fail(format!("metadata.yaml: {e}")))?;
        Ok(BagSummary {
            dir: self.dir.clone(),
            files: self
                .metadata
                .relative_file_paths
                .iter()
                .map(|p| self.dir.join(p))
                .collect(),
            message_count: self.metadata.message_count,
            topics: self
                .topics
                .iter()
                .map(|t| (t.spec.name.clone(), t.count))
                .collect(),
            time_range_ns: self.range,
        })
    }
}

impl Drop for BagWriter {
    fn drop(&mut self) {
        // A writer dropped without finish() (an error path) still leaves a complete bag when
        // it can; a failed one is left as it is, for `nosecap bag recover`.
        if self.mcap.is_some() && self.failed.is_none() {
            if let Err(e) = self.finish_inner() {
                tracing::warn!("closing bag on drop: {e}");
            }
        }
    }
}

/// A message type as the recorder needs it: its name, schema text and hash.
pub trait MessageType {
    /// `pkg/msg/Type`.
    fn type_name(&self) -> &str;
    /// The `ros2msg` schema text with every nested definition.
    fn schema_text(&self) -> &str;
    /// `RIHS01_<hex>`.
    fn type_hash(&self) -> &str;
}

/// A live recorder (`nosecap node --record DIR`): topics are added the first time a message
/// is written on them. A clean [`Recorder::close`] (or dropping it) leaves a complete bag; a
/// killed process leaves whole chunks up to the last flush (every second by default, when
/// messages flow; call [`Recorder::flush`] from a timer otherwise), which `nosecap bag recover`
/// turns back into a bag. After a write error (disk full) every write returns the same error
/// and [`Recorder::failure`] says why, so the caller logs once and keeps running.
///
/// ```no_run
/// use nosecap::bag::{qos::from_dds, Recorder};
/// use nosecap::msgs::nosecap_msgs::ClearanceStatus;
///
/// let mut rec = Recorder::open(std::path::Path::new("run_bag"))?;
/// let qos = from_dds(&nosecap::ros::qos::of(&nosecap::engine::topics::CLEARANCE_STATUS));
/// rec.record("/clearance_status", &qos, 1_700_000_000_000_000_000, &ClearanceStatus::default())?;
/// rec.close()?;
/// # Ok::<(), nosecap::bag::BagError>(())
/// ```
#[derive(Debug)]
pub struct Recorder {
    writer: BagWriter,
}

impl Recorder {
    /// Start recording into new bag directory `dir`, flushing at least every second.
    pub fn open(dir: &Path) -> Result<Self, BagError> {
        Self::open_with(dir, Self::live_options())
    }

    /// The options of a live recording: defaults, flushed at least every second.
    pub fn live_options() -> WriterOptions {
        WriterOptions {
            flush_interval: Some(Duration::from_secs(1)),
            ..WriterOptions::default()
        }
    }

    /// Start recording with explicit options.
    pub fn open_with(dir: &Path, options: WriterOptions) -> Result<Self, BagError> {
        Ok(Self {
            writer: BagWriter::create(dir, options)?,
        })
    }

    /// Record one message. `receive_time_ns`/`publish_time_ns` are ns since the epoch (or sim
    /// time), `cdr` the serialized message with its encapsulation header.
    pub fn write(
        &mut self,
        topic: &str,
        ty: &dyn MessageType,
        qos: &QosProfile,
        receive_time_ns: u64,
        publish_time_ns: u64,
        cdr: &[u8],
    ) -> Result<(), BagError> {
        let id = match self.writer.topic_id(topic) {
            Some(id) => id,
            None => self.writer.add_topic(TopicSpec {
                name: topic.to_string(),
                type_name: ty.type_name().to_string(),
                schema_encoding: "ros2msg".into(),
                schema_text: ty.schema_text().to_string(),
                type_hash: ty.type_hash().to_string(),
                qos: vec![*qos],
            })?,
        };
        self.writer.write(id, receive_time_ns, publish_time_ns, cdr)
    }

    /// Record a message the node published or received: encoded here (the same CDR encoder
    /// as DDS), stamped `time_ns` as both receive and send time, its topic offered with `qos`
    /// (convert a node QoS with [`super::qos::from_dds`]).
    pub fn record<M: crate::msgs::RosMessage>(
        &mut self,
        topic: &str,
        qos: &QosProfile,
        time_ns: u64,
        msg: &M,
    ) -> Result<(), BagError> {
        let cdr = crate::msgs::try_encode(msg).map_err(|e| {
            BagError::invalid(
                self.writer.file(),
                format!("encoding {}: {e}", M::TYPE_NAME),
            )
        })?;
        self.write(topic, M::type_info(), qos, time_ns, time_ns, &cdr)
    }

    /// Hand the open chunk to the operating system (call from a timer when traffic is sparse).
    pub fn flush(&mut self) -> Result<(), BagError> {
        self.writer.flush()
    }

    /// Finish the bag.
    pub fn close(self) -> Result<BagSummary, BagError> {
        self.writer.finish()
    }

    /// The bag directory.
    pub fn dir(&self) -> &Path {
        self.writer.dir()
    }

    /// Why recording failed (disk full, ...), once it has: every later write is refused with
    /// the same reason, so a caller logs it once and carries on without recording.
    pub fn failure(&self) -> Option<&str> {
        self.writer.failure()
    }
}
