//! The node on the ROS 2 graph: its DDS endpoints (from the engine's topic table), parameter
//! services, `~/separate`, introspection, diagnostics and recording, wired to the
//! [`crate::ros::driver`] that runs the [`crate::engine::Engine`]. [`run`] runs one node on a
//! ros2-client [`Context`] until `shutdown` resolves, so a test or the demo can run it
//! in-process.

use super::args::{RemapRule, RosArgs};
use super::diagnostics::{Diagnostics, RecorderState};
use super::driver::{Driver, DriverInput, Inputs, Note, Sink, Timer};
use super::log::{logger_name, Console, Logger, Severity};
use super::names::{node_fqn, remap_node_name, remap_node_namespace, resolve_topic_name};
use super::params::{NodeParams, ParamError, Typing};
use super::qos;
use super::time::RosClock;
use crate::bag::qos as bag_qos;
use crate::bag::Recorder;
use crate::engine::topics::{self, Topic};
use crate::engine::{startup, Output};
use crate::msgs::builtin_interfaces::Time;
use crate::msgs::diagnostic_msgs::DiagnosticArray;
use crate::msgs::geometry_msgs::PoseStamped;
use crate::msgs::lifecycle_msgs::TransitionEvent;
use crate::msgs::nosecap_msgs::{
    BoosterState, CapState, ClearanceStatus, ContactEvent, SeparationCommand,
};
use crate::msgs::rosgraph_msgs::Clock;
use crate::msgs::tf2_msgs::TFMessage;
use crate::msgs::visualization_msgs::MarkerArray;
use crate::msgs::RosMessage;
use ros2_client::{
    Context, MessageTypeName, Name, Node, NodeName, NodeOptions, ParameterValue, Publisher,
    QosProfile, Subscription,
};
use serde::Serialize;
use std::collections::VecDeque;
use std::future::Future;
use std::sync::{Arc, Mutex};

/// The node's name before remapping.
pub const DEFAULT_NODE_NAME: &str = "nosecap";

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
    /// A managed (lifecycle) node (`-p managed:=true`): starts `unconfigured`, loads its
    /// vehicle on `configure`, accepts commands and goals only while `active`.
    pub managed: bool,
}

/// The start-up parameter that makes the node a managed (lifecycle) node (read only).
pub const MANAGED: &str = "managed";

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
        let mut overrides = ros.params.for_node(&fqn);
        let source = |error: ParamError| match ros.params.source_for(&fqn, &error.name) {
            Some(source_name) => NodeError::Override { source_name, error },
            None => NodeError::Param(error),
        };
        let managed = match overrides.remove(MANAGED) {
            None | Some(ParameterValue::Boolean(false)) => false,
            Some(ParameterValue::Boolean(true)) => true,
            Some(other) => {
                return Err(source(ParamError {
                    name: MANAGED.into(),
                    value: format!("{other:?}"),
                    rule: "must be true or false".into(),
                }))
            }
        };
        // A managed node loads its vehicle on `configure` (a failure leaves it unconfigured,
        // with the reason); the other parameters are checked at start either way.
        let vehicle = match managed {
            true => overrides.remove("vehicle"),
            false => None,
        };
        let (mut params, ignored_overrides) =
            NodeParams::from_overrides(&overrides).map_err(source)?;
        match vehicle {
            Some(ParameterValue::String(path)) => params.vehicle_path = path,
            Some(other) => {
                return Err(source(ParamError {
                    name: "vehicle".into(),
                    value: format!("{other:?}"),
                    rule: "must be a string (a vehicle file, or empty)".into(),
                }))
            }
            None => {}
        }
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
            managed,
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
        managed: false,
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
struct Writer<T: Serialize> {
    publisher: Publisher<T>,
    name: String,
    qos: QosProfile,
}

/// The node's publishers, and the recording of everything it sends and receives.
struct Outputs {
    cap_pose: Writer<PoseStamped>,
    cap_state: Writer<CapState>,
    status: Writer<ClearanceStatus>,
    contact: Writer<ContactEvent>,
    tf: Writer<TFMessage>,
    tf_static: Writer<TFMessage>,
    markers: Writer<MarkerArray>,
    /// The pack and the cap's mated outline (transient local).
    markers_static: Writer<MarkerArray>,
    tape: Option<Tape>,
    diagnostics: Writer<DiagnosticArray>,
    /// What `/diagnostics` reports.
    health: Mutex<Diagnostics>,
    /// `~/separate`: feedback and result of the run a goal started.
    action: Mutex<super::action::ActionNotify>,
    /// `~/transition_event` (a managed node).
    transition_event: Option<Writer<TransitionEvent>>,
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

    fn action(&self) -> std::sync::MutexGuard<'_, super::action::ActionNotify> {
        self.action.lock().unwrap_or_else(|e| e.into_inner())
    }

    fn publish<T: RosMessage + Serialize>(&self, t: &Writer<T>, m: T, log: &Logger) {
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

    /// Publish (and record) one output on its topic.
    fn output(&self, o: Output, log: &Logger) {
        match o {
            Output::TfStatic(m) => self.publish(&self.tf_static, m, log),
            Output::CapPose(m) => self.publish(&self.cap_pose, m, log),
            Output::CapState(m) => self.publish(&self.cap_state, m, log),
            Output::Tf(m) => self.publish(&self.tf, m, log),
            Output::Markers(m) => self.publish(&self.markers, m, log),
            Output::MarkersStatic(m) => self.publish(&self.markers_static, m, log),
            Output::ClearanceStatus(m) => self.publish(&self.status, m, log),
            Output::ContactEvent(m) => self.publish(&self.contact, m, log),
        }
    }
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

/// A managed node's `vehicle` set to the path it already has: nothing changes (the file is
/// loaded by `configure`; at start the declaration passes before it is loaded).
fn unloaded_vehicle(p: &NodeParams, name: &str, v: &ParameterValue) -> bool {
    name == "vehicle" && matches!(v, ParameterValue::String(s) if *s == p.vehicle_path)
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
    // The parameter services are the node's own (param_services), in every client's mapping.
    options = options.start_parameter_services(false);
    let mut descriptors = super::params::descriptors();
    if setup.managed {
        descriptors.push(ros2_client::ParameterDescriptor {
            name: MANAGED.into(),
            param_type: ros2_client::parameters::ParameterType::NotSet,
            description: "a managed (lifecycle) node; set at start".into(),
            additional_constraints: "read only: set at start with -p managed:=true".into(),
            read_only: true,
            dynamic_typing: false,
            range: ros2_client::NumericRange::NotSpecified,
        });
        options = options.declare_parameter(MANAGED, ParameterValue::Boolean(true));
    }
    for d in &descriptors {
        options = options.describe_parameter(d.clone());
    }
    let managed = setup.managed;
    let validator_params = shared.clone();
    let action_params = shared.clone();
    let check: super::param_services::Check =
        std::sync::Arc::new(move |name: &str, v: &ParameterValue| {
            if name == MANAGED {
                // Its declaration (true) passes; any change is refused.
                return match v {
                    ParameterValue::Boolean(true) => Ok(()),
                    _ => Err(format!(
                        "parameter '{MANAGED}' is read only: set it at start (-p {MANAGED}:=true)"
                    )),
                };
            }
            let p = validator_params.lock().unwrap_or_else(|e| e.into_inner());
            if managed && unloaded_vehicle(&p, name, v) {
                return Ok(());
            }
            p.check(name, v, Typing::Strict).map_err(|e| e.to_string())
        });
    let validator = check.clone();
    options = options
        .parameter_validator(Box::new(move |name: &str, v: &ParameterValue| {
            validator(name, v)
        }))
        .parameter_set_action(Box::new(move |name: &str, v: &ParameterValue| {
            if name == MANAGED {
                return Ok(());
            }
            let mut p = action_params.lock().unwrap_or_else(|e| e.into_inner());
            if managed && unloaded_vehicle(&p, name, v) {
                return Ok(());
            }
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
    let (node_calls_tx, node_calls) = tokio::sync::mpsc::unbounded_channel();
    let param_tasks = super::param_services::serve(&mut node, node_calls_tx, descriptors, check)
        .map_err(NodeError::Dds)?;
    let type_description =
        super::introspection::serve_type_description(&mut node).map_err(NodeError::Dds)?;
    let (action_requests, action_notify, action_task) =
        super::action::start(&mut node, &context.domain_participant()).map_err(NodeError::Dds)?;
    let machine = super::lifecycle::Machine::new();
    let (lifecycle_requests, lifecycle_tasks) = if setup.managed {
        let (rx, tasks) = super::lifecycle::serve(&mut node, &machine).map_err(NodeError::Dds)?;
        (Some(rx), tasks)
    } else {
        (None, Vec::new())
    };

    let t = |def: &Topic| setup.topic(def.name);
    fn topic<T: RosMessage + Serialize>(
        node: &mut Node,
        def: &Topic,
        resolve: &impl Fn(&Topic) -> Result<String, NodeError>,
    ) -> Result<Writer<T>, NodeError> {
        let name = resolve(def)?;
        let qos = qos::of(def);
        Ok(Writer {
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
        cap_pose: topic(&mut node, &topics::CAP_POSE, &t)?,
        cap_state: topic(&mut node, &topics::CAP_STATE, &t)?,
        status: topic(&mut node, &topics::CLEARANCE_STATUS, &t)?,
        contact: topic(&mut node, &topics::CONTACT_EVENT, &t)?,
        tf: topic(&mut node, &topics::TF, &t)?,
        tf_static: topic(&mut node, &topics::TF_STATIC, &t)?,
        markers: topic(&mut node, &topics::MARKERS, &t)?,
        markers_static: topic(&mut node, &topics::MARKERS_STATIC, &t)?,
        health: Mutex::new(Diagnostics {
            recorder: match &setup.record {
                Some(dir) => RecorderState::Recording(dir.display().to_string()),
                None => RecorderState::Off,
            },
            ..Diagnostics::default()
        }),
        tape,
        diagnostics: topic(&mut node, &topics::DIAGNOSTICS, &t)?,
        action: Mutex::new(action_notify),
        transition_event: match setup.managed {
            true => {
                let name = setup.topic(&format!("~/{}", super::lifecycle::TRANSITION_EVENT))?;
                // rcl's publisher default QoS.
                let qos = qos::dds(&topics::Qos {
                    reliability: topics::Reliability::Reliable,
                    durability: topics::Durability::Volatile,
                    depth: 10,
                });
                Some(Writer {
                    publisher: publisher(&mut node, &name, qos.clone())?,
                    name,
                    qos,
                })
            }
            false => None,
        },
    };
    if setup.managed {
        out.health().lifecycle = Some((machine.current().label, None));
    }
    let booster_topic = t(&topics::BOOSTER_STATE)?;
    let command_topic = t(&topics::SEPARATION_COMMAND)?;
    let clock_topic = t(&topics::CLOCK)?;
    let booster_qos = qos::of(&topics::BOOSTER_STATE);
    let command_qos = qos::of(&topics::SEPARATION_COMMAND);
    let clock_qos = qos::of(&topics::CLOCK);
    let booster_sub: Subscription<BoosterState> =
        subscription(&mut node, &booster_topic, booster_qos.clone())?;
    let command_sub: Subscription<SeparationCommand> =
        subscription(&mut node, &command_topic, command_qos.clone())?;

    for note in &setup.ignored_overrides {
        log.debug(format!(
            "parameter override '{note}' is not a parameter of this node"
        ));
    }
    let now = |c: &RosClock| Time::from_nanos(c.now_ns());
    {
        let p = shared.lock().unwrap_or_else(|e| e.into_inner()).clone();
        // A managed node's outputs start on `activate`.
        if !setup.managed {
            for o in startup(&p.engine, now(&clock)) {
                out.output(o, &log);
            }
        }
        log.info(format!(
            "{} ready{}: subscribing {booster_topic}, {command_topic}; publishing {}; \
             time_scale {}, step {} s, duration {} s, integrator {}, vehicle {}, domain {}",
            setup.fqn(),
            if setup.managed {
                " (managed, unconfigured: configure and activate it through ~/change_state)"
            } else {
                ""
            },
            t(&topics::CLEARANCE_STATUS)?,
            p.time_scale,
            p.engine.step_s,
            p.engine.duration_s,
            p.engine.integrator.name(),
            if p.vehicle_path.is_empty() {
                "built-in SRB nose cap"
            } else {
                &p.vehicle_path
            },
            context.domain_id(),
        ));
    }

    let mut inputs = NodeInputs {
        node: &mut node,
        out: &out,
        log: &log,
        clock: &clock,
        fqn: setup.fqn(),
        booster_sub,
        command_sub,
        clock_sub: None,
        action_requests,
        lifecycle_requests,
        node_calls,
        booster_topic: &booster_topic,
        command_topic: &command_topic,
        clock_topic: &clock_topic,
        clock_qos: &clock_qos,
        pending: VecDeque::new(),
        housekeeping: tokio::time::interval(std::time::Duration::from_secs(1)),
        errors: Default::default(),
        failed: None,
    };
    inputs
        .housekeeping
        .set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
    inputs.sync_sim_time()?;
    let mut sink = NodeSink {
        out: &out,
        log: &log,
        booster: (&booster_topic, &booster_qos),
        command: (&command_topic, &command_qos),
        clock: (&clock_topic, &clock_qos),
    };
    let mut driver = Driver::new(clock.clone(), shared.clone(), log.clone(), Timer::Precise);
    if setup.managed {
        driver.manage(machine);
    }
    driver.run(&mut inputs, &mut sink, shutdown).await;
    if let Some(e) = inputs.failed.take() {
        return Err(e);
    }
    drop(inputs);
    log.info(format!("{} shutting down", setup.fqn()));
    action_task.abort();
    type_description.abort();
    // One service (a reader and a writer) at a time: RustDDS takes removed endpoints through a
    // channel of 4 that its event loop drains, and a burst of removals overflows it (logged
    // as an error) on a busy machine.
    for t in lifecycle_tasks.into_iter().chain(param_tasks) {
        t.abort();
        let _ = t.await;
        tokio::time::sleep(std::time::Duration::from_millis(2)).await;
    }
    if let Some(tape) = &out.tape {
        tape.close(&log);
    }
    // Dropping the node stops its spinner and tells the graph the node is gone.
    drop(node);
    let _ = tokio::time::timeout(std::time::Duration::from_secs(1), spin).await;
    Ok(())
}

/// The node's inputs from DDS, in the order they are taken: a command comes after every
/// booster state that arrived before it (latched first); `/clock` only with `use_sim_time`.
/// Between inputs, once a second: the recording is flushed, `/diagnostics` published and the
/// `use_sim_time` parameter followed.
struct NodeInputs<'a> {
    node: &'a mut Node,
    out: &'a Outputs,
    log: &'a Logger,
    clock: &'a RosClock,
    fqn: String,
    booster_sub: Subscription<BoosterState>,
    command_sub: Subscription<SeparationCommand>,
    clock_sub: Option<Subscription<Clock>>,
    /// Goals and cancel requests of `~/separate`.
    action_requests: tokio::sync::mpsc::UnboundedReceiver<super::action::Request>,
    /// What the parameter services ask of the node.
    node_calls: tokio::sync::mpsc::UnboundedReceiver<super::param_services::NodeCall>,
    /// `~/change_state` requests (a managed node).
    lifecycle_requests:
        Option<tokio::sync::mpsc::UnboundedReceiver<super::lifecycle::ChangeRequest>>,
    booster_topic: &'a str,
    command_topic: &'a str,
    clock_topic: &'a str,
    clock_qos: &'a QosProfile,
    pending: VecDeque<DriverInput>,
    housekeeping: tokio::time::Interval,
    /// Undecodable messages on booster_state, separation_command, /clock.
    errors: [ErrorCount; 3],
    /// A DDS failure that ended the inputs.
    failed: Option<NodeError>,
}

impl NodeInputs<'_> {
    /// A command (or goal) comes after the booster states that arrived before it but are not
    /// handled yet (the latest is latched), with the `use_sim_time` parameter followed.
    fn before_command(&mut self, command: DriverInput) -> Option<DriverInput> {
        loop {
            match self.booster_sub.take() {
                Ok(Some((b, _))) => self.pending.push_back(DriverInput::Booster(b)),
                Ok(None) => break,
                Err(e) => {
                    self.errors[0].note(self.log, self.booster_topic, e);
                    break;
                }
            }
        }
        if let Err(e) = self.sync_sim_time() {
            self.failed = Some(e);
            return None;
        }
        self.pending.push_back(command);
        self.pending.pop_front()
    }

    /// Follow the use_sim_time parameter (set on the command line or by `ros2 param set`).
    fn sync_sim_time(&mut self) -> Result<(), NodeError> {
        let on = matches!(
            self.node.get_parameter("use_sim_time"),
            Some(ParameterValue::Boolean(true))
        );
        if on != self.clock.use_sim_time() {
            self.clock.set_use_sim_time(on);
            self.log.info(format!("use_sim_time is now {on}"));
        }
        if on && self.clock_sub.is_none() {
            self.clock_sub = Some(subscription(
                self.node,
                self.clock_topic,
                self.clock_qos.clone(),
            )?);
        } else if !on && self.clock_sub.is_some() {
            self.clock_sub = None;
        }
        Ok(())
    }

    fn housekeep(&mut self) -> Result<(), NodeError> {
        if let Some(tape) = &self.out.tape {
            tape.flush(self.log);
        }
        {
            let mut h = self.out.health();
            h.set_undecodable(self.booster_topic, self.errors[0].0);
            h.set_undecodable(self.command_topic, self.errors[1].0);
            h.set_undecodable(self.clock_topic, self.errors[2].0);
            if let Some(e) = self.out.tape.as_ref().and_then(Tape::failure) {
                h.recorder = RecorderState::Failed(e);
            }
        }
        let report = self
            .out
            .health()
            .report(&self.fqn, Time::from_nanos(self.clock.now_ns()));
        self.out.publish(&self.out.diagnostics, report, self.log);
        self.sync_sim_time()
    }
}

impl Inputs for NodeInputs<'_> {
    async fn next(&mut self) -> Option<DriverInput> {
        if let Some(i) = self.pending.pop_front() {
            return Some(i);
        }
        loop {
            let clock_msg = async {
                match &self.clock_sub {
                    Some(s) => s.async_take().await,
                    None => std::future::pending().await,
                }
            };
            let lifecycle = async {
                match &mut self.lifecycle_requests {
                    Some(r) => r.recv().await,
                    None => std::future::pending().await,
                }
            };
            tokio::select! {
                biased;
                r = lifecycle => if let Some(r) = r {
                    return self.before_command(DriverInput::Lifecycle(r));
                },
                // Answered at once (a parameter change applies from the next separation).
                f = self.node_calls.recv() => if let Some(f) = f {
                    f(self.node);
                },
                c = self.command_sub.async_take() => match c {
                    Ok((c, _)) => return self.before_command(DriverInput::Command(c)),
                    Err(e) => self.errors[1].note(self.log, self.command_topic, e),
                },
                r = self.action_requests.recv() => match r {
                    Some(super::action::Request::Goal { command, reply }) => {
                        return self.before_command(DriverInput::Goal { command, reply });
                    }
                    Some(super::action::Request::Cancel { reply }) => {
                        return Some(DriverInput::Cancel { reply });
                    }
                    None => {}
                },
                b = self.booster_sub.async_take() => match b {
                    Ok((b, _)) => return Some(DriverInput::Booster(b)),
                    Err(e) => self.errors[0].note(self.log, self.booster_topic, e),
                },
                m = clock_msg => match m {
                    Ok((m, _)) => return Some(DriverInput::Clock(m)),
                    Err(e) => self.errors[2].note(self.log, self.clock_topic, e),
                },
                _ = self.housekeeping.tick() => {
                    if let Err(e) = self.housekeep() {
                        self.failed = Some(e);
                        return None;
                    }
                }
            }
        }
    }
}

/// Where the driver's outputs go: published, and recorded with the inputs.
struct NodeSink<'a> {
    out: &'a Outputs,
    log: &'a Logger,
    booster: (&'a str, &'a QosProfile),
    command: (&'a str, &'a QosProfile),
    clock: (&'a str, &'a QosProfile),
}

impl Sink for NodeSink<'_> {
    fn input(&mut self, input: &DriverInput) {
        match input {
            DriverInput::Booster(m) => {
                self.out
                    .received(self.booster.0, self.booster.1, m, self.log)
            }
            DriverInput::Command(m) => {
                self.out
                    .received(self.command.0, self.command.1, m, self.log)
            }
            DriverInput::Clock(m) => self.out.received(self.clock.0, self.clock.1, m, self.log),
            // A goal's command is recorded as the command it becomes.
            DriverInput::Goal { command, .. } => {
                self.out
                    .received(self.command.0, self.command.1, command, self.log)
            }
            DriverInput::Cancel { .. } | DriverInput::Lifecycle(_) => {}
        }
    }

    fn output(&mut self, output: Output) {
        self.out.output(output, self.log);
    }

    /// Every stream publisher's messages so far acknowledged by its matched reliable
    /// subscribers (RustDDS tracks this from their ACKNACKs; best-effort ones are not waited
    /// for).
    async fn delivered(&mut self) {
        let o = self.out;
        let _ = futures::join!(
            o.cap_pose.publisher.async_wait_for_acknowledgments(),
            o.cap_state.publisher.async_wait_for_acknowledgments(),
            o.tf.publisher.async_wait_for_acknowledgments(),
            o.markers.publisher.async_wait_for_acknowledgments(),
            o.status.publisher.async_wait_for_acknowledgments(),
        );
    }

    fn note(&mut self, note: Note<'_>) {
        let summary = |s: &crate::model::RunSummary| super::action::Summary {
            distin_m: s.crossing.map(|c| c.distance_up_pack_m),
            contact: s.contact.is_some(),
        };
        match note {
            Note::Accepted => self.out.health().accepted += 1,
            Note::Rejected(detail) => self.out.health().note_rejected(detail),
            Note::Repeated => self.out.health().repeated += 1,
            Note::PacedRun { summary, steps } => self.out.health().note_paced_run(summary, steps),
            Note::GoalAccepted(id) => self.out.action().active = Some(id),
            Note::StepOutputs(e) => {
                if e.publish || e.finished {
                    self.out.action().status(
                        e.command_id,
                        &e.messages.clearance_status,
                        e.summary.as_ref().map(summary),
                    );
                }
            }
            Note::Canceled(s, sum) => self
                .out
                .action()
                .status(s.command_id, s, Some(summary(sum))),
            Note::Transition(e) => {
                if let Some(w) = &self.out.transition_event {
                    self.out.publish(w, e.clone(), self.log);
                }
            }
            Note::Lifecycle { state, failure } => {
                self.out.health().lifecycle =
                    Some((state.to_string(), failure.map(str::to_string)));
            }
        }
    }
}
