//! The engine: booster state and separation commands in, the node's output messages out, with
//! no DDS, no clock and no I/O. The live node (`crate::ros`), replay (`nosecap replay`), the
//! demo and `nosecap bag make` all drive it, so they answer the same inputs with the same
//! messages in the same order.
//!
//! Owns: the command rules (a command latches the latest booster state as the initial conditions
//! and starts a [`Separation`]; one with no booster state yet, a non-finite or out-of-range
//! field, or one arriving while a separation runs is `REJECTED` with a detail saying why; a
//! repeated id is ignored), the [`EngineConfig`] the node's parameters wrap, the table of the
//! node's topics ([`topics`]), the one [`Output`] enum (one published message) and its order
//! ([`output`]), what one step publishes ([`StepOutputs`]), the start-up
//! messages and the step schedule ([`schedule`]); replay in bag time drives it from
//! [`crate::pipeline::bag_time`].
//!
//! Each [`Engine::step`] advances the running separation one step (the model's
//! [`crate::model::StepResult`]) and returns its [`StepOutputs`] (the sample's messages built by
//! [`crate::msgs::outputs`]); the run ends in `CLEARED` or `CONTACT`.
//!
//! Depends on [`crate::model`] and [`crate::msgs`] only.

pub mod config;
pub mod output;
pub mod schedule;
pub mod topics;

pub use config::EngineConfig;
pub use output::{startup, static_transforms, Output};

use crate::model::separation::MAX_STEPS;
use crate::model::tables::Table1;
use crate::model::{atmosphere, AeroMode, Case, Conditions, ModelError, RunOptions, Separation};
use crate::msgs::builtin_interfaces::Time;
use crate::msgs::nosecap_msgs::{BoosterState, ClearanceStatus, SeparationCommand};
use crate::msgs::outputs::{self, OutputBuilder, SampleMessages, DEFAULT_TRAIL_POINTS};
use std::collections::{HashSet, VecDeque};
use std::sync::Arc;

/// How many recent command ids are remembered to ignore repeats.
pub const REMEMBERED_IDS: usize = 4096;

/// What the node publishes for one step (or at the start, for step 0): the sample's
/// [`SampleMessages`], which of them are due, and the run's summary and static markers, handed
/// out as [`Output`]s by [`StepOutputs::outputs`].
#[derive(Debug, Clone)]
pub struct StepOutputs {
    pub command_id: u32,
    /// Steps taken (0: the initial sample).
    pub step: u64,
    /// Elapsed time of the sample, s.
    pub elapsed_s: f64,
    /// The run's last step (the status is CLEARED or CONTACT).
    pub finished: bool,
    /// Whether the per-step streams (pose, state, tf, markers, status) are due at this step
    /// (`publish_every`; the first, last and event steps always are).
    pub publish: bool,
    /// The messages of this sample.
    pub messages: SampleMessages,
    /// The run's summary, on its last step.
    pub summary: Option<crate::model::RunSummary>,
    /// `markers_static` for the run's vehicle, at step 0.
    pub markers_static: Option<crate::msgs::visualization_msgs::MarkerArray>,
}

impl StepOutputs {
    /// The messages to publish, in the one order: the per-step streams when due (`cap_pose`,
    /// `cap_state`, `/tf`, `markers`, `clearance_status`), then the step's `contact_event`, then
    /// (step 0) `markers_static`.
    pub fn outputs(&self) -> impl Iterator<Item = Output> + '_ {
        let m = &self.messages;
        let streams = self.publish.then(|| {
            [
                Output::CapPose(m.cap_pose.clone()),
                Output::CapState(m.cap_state.clone()),
                Output::Tf(m.tf.clone()),
                Output::Markers(m.markers.clone()),
                Output::ClearanceStatus(m.clearance_status.clone()),
            ]
        });
        streams
            .into_iter()
            .flatten()
            .chain(m.contact_event.clone().map(Output::ContactEvent))
            .chain(self.markers_static.clone().map(Output::MarkersStatic))
    }
}

/// What became of a command.
#[derive(Debug, Clone)]
pub enum CommandOutcome {
    /// Started: publish the initial sample's outputs.
    Accepted(Box<StepOutputs>),
    /// Refused: publish this `REJECTED` status.
    Rejected(ClearanceStatus),
    /// An id seen before: ignored (log it).
    Repeated(u32),
}

/// A separation in progress.
struct ActiveSeparation {
    command_id: u32,
    sep: Separation,
    publish_every: u32,
    builder: OutputBuilder,
}

/// Ids seen recently, bounded.
#[derive(Default)]
struct RecentIds {
    order: VecDeque<u32>,
    set: HashSet<u32>,
}

impl RecentIds {
    /// Remember `id`; false when it was already known.
    fn insert(&mut self, id: u32) -> bool {
        if !self.set.insert(id) {
            return false;
        }
        self.order.push_back(id);
        if self.order.len() > REMEMBERED_IDS {
            if let Some(old) = self.order.pop_front() {
                self.set.remove(&old);
            }
        }
        true
    }
}

/// The node's state.
pub struct Engine {
    booster: Option<BoosterState>,
    run: Option<ActiveSeparation>,
    ids: RecentIds,
    pressure: Arc<Table1>,
    last_status: ClearanceStatus,
}

impl Default for Engine {
    fn default() -> Self {
        Self::new()
    }
}

/// Why a booster state and a command cannot start a separation: the message whose field broke
/// its rule, with the field, its value and the rule (`field = value: rule`).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum InvalidInput {
    /// A field of the latest `booster_state`.
    #[error("booster_state.{0}")]
    BoosterState(String),
    /// A field of the `separation_command`.
    #[error("separation_command.{0}")]
    SeparationCommand(String),
}

/// `v` if it is finite; else the rule `field` broke.
fn finite(field: &str, v: f64) -> Result<f64, String> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(format!("{field} = {v}: must be a finite number"))
    }
}

/// Initial conditions from a booster state and a command; the error says which field broke
/// which rule.
pub fn conditions(b: &BoosterState, c: &SeparationCommand) -> Result<Conditions, InvalidInput> {
    let bs = |field: &str, v: f64| finite(field, v).map_err(InvalidInput::BoosterState);
    bs("altitude", b.altitude)?;
    let density = bs("air_density", b.air_density)?;
    let gravity = bs("gravity", b.gravity)?;
    if density < 0.0 {
        return Err(InvalidInput::BoosterState(format!(
            "air_density = {density}: must be 0 (from altitude) or a positive density in kg/m^3"
        )));
    }
    if gravity < 0.0 {
        return Err(InvalidInput::BoosterState(format!(
            "gravity = {gravity}: must be 0 (from altitude) or a positive gravity in m/s^2"
        )));
    }
    let from_altitude = |e: ModelError| InvalidInput::BoosterState(e.to_string());
    let density = if density == 0.0 {
        atmosphere::standard_air(b.altitude)
            .map_err(from_altitude)?
            .density_kg_m3
    } else {
        density
    };
    let gravity = if gravity == 0.0 {
        atmosphere::gravity(b.altitude).map_err(from_altitude)?
    } else {
        gravity
    };
    let cond = Conditions {
        angle_of_attack_rad: b.angle_of_attack,
        dynamic_pressure_pa: b.dynamic_pressure,
        flight_path_angle_rad: b.flight_path_angle,
        pitch_rate_rad_s: b.pitch_rate,
        delta_v_mps: c.delta_v,
        air_density_kg_m3: density,
        gravity_mps2: gravity,
    };
    cond.validate().map_err(|e| match &e {
        // The one field of the conditions that the command gives.
        ModelError::InvalidValue { field, .. } if field == "delta_v" => {
            InvalidInput::SeparationCommand(e.to_string())
        }
        _ => InvalidInput::BoosterState(e.to_string()),
    })?;
    Ok(cond)
}

/// The booster state and command that give `cond` (the inverse of [`conditions`]): density and
/// gravity given (altitude 0), the command's `id` and stamps left to the caller, its duration
/// to the engine's settings.
pub fn inputs_for(cond: &Conditions) -> (BoosterState, SeparationCommand) {
    (
        BoosterState {
            altitude: 0.0,
            dynamic_pressure: cond.dynamic_pressure_pa,
            angle_of_attack: cond.angle_of_attack_rad,
            flight_path_angle: cond.flight_path_angle_rad,
            pitch_rate: cond.pitch_rate_rad_s,
            air_density: cond.air_density_kg_m3,
            gravity: cond.gravity_mps2,
            ..Default::default()
        },
        SeparationCommand {
            delta_v: cond.delta_v_mps,
            duration: 0.0,
            ..Default::default()
        },
    )
}

/// The run options of a command under the engine's settings.
pub fn run_options(p: &EngineConfig, c: &SeparationCommand) -> Result<RunOptions, InvalidInput> {
    let duration = finite("duration", c.duration).map_err(InvalidInput::SeparationCommand)?;
    if duration < 0.0 {
        return Err(InvalidInput::SeparationCommand(format!(
            "duration = {duration}: must be 0 (the node's default, {} s) or a positive run \
             length in s",
            p.duration_s
        )));
    }
    let o = RunOptions {
        integrator: p.integrator,
        step_s: p.step_s,
        duration_s: if duration == 0.0 {
            p.duration_s
        } else {
            duration
        },
        aero_mode: if c.free_flight {
            AeroMode::FreeFlight
        } else {
            AeroMode::Proximity
        },
        aero_on: true,
    };
    o.total_steps().map_err(|e| {
        InvalidInput::SeparationCommand(format!(
            "{e} (at most {MAX_STEPS} steps of {} s)",
            p.step_s
        ))
    })?;
    Ok(o)
}

impl Engine {
    /// An idle engine (no booster state, no run).
    pub fn new() -> Self {
        Self {
            booster: None,
            run: None,
            ids: RecentIds::default(),
            pressure: Arc::new(Table1::zero()),
            last_status: outputs::status(ClearanceStatus::IDLE, 0, "", Time::default(), ""),
        }
    }

    /// Latch the latest booster state.
    pub fn booster_state(&mut self, b: BoosterState) {
        self.booster = Some(b);
    }

    /// The latest booster state.
    pub fn latest_booster_state(&self) -> Option<&BoosterState> {
        self.booster.as_ref()
    }

    /// Whether a separation is running.
    pub fn is_running(&self) -> bool {
        self.run.is_some()
    }

    /// The id of the running command.
    pub fn running_id(&self) -> Option<u32> {
        self.run.as_ref().map(|r| r.command_id)
    }

    /// The last status published (what a late joiner sees).
    pub fn last_status(&self) -> &ClearanceStatus {
        &self.last_status
    }

    /// The case a command would run: the same inputs [`Case::run`] takes.
    pub fn case_for(
        &self,
        p: &EngineConfig,
        b: &BoosterState,
        c: &SeparationCommand,
    ) -> Result<Case, InvalidInput> {
        Ok(Case {
            name: format!("command {}", c.id),
            vehicle: p.vehicle.clone(),
            pressure: self.pressure.clone(),
            conditions: conditions(b, c)?,
            options: run_options(p, c)?,
        })
    }

    /// Handle a command under settings `p`; outputs are stamped `stamp`.
    pub fn command(
        &mut self,
        p: &EngineConfig,
        c: &SeparationCommand,
        stamp: Time,
    ) -> CommandOutcome {
        if !self.ids.insert(c.id) {
            return CommandOutcome::Repeated(c.id);
        }
        let detail = if let Some(r) = &self.run {
            Err(format!(
                "busy: separation {} is running; wait for its CLEARED or CONTACT status",
                r.command_id
            ))
        } else if let Some(b) = &self.booster {
            self.case_for(p, b, c)
                .map_err(|e| e.to_string())
                .and_then(|case| case.start().map_err(|e| e.to_string()))
        } else {
            Err(
                "no booster_state received yet: publish nosecap_msgs/msg/BoosterState before \
                 a separation command"
                    .to_string(),
            )
        };
        let sep = match detail {
            Ok(sep) => sep,
            Err(detail) => {
                let s = outputs::status(
                    ClearanceStatus::REJECTED,
                    c.id,
                    detail,
                    stamp,
                    &p.frames.booster,
                );
                self.last_status = s.clone();
                return CommandOutcome::Rejected(s);
            }
        };
        let mut builder = OutputBuilder::new(c.id, p.frames.clone(), DEFAULT_TRAIL_POINTS);
        let messages = builder.initial(&sep, stamp);
        self.last_status = messages.clearance_status.clone();
        self.run = Some(ActiveSeparation {
            command_id: c.id,
            sep,
            publish_every: p.publish_every.max(1),
            builder,
        });
        CommandOutcome::Accepted(Box::new(StepOutputs {
            command_id: c.id,
            step: 0,
            elapsed_s: 0.0,
            finished: false,
            publish: true,
            messages,
            summary: None,
            // The run's vehicle (the `vehicle` parameter may have changed since the start).
            markers_static: Some(output::static_markers(p, stamp)),
        }))
    }

    /// The step the running separation takes next (1 for the first), and its step size, s.
    pub fn next_step(&self) -> Option<(u64, f64)> {
        self.run
            .as_ref()
            .map(|r| (r.sep.current().step + 1, r.sep.case().options.step_s))
    }

    /// Advance the running separation one step, stamping its outputs `stamp`. `None` when
    /// nothing runs. A model error ends the run with a `REJECTED` status naming it.
    pub fn step(&mut self, stamp: Time) -> Option<Result<StepOutputs, ClearanceStatus>> {
        let run = self.run.as_mut()?;
        let out = match run.sep.step() {
            Ok(Some(out)) => out,
            Ok(None) => {
                // Cannot happen: the run is dropped on its last step.
                self.run = None;
                return None;
            }
            Err(e) => {
                let s = outputs::status(
                    ClearanceStatus::REJECTED,
                    run.command_id,
                    format!("the integration stopped: {e}"),
                    stamp,
                    &run.builder.frames().booster.clone(),
                );
                self.run = None;
                self.last_status = s.clone();
                return Some(Err(s));
            }
        };
        let messages = run.builder.step(&run.sep, &out, stamp);
        let publish = out.finished
            || out.contact.is_some()
            || out.crossing.is_some()
            || out.sample.step % u64::from(run.publish_every) == 0;
        let emit = StepOutputs {
            command_id: run.command_id,
            step: out.sample.step,
            elapsed_s: out.sample.elapsed_s,
            finished: out.finished,
            publish,
            messages,
            summary: out.finished.then(|| run.sep.summary()),
            markers_static: None,
        };
        if publish {
            self.last_status = emit.messages.clearance_status.clone();
        }
        if out.finished {
            self.run = None;
        }
        Some(Ok(emit))
    }

    /// Stop the running separation (its `~/separate` goal was canceled): the `CANCELED`
    /// status of the last step taken, stamped `stamp`, and the run's summary so far. `None`
    /// when nothing runs.
    pub fn cancel(&mut self, stamp: Time) -> Option<(ClearanceStatus, crate::model::RunSummary)> {
        let run = self.run.take()?;
        let mut s = run.builder.final_status(&run.sep, stamp);
        s.phase = ClearanceStatus::CANCELED;
        s.detail = format!(
            "canceled after {} of {} steps",
            run.sep.current().step,
            run.sep.total_steps()
        );
        self.last_status = s.clone();
        Some((s, run.sep.summary()))
    }

    /// The run in progress: its stepper (read-only).
    pub fn separation(&self) -> Option<&Separation> {
        self.run.as_ref().map(|r| &r.sep)
    }
}
