//! The MCAP storage of a bag (`rosbag2_storage_mcap`): opening one file (its summary, the
//! header's profile, the `rosbag2` metadata record, the channels as topics) and its message
//! cursor: in log-time order through the chunk index, each uncompressed chunk's CRC checked, or,
//! for a file with no chunk index, front to back in file order.

use super::{Catalog, TopicInfo, MCAP_MAGIC};
use crate::bag::metadata::BagMetadata;
use crate::bag::qos::parse_profiles_str;
use crate::bag::{mcap_error_text, BagError, BagMessage};
use mcap::sans_io::indexed_reader::{IndexedReadEvent, IndexedReader, IndexedReaderOptions};
use mcap::sans_io::linear_reader::{LinearReadEvent, LinearReader};
use mcap::sans_io::summary_reader::{SummaryReadEvent, SummaryReader, SummaryReaderOptions};
use std::collections::HashMap;
use std::fs::File;
use std::io::{Read, Seek, SeekFrom};
use std::path::{Path, PathBuf};

/// One open MCAP storage file.
pub(super) struct McapStorage {
    pub(super) path: PathBuf,
    /// The storage file, or the decompressed copy of a file-mode one.
    file: File,
    summary: mcap::Summary,
    channel_topic: HashMap<u16, usize>,
}

/// Where a read of one MCAP file is.
pub(super) enum McapCursor {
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
}

impl McapStorage {
    /// `path` names the storage file, open (or decompressed) as `file`. Its topics go into
    /// `cat`, and its `rosbag2` record becomes the bag's metadata when there is none yet.
    pub(super) fn open(path: &Path, mut file: File, cat: &mut Catalog) -> Result<Self, BagError> {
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
                cat.warnings.push(format!(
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
                Err(m) => cat
                    .warnings
                    .push(format!("{}: rosbag2 metadata record: {m}", path.display())),
            }
        }
        if cat.metadata.is_none() {
            if let Some(s) = serialized {
                match BagMetadata::parse_serialized(&s) {
                    Ok(m) => cat.metadata = Some(m),
                    Err(e) => cat.warnings.push(format!(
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
                cat.warnings.push(format!(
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
                        cat.warnings.push(format!("{}: {e}", path.display()));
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
            let i = cat.topic_index(info, path);
            channel_topic.insert(ch.id, i);
        }
        Ok(McapStorage {
            path: path.to_path_buf(),
            file,
            summary,
            channel_topic,
        })
    }

    /// Earliest and latest log time, ns, from the statistics record (None without messages).
    pub(super) fn time_range_ns(&self) -> Option<(u64, u64)> {
        self.summary
            .stats
            .as_ref()
            .filter(|st| st.message_count > 0)
            .map(|st| (st.message_start_time, st.message_end_time))
    }

    /// A cursor at the first message: through the chunk index when there is one, else linear.
    pub(super) fn cursor(&mut self) -> Result<McapCursor, BagError> {
        let has_index = !self.summary.chunk_indexes.is_empty();
        let unindexed = self
            .summary
            .stats
            .as_ref()
            .is_some_and(|s| s.message_count > 0 && s.chunk_count == 0);
        if has_index && !unindexed {
            let reader = IndexedReader::new_with_options(
                &self.summary,
                IndexedReaderOptions::new()
                    .with_order(mcap::sans_io::indexed_reader::ReadOrder::LogTime),
            )
            .map_err(|e| {
                BagError::format(
                    &self.path,
                    format!("corrupt MCAP index: {}", mcap_error_text(&e)),
                )
            })?;
            let crc_of = self
                .summary
                .chunk_indexes
                .iter()
                .filter_map(|c| {
                    c.compressed_data_offset()
                        .ok()
                        .map(|o| (o, (c.chunk_start_offset, c.chunk_length)))
                })
                .collect();
            Ok(McapCursor::Indexed {
                reader: Box::new(reader),
                crc_of,
                buf: Vec::new(),
            })
        } else {
            self.file
                .seek(SeekFrom::Start(0))
                .map_err(|e| BagError::io(&self.path, e))?;
            let size = self.file.metadata().map(|x| x.len()).unwrap_or(u64::MAX);
            Ok(McapCursor::Linear {
                reader: Box::new(LinearReader::new_with_options(
                    mcap::sans_io::linear_reader::LinearReaderOptions::default()
                        .with_record_length_limit(size.min(usize::MAX as u64 / 2) as usize),
                )),
                last_time: 0,
                warned: false,
            })
        }
    }

    /// The next message at `cursor` (None at the end of the file); a warning about the order
    /// of an unindexed file goes to `warnings`.
    pub(super) fn next(
        &mut self,
        cursor: &mut McapCursor,
        warnings: &mut Vec<String>,
    ) -> Result<Option<BagMessage>, BagError> {
        match cursor {
            McapCursor::Indexed {
                reader,
                crc_of,
                buf,
            } => loop {
                let Some(ev) = reader.next_event() else {
                    return Ok(None);
                };
                match ev.map_err(|e| {
                    BagError::format(
                        &self.path,
                        format!("corrupt MCAP chunk: {}", mcap_error_text(&e)),
                    )
                })? {
                    IndexedReadEvent::ReadChunkRequest { offset, length } => {
                        let Some(&(start, len)) = crc_of.get(&offset) else {
                            return Err(BagError::format(
                                &self.path,
                                "corrupt MCAP index: unknown chunk",
                            ));
                        };
                        read_chunk(&mut self.file, &self.path, start, len, offset, length, buf)?;
                        let data_at = (offset - start) as usize;
                        reader
                            .insert_chunk_record_data(offset, &buf[data_at..data_at + length])
                            .map_err(|e| {
                                BagError::format(
                                    &self.path,
                                    format!(
                                        "corrupt MCAP chunk at byte {start}: {}",
                                        mcap_error_text(&e)
                                    ),
                                )
                            })?;
                    }
                    IndexedReadEvent::Message { header, data } => {
                        let Some(&topic) = self.channel_topic.get(&header.channel_id) else {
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
            McapCursor::Linear {
                reader,
                last_time,
                warned,
            } => loop {
                let Some(ev) = reader.next_event() else {
                    return Ok(None);
                };
                match ev.map_err(|e| {
                    BagError::format(
                        &self.path,
                        format!("corrupt MCAP data: {}", mcap_error_text(&e)),
                    )
                })? {
                    LinearReadEvent::ReadRequest(n) => {
                        let got = self
                            .file
                            .read(reader.insert(n))
                            .map_err(|e| BagError::io(&self.path, e))?;
                        reader.notify_read(got);
                    }
                    LinearReadEvent::Record { opcode, data } => {
                        if opcode != mcap::records::op::MESSAGE {
                            continue;
                        }
                        let rec = mcap::parse_record(opcode, data).map_err(|e| {
                            BagError::format(
                                &self.path,
                                format!("corrupt MCAP message: {}", mcap_error_text(&e)),
                            )
                        })?;
                        if let mcap::records::Record::Message { header, data } = rec {
                            let Some(&topic) = self.channel_topic.get(&header.channel_id) else {
                                continue;
                            };
                            if header.log_time < *last_time && !*warned {
                                *warned = true;
                                warnings.push(format!(
                                    "{}: messages of this unindexed MCAP are not in time order; read in file order",
                                    self.path.display()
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
