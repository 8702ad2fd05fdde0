//! The node on the ROS 2 graph: topics, parameters, time and the event loop around the
//! [`Engine`]. [`run`] runs one node on a ros2-client [`Context`] until `shutdown` resolves, so
//! a test or the demo can run it in-process.

use super::args::{RemapRule, RosArgs};
use super::diagnostics::{Diagnostics, RecorderState};
use super::engine::{CommandOutcome, Engine, StepEmit};
use super::log::{logger_name, Console, Logger, Severity};
use super::names::{node_fqn, remap_node_name, remap_node_namespace, resolve_topic_name};
use super::params::{NodeParams, ParamError, Typing};
use super::qos;
use super::time::{wait_until, Pacer, PacingStats, RosClock, SimSchedule};
use crate::bag::qos as bag_qos;
use crate::bag::Recorder;
use crate::msgs::builtin_interfaces::Time;
use crate::msgs::diagnostic_msgs::DiagnosticArray;
use crate::msgs::geometry_msgs::{PoseStamped, Quaternion, Transform, TransformStamped, Vector3};
use crate::msgs::nosecap_msgs::{
    BoosterState, CapState, ClearanceStatus, ContactEvent, SeparationCommand,
};
use crate::msgs::rosgraph_msgs::Clock;
use crate::msgs::std_msgs::Header;
use crate::msgs::tf2_msgs::TFMessage;
use crate::msgs::visualization_msgs::MarkerArray;
use crate::msgs::{outputs, RosMessage};
use futures::StreamExt;
use ros2_client::{
    Context, MessageTypeName, Name, Node, NodeName, NodeOptions, ParameterValue, Publisher,
    QosProfile, Subscription,
};
use serde::Serialize;
use std::future::Future;
use std::sync::{Arc, Mutex};
use tokio::time::Instant;

/// The node's name before remapping.
pub const DEFAULT_NODE_NAME: &str = "nosecap";

/// Relative topic names (so that a namespace and remapping apply).
pub mod topics {
    pub const BOOSTER_STATE: &str = "booster_state";
    pub const SEPARATION_COMMAND: &str = "separation_command";
    pub const CAP_POSE: &str = "cap_pose";
    pub const CAP_STATE: &str = "cap_state";
    pub const CLEARANCE_STATUS: &str = "clearance_status";
    pub const CONTACT_EVENT: &str = "contact_event";
    pub const MARKERS: &str = "markers";
    pub const MARKERS_STATIC: &str = "markers_static";
    pub const TF: &str = "/tf";
    pub const TF_STATIC: &str = "/tf_static";
    pub const CLOCK: &str = "/clock";
    pub const DIAGNOSTICS: &str = "/diagnostics";
}

/// Everything [`run`] needs besides the context.
#[derive(Debug, Clone)]
pub struct NodeSetup {
    /// Node name after remapping.
    pub name: String,
    /// Node namespace after remapping (absolute).
    pub namespace: String,
    /// Remap rules (topic rules apply to the node's topics).
    pub remaps: Vec<RemapRule>,
    /// Initial parameter values.
    pub params: NodeParams,
    /// Overrides that named no parameter of this node (logged).
    pub ignored_overrides: Vec<String>,
    pub level: Severity,
    pub console: Console,
    pub rosout: bool,
    /// Record the node's inputs and outputs into this new rosbag2 bag directory.
    pub record: Option<std::path::PathBuf>,
    /// How the recording is written (compression, splitting).
    pub record_options: crate::bag::WriterOptions,
}

/// The node could not start.
#[derive(Debug, thiserror::Error)]
pub enum NodeError {
    #[error("invalid node name or namespace '{namespace}' '{name}': {reason}")]
    Name {
        namespace: String,
        name: String,
        reason: String,
    },
    #[error("topic '{topic}': {reason}")]
    Topic { topic: String, reason: String },
    #[error("{0}")]
    Param(#[from] ParamError),
    #[error("{source_name}: {error}")]
    Override {
        /// `file:line` or `-p rule`.
        source_name: String,
        error: ParamError,
    },
    #[error("DDS: {0}")]
    Dds(String),
    #[error("--record: {0}")]
    Record(String),
}

impl NodeSetup {
    /// The node as the ROS arguments describe it (name, namespace, parameters for its fully
    /// qualified name, log level for its logger).
    pub fn from_ros_args(ros: &RosArgs) -> Result<Self, NodeError> {
        let name = remap_node_name(&ros.remaps, DEFAULT_NODE_NAME);
        let namespace = remap_node_namespace(&ros.remaps, DEFAULT_NODE_NAME, "/");
        let fqn = node_fqn(&namespace, &name);
        let (params, ignored_overrides) = NodeParams::from_overrides(&ros.params.for_node(&fqn))
            .map_err(|error| match ros.params.source_for(&fqn, &error.name) {
                Some(source_name) => NodeError::Override { source_name, error },
                None => NodeError::Param(error),
            })?;
        let level = ros
            .level_for(&logger_name(&namespace, &name))
            .unwrap_or(Severity::Info);
        Ok(Self {
            name,
            namespace,
            remaps: ros.remaps.clone(),
            params,
            ignored_overrides,
            level,
            console: if ros.stdout_logs {
                Console::Stdout
            } else {
                Console::Off
            },
            rosout: ros.rosout_logs,
            record: None,
            record_options: Recorder::live_options(),
        })
    }

    /// Default name and parameters.
    pub fn default_node() -> Self {
        Self::from_ros_args(&RosArgs::default()).unwrap_or_else(|_| unreachable_setup())
    }

    /// The fully qualified node name.
    pub fn fqn(&self) -> String {
        node_fqn(&self.namespace, &self.name)
    }

    /// A topic's resolved (fully qualified, remapped) name.
    pub fn topic(&self, relative: &str) -> Result<String, NodeError> {
        resolve_topic_name(&self.remaps, relative, &self.name, &self.namespace).map_err(|reason| {
            NodeError::Topic {
                topic: relative.into(),
                reason,
            }
        })
    }
}

fn unreachable_setup() -> NodeSetup {
    NodeSetup {
        name: DEFAULT_NODE_NAME.into(),
        namespace: "/".into(),
        remaps: Vec::new(),
        params: NodeParams::default(),
        ignored_overrides: Vec::new(),
        level: Severity::Info,
        console: Console::Stdout,
        rosout: true,
        record: None,
        record_options: Recorder::live_options(),
    }
}

fn type_name<T: RosMessage>() -> MessageTypeName {
    let pkg = T::TYPE_NAME.split('/').next().unwrap_or("");
    let ty = T::TYPE_NAME.rsplit('/').next().unwrap_or("");
    MessageTypeName::new(pkg, ty)
}

fn dds_err(e: impl std::fmt::Display) -> NodeError {
    NodeError::Dds(e.to_string())
}

fn ros_name(fqn: &str) -> Result<Name, NodeError> {
    Name::parse(fqn).map_err(|e| NodeError::Topic {
        topic: fqn.into(),
        reason: e.to_string(),
    })
}

/// A publisher of `T` on the fully qualified topic `fqn` with `qos`.
pub fn publisher<T: RosMessage + Serialize>(
    node: &mut Node,
    fqn: &str,
    qos: QosProfile,
) -> Result<Publisher<T>, NodeError> {
    let topic = node
        .create_topic(&ros_name(fqn)?, type_name::<T>(), &qos)
        .map_err(dds_err)?;
    node.create_publisher(&topic, Some(qos)).map_err(dds_err)
}

/// A subscription to `T` on the fully qualified topic `fqn` with `qos`.
pub fn subscription<T: RosMessage>(
    node: &mut Node,
    fqn: &str,
    qos: QosProfile,
) -> Result<Subscription<T>, NodeError> {
    let topic = node
        .create_topic(&ros_name(fqn)?, type_name::<T>(), &qos)
        .map_err(dds_err)?;
    node.create_subscription(&topic, Some(qos)).map_err(dds_err)
}

/// A publisher with its topic name and QoS (what a recording stores).
struct Topic<T: Serialize> {
    publisher: Publisher<T>,
    name: String,
    qos: QosProfile,
}

/// The node's publishers, and the recording of everything it sends and receives.
struct Outputs {
    cap_pose: Topic<PoseStamped>,
    cap_state: Topic<CapState>,
    status: Topic<ClearanceStatus>,
    contact: Topic<ContactEvent>,
    tf: Topic<TFMessage>,
    tf_static: Topic<TFMessage>,
    markers: Topic<MarkerArray>,
    /// The pack and the cap's mated outline (transient local).
    markers_static: Topic<MarkerArray>,
    tape: Option<Tape>,
    diagnostics: Topic<DiagnosticArray>,
    /// What `/diagnostics` reports.
    health: Mutex<Diagnostics>,
    /// `~/separate`: feedback and result of the run a goal started.
    action: Mutex<super::action::ActionNotify>,
}

/// `nosecap node --record DIR`: inputs as received and outputs as published, stamped with the
/// node's ROS time. A write error (disk full) is logged once; the node keeps publishing and the
/// chunks already written stay readable (`nosecap bag recover`).
struct Tape {
    recorder: Mutex<Option<Recorder>>,
    clock: Arc<RosClock>,
}

impl Tape {
    fn note<M: RosMessage>(&self, topic: &str, qos: &QosProfile, msg: &M, log: &Logger) {
        let mut guard = self.recorder.lock().unwrap_or_else(|e| e.into_inner());
        let Some(rec) = guard.as_mut() else { return };
        if rec.failure().is_some() {
            return;
        }
        let t = self.clock.now_ns().max(0) as u64;
        if let Err(e) = rec.record(topic, &bag_qos::from_dds(qos), t, msg) {
            log.error(format!(
                "recording to {} stopped: {e}; the node keeps publishing \
                 (`nosecap bag recover` restores what was written)",
                rec.dir().display()
            ));
        }
    }

    /// Why recording stopped, if it did.
    fn failure(&self) -> Option<String> {
        let guard = self.recorder.lock().unwrap_or_else(|e| e.into_inner());
        guard
            .as_ref()
            .and_then(|r| r.failure().map(|f| f.to_string()))
    }

    fn flush(&self, log: &Logger) {
        let mut guard = self.recorder.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(rec) = guard.as_mut() {
            if rec.failure().is_none() {
                if let Err(e) = rec.flush() {
                    log.error(format!("recording to {}: {e}", rec.dir().display()));
                }
            }
        }
    }

    fn close(&self, log: &Logger) {
        let rec = self
            .recorder
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .take();
        if let Some(rec) = rec {
            let dir = rec.dir().display().to_string();
            match rec.close() {
                Ok(_) => log.info(format!("recording closed: {dir}")),
                Err(e) => log.error(format!("recording to {dir} could not be closed: {e}")),
            }
        }
    }
}

impl Outputs {
    fn health(&self) -> std::sync::MutexGuard<'_, Diagnostics> {
        self.health.lock().unwrap_or_else(|e| e.into_inner())
    }

    fn publish<T: RosMessage + Serialize>(&self, t: &Topic<T>, m: T, log: &Logger) {
        if let Some(tape) = &self.tape {
            tape.note(&t.name, &t.qos, &m, log);
        }
        if let Err(e) = t.publisher.publish(m) {
            log.warn(format!("publish failed: {e}"));
        }
    }

    /// Record a received message (inputs).
    fn received<M: RosMessage>(&self, topic: &str, qos: &QosProfile, m: &M, log: &Logger) {
        if let Some(tape) = &self.tape {
            tape.note(topic, qos, m, log);
        }
    }

    fn action(&self) -> std::sync::MutexGuard<'_, super::action::ActionNotify> {
        self.action.lock().unwrap_or_else(|e| e.into_inner())
    }

    fn emit(&self, e: StepEmit, log: &Logger) {
        if e.publish || e.finished {
            let summary = e.summary.as_ref().map(|s| super::action::Summary {
                distin_m: s.crossing.map(|c| c.distance_up_pack_m),
                contact: s.contact.is_some(),
            });
            self.action()
                .status(e.command_id, &e.messages.clearance_status, summary);
        }
        let m = e.messages;
        if let Some(c) = m.contact_event {
            log.warn(format!(
                "separation {}: CONTACT of {} at {:.6} s, {:.4} m up the pack side, {:.3} m/s",
                e.command_id, c.point_name, c.elapsed, c.distance_up_pack, c.relative_speed
            ));
            self.publish(&self.contact, c, log);
        }
        if !e.publish {
            return;
        }
        self.publish(&self.cap_pose, m.cap_pose, log);
        self.publish(&self.cap_state, m.cap_state, log);
        self.publish(&self.tf, m.tf, log);
        self.publish(&self.markers, m.markers, log);
        self.publish(&self.status, m.clearance_status, log);
    }
}

/// `markers_static` for the vehicle of parameters `p`.
pub fn static_markers(p: &NodeParams, stamp: Time) -> MarkerArray {
    let frames = outputs::FrameIds {
        booster: p.frame_id.clone(),
        nose_cap: p.child_frame_id.clone(),
    };
    outputs::static_markers(&p.vehicle, stamp, &frames)
}

/// Fixed frames, merged in one `/tf_static` message as tf2's static broadcaster does:
/// `<child>_mated` (the cap at separation) and `drogue_pack` (the pack's base plane on the
/// axis), both children of the booster frame.
pub fn static_transforms(p: &NodeParams, stamp: Time) -> TFMessage {
    let e = &p.vehicle.data.envelope;
    let frame = |child: String, x: f64| TransformStamped {
        header: Header::new(stamp, &p.frame_id),
        child_frame_id: child,
        transform: Transform {
            translation: Vector3::new(x, 0.0, 0.0),
            rotation: Quaternion::IDENTITY,
        },
    };
    TFMessage {
        transforms: vec![
            frame(format!("{}_mated", p.child_frame_id), 0.0),
            frame("drogue_pack".into(), e.base_corner_x1_m),
        ],
    }
}

/// How the running separation is paced.
enum Pace {
    Fast,
    Real(Pacer, PacingStats),
    Sim(SimSchedule),
}

/// Counts subscription read errors so a flood of garbage is logged, not echoed line by line.
#[derive(Default)]
struct ErrorCount(u64);

impl ErrorCount {
    fn note(&mut self, log: &Logger, topic: &str, e: impl std::fmt::Debug) {
        self.0 += 1;
        if self.0 <= 10 || self.0.is_power_of_two() {
            log.warn(format!(
                "dropped an undecodable message on {topic} ({} so far): {e:?}",
                self.0
            ));
        }
    }
}

/// Run the node on `context` until `shutdown` resolves.
pub async fn run(
    context: Context,
    setup: NodeSetup,
    shutdown: impl Future<Output = ()>,
) -> Result<(), NodeError> {
    let clock = RosClock::new(setup.params.use_sim_time);
    let log = {
        let c = clock.clone();
        Logger::new(
            &logger_name(&setup.namespace, &setup.name),
            setup.level,
            setup.console,
            move || c.now_ns(),
        )
    };
    let shared = Arc::new(Mutex::new(setup.params.clone()));
    // The node reads /clock itself (rosgraph_msgs/msg/Clock, only with use_sim_time).
    let mut options = NodeOptions::new()
        .enable_rosout(setup.rosout)
        .subscribe_clock(false);
    for (name, value) in setup.params.to_values() {
        options = options.declare_parameter(name, value);
    }
    for d in super::params::descriptors() {
        options = options.describe_parameter(d);
    }
    let validator_params = shared.clone();
    let action_params = shared.clone();
    options = options
        .parameter_validator(Box::new(move |name: &str, v: &ParameterValue| {
            let p = validator_params.lock().unwrap_or_else(|e| e.into_inner());
            p.check(name, v, Typing::Strict).map_err(|e| e.to_string())
        }))
        .parameter_set_action(Box::new(move |name: &str, v: &ParameterValue| {
            let mut p = action_params.lock().unwrap_or_else(|e| e.into_inner());
            p.set(name, v, Typing::Strict).map_err(|e| e.to_string())
        }));
    let node_name = NodeName::new(&setup.namespace, &setup.name).map_err(|e| NodeError::Name {
        namespace: setup.namespace.clone(),
        name: setup.name.clone(),
        reason: e.to_string(),
    })?;
    let mut node = context
        .new_node(node_name, options)
        .map_err(|e| NodeError::Dds(e.to_string()))?;
    if setup.rosout {
        log.attach_rosout(node.logging_handle());
    }
    let spinner = node.spinner().map_err(dds_err)?;
    let spin = tokio::spawn(async move {
        let _ = spinner.spin().await;
    });
    let type_description =
        super::introspection::serve_type_description(&mut node).map_err(NodeError::Dds)?;
    let (mut action_requests, action_notify, action_task) =
        super::action::start(&mut node).map_err(NodeError::Dds)?;

    let t = |rel: &str| setup.topic(rel);
    fn topic<T: RosMessage + Serialize>(
        node: &mut Node,
        name: String,
        qos: QosProfile,
    ) -> Result<Topic<T>, NodeError> {
        Ok(Topic {
            publisher: publisher(node, &name, qos.clone())?,
            name,
            qos,
        })
    }
    let tape = match &setup.record {
        Some(dir) => Some(Tape {
            recorder: Mutex::new(Some(
                Recorder::open_with(dir, setup.record_options.clone())
                    .map_err(|e| NodeError::Record(e.to_string()))?,
            )),
            clock: clock.clone(),
        }),
        None => None,
    };
    let out = Outputs {
        cap_pose: topic(&mut node, t(topics::CAP_POSE)?, qos::stream())?,
        cap_state: topic(&mut node, t(topics::CAP_STATE)?, qos::stream())?,
        status: topic(
            &mut node,
            t(topics::CLEARANCE_STATUS)?,
            qos::clearance_status(),
        )?,
        contact: topic(&mut node, t(topics::CONTACT_EVENT)?, qos::contact_event())?,
        tf: topic(&mut node, t(topics::TF)?, qos::tf())?,
        tf_static: topic(&mut node, t(topics::TF_STATIC)?, qos::tf_static())?,
        markers: topic(&mut node, t(topics::MARKERS)?, qos::stream())?,
        markers_static: topic(&mut node, t(topics::MARKERS_STATIC)?, qos::markers_static())?,
        health: Mutex::new(Diagnostics {
            recorder: match &setup.record {
                Some(dir) => RecorderState::Recording(dir.display().to_string()),
                None => RecorderState::Off,
            },
            ..Diagnostics::default()
        }),
        tape,
        diagnostics: topic(&mut node, t(topics::DIAGNOSTICS)?, qos::diagnostics())?,
        action: Mutex::new(action_notify),
    };
    let booster_topic = t(topics::BOOSTER_STATE)?;
    let command_topic = t(topics::SEPARATION_COMMAND)?;
    let clock_topic = t(topics::CLOCK)?;
    let booster_sub: Subscription<BoosterState> =
        subscription(&mut node, &booster_topic, qos::booster_state())?;
    let command_sub: Subscription<SeparationCommand> =
        subscription(&mut node, &command_topic, qos::separation_command())?;
    let mut clock_sub: Option<Subscription<Clock>> = None;

    for note in &setup.ignored_overrides {
        log.debug(format!(
            "parameter override '{note}' is not a parameter of this node"
        ));
    }
    let now = |c: &RosClock| Time::from_nanos(c.now_ns());
    {
        let p = shared.lock().unwrap_or_else(|e| e.into_inner()).clone();
        out.publish(&out.tf_static, static_transforms(&p, now(&clock)), &log);
        out.publish(&out.markers_static, static_markers(&p, now(&clock)), &log);
        out.publish(
            &out.status,
            outputs::status(ClearanceStatus::IDLE, 0, "", now(&clock), &p.frame_id),
            &log,
        );
        log.info(format!(
            "{} ready: subscribing {booster_topic}, {command_topic}; publishing {}; \
             time_scale {}, step {} s, duration {} s, integrator {}, vehicle {}, domain {}",
            setup.fqn(),
            t(topics::CLEARANCE_STATUS)?,
            p.time_scale,
            p.step_s,
            p.duration_s,
            p.integrator.name(),
            if p.vehicle_path.is_empty() {
                "built-in SRB nose cap"
            } else {
                &p.vehicle_path
            },
            context.domain_id(),
        ));
    }

    let mut engine = Engine::new();
    let mut pace: Option<Pace> = None;
    let mut booster_errors = ErrorCount::default();
    let mut command_errors = ErrorCount::default();
    let mut clock_errors = ErrorCount::default();
    let mut last_clock_ns: Option<i64> = None;
    let booster_stream = booster_sub.async_stream();
    let command_stream = command_sub.async_stream();
    futures::pin_mut!(booster_stream, command_stream, shutdown);
    let mut housekeeping = tokio::time::interval(std::time::Duration::from_secs(1));
    housekeeping.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);

    // Follow the use_sim_time parameter (set on the command line or by `ros2 param set`).
    let sync_sim_time = |node: &mut Node,
                         clock_sub: &mut Option<Subscription<Clock>>,
                         log: &Logger|
     -> Result<(), NodeError> {
        let on = matches!(
            node.get_parameter("use_sim_time"),
            Some(ParameterValue::Boolean(true))
        );
        if on != clock.use_sim_time() {
            clock.set_use_sim_time(on);
            log.info(format!("use_sim_time is now {on}"));
        }
        if on && clock_sub.is_none() {
            *clock_sub = Some(subscription(node, &clock_topic, qos::clock())?);
        } else if !on && clock_sub.is_some() {
            *clock_sub = None;
        }
        Ok(())
    };
    sync_sim_time(&mut node, &mut clock_sub, &log)?;

    loop {
        let running = engine.is_running();
        let next = engine.next_step();
        let timer = async {
            match (&pace, next) {
                (Some(Pace::Real(p, _)), Some((k, _))) => wait_until(p.due(k), true).await,
                _ => std::future::pending().await,
            }
        };
        let fast = async {
            match pace {
                Some(Pace::Fast) if running => tokio::task::yield_now().await,
                _ => std::future::pending().await,
            }
        };
        let clock_msg = async {
            match &clock_sub {
                Some(s) => s.async_take().await,
                None => std::future::pending().await,
            }
        };
        // A command from the topic or from a ~/separate goal (with its answer).
        let mut incoming: Option<(SeparationCommand, Option<GoalReply>)> = None;
        tokio::select! {
            biased;
            _ = &mut shutdown => break,
            cmd = command_stream.next() => match cmd {
                Some(Ok((c, _))) => {
                    out.received(&command_topic, &qos::separation_command(), &c, &log);
                    incoming = Some((c, None));
                }
                Some(Err(e)) => command_errors.note(&log, &command_topic, e),
                None => break,
            },
            r = action_requests.recv() => match r {
                Some(super::action::Request::Goal { command, reply }) => {
                    log.info(format!("~/{} goal: separation {}", super::action::SEPARATE, command.id));
                    incoming = Some((command, Some(reply)));
                }
                Some(super::action::Request::Cancel { reply }) => {
                    let active = out.action().active;
                    let stopped = match active {
                        Some(id) if engine.running_id() == Some(id) => engine.cancel(now(&clock)),
                        _ => None,
                    };
                    let was_stopped = stopped.is_some();
                    if let Some((s, summary)) = stopped {
                        log.info(format!(
                            "separation {} CANCELED after {:.6} s: min clearance {:.4} m",
                            s.command_id, s.elapsed, s.min_clearance
                        ));
                        pace = None;
                        out.action().status(
                            s.command_id,
                            &s,
                            Some(super::action::Summary {
                                distin_m: summary.crossing.map(|c| c.distance_up_pack_m),
                                contact: summary.contact.is_some(),
                            }),
                        );
                        out.publish(&out.status, s, &log);
                    }
                    let _ = reply.send(was_stopped);
                }
                None => {}
            },
            _ = timer => {
                if let (Some(Pace::Real(p, stats)), Some((k, _))) = (&mut pace, next) {
                    stats.push((Instant::now() - p.due(k)).as_nanos() as i64);
                    let stamp = Time::from_nanos(p.stamp_ns(k));
                    step_once(&mut engine, stamp, &out, &log, &mut pace);
                }
            },
            b = booster_stream.next() => match b {
                Some(Ok((b, _))) => {
                    out.received(&booster_topic, &qos::booster_state(), &b, &log);
                    engine.booster_state(b)
                }
                Some(Err(e)) => booster_errors.note(&log, &booster_topic, e),
                None => break,
            },
            m = clock_msg => match m {
                Ok((m, _)) => {
                    out.received(&clock_topic, &qos::clock(), &m, &log);
                    let ns = m.clock.to_nanos();
                    if last_clock_ns.is_some_and(|last| ns < last) {
                        log.warn(format!(
                            "/clock jumped back from {:.9} s to {:.9} s",
                            last_clock_ns.unwrap_or(0) as f64 * 1e-9,
                            ns as f64 * 1e-9
                        ));
                    }
                    last_clock_ns = Some(ns);
                    clock.set_sim_ns(ns);
                    // Catch up in whole steps to the new clock.
                    while let (Some(Pace::Sim(s)), Some((k, _))) = (&mut pace, engine.next_step()) {
                        if s.t0_ns.is_none() {
                            s.t0_ns = Some(ns);
                        }
                        if !s.is_due(k, ns) {
                            break;
                        }
                        let stamp = Time::from_nanos(s.stamp_ns(k).unwrap_or(ns));
                        step_once(&mut engine, stamp, &out, &log, &mut pace);
                    }
                }
                Err(e) => clock_errors.note(&log, &clock_topic, e),
            },
            _ = fast => {
                let stamp = now(&clock);
                step_once(&mut engine, stamp, &out, &log, &mut pace);
            },
            _ = housekeeping.tick() => {
                if let Some(tape) = &out.tape {
                    tape.flush(&log);
                }
                {
                    let mut h = out.health();
                    h.set_undecodable(&booster_topic, booster_errors.0);
                    h.set_undecodable(&command_topic, command_errors.0);
                    h.set_undecodable(&clock_topic, clock_errors.0);
                    if let Some(e) = out.tape.as_ref().and_then(Tape::failure) {
                        h.recorder = RecorderState::Failed(e);
                    }
                }
                let report = out.health().report(&setup.fqn(), now(&clock));
                out.publish(&out.diagnostics, report, &log);
                sync_sim_time(&mut node, &mut clock_sub, &log)?
            }
        }
        if let Some((c, reply)) = incoming {
            let from_goal = reply.is_some();
            let answer = {
                // Latch the latest booster state: take any that arrived before this command
                // but are not yet handled.
                loop {
                    match booster_sub.take() {
                        Ok(Some((b, _))) => {
                            out.received(&booster_topic, &qos::booster_state(), &b, &log);
                            engine.booster_state(b)
                        }
                        Ok(None) => break,
                        Err(e) => {
                            booster_errors.note(&log, &booster_topic, e);
                            break;
                        }
                    }
                }
                sync_sim_time(&mut node, &mut clock_sub, &log)?;
                let p = shared.lock().unwrap_or_else(|e| e.into_inner()).clone();
                let start_ns = clock.now_ns();
                match engine.command(&p, &c, Time::from_nanos(start_ns)) {
                    CommandOutcome::Repeated(id) => {
                        out.health().repeated += 1;
                        log.info(format!(
                            "ignored separation_command id {id}: this id was already handled"
                        ));
                        Err(format!("id {id} was already handled"))
                    }
                    CommandOutcome::Rejected(s) => {
                        out.health().note_rejected(&s.detail);
                        log.warn(format!(
                            "REJECTED separation_command id {}: {}",
                            s.command_id, s.detail
                        ));
                        let detail = s.detail.clone();
                        out.publish(&out.status, s, &log);
                        Err(detail)
                    }
                    CommandOutcome::Accepted(first) => {
                        if from_goal {
                            out.action().active = Some(c.id);
                        }
                        out.health().accepted += 1;
                        let (_, step_s) = engine.next_step().unwrap_or((1, p.step_s));
                        pace = Some(if clock.use_sim_time() {
                            Pace::Sim(SimSchedule {
                                t0_ns: clock.sim_ns(),
                                step_s,
                            })
                        } else if p.time_scale == 0.0 {
                            Pace::Fast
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
                        // The first outputs go out before the log line (a /rosout write).
                        out.emit(*first, &log);
                        log.info(format!(
                            "separation {} started: delta_v {} m/s, {}, {} steps of {} s",
                            c.id,
                            c.delta_v,
                            if c.free_flight {
                                "free flight"
                            } else {
                                "afterbody present"
                            },
                            engine.separation().map(|s| s.total_steps()).unwrap_or(0),
                            step_s,
                        ));
                        // The run's vehicle (the `vehicle` parameter may have changed).
                        out.publish(&out.markers_static, static_markers(&p, now(&clock)), &log);
                        Ok(())
                    }
                }
            };
            if let Some(reply) = reply {
                let _ = reply.send(answer);
            }
        }
    }
    log.info(format!("{} shutting down", setup.fqn()));
    action_task.abort();
    type_description.abort();
    if let Some(tape) = &out.tape {
        tape.close(&log);
    }
    // Dropping the node stops its spinner and tells the graph the node is gone.
    drop(node);
    let _ = tokio::time::timeout(std::time::Duration::from_secs(1), spin).await;
    Ok(())
}

/// The answer to a `~/separate` goal: accepted, or the REJECTED detail.
type GoalReply = tokio::sync::oneshot::Sender<Result<(), String>>;

/// Take one step and publish it; log the end of the run.
fn step_once(
    engine: &mut Engine,
    stamp: Time,
    out: &Outputs,
    log: &Logger,
    pace: &mut Option<Pace>,
) {
    match engine.step(stamp) {
        None => *pace = None,
        Some(Err(s)) => {
            log.error(format!("separation {}: {}", s.command_id, s.detail));
            out.publish(&out.status, s, log);
            *pace = None;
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
                if let Some(Pace::Real(_, stats)) = pace {
                    if let Some((p50, p99, max)) = stats.summary() {
                        out.health().note_paced_run((p50, p99, max), stats.len());
                        line.push_str(&format!(
                            "; pacing error p50 {:.1} us, p99 {:.1} us, max {:.1} us over {} steps",
                            p50 as f64 / 1e3,
                            p99 as f64 / 1e3,
                            max as f64 / 1e3,
                            stats.len()
                        ));
                    }
                }
                log.info(line);
                *pace = None;
            }
            out.emit(e, log);
        }
    }
}
