//! The node's loop without DDS: the [`Driver`] runs the [`Engine`] over a stream of [`DriverInput`]s,
//! hands what it emits to a [`Sink`], and paces each separation by one of three strategies
//! ([`Pace`]): as fast as possible (`time_scale` 0), real time or N times real time
//! (`time_scale` N: wall-clock deadlines), or sim time (`use_sim_time`: steps follow `/clock`).
//! `crate::ros::node` feeds it from DDS and publishes and records what the sink receives; tests
//! feed it from a channel under tokio's paused clock.
//!
//! At `time_scale` 0 a run hands out its first output (step 0's `cap_pose`) alone and the
//! rest once that is delivered ([`Sink::delivered`], at most [`FIRST_DELIVERY_MAX`]).
//!
//! Pacing is decided when a command is accepted, from the parameters then: `use_sim_time`
//! first, then `time_scale`. While a separation runs, inputs are still handled between steps, so
//! a command that arrives meanwhile is refused as busy (by the engine's rule).
//!
//! Real time: step k of a run started at instant t0 is due at `t0 + k * step / time_scale`
//! ([`Pacer`]), waited for by the precise timer of [`super::timer`] ([`Timer::Precise`]: tokio's
//! timer to within [`FINE_WINDOW`] of the deadline, then a timer thread of its own); under a
//! paused test clock [`Timer::Tokio`] waits on tokio's timer alone.

use super::lifecycle::{CallbackReturn, Machine, Step};
use super::log::Logger;
use super::params::NodeParams;
use super::time::{Pacer, PacingStats, RosClock};
use super::timer::{wait_until, Waiting};
pub use super::timer::{Timer, FINE_WINDOW};
use crate::engine::schedule::SimSchedule;
use crate::engine::{CommandOutcome, Engine, Output, StepOutputs};
use crate::msgs::builtin_interfaces::Time;
use crate::msgs::lifecycle_msgs::{State, TransitionEvent};
use crate::msgs::nosecap_msgs::{BoosterState, ClearanceStatus, SeparationCommand};
use crate::msgs::rosgraph_msgs::Clock;
use std::future::Future;
use std::sync::{Arc, Mutex};
use tokio::sync::oneshot;
use tokio::time::{Duration, Instant};

/// One input of the node's loop, as received: a message on one of its input topics, or a
/// request of its action or lifecycle services (a replay's input is
/// `crate::pipeline::ReplayInput`).
#[derive(Debug)]
pub enum DriverInput {
    Booster(BoosterState),
    Command(SeparationCommand),
    Clock(Clock),
    /// A `~/separate` goal: its command, handled as one from the topic; answered Ok
    /// (accepted) or with the refusal.
    Goal {
        command: SeparationCommand,
        reply: oneshot::Sender<Result<(), String>>,
    },
    /// Cancel the goal's run: answered true when its run was stopped.
    Cancel {
        reply: oneshot::Sender<bool>,
    },
    /// A `~/change_state` request (a managed node): answered with the service's `success`.
    Lifecycle(super::lifecycle::ChangeRequest),
}

/// Where the driver's inputs come from.
pub trait Inputs {
    /// The next input; `None` ends the loop.
    fn next(&mut self) -> impl Future<Output = Option<DriverInput>>;
}

/// What the driver tells the node besides its outputs (for `/diagnostics` and `~/separate`).
#[derive(Debug, Clone, Copy)]
pub enum Note<'a> {
    Accepted,
    Rejected(&'a str),
    Repeated,
    /// A real-time run ended: pacing error (p50, p99, max) in ns over `steps` steps.
    PacedRun {
        summary: (i64, i64, i64),
        steps: usize,
    },
    /// A `~/separate` goal started the run of this command id.
    GoalAccepted(u32),
    /// A step's outputs, before they are handed out.
    StepOutputs(&'a StepOutputs),
    /// The goal's run was canceled: its CANCELED status and summary so far.
    Canceled(&'a ClearanceStatus, &'a crate::model::RunSummary),
    /// A managed node changed state (one half of a transition): publish on
    /// `~/transition_event`.
    Transition(&'a TransitionEvent),
    /// A managed node's state after a transition, and why its last configure failed (for
    /// `/diagnostics`).
    Lifecycle {
        state: &'a str,
        failure: Option<&'a str>,
    },
}

/// Where the driver's outputs go.
pub trait Sink {
    /// An input, before it is handled (a recording keeps it).
    fn input(&mut self, _input: &DriverInput) {}
    /// A message to publish, in the engine's order.
    fn output(&mut self, output: Output);
    /// A command's fate or a run's pacing.
    fn note(&mut self, _note: Note<'_>) {}
    /// Resolves once the outputs handed out so far have reached their receivers, as far as the
    /// sink can tell (the node: acknowledged by every matched reliable subscriber); at once by
    /// default. At `time_scale` 0 the driver waits for it, at most [`FIRST_DELIVERY_MAX`],
    /// between a run's first output (its `cap_pose`) and the rest of the run.
    fn delivered(&mut self) -> impl Future<Output = ()> {
        std::future::ready(())
    }
}

/// At `time_scale` 0, how long the rest of a run waits at most for its first output (step 0's
/// `cap_pose`) to be delivered ([`Sink::delivered`]). The rest (step 0's other outputs and
/// the start log line, then 40 steps, about 200 writes) then follows at once. Without the
/// wait it follows while the first `cap_pose` is still on its way: a woken thread is queued
/// on its waker's CPU, so the RustDDS event loop sends the `cap_pose` only once the node's
/// task stops writing, and the subscriber's task takes it only once its event loop has read
/// what came after it (`benches/node_latency.sh`; README). Acknowledgement normally takes one
/// round trip; the bound keeps a subscriber that never acknowledges from holding the run
/// (tokio's timer: up to a millisecond more).
pub const FIRST_DELIVERY_MAX: Duration = Duration::from_millis(1);

/// How the running separation is paced.
#[derive(Debug)]
pub enum Pace {
    /// `time_scale` 0: step after step, yielding between steps so inputs are still handled;
    /// the rest of the run waits until its first output is delivered, at most until
    /// `first_delivered_by` (see [`FIRST_DELIVERY_MAX`]).
    Fast { first_delivered_by: Option<Instant> },
    /// `time_scale` > 0: wall-clock deadlines, and the pacing error of each step.
    Real(Pacer, PacingStats),
    /// `use_sim_time`: steps due by `/clock`, caught up in whole steps.
    Sim(SimSchedule),
}

/// The engine, its pacing and its clock.
pub struct Driver {
    engine: Engine,
    pace: Option<Pace>,
    clock: Arc<RosClock>,
    params: Arc<Mutex<NodeParams>>,
    log: Logger,
    timer: Timer,
    waiting: Waiting,
    last_clock_ns: Option<i64>,
    /// The command id of the run a `~/separate` goal started.
    goal: Option<u32>,
    /// The rest of a `time_scale` 0 run's first step and its start log line, handed out once
    /// the first output is delivered (or before anything else the driver does).
    first_rest: Option<(Vec<Output>, String)>,
    /// Every real-time step's pacing error since the start, ns (for a benchmark).
    history: Option<Vec<i64>>,
    /// A managed node's state machine (`None`: unmanaged, always active).
    lifecycle: Option<Machine>,
}

/// The `detail` of a command refused because a managed node is not active.
pub const INACTIVE: &str = "inactive";

impl Driver {
    /// A driver reading ROS time from `clock` and the current parameters from `params`.
    pub fn new(
        clock: Arc<RosClock>,
        params: Arc<Mutex<NodeParams>>,
        log: Logger,
        timer: Timer,
    ) -> Self {
        Self {
            engine: Engine::new(),
            pace: None,
            clock,
            params,
            log,
            timer,
            waiting: None,
            last_clock_ns: None,
            goal: None,
            first_rest: None,
            history: None,
            lifecycle: None,
        }
    }

    /// Make the node managed by `machine` (starting in its state, `unconfigured`): commands
    /// and goals are refused until it is active.
    pub fn manage(&mut self, machine: Machine) {
        self.lifecycle = Some(machine);
    }

    /// Whether commands and goals are accepted (always, unmanaged).
    pub fn is_active(&self) -> bool {
        self.lifecycle
            .as_ref()
            .is_none_or(|m| m.id() == State::PRIMARY_STATE_ACTIVE)
    }

    /// Keep every real-time step's pacing error (see [`Driver::pacing_history`]).
    pub fn keep_pacing_history(&mut self) {
        self.history = Some(Vec::new());
    }

    /// Every real-time step's pacing error (actual minus due), ns, when kept.
    pub fn pacing_history(&self) -> &[i64] {
        self.history.as_deref().unwrap_or(&[])
    }

    /// The engine (read-only).
    pub fn engine(&self) -> &Engine {
        &self.engine
    }

    /// How the running separation is paced.
    pub fn pace(&self) -> Option<&Pace> {
        self.pace.as_ref()
    }

    fn params(&self) -> NodeParams {
        self.params
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .clone()
    }

    /// Run until `shutdown` resolves or the inputs end.
    pub async fn run(
        &mut self,
        inputs: &mut impl Inputs,
        sink: &mut impl Sink,
        shutdown: impl Future<Output = ()>,
    ) {
        futures::pin_mut!(shutdown);
        loop {
            let next = self.engine.next_step().map(|(k, _)| k);
            let due = match (&self.pace, next) {
                (Some(Pace::Real(p, _)), Some(k)) => Some(Due::At(p.due(k))),
                (Some(Pace::Fast { first_delivered_by }), Some(_)) => {
                    Some(first_delivered_by.map_or(Due::Now, Due::Delivered))
                }
                _ => None,
            };
            let timer = self.timer;
            let waiting = &mut self.waiting;
            let delivered = &mut *sink;
            let step_due = async move {
                match due {
                    Some(Due::At(t)) => wait_until(t, timer, waiting).await,
                    Some(Due::Delivered(by)) => {
                        let _ = tokio::time::timeout_at(by, delivered.delivered()).await;
                    }
                    Some(Due::Now) => tokio::task::yield_now().await,
                    None => std::future::pending().await,
                }
            };
            tokio::select! {
                biased;
                _ = &mut shutdown => break,
                i = inputs.next() => match i {
                    Some(i) => self.input(i, sink),
                    None => break,
                },
                _ = step_due => self.step_due(sink),
            }
        }
        self.send_first_rest(sink);
    }

    /// Hand out the rest of a fast run's first step, if it is waiting.
    fn send_first_rest(&mut self, sink: &mut impl Sink) {
        if let Some((outputs, line)) = self.first_rest.take() {
            for o in outputs {
                sink.output(o);
            }
            self.log.info(line);
        }
    }

    /// Handle one input.
    pub fn input(&mut self, input: DriverInput, sink: &mut impl Sink) {
        // What the run's first step still holds came before this input.
        self.send_first_rest(sink);
        sink.input(&input);
        match input {
            DriverInput::Booster(b) => self.engine.booster_state(b),
            DriverInput::Command(c) => {
                // A refusal is published as a REJECTED status; nobody else to tell.
                let _ = self.command(&c, sink);
            }
            DriverInput::Clock(m) => self.clock_tick(m.clock.to_nanos(), sink),
            DriverInput::Goal { command, reply } => {
                self.log
                    .info(format!("~/separate goal: separation {}", command.id));
                let answer = self.command(&command, sink);
                match &answer {
                    Ok(()) => {
                        self.goal = Some(command.id);
                        sink.note(Note::GoalAccepted(command.id));
                    }
                    Err(why) if why == INACTIVE => self.log.warn(format!(
                        "~/separate goal for separation {} rejected: the node is not active \
                         (lifecycle state {}); activate it through ~/change_state first",
                        command.id,
                        self.state_label()
                    )),
                    Err(why) => self.log.info(format!(
                        "~/separate goal for separation {} rejected: {why}",
                        command.id
                    )),
                }
                let _ = reply.send(answer);
            }
            DriverInput::Cancel { reply } => {
                let stopped = match self.goal {
                    Some(id) if self.engine.running_id() == Some(id) => self.cancel_run(sink),
                    _ => false,
                };
                let _ = reply.send(stopped);
            }
            DriverInput::Lifecycle(request) => {
                let success = self.change_state(&request.transition, sink);
                let _ = request.reply.send(success);
            }
        }
    }

    /// The managed node's state label (`active` unmanaged).
    fn state_label(&self) -> &'static str {
        super::lifecycle::label(
            self.lifecycle
                .as_ref()
                .map_or(State::PRIMARY_STATE_ACTIVE, Machine::id),
        )
    }

    /// Stop the running separation with its CANCELED status (a canceled goal, a deactivation);
    /// true when one ran.
    fn cancel_run(&mut self, sink: &mut impl Sink) -> bool {
        self.send_first_rest(sink);
        let stamp = Time::from_nanos(self.clock.now_ns());
        let Some((s, summary)) = self.engine.cancel(stamp) else {
            return false;
        };
        self.log.info(format!(
            "separation {} CANCELED after {:.6} s: min clearance {:.4} m",
            s.command_id, s.elapsed, s.min_clearance
        ));
        self.pace = None;
        self.goal = None;
        sink.note(Note::Canceled(&s, &summary));
        sink.output(Output::ClearanceStatus(s));
        true
    }

    /// A `~/change_state` request on a managed node: the transition's walk through the state
    /// machine with the node's callbacks; true when the transition succeeded. Unmanaged, false.
    fn change_state(
        &mut self,
        request: &crate::msgs::lifecycle_msgs::Transition,
        sink: &mut impl Sink,
    ) -> bool {
        let Some(machine) = self.lifecycle.clone() else {
            return false;
        };
        let mut failure: Option<String> = None;
        let outcome = machine.change_state(request, |step| match step {
            Step::Event(e) => {
                self.log.info(format!(
                    "lifecycle: {} -> {}",
                    e.start_state.label, e.goal_state.label
                ));
                sink.note(Note::Transition(&e));
                CallbackReturn::Success
            }
            Step::Callback { state, from } => self.on_transition(state, from, sink, &mut failure),
        });
        match outcome {
            Ok(o) => {
                sink.note(Note::Lifecycle {
                    state: self.state_label(),
                    failure: failure.as_deref(),
                });
                o == CallbackReturn::Success
            }
            Err(why) => {
                self.log.warn(format!(
                    "~/change_state {{id: {}, label: '{}'}} refused: {why}",
                    request.id, request.label
                ));
                false
            }
        }
    }

    /// The node's callback for the transitional state `state` (entered from `previous`).
    fn on_transition(
        &mut self,
        state: u8,
        previous: u8,
        sink: &mut impl Sink,
        failure: &mut Option<String>,
    ) -> CallbackReturn {
        match state {
            State::TRANSITION_STATE_CONFIGURING => match self.configure() {
                Ok(line) => {
                    self.log.info(line);
                    CallbackReturn::Success
                }
                Err(why) => {
                    self.log.error(format!("configure failed: {why}"));
                    *failure = Some(why);
                    CallbackReturn::Failure
                }
            },
            State::TRANSITION_STATE_ACTIVATING => {
                // The outputs start with the static frame and the pack, as an unmanaged node's
                // do at start.
                let p = self.params();
                for o in crate::engine::startup(&p.engine, Time::from_nanos(self.clock.now_ns())) {
                    sink.output(o);
                }
                CallbackReturn::Success
            }
            State::TRANSITION_STATE_DEACTIVATING | State::TRANSITION_STATE_SHUTTINGDOWN => {
                self.cancel_run(sink);
                CallbackReturn::Success
            }
            State::TRANSITION_STATE_CLEANINGUP => {
                self.reset();
                CallbackReturn::Success
            }
            State::TRANSITION_STATE_ERRORPROCESSING => {
                self.log.error(format!(
                    "lifecycle: error processing after a failed transition from {}",
                    super::lifecycle::label(previous)
                ));
                self.cancel_run(sink);
                self.reset();
                CallbackReturn::Success
            }
            _ => CallbackReturn::Error,
        }
    }

    /// Back to the state of a new node: no booster state, no handled command ids, no run.
    fn reset(&mut self) {
        self.engine = Engine::new();
        self.pace = None;
        self.goal = None;
        self.first_rest = None;
    }

    /// Load the vehicle and check every parameter, as at the start of an unmanaged node; the
    /// node runs with what this gives. Ok: the line to log.
    fn configure(&mut self) -> Result<String, String> {
        let current = self.params();
        let values: std::collections::BTreeMap<String, ros2_client::ParameterValue> = current
            .to_values()
            .into_iter()
            .map(|(k, v)| (k.to_string(), v))
            .collect();
        let (p, _) = NodeParams::from_overrides(&values).map_err(|e| e.to_string())?;
        let line = format!(
            "configured: vehicle {}, step {} s, duration {} s, integrator {}, time_scale {}",
            if p.vehicle_path.is_empty() {
                "built-in SRB nose cap"
            } else {
                &p.vehicle_path
            },
            p.engine.step_s,
            p.engine.duration_s,
            p.engine.integrator.name(),
            p.time_scale
        );
        *self.params.lock().unwrap_or_else(|e| e.into_inner()) = p;
        Ok(line)
    }

    /// Handle a command; Ok when it started a run, else why not.
    fn command(&mut self, c: &SeparationCommand, sink: &mut impl Sink) -> Result<(), String> {
        let p = self.params();
        let start_ns = self.clock.now_ns();
        if !self.is_active() {
            let s = crate::msgs::outputs::status(
                ClearanceStatus::REJECTED,
                c.id,
                INACTIVE,
                Time::from_nanos(start_ns),
                &p.engine.frames.booster,
            );
            sink.note(Note::Rejected(INACTIVE));
            self.log.warn(format!(
                "REJECTED separation_command id {}: {INACTIVE} (lifecycle state {}; activate \
                 the node through ~/change_state first)",
                c.id,
                self.state_label()
            ));
            sink.output(Output::ClearanceStatus(s));
            return Err(INACTIVE.into());
        }
        match self
            .engine
            .command(&p.engine, c, Time::from_nanos(start_ns))
        {
            CommandOutcome::Repeated(id) => {
                sink.note(Note::Repeated);
                self.log.info(format!(
                    "ignored separation_command id {id}: this id was already handled"
                ));
                Err(format!("id {id} was already handled"))
            }
            CommandOutcome::Rejected(s) => {
                sink.note(Note::Rejected(&s.detail));
                self.log.warn(format!(
                    "REJECTED separation_command id {}: {}",
                    s.command_id, s.detail
                ));
                let detail = s.detail.clone();
                sink.output(Output::ClearanceStatus(s));
                Err(detail)
            }
            CommandOutcome::Accepted(first) => {
                sink.note(Note::Accepted);
                let (_, step_s) = self.engine.next_step().unwrap_or((1, p.engine.step_s));
                self.pace = Some(if self.clock.use_sim_time() {
                    Pace::Sim(SimSchedule {
                        t0_ns: self.clock.sim_ns(),
                        step_s,
                    })
                } else if p.time_scale == 0.0 {
                    Pace::Fast {
                        first_delivered_by: Some(Instant::now() + FIRST_DELIVERY_MAX),
                    }
                } else {
                    Pace::Real(
                        Pacer {
                            t0: Instant::now(),
                            ros_t0_ns: start_ns,
                            step_s,
                            scale: p.time_scale,
                        },
                        PacingStats::default(),
                    )
                });
                let line = format!(
                    "separation {} started: delta_v {} m/s, {}, {} steps of {} s",
                    c.id,
                    c.delta_v,
                    if c.free_flight {
                        "free flight"
                    } else {
                        "afterbody present"
                    },
                    self.engine
                        .separation()
                        .map(|s| s.total_steps())
                        .unwrap_or(0),
                    step_s,
                );
                if matches!(self.pace, Some(Pace::Fast { .. })) && self.engine.next_step().is_some()
                {
                    // The run's first output (its cap_pose) leaves alone; the rest of the
                    // step and the log line once it is delivered (see FIRST_DELIVERY_MAX).
                    sink.note(Note::StepOutputs(&first));
                    let mut outputs = first.outputs();
                    if let Some(o) = outputs.next() {
                        sink.output(o);
                    }
                    self.first_rest = Some((outputs.collect(), line));
                } else {
                    // The first outputs go out before the log line (a /rosout write).
                    self.emit(*first, sink);
                    self.log.info(line);
                }
                Ok(())
            }
        }
    }

    /// A `/clock` value: ROS time follows it; a sim-time run catches up in whole steps.
    fn clock_tick(&mut self, ns: i64, sink: &mut impl Sink) {
        if let Some(last) = self.last_clock_ns.filter(|&last| ns < last) {
            self.log.warn(format!(
                "/clock jumped back from {:.9} s to {:.9} s",
                last as f64 * 1e-9,
                ns as f64 * 1e-9
            ));
        }
        self.last_clock_ns = Some(ns);
        self.clock.set_sim_ns(ns);
        while let (Some(Pace::Sim(s)), Some((k, _))) = (&mut self.pace, self.engine.next_step()) {
            if s.t0_ns.is_none() {
                s.t0_ns = Some(ns);
            }
            if !s.is_due(k, ns) {
                break;
            }
            let stamp = Time::from_nanos(s.stamp_ns(k).unwrap_or(ns));
            self.step(stamp, sink);
        }
    }

    /// The step the timer (real time) or the yield (fast) was waiting for.
    fn step_due(&mut self, sink: &mut impl Sink) {
        self.send_first_rest(sink);
        let Some((k, _)) = self.engine.next_step() else {
            return;
        };
        let stamp = match &mut self.pace {
            Some(Pace::Real(p, stats)) => {
                let late = (Instant::now() - p.due(k)).as_nanos() as i64;
                stats.push(late);
                if let Some(h) = self.history.as_mut() {
                    h.push(late);
                }
                Time::from_nanos(p.stamp_ns(k))
            }
            Some(Pace::Fast { first_delivered_by }) => {
                *first_delivered_by = None;
                Time::from_nanos(self.clock.now_ns())
            }
            _ => return,
        };
        self.step(stamp, sink);
    }

    /// Take one step and emit it; log the end of the run.
    fn step(&mut self, stamp: Time, sink: &mut impl Sink) {
        match self.engine.step(stamp) {
            None => self.pace = None,
            Some(Err(s)) => {
                self.log
                    .error(format!("separation {}: {}", s.command_id, s.detail));
                sink.output(Output::ClearanceStatus(s));
                self.pace = None;
            }
            Some(Ok(e)) => {
                if e.finished {
                    let s = &e.messages.clearance_status;
                    let mut line = format!(
                        "separation {} {} after {:.6} s: min clearance {:.4} m",
                        e.command_id,
                        ClearanceStatus::phase_name(s.phase),
                        s.elapsed,
                        s.min_clearance
                    );
                    if let Some(Pace::Real(_, stats)) = &self.pace {
                        if let Some((p50, p99, max)) = stats.summary() {
                            sink.note(Note::PacedRun {
                                summary: (p50, p99, max),
                                steps: stats.len(),
                            });
                            line.push_str(&format!(
                                "; pacing error p50 {:.1} us, p99 {:.1} us, max {:.1} us over {} steps",
                                p50 as f64 / 1e3,
                                p99 as f64 / 1e3,
                                max as f64 / 1e3,
                                stats.len()
                            ));
                        }
                    }
                    self.log.info(line);
                    self.pace = None;
                }
                self.emit(e, sink);
            }
        }
    }

    fn emit(&self, e: StepOutputs, sink: &mut impl Sink) {
        sink.note(Note::StepOutputs(&e));
        if let Some(c) = &e.messages.contact_event {
            self.log.warn(format!(
                "separation {}: CONTACT of {} at {:.6} s, {:.4} m up the pack side, {:.3} m/s",
                e.command_id, c.point_name, c.elapsed, c.distance_up_pack, c.relative_speed
            ));
        }
        for o in e.outputs() {
            sink.output(o);
        }
    }
}

/// When the next step is due.
#[derive(Clone, Copy)]
enum Due {
    At(Instant),
    /// Once the outputs so far are delivered, or at this instant at the latest.
    Delivered(Instant),
    Now,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ros::log::{Console, Severity};
    use tokio::sync::mpsc;

    /// Inputs from a channel; the loop ends when the sender is dropped.
    struct Chan(mpsc::UnboundedReceiver<DriverInput>);

    impl Inputs for Chan {
        async fn next(&mut self) -> Option<DriverInput> {
            self.0.recv().await
        }
    }

    /// Everything the driver hands out, with the (paused) instant it came.
    #[derive(Default)]
    struct RecordingSink {
        inputs: Vec<(Instant, &'static str)>,
        outputs: Vec<(Instant, Output)>,
        notes: Vec<String>,
    }

    impl Sink for RecordingSink {
        fn input(&mut self, input: &DriverInput) {
            let kind = match input {
                DriverInput::Booster(_) => "booster",
                DriverInput::Command(_) => "command",
                DriverInput::Clock(_) => "clock",
                DriverInput::Goal { .. } => "goal",
                DriverInput::Cancel { .. } => "cancel",
                DriverInput::Lifecycle(_) => "lifecycle",
            };
            self.inputs.push((Instant::now(), kind));
        }
        fn output(&mut self, output: Output) {
            self.outputs.push((Instant::now(), output));
        }
        fn note(&mut self, note: Note<'_>) {
            if !matches!(note, Note::StepOutputs(_)) {
                self.notes.push(format!("{note:?}"));
            }
        }
    }

    impl RecordingSink {
        fn poses(&self) -> Vec<(Instant, i64)> {
            self.outputs
                .iter()
                .filter_map(|(t, o)| match o {
                    Output::CapPose(p) => Some((*t, p.header.stamp.to_nanos())),
                    _ => None,
                })
                .collect()
        }
        fn statuses(&self) -> Vec<ClearanceStatus> {
            self.outputs
                .iter()
                .filter_map(|(_, o)| match o {
                    Output::ClearanceStatus(s) => Some(s.clone()),
                    _ => None,
                })
                .collect()
        }
    }

    /// Run 0464's booster state and DV, from the built-in `config/cases/run0464_sled.toml`.
    fn run0464_inputs() -> (BoosterState, SeparationCommand) {
        let c = crate::config::builtin_case("run0464_sled").unwrap();
        crate::engine::inputs_for(&c.conditions)
    }

    fn run0464() -> BoosterState {
        run0464_inputs().0
    }

    fn command(id: u32) -> SeparationCommand {
        SeparationCommand {
            id,
            free_flight: true,
            ..run0464_inputs().1
        }
    }

    /// A driver with `params` on its own task, fed by the returned sender; the task gives
    /// back the driver and what it handed out once the sender is dropped.
    fn start(
        params: NodeParams,
    ) -> (
        mpsc::UnboundedSender<DriverInput>,
        tokio::task::JoinHandle<(Driver, RecordingSink)>,
    ) {
        let clock = RosClock::new(params.use_sim_time);
        let log = Logger::new("test", Severity::Info, Console::Off, || 0);
        let mut d = Driver::new(clock, Arc::new(Mutex::new(params)), log, Timer::Tokio);
        d.keep_pacing_history();
        let (tx, rx) = mpsc::unbounded_channel();
        let task = tokio::spawn(async move {
            let mut tape = RecordingSink::default();
            d.run(&mut Chan(rx), &mut tape, std::future::pending())
                .await;
            (d, tape)
        });
        (tx, task)
    }

    const STEP_NS: i64 = 3_906_250;

    #[tokio::test(start_paused = true)]
    async fn real_time_steps_fire_on_their_deadlines_and_stamp_them() {
        for scale in [1.0, 2.0] {
            let (tx, task) = start(NodeParams {
                time_scale: scale,
                ..NodeParams::default()
            });
            tx.send(DriverInput::Booster(run0464())).unwrap();
            tx.send(DriverInput::Command(command(1))).unwrap();
            tokio::time::sleep(Duration::from_secs(1)).await;
            drop(tx);
            let (d, tape) = task.await.unwrap();
            let poses = tape.poses();
            assert_eq!(poses.len(), 42, "steps 0..=41");
            let (t0, s0) = poses[0];
            for (k, (t, stamp)) in poses.iter().enumerate() {
                let due = t0 + Duration::from_nanos((k as f64 * STEP_NS as f64 / scale) as u64);
                // tokio's timer fires on whole milliseconds: at most 1 ms late, never early.
                assert!(*t >= due && *t - due < Duration::from_millis(1), "step {k}");
                // Stamps are the ROS time at the deadline: exactly k * step / scale apart.
                assert_eq!(
                    stamp - s0,
                    (k as f64 * STEP_NS as f64 / scale).round() as i64
                );
            }
            assert_eq!(d.pacing_history().len(), 41);
            assert!(tape.notes.iter().any(|n| n.starts_with("PacedRun")));
            let last = tape.statuses().pop().unwrap();
            assert_eq!(last.phase, ClearanceStatus::CLEARED);
        }
    }

    #[tokio::test(start_paused = true)]
    async fn as_fast_as_possible_takes_no_time() {
        let (tx, task) = start(NodeParams {
            time_scale: 0.0,
            ..NodeParams::default()
        });
        tx.send(DriverInput::Booster(run0464())).unwrap();
        tx.send(DriverInput::Command(command(1))).unwrap();
        tokio::time::sleep(Duration::from_millis(1)).await;
        drop(tx);
        let (d, tape) = task.await.unwrap();
        let poses = tape.poses();
        assert_eq!(poses.len(), 42);
        assert!(
            poses.iter().all(|(t, _)| *t == poses[0].0),
            "no time passes"
        );
        assert!(d.pacing_history().is_empty());
        assert_eq!(
            tape.statuses().pop().unwrap().phase,
            ClearanceStatus::CLEARED
        );
    }

    /// A tape whose deliveries are reported when the test opens `gate` (never if it does not):
    /// when each `delivered` was asked for, with how many outputs had been handed out then;
    /// `poses` counts the poses handed out, for the test to watch the run.
    struct Gated {
        tape: RecordingSink,
        gate: Arc<tokio::sync::Notify>,
        poses: Arc<std::sync::atomic::AtomicUsize>,
        asked: Vec<(Instant, usize)>,
    }

    impl Sink for Gated {
        fn output(&mut self, output: Output) {
            if matches!(output, Output::CapPose(_)) {
                self.poses.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
            }
            self.tape.output(output);
        }
        async fn delivered(&mut self) {
            self.asked.push((Instant::now(), self.tape.outputs.len()));
            self.gate.notified().await;
        }
    }

    /// A time_scale 0 run of run 0464 on a [`Gated`] sink. With `open`, the test waits (no
    /// time passing on the paused clock) until the driver has handed out step 0's outputs and
    /// holds: it checks that no other step came meanwhile, then opens the gate.
    async fn fast_run_gated(open: bool) -> Gated {
        let clock = RosClock::new(false);
        let log = Logger::new("test", Severity::Info, Console::Off, || 0);
        let params = NodeParams {
            time_scale: 0.0,
            ..NodeParams::default()
        };
        let mut d = Driver::new(clock, Arc::new(Mutex::new(params)), log, Timer::Tokio);
        let gate = Arc::new(tokio::sync::Notify::new());
        let poses = Arc::new(std::sync::atomic::AtomicUsize::new(0));
        let (tx, rx) = mpsc::unbounded_channel();
        let mut sink = Gated {
            tape: RecordingSink::default(),
            gate: gate.clone(),
            poses: poses.clone(),
            asked: Vec::new(),
        };
        let task = tokio::spawn(async move {
            d.run(&mut Chan(rx), &mut sink, std::future::pending())
                .await;
            sink
        });
        tx.send(DriverInput::Booster(run0464())).unwrap();
        tx.send(DriverInput::Command(command(1))).unwrap();
        if open {
            let t0 = Instant::now();
            let seen = || poses.load(std::sync::atomic::Ordering::SeqCst);
            for _ in 0..10_000 {
                if seen() > 0 {
                    break;
                }
                tokio::task::yield_now().await;
            }
            for _ in 0..1000 {
                tokio::task::yield_now().await;
            }
            assert_eq!(seen(), 1, "only the first pose before the delivery");
            assert_eq!(Instant::now(), t0, "no time passed");
            gate.notify_one();
        }
        tokio::time::sleep(Duration::from_secs(1)).await;
        drop(tx);
        task.await.unwrap()
    }

    #[tokio::test(start_paused = true)]
    async fn a_fast_run_hands_out_the_rest_once_its_first_output_is_delivered() {
        let sink = fast_run_gated(true).await;
        let poses = sink.tape.poses();
        assert_eq!(poses.len(), 42);
        // Asked once, after the first output (step 0's cap_pose) and before any other.
        assert_eq!(sink.asked.len(), 1);
        assert_eq!(sink.asked[0].1, 1);
        assert!(matches!(sink.tape.outputs[0].1, Output::CapPose(_)));
        // Every output of the engine's run, in the engine's order.
        let mut e = Engine::new();
        e.booster_state(run0464());
        let CommandOutcome::Accepted(first) =
            e.command(&NodeParams::default().engine, &command(1), Time::default())
        else {
            panic!("run 0464 is accepted")
        };
        let mut engine: Vec<Output> = first.outputs().collect();
        while let Some(Ok(step)) = e.step(Time::default()) {
            engine.extend(step.outputs());
        }
        let kind = |o: &Output| std::mem::discriminant(o);
        assert_eq!(
            sink.tape
                .outputs
                .iter()
                .map(|(_, o)| kind(o))
                .collect::<Vec<_>>(),
            engine.iter().map(kind).collect::<Vec<_>>()
        );
        // The rest follows the delivery at once: not at the bound.
        assert!(poses.iter().all(|(t, _)| *t == poses[0].0));
        assert_eq!(
            sink.tape.statuses().pop().unwrap().phase,
            ClearanceStatus::CLEARED
        );
    }

    #[tokio::test(start_paused = true)]
    async fn a_fast_run_waits_for_its_first_delivery_at_most_first_delivery_max() {
        let sink = fast_run_gated(false).await;
        let poses = sink.tape.poses();
        assert_eq!(poses.len(), 42, "the run goes on without the delivery");
        assert_eq!(sink.asked.len(), 1);
        // tokio's timer fires on whole milliseconds: up to 1 ms after the bound.
        let waited = poses[1].0 - poses[0].0;
        assert!(
            waited >= FIRST_DELIVERY_MAX && waited <= FIRST_DELIVERY_MAX + Duration::from_millis(1),
            "{waited:?}"
        );
        assert_eq!(
            sink.tape.statuses().pop().unwrap().phase,
            ClearanceStatus::CLEARED
        );
    }

    #[tokio::test(start_paused = true)]
    async fn a_command_during_a_run_is_rejected_busy_and_the_run_goes_on() {
        let (tx, task) = start(NodeParams::default());
        tx.send(DriverInput::Booster(run0464())).unwrap();
        tx.send(DriverInput::Command(command(1))).unwrap();
        tokio::time::sleep(Duration::from_millis(50)).await;
        tx.send(DriverInput::Command(command(2))).unwrap();
        tx.send(DriverInput::Command(command(1))).unwrap();
        tokio::time::sleep(Duration::from_secs(1)).await;
        // After the run, a new command runs.
        tx.send(DriverInput::Command(command(3))).unwrap();
        tokio::time::sleep(Duration::from_secs(1)).await;
        drop(tx);
        let (_, tape) = task.await.unwrap();
        let st = tape.statuses();
        let of = |id: u32| st.iter().filter(|s| s.command_id == id).collect::<Vec<_>>();
        let two = of(2);
        assert_eq!(two.len(), 1);
        assert_eq!(two[0].phase, ClearanceStatus::REJECTED);
        assert!(
            two[0].detail.starts_with("busy: separation 1"),
            "{}",
            two[0].detail
        );
        // The repeated id 1 is ignored; run 1 has its 42 statuses and ends CLEARED.
        let one = of(1);
        assert_eq!(one.len(), 42);
        assert_eq!(one[41].phase, ClearanceStatus::CLEARED);
        assert_eq!(of(3).last().unwrap().phase, ClearanceStatus::CLEARED);
        assert_eq!(
            tape.notes[..3],
            [
                "Accepted",
                "Rejected(\"busy: separation 1 is running; wait for its CLEARED or CONTACT status\")",
                "Repeated"
            ]
        );
        // The rejection came while the run was at about 50 ms: between its steps 12 and 13.
        let at = tape
            .outputs
            .iter()
            .position(|(_, o)| matches!(o, Output::ClearanceStatus(s) if s.command_id == 2))
            .unwrap();
        let poses_before = tape.outputs[..at]
            .iter()
            .filter(|(_, o)| matches!(o, Output::CapPose(_)))
            .count();
        assert_eq!(poses_before, 13, "steps 0..=12 (12 * 3.906 ms = 46.9 ms)");
    }

    #[tokio::test(start_paused = true)]
    async fn sim_time_follows_clock_and_catches_up_in_whole_steps() {
        let (tx, task) = start(NodeParams {
            use_sim_time: true,
            ..NodeParams::default()
        });
        let clock = |ns: i64| {
            DriverInput::Clock(Clock {
                clock: Time::from_nanos(ns),
            })
        };
        let t0 = 100_000_000_000;
        tx.send(DriverInput::Booster(run0464())).unwrap();
        tx.send(clock(t0)).unwrap();
        tx.send(DriverInput::Command(command(1))).unwrap();
        tokio::time::sleep(Duration::from_secs(5)).await;
        tx.send(clock(t0 + 10 * STEP_NS + 1)).unwrap();
        tokio::time::sleep(Duration::from_millis(1)).await;
        tx.send(clock(t0 + 10 * STEP_NS + 2)).unwrap();
        tx.send(clock(t0 + 100 * STEP_NS)).unwrap();
        tokio::time::sleep(Duration::from_millis(1)).await;
        drop(tx);
        let (_, tape) = task.await.unwrap();
        let poses = tape.poses();
        // Wall time does not move a sim-time run: nothing for 5 s, then steps 1..=10 at once
        // on the first clock past them, none on a clock inside step 11, the rest on the jump.
        assert_eq!(poses.len(), 42);
        let stamps: Vec<i64> = poses.iter().map(|p| p.1).collect();
        let want: Vec<i64> = (0..42).map(|k| t0 + k * STEP_NS).collect();
        assert_eq!(stamps, want);
        assert!(poses[1..=10].iter().all(|p| p.0 == poses[1].0));
        assert!(poses[1].0 - poses[0].0 >= Duration::from_secs(5));
        assert!(poses[11].0 > poses[10].0);
    }

    #[tokio::test(start_paused = true)]
    async fn publish_every_thins_the_streams_but_keeps_events_and_the_last_step() {
        let mut p = NodeParams {
            time_scale: 0.0,
            ..NodeParams::default()
        };
        p.engine.publish_every = 10;
        let (tx, task) = start(p);
        tx.send(DriverInput::Booster(run0464())).unwrap();
        tx.send(DriverInput::Command(command(1))).unwrap();
        tokio::time::sleep(Duration::from_millis(1)).await;
        drop(tx);
        let (_, tape) = task.await.unwrap();
        let steps: Vec<u32> = tape
            .outputs
            .iter()
            .filter_map(|(_, o)| match o {
                Output::CapState(s) => Some(s.step),
                _ => None,
            })
            .collect();
        for k in [0, 10, 20, 30, 40, 41] {
            assert!(steps.contains(&k), "{steps:?}");
        }
        assert!(!steps.contains(&1) && steps.len() < 42, "{steps:?}");
        // The five per-step streams come together, in the one order.
        let kinds: Vec<&str> = tape.outputs[..5]
            .iter()
            .map(|(_, o)| o.topic().name)
            .collect();
        assert_eq!(
            kinds,
            [
                "cap_pose",
                "cap_state",
                "/tf",
                "markers",
                "clearance_status"
            ]
        );
    }

    #[tokio::test(start_paused = true)]
    async fn every_input_reaches_the_recording_before_what_it_causes() {
        let (tx, task) = start(NodeParams {
            time_scale: 0.0,
            ..NodeParams::default()
        });
        tx.send(DriverInput::Booster(run0464())).unwrap();
        tx.send(DriverInput::Command(command(1))).unwrap();
        tx.send(DriverInput::Command(command(1))).unwrap();
        tokio::time::sleep(Duration::from_millis(1)).await;
        drop(tx);
        let (_, tape) = task.await.unwrap();
        let kinds: Vec<&str> = tape.inputs.iter().map(|(_, k)| *k).collect();
        assert_eq!(kinds, ["booster", "command", "command"]);
        // The first output (step 0) comes after the command was recorded.
        assert!(tape.inputs[1].0 <= tape.outputs[0].0);
    }
}
