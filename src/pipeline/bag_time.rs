//! Replay in bag time, without I/O: inputs (`booster_state`, `separation_command`, `/clock`) at
//! their bag times go through the [`Engine`] and every output the node would publish comes out
//! with the bag time it is due at, in the order of [`crate::engine::output`]. `nosecap replay`
//! ([`super::replay()`]) feeds it from an input bag and writes what comes out to a new one.
//!
//! A separation accepted at bag time `t0` has its step `k` due at `t0 + k * step` ([`due_ns`]);
//! before each input is handled every step already due is taken ([`Replay::advance`]), so a
//! command arriving while a separation runs is `REJECTED` exactly as live. At the first input
//! come the start-up messages, as at the node's start. After the last input,
//! [`Replay::finish`] runs the running separation to its end.

use crate::engine::schedule::due_ns;
use crate::engine::{startup, CommandOutcome, Engine, EngineConfig, Output, StepOutputs};
use crate::model::Outcome;
use crate::msgs::builtin_interfaces::Time;
use crate::msgs::nosecap_msgs::{BoosterState, ClearanceStatus, SeparationCommand};
use crate::msgs::rosgraph_msgs::Clock;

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

/// One input of a replay: a message on `booster_state`, `separation_command` or `/clock` at its
/// bag time (what a replay reads and a scenario's bag holds; the live node's loop takes
/// `crate::ros::driver::DriverInput`).
#[derive(Debug, Clone, PartialEq)]
pub enum ReplayInput {
    Booster(BoosterState),
    Command(SeparationCommand),
    /// Bag time itself: the caller gives each input its time, so [`Replay::input`] takes
    /// nothing from it.
    Clock(Clock),
}

/// What became of the commands of a replay.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Outcomes {
    pub separations: Vec<SeparationReport>,
    pub rejected: Vec<RejectedCommand>,
    /// Commands ignored because their id was seen before.
    pub repeated: Vec<u32>,
}

/// Bag time (ns since the epoch) as a ROS time.
pub fn to_time(ns: u64) -> Time {
    Time {
        sec: (ns / 1_000_000_000).min(i32::MAX as u64) as i32,
        nanosec: (ns % 1_000_000_000) as u32,
    }
}

/// A separation being followed, for the report.
struct FollowedSeparation {
    command_id: u32,
    start_ns: u64,
    contact: Option<f64>,
}

/// The engine driven in bag time.
pub struct Replay {
    engine: Engine,
    config: EngineConfig,
    running: Option<FollowedSeparation>,
    started: bool,
    outcomes: Outcomes,
    /// The crossing of the running separation, kept from its stepper before each step.
    crossing: Option<f64>,
}

impl Replay {
    pub fn new(config: EngineConfig) -> Self {
        Self {
            engine: Engine::new(),
            config,
            running: None,
            started: false,
            outcomes: Outcomes::default(),
            crossing: None,
        }
    }

    fn emit<E>(
        &mut self,
        e: &StepOutputs,
        t_ns: u64,
        sink: &mut impl FnMut(u64, Output) -> Result<(), E>,
    ) -> Result<(), E> {
        for o in e.outputs() {
            if let (Output::ContactEvent(c), Some(r)) = (&o, self.running.as_mut()) {
                r.contact = Some(c.distance_up_pack);
            }
            sink(t_ns, o)?;
        }
        Ok(())
    }

    /// Up to bag time `t_ns` (before the input at that time is handled): the start-up messages
    /// before the first input, then every step due at or before `t_ns` (all remaining steps for
    /// `None`).
    pub fn advance<E>(
        &mut self,
        t_ns: Option<u64>,
        sink: &mut impl FnMut(u64, Output) -> Result<(), E>,
    ) -> Result<(), E> {
        if let (false, Some(now)) = (self.started, t_ns) {
            self.started = true;
            for o in startup(&self.config, to_time(now)) {
                sink(now, o)?;
            }
        }
        while let Some((k, h)) = self.engine.next_step() {
            let Some(run) = self.running.as_ref() else {
                break;
            };
            let due = due_ns(run.start_ns, k, h);
            if t_ns.is_some_and(|t| due > t) {
                break;
            }
            match self.engine.step(to_time(due)) {
                Some(Ok(emit)) => {
                    self.emit(&emit, due, sink)?;
                    if let Some(s) = self.engine.separation() {
                        self.crossing = s.summary().crossing.map(|c| c.distance_up_pack_m);
                    } else if emit.finished {
                        self.finish_run(&emit, emit.summary.clone());
                    }
                }
                Some(Err(status)) => {
                    let id = status.command_id;
                    let detail = status.detail.clone();
                    sink(due, Output::ClearanceStatus(status))?;
                    self.running = None;
                    self.outcomes.rejected.push(RejectedCommand {
                        command_id: id,
                        at_ns: due,
                        detail,
                    });
                }
                None => break,
            }
        }
        Ok(())
    }

    fn finish_run(&mut self, emit: &StepOutputs, summary: Option<crate::model::RunSummary>) {
        let Some(run) = self.running.take() else {
            return;
        };
        let st = &emit.messages.clearance_status;
        let pose = &emit.messages.cap_pose.pose;
        // The attitude change as published (CapState.pitch), not read back from the pose's
        // quaternion (built about y from minus the pitch).
        let theta = emit.messages.cap_state.pitch;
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
        self.outcomes.separations.push(SeparationReport {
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

    /// Handle an input at bag time `t_ns` (after [`Replay::advance`] to `t_ns`).
    pub fn input<E>(
        &mut self,
        t_ns: u64,
        input: ReplayInput,
        sink: &mut impl FnMut(u64, Output) -> Result<(), E>,
    ) -> Result<(), E> {
        let c = match input {
            ReplayInput::Booster(b) => {
                self.engine.booster_state(b);
                return Ok(());
            }
            ReplayInput::Command(c) => c,
            ReplayInput::Clock(_) => return Ok(()),
        };
        match self.engine.command(&self.config, &c, to_time(t_ns)) {
            CommandOutcome::Accepted(first) => {
                self.running = Some(FollowedSeparation {
                    command_id: c.id,
                    start_ns: t_ns,
                    contact: None,
                });
                self.crossing = None;
                self.emit(&first, t_ns, sink)?;
            }
            CommandOutcome::Rejected(status) => {
                let detail = status.detail.clone();
                sink(t_ns, Output::ClearanceStatus(status))?;
                self.outcomes.rejected.push(RejectedCommand {
                    command_id: c.id,
                    at_ns: t_ns,
                    detail,
                });
            }
            CommandOutcome::Repeated(id) => self.outcomes.repeated.push(id),
        }
        Ok(())
    }

    /// Run the running separation to its end; what became of every command.
    pub fn finish<E>(
        mut self,
        sink: &mut impl FnMut(u64, Output) -> Result<(), E>,
    ) -> Result<Outcomes, E> {
        self.advance(None, sink)?;
        Ok(self.outcomes)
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
