//! `~/separate`: the `nosecap_msgs/action/Separate` action server. It runs on a task of its own
//! (ros2-client's `AsyncActionServer`, whose result reply waits for the client's
//! `get_result` request) and hands every goal and cancel request to the node loop, which drives
//! the one engine the topics drive too: a goal becomes the `SeparationCommand` of its fields
//! and is accepted or rejected exactly as that command would be (a second separation while one
//! runs is rejected, and its REJECTED status published, by either path). The loop sends back
//! the run's feedback (each published step) and its end.
//!
//! On the wire, as rclcpp's action server (rmw naming): services
//! `rq/<node>/separate/_action/send_goalRequest` / `rr/.../send_goalReply`, `.../cancel_goal...`,
//! `.../get_result...`, topics `rt/<node>/separate/_action/feedback` and `.../status`.

use crate::msgs::nosecap_msgs::{
    ClearanceStatus, SeparateFeedback, SeparateGoal, SeparateResult, SeparationCommand,
};
use ros2_client::action::{ActionServerQosPolicies, AsyncActionServer, ExecutingGoalHandle};
use ros2_client::{ActionTypeName, Name, Node, ServiceMapping};
use std::time::Duration;
use tokio::sync::{mpsc, oneshot};

/// The action's name under the node (`~/separate`).
pub const SEPARATE: &str = "separate";
/// How long a finished goal's result waits for the client's `get_result` request.
const RESULT_WAIT: Duration = Duration::from_secs(30);

/// What the action server asks of the node loop.
#[derive(Debug)]
pub enum Request {
    /// A new goal: start its command; answer Ok (accepted) or the REJECTED detail.
    Goal {
        command: SeparationCommand,
        reply: oneshot::Sender<Result<(), String>>,
    },
    /// Cancel the goal's run: answer true when its run was stopped.
    Cancel { reply: oneshot::Sender<bool> },
}

/// What the node loop tells the action server about the goal's run.
#[derive(Debug, Clone)]
pub enum Event {
    /// One published step.
    Feedback(SeparateFeedback),
    /// The run ended (CLEARED, CONTACT or CANCELED).
    Finished(SeparateResult),
}

/// The node loop's end of the action's events: which run a goal started, and where its
/// feedback and result go.
#[derive(Debug)]
pub struct ActionNotify {
    events: mpsc::UnboundedSender<Event>,
    /// The command id of the run a goal started, while it runs.
    pub active: Option<u32>,
}

impl ActionNotify {
    /// Pass on what the engine published for `command_id`: feedback while it runs, the result
    /// at its end (a final status: CLEARED, CONTACT or CANCELED).
    pub fn status(&mut self, command_id: u32, s: &ClearanceStatus, summary: Option<Summary>) {
        if self.active != Some(command_id) {
            return;
        }
        match summary {
            None => {
                let _ = self.events.send(Event::Feedback(feedback(s)));
            }
            Some(sum) => {
                self.active = None;
                let _ = self.events.send(Event::Finished(result(s, sum)));
            }
        }
    }
}

/// What the result takes from the run beyond its last status.
#[derive(Debug, Clone, Copy)]
pub struct Summary {
    /// DISTIN, m, when the tracked corner crossed the envelope line.
    pub distin_m: Option<f64>,
    pub contact: bool,
}

/// The feedback of a status.
pub fn feedback(s: &ClearanceStatus) -> SeparateFeedback {
    SeparateFeedback {
        elapsed: s.elapsed,
        clearance: s.clearance,
        min_clearance: s.min_clearance,
        axial_separation: s.axial_separation,
    }
}

/// The result of a run whose final status is `s`.
pub fn result(s: &ClearanceStatus, sum: Summary) -> SeparateResult {
    SeparateResult {
        outcome: s.phase,
        distin: sum.distin_m.unwrap_or(f64::NAN),
        min_clearance: s.min_clearance,
        contact: sum.contact,
    }
}

/// rcl_action's default QoS: services reliable, volatile, keep last 10; feedback the same;
/// status reliable, transient local, keep last 1.
fn qos() -> ActionServerQosPolicies {
    let service = super::qos::services();
    ActionServerQosPolicies {
        goal_service: service.clone(),
        result_service: service.clone(),
        cancel_service: service,
        feedback_publisher: super::qos::services(),
        status_publisher: super::qos::of(&crate::engine::topics::CLEARANCE_STATUS),
    }
}

/// The requests of the action server, its events, and its task.
pub type Started = (
    mpsc::UnboundedReceiver<Request>,
    ActionNotify,
    tokio::task::JoinHandle<()>,
);

/// Create `~/separate` on `node` and start its task; the node loop keeps the request receiver
/// and the notifier.
pub fn start(node: &mut Node) -> Result<Started, String> {
    let name = Name::new(&node.fully_qualified_name(), SEPARATE).map_err(|e| e.to_string())?;
    let server = node
        .create_action_server::<SeparateGoal, SeparateResult, SeparateFeedback>(
            ServiceMapping::Enhanced,
            &name,
            &ActionTypeName::new("nosecap_msgs", "Separate"),
            qos(),
        )
        .map_err(|e| format!("~/{SEPARATE}: {e:?}"))?;
    let (req_tx, req_rx) = mpsc::unbounded_channel();
    let (ev_tx, ev_rx) = mpsc::unbounded_channel();
    let task = tokio::spawn(serve(AsyncActionServer::new(server), req_tx, ev_rx));
    Ok((
        req_rx,
        ActionNotify {
            events: ev_tx,
            active: None,
        },
        task,
    ))
}

type Server = AsyncActionServer<SeparateGoal, SeparateResult, SeparateFeedback>;

async fn serve(
    server: Server,
    requests: mpsc::UnboundedSender<Request>,
    mut events: mpsc::UnboundedReceiver<Event>,
) {
    use ros2_client::action::GoalEndStatus;
    let mut current: Option<ExecutingGoalHandle<SeparateGoal>> = None;
    let mut canceling = false;
    loop {
        tokio::select! {
            // Both receive futures complete without a further await once a request is read, so
            // dropping one when another branch wins loses nothing.
            g = server.receive_new_goal() => {
                let Ok(handle) = g else { continue };
                let Some(goal) = server.get_new_goal(handle.clone()) else { continue };
                let (reply, answer) = oneshot::channel();
                if requests.send(Request::Goal { command: goal.command(), reply }).is_err() {
                    return;
                }
                match answer.await {
                    Ok(Ok(())) => {
                        let Ok(accepted) = server.accept_goal(handle).await else { continue };
                        if let Ok(h) = server.start_executing_goal(accepted).await {
                            current = Some(h);
                            canceling = false;
                        }
                    }
                    _ => {
                        let _ = server.reject_goal(handle).await;
                    }
                }
            }
            c = server.receive_cancel_request() => {
                let Ok(cancel) = c else { continue };
                let ours: Vec<_> = cancel
                    .goals()
                    .filter(|g| current.as_ref().is_some_and(|h| h.goal_id() == *g))
                    .collect();
                let mut stopping = Vec::new();
                if !ours.is_empty() && !canceling {
                    let (reply, answer) = oneshot::channel();
                    if requests.send(Request::Cancel { reply }).is_err() {
                        return;
                    }
                    if answer.await.unwrap_or(false) {
                        canceling = true;
                        stopping = ours;
                    }
                }
                let _ = server.respond_to_cancel_requests(&cancel, stopping.into_iter()).await;
            }
            e = events.recv() => match e {
                None => return,
                Some(Event::Feedback(f)) => {
                    if let Some(h) = &current {
                        let _ = server.publish_feedback(h.clone(), f).await;
                    }
                }
                Some(Event::Finished(r)) => {
                    if let Some(h) = current.take() {
                        let status = if r.outcome == ClearanceStatus::CANCELED {
                            GoalEndStatus::Canceled
                        } else {
                            GoalEndStatus::Succeeded
                        };
                        // Waits for the client's get_result request (normally already there).
                        let _ = tokio::time::timeout(
                            RESULT_WAIT,
                            server.send_result_response(h, status, r),
                        )
                        .await;
                    }
                }
            },
        }
    }
}
