//! Replay from bag to bag: the input bag's topics mapped to the node's inputs, the engine driven
//! in bag time ([`super::bag_time`]), its outputs written to a new bag. `nosecap replay`
//! (`crate::cli::replay`) parses the arguments and prints the [`ReplayReport`].
//!
//! Bag time is each input's log (receive) time, or the latest `/clock` value when the input
//! has `/clock` messages (as a `use_sim_time` node playing `ros2 bag play --clock`). The output
//! bag holds the node's outputs (every output topic of [`crate::engine::topics`], names resolved
//! and remapped as the node resolves them) and, unless told otherwise, copies of the inputs, so
//! one bag has the whole exchange.

use super::bag_time::{RejectedCommand, Replay, ReplayInput, SeparationReport};
use super::recorded_qos;
use crate::bag::qos::QosProfile;
use crate::bag::writer::{BagSummary, BagWriter, TopicId, WriterOptions};
use crate::bag::{BagError, BagReader, TopicSpec};
use crate::engine::topics::{self, Topic};
use crate::engine::{EngineConfig, Output};
use crate::msgs;
use crate::msgs::builtin_interfaces::Time;
use crate::msgs::nosecap_msgs::{BoosterState, SeparationCommand};
use crate::msgs::rosgraph_msgs::Clock;
use std::path::Path;

/// The resolved names of the node's topics ([`topics::TOPICS`]) for replay.
#[derive(Debug, Clone, PartialEq)]
pub struct ReplayTopics {
    names: Vec<String>,
}

impl Default for ReplayTopics {
    /// The names of a node `nosecap` in namespace `/` without remapping.
    fn default() -> Self {
        Self {
            names: topics::TOPICS.iter().map(|t| t.default_name()).collect(),
        }
    }
}

impl ReplayTopics {
    /// Every name as `resolve` gives it from the table's (relative) name; the node's own rule
    /// (relative to its namespace, then the first matching remap rule) is
    /// `crate::ros::NodeSetup::topic`.
    pub fn resolve<E>(resolve: impl Fn(&str) -> Result<String, E>) -> Result<Self, E> {
        Ok(Self {
            names: topics::TOPICS
                .iter()
                .map(|t| resolve(t.name))
                .collect::<Result<_, _>>()?,
        })
    }

    /// The resolved name of `t` (a topic of the table).
    pub fn name(&self, t: &Topic) -> &str {
        topics::TOPICS
            .iter()
            .position(|u| u == t)
            .and_then(|i| self.names.get(i))
            .map_or(t.name, String::as_str)
    }
}

/// How to replay.
#[derive(Debug, Clone)]
pub struct ReplayOptions {
    /// The engine's settings (the node's parameters step, duration, integrator, vehicle,
    /// frames, publish_every).
    pub engine: EngineConfig,
    pub topics: ReplayTopics,
    /// Copy the inputs into the output bag.
    pub copy_inputs: bool,
    pub writer: WriterOptions,
}

impl Default for ReplayOptions {
    fn default() -> Self {
        Self {
            engine: EngineConfig::with_vehicle(crate::config::builtin_vehicle()),
            topics: ReplayTopics::default(),
            copy_inputs: true,
            writer: WriterOptions::default(),
        }
    }
}

/// What a replay did.
#[derive(Debug, Clone, PartialEq)]
pub struct ReplayReport {
    pub separations: Vec<SeparationReport>,
    pub rejected: Vec<RejectedCommand>,
    /// Commands ignored because their id was seen before.
    pub repeated: Vec<u32>,
    /// Messages read from the input (every topic).
    pub input_messages: u64,
    /// Input messages used (booster_state, separation_command, /clock).
    pub used_messages: u64,
    pub output: BagSummary,
    pub warnings: Vec<String>,
}

/// Replay failures.
#[derive(Debug, thiserror::Error)]
pub enum ReplayError {
    #[error(transparent)]
    Bag(#[from] BagError),
    #[error("{}: {message}", path.display())]
    Input {
        path: std::path::PathBuf,
        message: String,
    },
}

fn time_ns(t: &Time) -> u64 {
    if t.sec < 0 {
        0
    } else {
        t.sec as u64 * 1_000_000_000 + u64::from(t.nanosec.min(999_999_999))
    }
}

/// Which input topic a message is on.
#[derive(Clone, Copy, PartialEq)]
enum InputTopic {
    Booster,
    Command,
    Clock,
    Other,
}

/// Replay `input` into new bag directory `output`. `progress` is called with (messages read,
/// messages in the bag) every few thousand messages.
pub fn replay(
    input: &Path,
    output: &Path,
    options: &ReplayOptions,
    progress: &mut dyn FnMut(u64, u64),
) -> Result<ReplayReport, ReplayError> {
    let mut reader = BagReader::open(input)?;
    let names = &options.topics;
    let mut warnings: Vec<String> = reader.warnings().to_vec();
    let opened_warnings = warnings.len();
    let input_err = |message: String| ReplayError::Input {
        path: input.to_path_buf(),
        message,
    };

    // Map the bag's topics to the inputs; refuse a wrong type on an input topic.
    let mut kinds = Vec::new();
    let mut ignored = Vec::new();
    for t in reader.topics() {
        let (kind, want) = if t.name == names.name(&topics::BOOSTER_STATE) {
            (InputTopic::Booster, topics::BOOSTER_STATE.type_name)
        } else if t.name == names.name(&topics::SEPARATION_COMMAND) {
            (InputTopic::Command, topics::SEPARATION_COMMAND.type_name)
        } else if t.name == names.name(&topics::CLOCK) {
            (InputTopic::Clock, topics::CLOCK.type_name)
        } else {
            ignored.push(format!("{} ({})", t.name, t.type_name));
            kinds.push(InputTopic::Other);
            continue;
        };
        if t.type_name != want {
            return Err(input_err(format!(
                "topic {} has type {}; replay reads {} from it",
                t.name,
                if t.type_name.is_empty() {
                    "(none)"
                } else {
                    &t.type_name
                },
                want
            )));
        }
        let ours = &msgs::type_info(want)
            .map(|i| i.hash.clone())
            .unwrap_or_default();
        if !t.type_hash.is_empty() && &t.type_hash != ours {
            warnings.push(format!(
                "topic {} was recorded with another definition of {} (hash {}, this build has {}); decoding may fail",
                t.name, want, t.type_hash, ours
            ));
        }
        kinds.push(kind);
    }
    if !ignored.is_empty() {
        warnings.push(format!(
            "ignored topics that are not replay inputs: {}",
            ignored.join(", ")
        ));
    }
    let has = |k: InputTopic| kinds.contains(&k);
    if !has(InputTopic::Command) {
        return Err(input_err(format!(
            "no topic {} (nosecap_msgs/msg/SeparationCommand) in the bag, so nothing to replay; it has: {} (remap with --ros-args -r separation_command:=/your/topic)",
            names.name(&topics::SEPARATION_COMMAND),
            topic_list(&reader)
        )));
    }
    if !has(InputTopic::Booster) {
        warnings.push(format!(
            "no topic {} in the bag: every command will be REJECTED (no booster state)",
            names.name(&topics::BOOSTER_STATE)
        ));
    }
    let use_clock = reader
        .topic(names.name(&topics::CLOCK))
        .is_some_and(|i| reader.topics()[i].message_count > 0);

    let mut out = BagWriter::create(output, options.writer.clone())?;
    // The engine's outputs, in their order.
    let mut ids: Vec<TopicId> = Vec::new();
    for t in Output::TOPICS {
        let info = msgs::type_info(t.type_name)
            .ok_or_else(|| input_err(format!("unknown type {}", t.type_name)))?;
        let spec = TopicSpec::from_type_info(names.name(t), info, recorded_qos(t));
        ids.push(out.add_topic(spec)?);
    }
    // Copies of the inputs keep the QoS they were recorded with.
    let mut copies = vec![None; kinds.len()];
    if options.copy_inputs {
        for (i, k) in kinds.iter().enumerate() {
            let def = match k {
                InputTopic::Booster => &topics::BOOSTER_STATE,
                InputTopic::Command => &topics::SEPARATION_COMMAND,
                InputTopic::Clock => &topics::CLOCK,
                InputTopic::Other => continue,
            };
            let t = &reader.topics()[i];
            let info = msgs::type_info(&t.type_name)
                .ok_or_else(|| input_err(format!("unknown type {}", t.type_name)))?;
            let mut s = TopicSpec::from_type_info(&t.name, info, QosProfile::default_reliable());
            s.qos = if t.qos.is_empty() {
                vec![recorded_qos(def)]
            } else {
                t.qos.clone()
            };
            copies[i] = Some(out.add_topic(s)?);
        }
    }

    let total = reader.message_count();
    let mut rp = Replay::new(options.engine.clone());
    let file = out.file().to_path_buf();
    // Write each output the engine emits to its topic.
    let write = |out: &mut BagWriter, t_ns: u64, o: Output| -> Result<(), BagError> {
        let at = Output::TOPICS.iter().position(|t| *t == o.topic());
        let Some(id) = at.map(|i| ids[i]) else {
            return Err(BagError::invalid(
                &file,
                format!("no topic {}", o.topic().name),
            ));
        };
        let data = o.encode().map_err(|e| BagError::invalid(&file, e))?;
        out.write(id, t_ns, t_ns, &data)
    };
    let mut read = 0u64;
    let mut used = 0u64;
    let mut bad = [0u64; 3];
    let mut clock_ns: Option<u64> = None;
    for m in reader.messages() {
        let m = m?;
        read += 1;
        if read.is_multiple_of(4096) {
            progress(read, total);
        }
        let kind = kinds[m.topic];
        if kind == InputTopic::Other {
            continue;
        }
        // Bag time of this input.
        let now = if use_clock {
            if kind == InputTopic::Clock {
                match msgs::decode::<Clock>(&m.data) {
                    Ok(c) => {
                        let t = time_ns(&c.clock);
                        clock_ns = Some(clock_ns.map_or(t, |c0: u64| c0.max(t)));
                    }
                    Err(_) => {
                        bad[2] += 1;
                        continue;
                    }
                }
            }
            // Before the first /clock, a sim-time node reads time 0.
            clock_ns.unwrap_or_default()
        } else {
            m.log_time_ns
        };
        rp.advance(Some(now), &mut |t, o| write(&mut out, t, o))?;
        if let Some(id) = copies[m.topic] {
            out.write(
                id,
                now,
                if use_clock { now } else { m.publish_time_ns },
                &m.data,
            )?;
        }
        let input = match kind {
            InputTopic::Booster => match msgs::decode::<BoosterState>(&m.data) {
                Ok(b) => ReplayInput::Booster(b),
                Err(_) => {
                    bad[0] += 1;
                    continue;
                }
            },
            InputTopic::Command => match msgs::decode::<SeparationCommand>(&m.data) {
                Ok(c) => ReplayInput::Command(c),
                Err(_) => {
                    bad[1] += 1;
                    continue;
                }
            },
            InputTopic::Clock | InputTopic::Other => {
                used += u64::from(kind == InputTopic::Clock);
                continue;
            }
        };
        used += 1;
        rp.input(now, input, &mut |t, o| write(&mut out, t, o))?;
    }
    progress(read, total);
    let outcomes = rp.finish(&mut |t, o| write(&mut out, t, o))?;
    warnings.extend(reader.warnings().iter().skip(opened_warnings).cloned());
    for (n, what) in bad.iter().zip([
        &topics::BOOSTER_STATE,
        &topics::SEPARATION_COMMAND,
        &topics::CLOCK,
    ]) {
        if *n > 0 {
            warnings.push(format!(
                "{n} messages on {} could not be decoded and were skipped",
                names.name(what)
            ));
        }
    }
    if !outcomes.repeated.is_empty() {
        warnings.push(format!(
            "ignored commands with an id seen before: {}",
            outcomes
                .repeated
                .iter()
                .map(u32::to_string)
                .collect::<Vec<_>>()
                .join(", ")
        ));
    }
    let output = out.finish()?;
    Ok(ReplayReport {
        separations: outcomes.separations,
        rejected: outcomes.rejected,
        repeated: outcomes.repeated,
        input_messages: read,
        used_messages: used,
        output,
        warnings,
    })
}

fn topic_list(r: &BagReader) -> String {
    if r.topics().is_empty() {
        "no topic at all".into()
    } else {
        r.topics()
            .iter()
            .map(|t| format!("{} ({})", t.name, t.type_name))
            .collect::<Vec<_>>()
            .join(", ")
    }
}
