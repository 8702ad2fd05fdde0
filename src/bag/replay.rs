//! Replay: a bag of `booster_state` and `separation_command` messages (and `/clock`) goes
//! through the node's own command handling ([`crate::ros::engine::Engine`], the same code the
//! live node runs) in bag time, as fast as the machine goes, and every output the node would
//! publish is written to a new bag, stamped in bag time.
//!
//! Bag time is each input's log (receive) time, or the latest `/clock` value when the input
//! has `/clock` messages (as a `use_sim_time` node playing `ros2 bag play --clock`). A separation
//! accepted at bag time `t0` has its step `k` due at `t0 + k * step`; before each input is
//! handled every step already due is taken, so a command arriving while a separation runs is
//! `REJECTED` exactly as live. After the last input the running separation runs to its end.
//!
//! The output bag holds the node's outputs (`cap_pose`, `cap_state`, `clearance_status`,
//! `contact_event`, `/tf`, `/tf_static`, `markers`, names resolved and remapped as the node
//! resolves them; at the first input, as at the node's start, `/tf_static` and an IDLE status)
//! and, unless told otherwise, copies of the inputs, so one bag has the whole exchange.

use super::qos::from_dds;
use super::reader::BagReader;
use super::writer::{BagSummary, BagWriter, TopicId, WriterOptions};
use super::{BagError, TopicSpec};
use crate::model::Outcome;
use crate::msgs::builtin_interfaces::Time;
use crate::msgs::nosecap_msgs::{BoosterState, ClearanceStatus, SeparationCommand};
use crate::msgs::rosgraph_msgs::Clock;
use crate::msgs::{self, RosMessage};
use crate::ros::engine::{CommandOutcome, Engine, StepEmit};
use crate::ros::params::NodeParams;
use crate::ros::qos as node_qos;
use std::path::Path;

/// The resolved topic names of replay: the node's inputs and outputs.
#[derive(Debug, Clone, PartialEq)]
pub struct ReplayTopics {
    pub booster_state: String,
    pub separation_command: String,
    pub clock: String,
    pub cap_pose: String,
    pub cap_state: String,
    pub clearance_status: String,
    pub contact_event: String,
    pub tf: String,
    pub tf_static: String,
    pub markers: String,
}

impl Default for ReplayTopics {
    /// The names of a node `nosecap` in namespace `/` without remapping.
    fn default() -> Self {
        Self {
            booster_state: "/booster_state".into(),
            separation_command: "/separation_command".into(),
            clock: "/clock".into(),
            cap_pose: "/cap_pose".into(),
            cap_state: "/cap_state".into(),
            clearance_status: "/clearance_status".into(),
            contact_event: "/contact_event".into(),
            tf: "/tf".into(),
            tf_static: "/tf_static".into(),
            markers: "/markers".into(),
        }
    }
}

impl ReplayTopics {
    /// Every name as the node resolves it: relative to its namespace, then the first matching
    /// remap rule (the node's own [`crate::ros::NodeSetup::topic`]).
    pub fn resolve(setup: &crate::ros::NodeSetup) -> Result<Self, crate::ros::NodeError> {
        use crate::ros::node::topics as t;
        Ok(Self {
            booster_state: setup.topic(t::BOOSTER_STATE)?,
            separation_command: setup.topic(t::SEPARATION_COMMAND)?,
            clock: setup.topic(t::CLOCK)?,
            cap_pose: setup.topic(t::CAP_POSE)?,
            cap_state: setup.topic(t::CAP_STATE)?,
            clearance_status: setup.topic(t::CLEARANCE_STATUS)?,
            contact_event: setup.topic(t::CONTACT_EVENT)?,
            tf: setup.topic(t::TF)?,
            tf_static: setup.topic(t::TF_STATIC)?,
            markers: setup.topic(t::MARKERS)?,
        })
    }
}

/// How to replay.
#[derive(Debug, Clone)]
pub struct ReplayOptions {
    /// The node's parameters (step, duration, integrator, vehicle, frames, publish_every).
    pub params: NodeParams,
    pub topics: ReplayTopics,
    /// Copy the inputs into the output bag.
    pub copy_inputs: bool,
    pub writer: WriterOptions,
}

impl Default for ReplayOptions {
    fn default() -> Self {
        Self {
            params: NodeParams::default(),
            topics: ReplayTopics::default(),
            copy_inputs: true,
            writer: WriterOptions::default(),
        }
    }
}

/// One separation as replayed.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct SeparationReport {
    pub command_id: u32,
    /// Bag time of the command, ns.
    pub start_ns: u64,
    pub outcome: Outcome,
    /// The envelope crossing's distance up the pack (the report's DISTIN), m.
    pub distin_m: Option<f64>,
    /// Distance up the pack of the contact, m (contact runs).
    pub contact_distance_up_pack_m: Option<f64>,
    pub min_clearance_m: f64,
    /// Elapsed time at the end, s.
    pub final_elapsed_s: f64,
    /// Final cap pose in the booster frame: x, z (m) and attitude change (rad).
    pub final_x_m: f64,
    pub final_z_m: f64,
    pub final_theta_rad: f64,
    pub steps: u64,
}

/// A command that did not start a separation.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct RejectedCommand {
    pub command_id: u32,
    pub at_ns: u64,
    pub detail: String,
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

fn to_time(ns: u64) -> Time {
    Time {
        sec: (ns / 1_000_000_000).min(i32::MAX as u64) as i32,
        nanosec: (ns % 1_000_000_000) as u32,
    }
}

fn time_ns(t: &Time) -> u64 {
    if t.sec < 0 {
        0
    } else {
        t.sec as u64 * 1_000_000_000 + u64::from(t.nanosec.min(999_999_999))
    }
}

struct Outputs {
    cap_pose: TopicId,
    cap_state: TopicId,
    clearance_status: TopicId,
    contact_event: TopicId,
    tf: TopicId,
    tf_static: TopicId,
    markers: TopicId,
}

/// A separation being followed, for the report.
struct Running {
    command_id: u32,
    start_ns: u64,
    contact: Option<f64>,
}

struct Replayer<'a> {
    out: BagWriter,
    ids: Outputs,
    engine: Engine,
    params: &'a NodeParams,
    running: Option<Running>,
    report_seps: Vec<SeparationReport>,
    rejected: Vec<RejectedCommand>,
    repeated: Vec<u32>,
    /// The crossing of the running separation, kept from its stepper before each step.
    crossing: Option<f64>,
}

impl Replayer<'_> {
    fn write<M: RosMessage>(&mut self, id: TopicId, t_ns: u64, msg: &M) -> Result<(), BagError> {
        let data = msgs::try_encode(msg).map_err(|e| {
            BagError::invalid(self.out.file(), format!("encoding {}: {e}", M::TYPE_NAME))
        })?;
        self.out.write(id, t_ns, t_ns, &data)
    }

    fn emit(&mut self, e: &StepEmit, t_ns: u64) -> Result<(), BagError> {
        let m = &e.messages;
        if e.publish {
            self.write(self.ids.cap_pose, t_ns, &m.cap_pose)?;
            self.write(self.ids.cap_state, t_ns, &m.cap_state)?;
            self.write(self.ids.tf, t_ns, &m.tf)?;
            self.write(self.ids.markers, t_ns, &m.markers)?;
            self.write(self.ids.clearance_status, t_ns, &m.clearance_status)?;
        }
        if let Some(c) = &m.contact_event {
            self.write(self.ids.contact_event, t_ns, c)?;
            if let Some(r) = self.running.as_mut() {
                r.contact = Some(c.distance_up_pack);
            }
        }
        Ok(())
    }

    /// Take every step due at or before bag time `t_ns` (all remaining steps for `None`).
    fn advance(&mut self, t_ns: Option<u64>) -> Result<(), BagError> {
        while let Some((k, h)) = self.engine.next_step() {
            let Some(run) = self.running.as_ref() else {
                break;
            };
            let due = run.start_ns + (k as f64 * h * 1e9).round() as u64;
            if t_ns.is_some_and(|t| due > t) {
                break;
            }
            match self.engine.step(to_time(due)) {
                Some(Ok(emit)) => {
                    self.emit(&emit, due)?;
                    if let Some(s) = self.engine.separation() {
                        self.crossing = s.summary().crossing.map(|c| c.distance_up_pack_m);
                    } else if emit.finished {
                        self.finish_run(&emit, emit.summary.clone());
                    }
                }
                Some(Err(status)) => {
                    self.write(self.ids.clearance_status, due, &status)?;
                    let id = status.command_id;
                    self.running = None;
                    self.rejected.push(RejectedCommand {
                        command_id: id,
                        at_ns: due,
                        detail: status.detail,
                    });
                }
                None => break,
            }
        }
        Ok(())
    }

    fn finish_run(&mut self, emit: &StepEmit, summary: Option<crate::model::RunSummary>) {
        let Some(run) = self.running.take() else {
            return;
        };
        let st = &emit.messages.clearance_status;
        let pose = &emit.messages.cap_pose.pose;
        let theta = 2.0 * pose.orientation.y.atan2(pose.orientation.w);
        let outcome = if st.phase == ClearanceStatus::CONTACT {
            Outcome::Contact
        } else {
            Outcome::Cleared
        };
        let (distin, min_clearance, theta) = match &summary {
            Some(s) => (
                s.crossing.map(|c| c.distance_up_pack_m),
                s.min_clearance_m,
                s.final_sample.booster.theta_rad,
            ),
            None => (self.crossing, st.min_clearance, theta),
        };
        self.report_seps.push(SeparationReport {
            command_id: run.command_id,
            start_ns: run.start_ns,
            outcome,
            distin_m: distin,
            contact_distance_up_pack_m: run.contact,
            min_clearance_m: min_clearance,
            final_elapsed_s: st.elapsed,
            final_x_m: pose.position.x,
            final_z_m: pose.position.z,
            final_theta_rad: theta,
            steps: emit.step,
        });
        self.crossing = None;
    }

    fn command(&mut self, c: &SeparationCommand, t_ns: u64) -> Result<(), BagError> {
        match self.engine.command(self.params, c, to_time(t_ns)) {
            CommandOutcome::Accepted(first) => {
                self.running = Some(Running {
                    command_id: c.id,
                    start_ns: t_ns,
                    contact: None,
                });
                self.crossing = None;
                self.emit(&first, t_ns)?;
            }
            CommandOutcome::Rejected(status) => {
                self.write(self.ids.clearance_status, t_ns, &status)?;
                self.rejected.push(RejectedCommand {
                    command_id: c.id,
                    at_ns: t_ns,
                    detail: status.detail,
                });
            }
            CommandOutcome::Repeated(id) => self.repeated.push(id),
        }
        Ok(())
    }
}

/// Which input topic a message is on.
#[derive(Clone, Copy, PartialEq)]
enum Input {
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
    let topics = &options.topics;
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
        let (kind, want) = if t.name == topics.booster_state {
            (Input::Booster, BoosterState::TYPE_NAME)
        } else if t.name == topics.separation_command {
            (Input::Command, SeparationCommand::TYPE_NAME)
        } else if t.name == topics.clock {
            (Input::Clock, Clock::TYPE_NAME)
        } else {
            ignored.push(format!("{} ({})", t.name, t.type_name));
            kinds.push(Input::Other);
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
    let has = |k: Input| kinds.contains(&k);
    if !has(Input::Command) {
        return Err(input_err(format!(
            "no topic {} (nosecap_msgs/msg/SeparationCommand) in the bag, so nothing to replay; it has: {} (remap with --ros-args -r separation_command:=/your/topic)",
            topics.separation_command,
            topic_list(&reader)
        )));
    }
    if !has(Input::Booster) {
        warnings.push(format!(
            "no topic {} in the bag: every command will be REJECTED (no booster state)",
            topics.booster_state
        ));
    }
    let use_clock = reader
        .topic(&topics.clock)
        .is_some_and(|i| reader.topics()[i].message_count > 0);

    let mut out = BagWriter::create(output, options.writer.clone())?;
    let spec = |name: &str, info: &msgs::TypeInfo, q: ros2_client::qos::QosProfile| {
        TopicSpec::from_type_info(name, info, from_dds(&q))
    };
    use crate::msgs::geometry_msgs::PoseStamped;
    use crate::msgs::nosecap_msgs::{CapState, ContactEvent};
    use crate::msgs::tf2_msgs::TFMessage;
    use crate::msgs::visualization_msgs::MarkerArray;
    let ids = Outputs {
        cap_pose: out.add_topic(spec(
            &topics.cap_pose,
            PoseStamped::type_info(),
            node_qos::stream(),
        ))?,
        cap_state: out.add_topic(spec(
            &topics.cap_state,
            CapState::type_info(),
            node_qos::stream(),
        ))?,
        clearance_status: out.add_topic(spec(
            &topics.clearance_status,
            ClearanceStatus::type_info(),
            node_qos::clearance_status(),
        ))?,
        contact_event: out.add_topic(spec(
            &topics.contact_event,
            ContactEvent::type_info(),
            node_qos::contact_event(),
        ))?,
        tf: out.add_topic(spec(&topics.tf, TFMessage::type_info(), node_qos::tf()))?,
        tf_static: out.add_topic(spec(
            &topics.tf_static,
            TFMessage::type_info(),
            node_qos::tf_static(),
        ))?,
        markers: out.add_topic(spec(
            &topics.markers,
            MarkerArray::type_info(),
            node_qos::stream(),
        ))?,
    };
    // Copies of the inputs keep the QoS they were recorded with.
    let mut copies = vec![None; kinds.len()];
    if options.copy_inputs {
        for (i, k) in kinds.iter().enumerate() {
            if *k == Input::Other {
                continue;
            }
            let t = &reader.topics()[i];
            let info = msgs::type_info(&t.type_name)
                .ok_or_else(|| input_err(format!("unknown type {}", t.type_name)))?;
            let mut s = TopicSpec::from_type_info(
                &t.name,
                info,
                crate::bag::QosProfile::default_reliable(),
            );
            s.qos = if t.qos.is_empty() {
                vec![from_dds(&match k {
                    Input::Booster => node_qos::booster_state(),
                    Input::Command => node_qos::separation_command(),
                    _ => node_qos::clock(),
                })]
            } else {
                t.qos.clone()
            };
            copies[i] = Some(out.add_topic(s)?);
        }
    }

    let total = reader.message_count();
    let mut rp = Replayer {
        out,
        ids,
        engine: Engine::new(),
        params: &options.params,
        running: None,
        report_seps: Vec::new(),
        rejected: Vec::new(),
        repeated: Vec::new(),
        crossing: None,
    };
    let mut read = 0u64;
    let mut used = 0u64;
    let mut bad = [0u64; 3];
    let mut clock_ns: Option<u64> = None;
    let mut started = false;
    for m in reader.messages() {
        let m = m?;
        read += 1;
        if read.is_multiple_of(4096) {
            progress(read, total);
        }
        let kind = kinds[m.topic];
        if kind == Input::Other {
            continue;
        }
        // Bag time of this input.
        let now = if use_clock {
            if kind == Input::Clock {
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
        if !started {
            // What the node publishes when it comes up: the fixed frames and an IDLE status.
            started = true;
            let stamp = to_time(now);
            let p = rp.params;
            rp.write(
                rp.ids.tf_static,
                now,
                &crate::ros::node::static_transforms(p, stamp),
            )?;
            let idle =
                crate::msgs::outputs::status(ClearanceStatus::IDLE, 0, "", stamp, &p.frame_id);
            rp.write(rp.ids.clearance_status, now, &idle)?;
        }
        rp.advance(Some(now))?;
        if let Some(id) = copies[m.topic] {
            rp.out.write(
                id,
                now,
                if use_clock { now } else { m.publish_time_ns },
                &m.data,
            )?;
        }
        match kind {
            Input::Booster => match msgs::decode::<BoosterState>(&m.data) {
                Ok(b) => {
                    rp.engine.booster_state(b);
                    used += 1;
                }
                Err(_) => bad[0] += 1,
            },
            Input::Command => match msgs::decode::<SeparationCommand>(&m.data) {
                Ok(c) => {
                    rp.command(&c, now)?;
                    used += 1;
                }
                Err(_) => bad[1] += 1,
            },
            Input::Clock => used += 1,
            Input::Other => {}
        }
    }
    progress(read, total);
    rp.advance(None)?;
    warnings.extend(reader.warnings().iter().skip(opened_warnings).cloned());
    for (n, what) in bad.iter().zip([
        &topics.booster_state,
        &topics.separation_command,
        &topics.clock,
    ]) {
        if *n > 0 {
            warnings.push(format!(
                "{n} messages on {what} could not be decoded and were skipped"
            ));
        }
    }
    if !rp.repeated.is_empty() {
        warnings.push(format!(
            "ignored commands with an id seen before: {}",
            rp.repeated
                .iter()
                .map(u32::to_string)
                .collect::<Vec<_>>()
                .join(", ")
        ));
    }
    let Replayer {
        out,
        report_seps,
        rejected,
        repeated,
        ..
    } = rp;
    let output = out.finish()?;
    Ok(ReplayReport {
        separations: report_seps,
        rejected,
        repeated,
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

/// One line per separation: outcome, DISTIN, min clearance.
pub fn summary_line(s: &SeparationReport) -> String {
    let outcome = match s.outcome {
        Outcome::Cleared => "CLEARED",
        Outcome::Contact => "CONTACT",
    };
    let distin = s
        .distin_m
        .map(|d| format!("{d:.4} m"))
        .unwrap_or_else(|| "none".into());
    format!(
        "separation {} at {}.{:09} s: {outcome}, DISTIN {distin}, min clearance {:.4} m, final x {:.4} m z {:.4} m theta {:.4} rad after {:.4} s",
        s.command_id,
        s.start_ns / 1_000_000_000,
        s.start_ns % 1_000_000_000,
        s.min_clearance_m,
        s.final_x_m,
        s.final_z_m,
        s.final_theta_rad,
        s.final_elapsed_s
    )
}
