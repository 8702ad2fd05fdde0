//! `nosecap bag recover`: turn the MCAP file a killed (or disk-full) writer left, which has no
//! summary or footer and which other readers refuse, back into a complete bag holding every
//! message of every whole chunk. The file is read front to back, one chunk in memory at a time;
//! a chunk that is cut off or fails its CRC ends the scan, and everything before it is kept.
//!
//! A message-mode bag (rosbag2's `--compression-mode message`, said by `metadata.yaml` beside
//! the file or by the file's opening `rosbag2` record) stays one: its zstd frames are copied as
//! they are and the new bag's metadata says `compression_mode: MESSAGE`.

use super::compression::CompressionMode;
use super::metadata::BagMetadata;
use super::qos::parse_profiles_str;
use super::writer::{BagSummary, BagWriter, WriterOptions};
use super::{mcap_error_text, BagError, TopicSpec};
use mcap::records::Record;
use mcap::sans_io::linear_reader::{LinearReadEvent, LinearReader, LinearReaderOptions};
use std::collections::HashMap;
use std::fs::File;
use std::io::Read;
use std::path::{Path, PathBuf};

/// What recovery found and kept.
#[derive(Debug, Clone, PartialEq)]
pub struct RecoverReport {
    /// The file read.
    pub input: PathBuf,
    /// Whole chunks kept.
    pub chunks: u64,
    pub messages: u64,
    /// Bytes at the end of the input that were not part of a whole record.
    pub dropped_bytes: u64,
    /// Why the scan stopped before the footer, if it did.
    pub stopped: Option<String>,
    /// Whether the input was complete already (it had a footer).
    pub was_complete: bool,
    pub summary: BagSummary,
}

fn find_mcap(input: &Path) -> Result<PathBuf, BagError> {
    if input.is_dir() {
        let mut found: Vec<PathBuf> = std::fs::read_dir(input)
            .map_err(|e| BagError::io(input, e))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().and_then(|e| e.to_str()) == Some("mcap"))
            .collect();
        found.sort();
        match found.len() {
            0 => Err(BagError::invalid(
                input,
                "no .mcap file to recover in this directory",
            )),
            1 => Ok(found.remove(0)),
            _ => Err(BagError::invalid(
                input,
                format!(
                    "several .mcap files ({}); name the one to recover",
                    found
                        .iter()
                        .map(|p| p.display().to_string())
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            )),
        }
    } else {
        Ok(input.to_path_buf())
    }
}

struct Channel {
    topic: String,
    schema_id: u16,
    metadata: std::collections::BTreeMap<String, String>,
}

#[derive(Default)]
struct State {
    schemas: HashMap<u16, (String, String, Vec<u8>)>,
    channels: HashMap<u16, Channel>,
    topic_of: HashMap<u16, super::writer::TopicId>,
    messages: u64,
    /// The messages are zstd frames (message mode), copied as they are.
    frames: bool,
}

impl State {
    fn take_record(&mut self, rec: Record<'_>, out: &mut BagWriter) -> Result<(), BagError> {
        match rec {
            Record::Schema { header, data } => {
                self.schemas
                    .insert(header.id, (header.name, header.encoding, data.into_owned()));
            }
            Record::Channel(c) => {
                self.channels.insert(
                    c.id,
                    Channel {
                        topic: c.topic,
                        schema_id: c.schema_id,
                        metadata: c.metadata,
                    },
                );
            }
            Record::Message { header, data } => {
                let id = match self.topic_of.get(&header.channel_id) {
                    Some(id) => *id,
                    None => {
                        let Some(ch) = self.channels.get(&header.channel_id) else {
                            // A message whose channel record was lost: nothing says what it is.
                            return Ok(());
                        };
                        let (type_name, encoding, text) = self
                            .schemas
                            .get(&ch.schema_id)
                            .map(|(n, e, d)| {
                                (
                                    n.clone(),
                                    e.clone(),
                                    String::from_utf8_lossy(d).into_owned(),
                                )
                            })
                            .unwrap_or_default();
                        let qos = ch
                            .metadata
                            .get("offered_qos_profiles")
                            .and_then(|s| parse_profiles_str(s, "offered_qos_profiles").ok())
                            .unwrap_or_default();
                        let spec = TopicSpec {
                            name: ch.topic.clone(),
                            type_name,
                            schema_encoding: encoding,
                            schema_text: text,
                            type_hash: ch
                                .metadata
                                .get("topic_type_hash")
                                .cloned()
                                .unwrap_or_default(),
                            qos,
                        };
                        let id = out.add_topic(spec)?;
                        self.topic_of.insert(header.channel_id, id);
                        id
                    }
                };
                if self.frames {
                    out.write_stored(id, header.log_time, header.publish_time, &data)?;
                } else {
                    out.write(id, header.log_time, header.publish_time, &data)?;
                }
                self.messages += 1;
            }
            _ => {}
        }
        Ok(())
    }
}

/// The compression mode of the bag being recovered: `metadata.yaml` in the directory `input`
/// when it has one that parses, else the `rosbag2` record the writer put at the start of `path`
/// (before its first chunk); none when neither says.
fn compression_of(input: &Path, path: &Path) -> CompressionMode {
    let mode = |m: &BagMetadata| CompressionMode::from_metadata(&m.compression_mode);
    if input.is_dir() {
        if let Some(m) = BagMetadata::read_dir(input).ok().as_ref().and_then(mode) {
            return m;
        }
    }
    let Ok(mut file) = File::open(path) else {
        return CompressionMode::None;
    };
    let size = file.metadata().map(|m| m.len()).unwrap_or(0);
    let mut reader = LinearReader::new_with_options(
        LinearReaderOptions::default()
            .with_emit_chunks(true)
            .with_skip_end_magic(true)
            .with_record_length_limit(size.min(usize::MAX as u64 / 2) as usize),
    );
    while let Some(Ok(ev)) = reader.next_event() {
        match ev {
            LinearReadEvent::ReadRequest(n) => match file.read(reader.insert(n)) {
                Ok(got) => reader.notify_read(got),
                Err(_) => break,
            },
            LinearReadEvent::Record { opcode, data } => match mcap::parse_record(opcode, data) {
                Ok(Record::Metadata(m)) if m.name == "rosbag2" => {
                    return m
                        .metadata
                        .get("serialized_metadata")
                        .and_then(|s| BagMetadata::parse_serialized(s).ok())
                        .as_ref()
                        .and_then(mode)
                        .unwrap_or_default();
                }
                Ok(Record::Chunk { .. } | Record::Message { .. }) | Err(_) => break,
                Ok(_) => {}
            },
        }
    }
    CompressionMode::None
}

/// Recover the MCAP file `input` (or the one `.mcap` in directory `input`) into new bag
/// directory `output`. A message-mode input gives a message-mode bag whatever `options` say.
pub fn recover(
    input: &Path,
    output: &Path,
    mut options: WriterOptions,
) -> Result<RecoverReport, BagError> {
    let path = find_mcap(input)?;
    let frames = compression_of(input, &path) == CompressionMode::Message;
    if frames {
        options.compression_mode = CompressionMode::Message;
    }
    let mut file = File::open(&path).map_err(|e| BagError::io(&path, e))?;
    let size = file.metadata().map_err(|e| BagError::io(&path, e))?.len();
    if size == 0 {
        return Err(BagError::Empty { path });
    }
    let mut reader = LinearReader::new_with_options(
        // The limit matters: a chunk cut off mid-write still has the writer's placeholder
        // length, and an unlimited reader overflows on it.
        LinearReaderOptions::default()
            .with_emit_chunks(true)
            .with_skip_end_magic(false)
            .with_record_length_limit(size.min(usize::MAX as u64 / 2) as usize),
    );
    let mut out = BagWriter::create(output, options)?;
    let mut st = State {
        frames,
        ..State::default()
    };
    let mut chunks = 0u64;
    let mut consumed = 0u64; // bytes of input belonging to whole records
    let mut read_total = 0u64;
    let mut stopped = None;
    let mut was_complete = false;
    let mut saw_header = false;
    loop {
        let Some(ev) = reader.next_event() else {
            break;
        };
        let ev = match ev {
            Ok(ev) => ev,
            Err(e) => {
                stopped = Some(mcap_error_text(&e));
                break;
            }
        };
        match ev {
            LinearReadEvent::ReadRequest(n) => {
                let got = file
                    .read(reader.insert(n))
                    .map_err(|e| BagError::io(&path, e))?;
                read_total += got as u64;
                reader.notify_read(got);
            }
            LinearReadEvent::Record { opcode, data } => {
                let len = data.len() as u64 + 9;
                let rec = match mcap::parse_record(opcode, data) {
                    Ok(r) => r,
                    Err(e) => {
                        stopped = Some(format!(
                            "record at about byte {consumed}: {}",
                            mcap_error_text(&e)
                        ));
                        break;
                    }
                };
                match rec {
                    Record::Header(h) => {
                        saw_header = true;
                        if h.profile != "ros2" {
                            tracing::warn!(
                                "{}: MCAP profile `{}`, not ros2",
                                path.display(),
                                h.profile
                            );
                        }
                    }
                    Record::Chunk { header, data } => {
                        let plain = match chunk_content(&header, &data) {
                            Ok(plain) => plain,
                            Err(why) => {
                                stopped = Some(format!("chunk at byte {consumed}: {why}"));
                                break;
                            }
                        };
                        let header = mcap::records::ChunkHeader {
                            compression: String::new(),
                            compressed_size: plain.len() as u64,
                            ..header
                        };
                        let records: Result<Vec<_>, _> =
                            match mcap::read::ChunkReader::new(header, &plain) {
                                Ok(r) => r.collect(),
                                Err(e) => Err(e),
                            };
                        match records {
                            Ok(records) => {
                                for r in records {
                                    st.take_record(r, &mut out)?;
                                }
                                chunks += 1;
                            }
                            Err(e) => {
                                stopped = Some(format!(
                                    "chunk at byte {consumed}: {}",
                                    mcap_error_text(&e)
                                ));
                                break;
                            }
                        }
                    }
                    Record::DataEnd(_) | Record::Footer(_) => {
                        was_complete = true;
                    }
                    other => st.take_record(other, &mut out)?,
                }
                consumed += len;
            }
        }
    }
    if !saw_header {
        drop(out);
        let _ = std::fs::remove_dir_all(output);
        return Err(BagError::format(
            &path,
            format!(
                "no MCAP header: nothing to recover ({})",
                stopped.unwrap_or_else(|| "no records".into())
            ),
        ));
    }
    let messages = st.messages;
    let summary = out.finish()?;
    let dropped = if was_complete {
        0
    } else {
        size.saturating_sub(consumed + 8)
    };
    let _ = read_total;
    Ok(RecoverReport {
        input: path,
        chunks,
        messages,
        dropped_bytes: dropped,
        stopped: if was_complete { None } else { stopped },
        was_complete,
        summary,
    })
}

/// A chunk's records as stored, decompressed when the chunk is, with every record's length
/// checked against the bytes that remain. The MCAP crate's chunk reader reads a chunk with no
/// record-length limit, and a damaged length (up to 2^64 - 1) overflows its arithmetic; so
/// recovery hands it only content whose record lengths fit.
fn chunk_content<'a>(
    header: &mcap::records::ChunkHeader,
    data: &'a [u8],
) -> Result<std::borrow::Cow<'a, [u8]>, String> {
    let plain: std::borrow::Cow<'a, [u8]> = match header.compression.as_str() {
        "" => std::borrow::Cow::Borrowed(data),
        "zstd" => {
            // Read at most one byte more than the header promises: a damaged size neither
            // allocates up front nor lets a damaged frame run on.
            let mut out = Vec::new();
            zstd::stream::read::Decoder::new(data)
                .and_then(|d| {
                    d.take(header.uncompressed_size.saturating_add(1))
                        .read_to_end(&mut out)
                })
                .map_err(|e| format!("zstd chunk does not decompress: {e}"))?;
            if out.len() as u64 != header.uncompressed_size {
                return Err(format!(
                    "zstd chunk decompresses to {} bytes, its header says {}",
                    out.len(),
                    header.uncompressed_size
                ));
            }
            std::borrow::Cow::Owned(out)
        }
        other => return Err(format!("unsupported chunk compression `{other}`")),
    };
    let mut at = 0usize;
    while at < plain.len() {
        let rest = plain.len() - at;
        if rest < 9 {
            return Err(format!(
                "record at byte {at} of the chunk is cut off ({rest} bytes left, 9 needed)"
            ));
        }
        let mut len_bytes = [0u8; 8];
        len_bytes.copy_from_slice(&plain[at + 1..at + 9]);
        let len = u64::from_le_bytes(len_bytes);
        if len > (rest - 9) as u64 {
            return Err(format!(
                "record at byte {at} of the chunk claims {len} bytes, {} remain",
                rest - 9
            ));
        }
        at += 9 + len as usize;
    }
    Ok(plain)
}
