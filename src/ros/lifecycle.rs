//! The managed-node (lifecycle) state machine, as rcl_lifecycle's default state machine
//! (ros2/rcl `rcl_lifecycle/src/default_state_machine.c`) defines it and rclcpp_lifecycle
//! drives it (`lifecycle_node_interface_impl.cpp`), without I/O: [`STATES`] and
//! [`TRANSITIONS`] in rcl's registration order, with its ids and labels, and
//! [`Machine::change_state`], which walks one public transition through its transitional state
//! and the node's callback, into error processing when the callback errs.
//!
//! The node (`crate::ros::driver`) holds the machine and the callbacks (configure, activate,
//! ...); [`serve`] puts the lifecycle services on the node: `~/change_state`, `~/get_state`,
//! `~/get_available_states`, `~/get_available_transitions`, `~/get_transition_graph`
//! (rmw's services default QoS), and `~/transition_event` (rcl's publisher default QoS:
//! reliable, volatile, keep last 10) is published by the node from the events
//! [`Machine::change_state`] gives.
//!
//! As rcl_lifecycle publishes it, a `TransitionEvent` carries the start and goal states only:
//! its `timestamp` is 0 and its `transition` is `{id: 0, label: ""}`.

use crate::msgs::lifecycle_msgs::{State, Transition, TransitionDescription, TransitionEvent};
use ros2_client::Node;
use serde::{Deserialize, Serialize};
use std::sync::atomic::{AtomicU8, Ordering};
use std::sync::Arc;
use tokio::sync::{mpsc, oneshot};

/// Every state: (id, label), in rcl_lifecycle's registration order (primary states, then
/// transitional ones).
pub const STATES: [(u8, &str); 11] = [
    (State::PRIMARY_STATE_UNKNOWN, "unknown"),
    (State::PRIMARY_STATE_UNCONFIGURED, "unconfigured"),
    (State::PRIMARY_STATE_INACTIVE, "inactive"),
    (State::PRIMARY_STATE_ACTIVE, "active"),
    (State::PRIMARY_STATE_FINALIZED, "finalized"),
    (State::TRANSITION_STATE_CONFIGURING, "configuring"),
    (State::TRANSITION_STATE_CLEANINGUP, "cleaningup"),
    (State::TRANSITION_STATE_SHUTTINGDOWN, "shuttingdown"),
    (State::TRANSITION_STATE_ACTIVATING, "activating"),
    (State::TRANSITION_STATE_DEACTIVATING, "deactivating"),
    (State::TRANSITION_STATE_ERRORPROCESSING, "errorprocessing"),
];

/// One transition of the state machine.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct TransitionDef {
    pub id: u8,
    pub label: &'static str,
    pub start: u8,
    pub goal: u8,
}

const fn t(id: u8, label: &'static str, start: u8, goal: u8) -> TransitionDef {
    TransitionDef {
        id,
        label,
        start,
        goal,
    }
}

const UNCONFIGURED: u8 = State::PRIMARY_STATE_UNCONFIGURED;
const INACTIVE: u8 = State::PRIMARY_STATE_INACTIVE;
const ACTIVE: u8 = State::PRIMARY_STATE_ACTIVE;
const FINALIZED: u8 = State::PRIMARY_STATE_FINALIZED;
const CONFIGURING: u8 = State::TRANSITION_STATE_CONFIGURING;
const CLEANINGUP: u8 = State::TRANSITION_STATE_CLEANINGUP;
const SHUTTINGDOWN: u8 = State::TRANSITION_STATE_SHUTTINGDOWN;
const ACTIVATING: u8 = State::TRANSITION_STATE_ACTIVATING;
const DEACTIVATING: u8 = State::TRANSITION_STATE_DEACTIVATING;
const ERRORPROCESSING: u8 = State::TRANSITION_STATE_ERRORPROCESSING;

/// rcl_lifecycle's labels of a callback's outcome.
const SUCCESS: &str = "transition_success";
const FAILURE: &str = "transition_failure";
const ERROR: &str = "transition_error";

/// Every transition, in rcl_lifecycle's registration order (the order of
/// `~/get_transition_graph`, and of each state's valid transitions).
pub const TRANSITIONS: [TransitionDef; 25] = [
    t(
        Transition::TRANSITION_CONFIGURE,
        "configure",
        UNCONFIGURED,
        CONFIGURING,
    ),
    t(
        Transition::TRANSITION_ON_CONFIGURE_SUCCESS,
        SUCCESS,
        CONFIGURING,
        INACTIVE,
    ),
    t(
        Transition::TRANSITION_ON_CONFIGURE_FAILURE,
        FAILURE,
        CONFIGURING,
        UNCONFIGURED,
    ),
    t(
        Transition::TRANSITION_ON_CONFIGURE_ERROR,
        ERROR,
        CONFIGURING,
        ERRORPROCESSING,
    ),
    t(
        Transition::TRANSITION_CLEANUP,
        "cleanup",
        INACTIVE,
        CLEANINGUP,
    ),
    t(
        Transition::TRANSITION_ON_CLEANUP_SUCCESS,
        SUCCESS,
        CLEANINGUP,
        UNCONFIGURED,
    ),
    t(
        Transition::TRANSITION_ON_CLEANUP_FAILURE,
        FAILURE,
        CLEANINGUP,
        INACTIVE,
    ),
    t(
        Transition::TRANSITION_ON_CLEANUP_ERROR,
        ERROR,
        CLEANINGUP,
        ERRORPROCESSING,
    ),
    t(
        Transition::TRANSITION_ACTIVATE,
        "activate",
        INACTIVE,
        ACTIVATING,
    ),
    t(
        Transition::TRANSITION_ON_ACTIVATE_SUCCESS,
        SUCCESS,
        ACTIVATING,
        ACTIVE,
    ),
    t(
        Transition::TRANSITION_ON_ACTIVATE_FAILURE,
        FAILURE,
        ACTIVATING,
        INACTIVE,
    ),
    t(
        Transition::TRANSITION_ON_ACTIVATE_ERROR,
        ERROR,
        ACTIVATING,
        ERRORPROCESSING,
    ),
    t(
        Transition::TRANSITION_DEACTIVATE,
        "deactivate",
        ACTIVE,
        DEACTIVATING,
    ),
    t(
        Transition::TRANSITION_ON_DEACTIVATE_SUCCESS,
        SUCCESS,
        DEACTIVATING,
        INACTIVE,
    ),
    t(
        Transition::TRANSITION_ON_DEACTIVATE_FAILURE,
        FAILURE,
        DEACTIVATING,
        ACTIVE,
    ),
    t(
        Transition::TRANSITION_ON_DEACTIVATE_ERROR,
        ERROR,
        DEACTIVATING,
        ERRORPROCESSING,
    ),
    t(
        Transition::TRANSITION_UNCONFIGURED_SHUTDOWN,
        "shutdown",
        UNCONFIGURED,
        SHUTTINGDOWN,
    ),
    t(
        Transition::TRANSITION_INACTIVE_SHUTDOWN,
        "shutdown",
        INACTIVE,
        SHUTTINGDOWN,
    ),
    t(
        Transition::TRANSITION_ACTIVE_SHUTDOWN,
        "shutdown",
        ACTIVE,
        SHUTTINGDOWN,
    ),
    t(
        Transition::TRANSITION_ON_SHUTDOWN_SUCCESS,
        SUCCESS,
        SHUTTINGDOWN,
        FINALIZED,
    ),
    t(
        Transition::TRANSITION_ON_SHUTDOWN_FAILURE,
        FAILURE,
        SHUTTINGDOWN,
        FINALIZED,
    ),
    t(
        Transition::TRANSITION_ON_SHUTDOWN_ERROR,
        ERROR,
        SHUTTINGDOWN,
        ERRORPROCESSING,
    ),
    t(
        Transition::TRANSITION_ON_ERROR_SUCCESS,
        SUCCESS,
        ERRORPROCESSING,
        UNCONFIGURED,
    ),
    t(
        Transition::TRANSITION_ON_ERROR_FAILURE,
        FAILURE,
        ERRORPROCESSING,
        FINALIZED,
    ),
    t(
        Transition::TRANSITION_ON_ERROR_ERROR,
        ERROR,
        ERRORPROCESSING,
        FINALIZED,
    ),
];

/// A state's label (`""` for an id rcl_lifecycle does not register).
pub fn label(id: u8) -> &'static str {
    STATES.iter().find(|(i, _)| *i == id).map_or("", |(_, l)| l)
}

/// The `State` message of a state id.
pub fn state(id: u8) -> State {
    State {
        id,
        label: label(id).into(),
    }
}

fn describe(t: &TransitionDef) -> TransitionDescription {
    TransitionDescription {
        transition: Transition {
            id: t.id,
            label: t.label.into(),
        },
        start_state: state(t.start),
        goal_state: state(t.goal),
    }
}

/// Whether `id` is a primary state (one a transition can be requested in).
pub fn is_primary(id: u8) -> bool {
    (State::PRIMARY_STATE_UNCONFIGURED..=State::PRIMARY_STATE_FINALIZED).contains(&id)
}

/// What a transition's callback (`on_configure`, ..., `on_error`) returns, as rclcpp_lifecycle's
/// `CallbackReturn`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CallbackReturn {
    Success,
    Failure,
    Error,
}

impl CallbackReturn {
    fn label(self) -> &'static str {
        match self {
            CallbackReturn::Success => SUCCESS,
            CallbackReturn::Failure => FAILURE,
            CallbackReturn::Error => ERROR,
        }
    }
}

/// The state machine: the current state, shared with the lifecycle services that read it.
#[derive(Debug, Clone)]
pub struct Machine {
    current: Arc<AtomicU8>,
}

impl Default for Machine {
    fn default() -> Self {
        Self::new()
    }
}

impl Machine {
    /// A machine in `unconfigured` (where rcl_lifecycle starts a node).
    pub fn new() -> Self {
        Self {
            current: Arc::new(AtomicU8::new(UNCONFIGURED)),
        }
    }

    /// The current state id.
    pub fn id(&self) -> u8 {
        self.current.load(Ordering::SeqCst)
    }

    /// The current state.
    pub fn current(&self) -> State {
        state(self.id())
    }

    /// The transitions valid from the current state (`~/get_available_transitions`).
    pub fn available_transitions(&self) -> Vec<TransitionDescription> {
        let id = self.id();
        TRANSITIONS
            .iter()
            .filter(|t| t.start == id)
            .map(describe)
            .collect()
    }

    /// Every state (`~/get_available_states`).
    pub fn available_states() -> Vec<State> {
        STATES.iter().map(|(id, _)| state(*id)).collect()
    }

    /// Every transition (`~/get_transition_graph`).
    pub fn graph() -> Vec<TransitionDescription> {
        TRANSITIONS.iter().map(describe).collect()
    }

    /// The transition a `~/change_state` request names from the current state: by its label
    /// when it has one (rclcpp_lifecycle: the label takes precedence, as `ros2 service call`
    /// leaves the id 0), else by id; only a public transition (id below 10) can be requested.
    pub fn resolve(&self, request: &Transition) -> Result<TransitionDef, String> {
        let id = self.id();
        let found = TRANSITIONS.iter().find(|t| {
            t.start == id
                && t.id < Transition::TRANSITION_ON_CONFIGURE_SUCCESS
                && if request.label.is_empty() {
                    t.id == request.id
                } else {
                    t.label == request.label
                }
        });
        found.copied().ok_or_else(|| {
            let what = if request.label.is_empty() {
                format!("id {}", request.id)
            } else {
                format!("label '{}'", request.label)
            };
            format!(
                "no transition with {what} from state {} (valid: {})",
                label(id),
                TRANSITIONS
                    .iter()
                    .filter(|t| t.start == id && t.id < 10)
                    .map(|t| format!("{} ({})", t.label, t.id))
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        })
    }

    fn trigger(&self, t: &TransitionDef) -> TransitionEvent {
        self.current.store(t.goal, Ordering::SeqCst);
        TransitionEvent {
            timestamp: 0,
            transition: Transition::default(),
            start_state: state(t.start),
            goal_state: state(t.goal),
        }
    }

    fn trigger_by_label(&self, l: &str) -> Option<TransitionEvent> {
        let id = self.id();
        let t = TRANSITIONS.iter().find(|t| t.start == id && t.label == l)?;
        Some(self.trigger(t))
    }

    /// Walk the transition `request` names, as rclcpp_lifecycle's `change_state` does: into its
    /// transitional state, [`Step::Callback`] (the node's callback for it), out by the
    /// callback's outcome; on `Error`, the callback of `errorprocessing` decides between
    /// `unconfigured` (success) and `finalized`. Each change of state is a [`Step::Event`] as it
    /// happens (its return value is not used). Returns the callback's outcome (`~/change_state`
    /// succeeds on `Success`), or why the transition cannot start (nothing changed).
    pub fn change_state(
        &self,
        request: &Transition,
        mut step: impl FnMut(Step) -> CallbackReturn,
    ) -> Result<CallbackReturn, String> {
        let previous = self.id();
        if !is_primary(previous) {
            return Err(format!(
                "state {} is not a primary state: a transition is in progress",
                label(previous)
            ));
        }
        let t = self.resolve(request)?;
        step(Step::Event(self.trigger(&t)));
        let outcome = step(Step::Callback {
            state: t.goal,
            from: previous,
        });
        if let Some(e) = self.trigger_by_label(outcome.label()) {
            step(Step::Event(e));
        }
        if outcome == CallbackReturn::Error {
            let on_error = step(Step::Callback {
                state: ERRORPROCESSING,
                from: previous,
            });
            if let Some(e) = self.trigger_by_label(on_error.label()) {
                step(Step::Event(e));
            }
        }
        Ok(outcome)
    }
}

/// One step of [`Machine::change_state`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Step {
    /// The machine changed state (publish it on `~/transition_event`).
    Event(TransitionEvent),
    /// Run the node's callback of the transitional state `state`, entered from `from`.
    Callback { state: u8, from: u8 },
}

/// `lifecycle_msgs/srv/ChangeState` request.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct ChangeStateRequest {
    pub transition: Transition,
}

/// `lifecycle_msgs/srv/ChangeState` response.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct ChangeStateResponse {
    pub success: bool,
}

/// The request of the services that take no arguments (`GetState`, `GetAvailableStates`,
/// `GetAvailableTransitions`): rosidl gives an empty structure one `uint8` member.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct EmptyRequest {
    pub structure_needs_at_least_one_member: u8,
}

/// `lifecycle_msgs/srv/GetState` response.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct GetStateResponse {
    pub current_state: State,
}

/// `lifecycle_msgs/srv/GetAvailableStates` response.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct GetAvailableStatesResponse {
    pub available_states: Vec<State>,
}

/// `lifecycle_msgs/srv/GetAvailableTransitions` response.
#[derive(Debug, Clone, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct GetAvailableTransitionsResponse {
    pub available_transitions: Vec<TransitionDescription>,
}

/// A `~/change_state` request for the node loop: the transition asked for, answered with the
/// service's `success`.
#[derive(Debug)]
pub struct ChangeRequest {
    pub transition: Transition,
    pub reply: oneshot::Sender<bool>,
}

/// The lifecycle services' names under the node.
pub const SERVICES: [(&str, &str); 5] = [
    ("change_state", "lifecycle_msgs/srv/ChangeState"),
    ("get_state", "lifecycle_msgs/srv/GetState"),
    (
        "get_available_states",
        "lifecycle_msgs/srv/GetAvailableStates",
    ),
    (
        "get_available_transitions",
        "lifecycle_msgs/srv/GetAvailableTransitions",
    ),
    (
        "get_transition_graph",
        "lifecycle_msgs/srv/GetAvailableTransitions",
    ),
];

/// The topic of the transition events under the node.
pub const TRANSITION_EVENT: &str = "transition_event";

/// Serve the five lifecycle services on `node` for `machine`: the queries are answered from
/// the machine; `~/change_state` goes to the node loop through the returned receiver.
pub fn serve(
    node: &mut Node,
    machine: &Machine,
) -> Result<
    (
        mpsc::UnboundedReceiver<ChangeRequest>,
        Vec<tokio::task::JoinHandle<()>>,
    ),
    String,
> {
    use super::service::serve;
    let (tx, rx) = mpsc::unbounded_channel();
    let mut tasks = Vec::new();
    tasks.push(serve(
        node,
        SERVICES[0].0,
        SERVICES[0].1,
        move |req: ChangeStateRequest| {
            let tx = tx.clone();
            async move {
                let (reply, answer) = oneshot::channel();
                let sent = tx
                    .send(ChangeRequest {
                        transition: req.transition,
                        reply,
                    })
                    .is_ok();
                ChangeStateResponse {
                    success: sent && answer.await.unwrap_or(false),
                }
            }
        },
    )?);
    let m = machine.clone();
    tasks.push(serve(
        node,
        SERVICES[1].0,
        SERVICES[1].1,
        move |_: EmptyRequest| {
            let current_state = m.current();
            async move { GetStateResponse { current_state } }
        },
    )?);
    tasks.push(serve(
        node,
        SERVICES[2].0,
        SERVICES[2].1,
        |_: EmptyRequest| async {
            GetAvailableStatesResponse {
                available_states: Machine::available_states(),
            }
        },
    )?);
    let m = machine.clone();
    tasks.push(serve(
        node,
        SERVICES[3].0,
        SERVICES[3].1,
        move |_: EmptyRequest| {
            let available_transitions = m.available_transitions();
            async move {
                GetAvailableTransitionsResponse {
                    available_transitions,
                }
            }
        },
    )?);
    tasks.push(serve(
        node,
        SERVICES[4].0,
        SERVICES[4].1,
        |_: EmptyRequest| async {
            GetAvailableTransitionsResponse {
                available_transitions: Machine::graph(),
            }
        },
    )?);
    Ok((rx, tasks))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ask(id: u8, label: &str) -> Transition {
        Transition {
            id,
            label: label.into(),
        }
    }

    fn walk(m: &Machine, req: Transition, outcome: CallbackReturn) -> Vec<(u8, u8)> {
        let mut events = Vec::new();
        m.change_state(&req, |step| match step {
            Step::Callback { state, .. } if state == ERRORPROCESSING => CallbackReturn::Success,
            Step::Callback { .. } => outcome,
            Step::Event(e) => {
                events.push((e.start_state.id, e.goal_state.id));
                CallbackReturn::Success
            }
        })
        .unwrap();
        events
    }

    #[test]
    fn the_full_walk_has_both_halves_of_every_transition() {
        let m = Machine::new();
        assert_eq!(m.current(), state(1));
        assert_eq!(m.current().label, "unconfigured");
        let ok = CallbackReturn::Success;
        assert_eq!(walk(&m, ask(1, ""), ok), [(1, 10), (10, 2)]);
        assert_eq!(walk(&m, ask(3, ""), ok), [(2, 13), (13, 3)]);
        assert_eq!(walk(&m, ask(0, "deactivate"), ok), [(3, 14), (14, 2)]);
        assert_eq!(walk(&m, ask(2, ""), ok), [(2, 11), (11, 1)]);
        // "shutdown" is 5, 6 or 7 by state; the label finds the right one.
        assert_eq!(walk(&m, ask(0, "shutdown"), ok), [(1, 12), (12, 4)]);
        assert_eq!(m.current().label, "finalized");
        assert!(m.available_transitions().is_empty());
        assert!(m.change_state(&ask(1, ""), |_| ok).is_err());
    }

    #[test]
    fn failure_and_error_follow_rcl_lifecycle() {
        let m = Machine::new();
        // A configure that fails goes back to unconfigured.
        assert_eq!(
            walk(&m, ask(1, ""), CallbackReturn::Failure),
            [(1, 10), (10, 1)]
        );
        // One that errs goes through errorprocessing, whose success is unconfigured.
        assert_eq!(
            walk(&m, ask(1, ""), CallbackReturn::Error),
            [(1, 10), (10, 15), (15, 1)]
        );
        // An error whose processing fails ends in finalized.
        let mut events = Vec::new();
        let r = m
            .change_state(&ask(1, ""), |step| match step {
                Step::Callback { state, .. } if state == ERRORPROCESSING => CallbackReturn::Failure,
                Step::Callback { .. } => CallbackReturn::Error,
                Step::Event(e) => {
                    events.push(e.goal_state.id);
                    CallbackReturn::Success
                }
            })
            .unwrap();
        assert_eq!(r, CallbackReturn::Error);
        assert_eq!(events, [10, 15, 4]);
    }

    #[test]
    fn requests_name_public_transitions_of_the_current_state() {
        let m = Machine::new();
        assert_eq!(m.resolve(&ask(1, "")).unwrap().goal, CONFIGURING);
        assert_eq!(m.resolve(&ask(0, "shutdown")).unwrap().id, 5);
        let e = m.resolve(&ask(3, "")).unwrap_err();
        assert!(e.contains("from state unconfigured"), "{e}");
        assert!(e.contains("configure (1), shutdown (5)"), "{e}");
        // Private transitions cannot be asked for.
        assert!(m.resolve(&ask(10, "")).is_err());
        assert!(m.resolve(&ask(0, "transition_success")).is_err());
        let labels: Vec<_> = m
            .available_transitions()
            .iter()
            .map(|t| (t.transition.id, t.goal_state.label.clone()))
            .collect();
        assert_eq!(
            labels,
            [(1, "configuring".to_string()), (5, "shuttingdown".into())]
        );
    }

    #[test]
    fn states_and_graph_are_rcl_lifecycles() {
        let s = Machine::available_states();
        assert_eq!(s.len(), 11);
        assert_eq!((s[0].id, s[0].label.as_str()), (0, "unknown"));
        assert_eq!((s[10].id, s[10].label.as_str()), (15, "errorprocessing"));
        let g = Machine::graph();
        assert_eq!(g.len(), 25);
        // Every transition joins registered states; every transitional state has its three
        // outcomes.
        for d in &g {
            assert!(!d.start_state.label.is_empty() && !d.goal_state.label.is_empty());
        }
        for ts in 10..=15 {
            let n = g.iter().filter(|d| d.start_state.id == ts).count();
            assert_eq!(n, 3, "{}", label(ts));
        }
    }
}
