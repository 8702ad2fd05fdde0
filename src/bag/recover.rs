//! `nosecap bag recover`: turn the MCAP file a killed (or disk-full) writer left, which has no
//! summary or footer and which other readers refuse, back into a complete bag holding every
//! message of every whole chunk. The file is read front to back, one chunk in memory at a time;
//! a chunk that is cut off or fails its CRC ends the scan, and everything before it is kept.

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
                out.write(id, header.log_time, header.publish_time, &data)?;
                self.messages += 1;
            }
            _ => {}
        }
        Ok(())
    }
}

/// Recover the MCAP file `input` (or the one `.mcap` in directory `input`) into new bag
/// directory `output`.
pub fn recover(
    input: &Path,
    output: &Path,
    options: WriterOptions,
) -> Result<RecoverReport, BagError> {
    let path = find_mcap(input)?;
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
    let mut st = State::default();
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
                        let records: Result<Vec<_>, _> =
                            match mcap::read::ChunkReader::new(header, &data) {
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
