//! `~/separate`: the `nosecap_msgs/action/Separate` action server. It runs on a task of its own
//! and hands every goal and cancel request to the node loop, which drives the one engine the
//! topics drive too: a goal becomes the `SeparationCommand` of its fields and is accepted or
//! rejected exactly as that command would be (a second separation while one runs is rejected,
//! and its REJECTED status published, by either path). The loop sends back the run's feedback
//! (each published step) and its end.
//!
//! On the wire, as rcl_action's server (rmw naming): services
//! `rq/<node>/separate/_action/send_goalRequest` / `rr/.../send_goalReply`, `.../cancel_goal...`,
//! `.../get_result...`, topics `rt/<node>/separate/_action/feedback` and `.../status`. The
//! three services answer each request in the mapping its client used (sample identity for
//! rmw_fastrtps_cpp, the request header for rmw_cyclonedds_cpp: [`super::service`]), so the
//! goal bookkeeping is the node's own, as rcl_action's (`action_server.c`) does it:
//!
//! - `send_goal`: a goal id already known is rejected; otherwise the node loop accepts or
//!   rejects the goal. An accepted goal is ACCEPTED, then EXECUTING (each published on
//!   `status`), and the reply carries its acceptance stamp.
//! - `cancel_goal` (`rcl_action_process_cancel_request`): a goal id with a zero stamp cancels
//!   that goal (ERROR_UNKNOWN_GOAL_ID when unknown, ERROR_GOAL_TERMINATED when it is no longer
//!   cancelable); otherwise every cancelable goal accepted at or before the stamp (all of them
//!   for a zero id and stamp) and the one named. The node loop then stops the run; when it
//!   refuses every goal asked for, the answer is ERROR_REJECTED with no goal (rclcpp's rule).
//!   A canceled goal is CANCELING until its run ends (CANCELED).
//! - `get_result`: answered when the goal has ended (at once if it has), with its terminal
//!   status (SUCCEEDED for a run that ended CLEARED or CONTACT, CANCELED for a canceled one);
//!   a goal id the server does not know is answered at once with STATUS_UNKNOWN and an empty
//!   result, as rclpy's server answers it.
//! - Results are kept for [`RESULT_TIMEOUT`] after the goal ends, and at most [`KEPT_GOALS`]
//!   ended goals (the oldest go first), then forgotten (their `get_result` is then
//!   STATUS_UNKNOWN). `status` lists every goal kept (reliable, transient local, keep last 1,
//!   rcl_action's status QoS), so a late client sees the latest array.
//!
//! Goal, reply and status stamps are the system clock's, as before.

use super::service::{decode_request, Endpoints, Framing, Incoming};
use crate::msgs::builtin_interfaces::Time;
use crate::msgs::nosecap_msgs::{
    ClearanceStatus, SeparateFeedback, SeparateGoal, SeparateResult, SeparationCommand,
};
use ros2_client::{Node, Publisher, RmwRequestId};
use serde::{Deserialize, Serialize};
use std::time::{Duration, Instant};
use tokio::sync::{mpsc, oneshot};

/// The action's name under the node (`~/separate`).
pub const SEPARATE: &str = "separate";
/// How long an ended goal's result is kept for `get_result`: rcl_action's default
/// `result_timeout` in Jazzy, 10 s (`rcl_action_server_get_default_options`, rcl 9.2; it was
/// 15 minutes up to Humble, reduced in ros2/rcl#1012).
pub const RESULT_TIMEOUT: Duration = Duration::from_secs(10);
/// How many ended goals are kept at most (one separation runs at a time, so this is the last
/// 64 runs' results).
pub const KEPT_GOALS: usize = 64;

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
    /// One published step of separation `command_id`.
    Feedback(u32, SeparateFeedback),
    /// Separation `command_id` ended (CLEARED, CONTACT or CANCELED).
    Finished(u32, SeparateResult),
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
                let _ = self.events.send(Event::Feedback(command_id, feedback(s)));
            }
            Some(sum) => {
                self.active = None;
                let _ = self
                    .events
                    .send(Event::Finished(command_id, result(s, sum)));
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

/// A goal's id (`unique_identifier_msgs/UUID`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default, Serialize, Deserialize)]
pub struct GoalId(pub [u8; 16]);

/// `action_msgs/GoalInfo`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct GoalInfo {
    pub goal_id: GoalId,
    /// When the goal was accepted.
    pub stamp: Time,
}

/// `action_msgs/GoalStatus` values.
pub mod status {
    pub const UNKNOWN: i8 = 0;
    pub const ACCEPTED: i8 = 1;
    pub const EXECUTING: i8 = 2;
    pub const CANCELING: i8 = 3;
    pub const SUCCEEDED: i8 = 4;
    pub const CANCELED: i8 = 5;
}

/// `action_msgs/srv/CancelGoal` return codes.
pub mod cancel {
    pub const ERROR_NONE: i8 = 0;
    pub const ERROR_REJECTED: i8 = 1;
    pub const ERROR_UNKNOWN_GOAL_ID: i8 = 2;
    pub const ERROR_GOAL_TERMINATED: i8 = 3;
}

/// `action_msgs/GoalStatus`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GoalStatus {
    pub goal_info: GoalInfo,
    pub status: i8,
}

/// `action_msgs/GoalStatusArray`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GoalStatusArray {
    pub status_list: Vec<GoalStatus>,
}

/// `Separate_SendGoal` request.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SendGoalRequest {
    pub goal_id: GoalId,
    pub goal: SeparateGoal,
}

/// `Separate_SendGoal` response.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SendGoalResponse {
    pub accepted: bool,
    pub stamp: Time,
}

/// `Separate_GetResult` request.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GetResultRequest {
    pub goal_id: GoalId,
}

/// `Separate_GetResult` response.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GetResultResponse {
    pub status: i8,
    pub result: SeparateResult,
}

/// `action_msgs/srv/CancelGoal` request.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CancelGoalRequest {
    pub goal_info: GoalInfo,
}

/// `action_msgs/srv/CancelGoal` response.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CancelGoalResponse {
    pub return_code: i8,
    pub goals_canceling: Vec<GoalInfo>,
}

/// `Separate_FeedbackMessage`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FeedbackMessage {
    pub goal_id: GoalId,
    pub feedback: SeparateFeedback,
}

/// The system clock as a ROS stamp.
fn now() -> Time {
    let d = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap_or_default();
    Time {
        sec: d.as_secs().min(i32::MAX as u64) as i32,
        nanosec: d.subsec_nanos(),
    }
}

/// One goal the server knows.
#[derive(Debug)]
struct Goal {
    info: GoalInfo,
    /// The separation it started (its goal's `id`).
    command_id: u32,
    status: i8,
    /// Its result, once it ended, and when.
    result: Option<(SeparateResult, Instant)>,
    /// `get_result` requests waiting for its end.
    waiting: Vec<(RmwRequestId, Framing)>,
}

impl Goal {
    fn cancelable(&self) -> bool {
        matches!(self.status, status::ACCEPTED | status::EXECUTING)
    }
}

/// The goals the server knows, oldest first, with the rcl_action rules over them.
#[derive(Debug, Default)]
pub struct Goals {
    goals: Vec<Goal>,
}

impl Goals {
    fn get_mut(&mut self, id: &GoalId) -> Option<&mut Goal> {
        self.goals.iter_mut().find(|g| g.info.goal_id == *id)
    }

    /// The goal an event of separation `command_id` is about: the oldest goal of that
    /// separation that has not ended (runs go one at a time, and the events of a run all come
    /// before those of the next, so a goal accepted before the end of the previous run was
    /// taken is not mistaken for it).
    fn running(&mut self, command_id: u32) -> Option<&mut Goal> {
        self.goals
            .iter_mut()
            .find(|g| g.result.is_none() && g.command_id == command_id)
    }

    /// The goal whose run is on, once every event told so far is taken: the newest that has
    /// not ended.
    fn current(&self) -> Option<GoalId> {
        self.goals
            .iter()
            .rev()
            .find(|g| g.result.is_none())
            .map(|g| g.info.goal_id)
    }

    /// The status array published on `status`.
    pub fn status_array(&self) -> GoalStatusArray {
        GoalStatusArray {
            status_list: self
                .goals
                .iter()
                .map(|g| GoalStatus {
                    goal_info: g.info,
                    status: g.status,
                })
                .collect(),
        }
    }

    /// The goals `req` asks to cancel and the return code so far
    /// (`rcl_action_process_cancel_request`).
    pub fn to_cancel(&self, req: &GoalInfo) -> (Vec<GoalId>, i8) {
        let zero_id = req.goal_id == GoalId::default();
        let zero_stamp = req.stamp == Time::default();
        if !zero_id && zero_stamp {
            return match self.goals.iter().find(|g| g.info.goal_id == req.goal_id) {
                None => (vec![], cancel::ERROR_UNKNOWN_GOAL_ID),
                Some(g) if g.cancelable() => (vec![g.info.goal_id], cancel::ERROR_NONE),
                Some(_) => (vec![], cancel::ERROR_GOAL_TERMINATED),
            };
        }
        let all = zero_id && zero_stamp;
        let ids = self
            .goals
            .iter()
            .filter(|g| {
                g.cancelable()
                    && (all || g.info.stamp <= req.stamp || g.info.goal_id == req.goal_id)
            })
            .map(|g| g.info.goal_id)
            .collect();
        (ids, cancel::ERROR_NONE)
    }

    /// Forget ended goals older than `timeout` at `t`, and the oldest ended ones beyond `kept`;
    /// true when one was forgotten.
    pub fn expire(&mut self, t: Instant, timeout: Duration, kept: usize) -> bool {
        let before = self.goals.len();
        self.goals.retain(|g| {
            g.result
                .as_ref()
                .is_none_or(|(_, end)| t.saturating_duration_since(*end) <= timeout)
        });
        let mut ended = self.goals.iter().filter(|g| g.result.is_some()).count();
        self.goals.retain(|g| {
            if ended > kept && g.result.is_some() {
                ended -= 1;
                false
            } else {
                true
            }
        });
        self.goals.len() != before
    }
}

/// The node's `~/separate` endpoints.
struct Server {
    send_goal: Endpoints,
    cancel_goal: Endpoints,
    get_result: Endpoints,
    feedback: Publisher<FeedbackMessage>,
    status: Publisher<GoalStatusArray>,
}

/// rcl_action's default QoS: services reliable, volatile, keep last 10
/// (`rmw_qos_profile_services_default`); feedback the same (`rmw_qos_profile_default`);
/// status reliable, transient local, keep last 1 (`rcl_action_qos_profile_status_default`).
fn status_qos() -> ros2_client::QosProfile {
    use crate::engine::topics;
    super::qos::dds(&topics::Qos {
        reliability: topics::Reliability::Reliable,
        durability: topics::Durability::TransientLocal,
        depth: 1,
    })
}

/// The requests of the action server, its events, and its task.
pub type Started = (
    mpsc::UnboundedReceiver<Request>,
    ActionNotify,
    tokio::task::JoinHandle<()>,
);

/// Create `~/separate` on `node` (on `participant`, the node's) and start its task; the node
/// loop keeps the request receiver and the notifier.
pub fn start(node: &mut Node, participant: &rustdds::DomainParticipant) -> Result<Started, String> {
    let ty = |s: &str| format!("nosecap_msgs::action::dds_::Separate_{s}");
    let base = format!("{SEPARATE}/_action");
    let send_goal = Endpoints::new(
        node,
        participant,
        &format!("{base}/send_goal"),
        &ty("SendGoal_Request_"),
        &ty("SendGoal_Response_"),
    )?;
    let cancel_goal = Endpoints::new(
        node,
        participant,
        &format!("{base}/cancel_goal"),
        "action_msgs::srv::dds_::CancelGoal_Request_",
        "action_msgs::srv::dds_::CancelGoal_Response_",
    )?;
    let get_result = Endpoints::new(
        node,
        participant,
        &format!("{base}/get_result"),
        &ty("GetResult_Request_"),
        &ty("GetResult_Response_"),
    )?;
    let fqn = node.fully_qualified_name();
    let topic_base = format!("rt{}/{base}", fqn.trim_end_matches('/'));
    let publisher = |topic: &str, type_name: String, qos: ros2_client::QosProfile| {
        let dds_qos: rustdds::QosPolicies = (&qos).into();
        participant
            .create_topic(
                format!("{topic_base}/{topic}"),
                type_name,
                &dds_qos,
                rustdds::TopicKind::NoKey,
            )
            .map_err(|e| format!("~/{SEPARATE}: {e}"))
            .map(|t| (t, qos))
    };
    let (feedback_topic, feedback_qos) =
        publisher("feedback", ty("FeedbackMessage_"), super::qos::services())?;
    let (status_topic, status_qos) = publisher(
        "status",
        "action_msgs::msg::dds_::GoalStatusArray_".to_string(),
        status_qos(),
    )?;
    let feedback = node
        .create_publisher(&feedback_topic, Some(feedback_qos))
        .map_err(|e| format!("~/{SEPARATE}: {e:?}"))?;
    let status = node
        .create_publisher(&status_topic, Some(status_qos))
        .map_err(|e| format!("~/{SEPARATE}: {e:?}"))?;
    let server = Server {
        send_goal,
        cancel_goal,
        get_result,
        feedback,
        status,
    };
    let (req_tx, req_rx) = mpsc::unbounded_channel();
    let (ev_tx, ev_rx) = mpsc::unbounded_channel();
    let task = tokio::spawn(serve(server, req_tx, ev_rx));
    Ok((
        req_rx,
        ActionNotify {
            events: ev_tx,
            active: None,
        },
        task,
    ))
}

impl Server {
    fn publish_status(&self, goals: &Goals) {
        let _ = self.status.publish(goals.status_array());
    }

    /// A `send_goal` request: accepted or rejected by the node loop (false: the loop is gone).
    async fn send_goal(
        &self,
        goals: &mut Goals,
        requests: &mpsc::UnboundedSender<Request>,
        r: Incoming,
    ) -> bool {
        let Ok((framing, req)) = decode_request::<SendGoalRequest>(&r.raw) else {
            return true;
        };
        let accepted = if goals.get_mut(&req.goal_id).is_some() {
            // rcl_action_accept_new_goal: "goal ID already exists".
            false
        } else {
            let (reply, answer) = oneshot::channel();
            let command = req.goal.command();
            if requests.send(Request::Goal { command, reply }).is_err() {
                return false;
            }
            matches!(answer.await, Ok(Ok(())))
        };
        let stamp = now();
        if accepted {
            goals.goals.push(Goal {
                info: GoalInfo {
                    goal_id: req.goal_id,
                    stamp,
                },
                command_id: req.goal.id,
                status: status::ACCEPTED,
                result: None,
                waiting: vec![],
            });
            self.publish_status(goals);
        }
        let _ = self
            .send_goal
            .reply(r.id, framing, &SendGoalResponse { accepted, stamp })
            .await;
        if accepted {
            if let Some(g) = goals.get_mut(&req.goal_id) {
                g.status = status::EXECUTING;
            }
            self.publish_status(goals);
        }
        true
    }

    /// A `cancel_goal` request (false: the node loop is gone).
    async fn cancel_goal(
        &self,
        goals: &mut Goals,
        events: &mut mpsc::UnboundedReceiver<Event>,
        requests: &mpsc::UnboundedSender<Request>,
        r: Incoming,
    ) -> bool {
        let Ok((framing, req)) = decode_request::<CancelGoalRequest>(&r.raw) else {
            return true;
        };
        // What the node loop has told so far (a run that ended is no longer cancelable).
        while let Ok(e) = events.try_recv() {
            self.event(goals, e).await;
        }
        let current = goals.current();
        let (asked, mut code) = goals.to_cancel(&req.goal_info);
        let mut canceling = Vec::new();
        for id in &asked {
            // Only the goal whose run is on can be stopped.
            let stopped = if current == Some(*id) {
                let (reply, answer) = oneshot::channel();
                if requests.send(Request::Cancel { reply }).is_err() {
                    return false;
                }
                answer.await.unwrap_or(false)
            } else {
                false
            };
            if let (true, Some(g)) = (stopped, goals.get_mut(id)) {
                // The run may have ended (CANCELED) already; its end is taken next.
                if g.cancelable() {
                    g.status = status::CANCELING;
                }
                canceling.push(g.info);
            }
        }
        if !asked.is_empty() && canceling.is_empty() {
            code = cancel::ERROR_REJECTED;
        }
        if !canceling.is_empty() {
            self.publish_status(goals);
        }
        let resp = CancelGoalResponse {
            return_code: code,
            goals_canceling: canceling,
        };
        let _ = self.cancel_goal.reply(r.id, framing, &resp).await;
        true
    }

    /// A `get_result` request: answered now if its goal ended or is unknown, else when it ends.
    async fn get_result(&self, goals: &mut Goals, r: Incoming) {
        let Ok((framing, req)) = decode_request::<GetResultRequest>(&r.raw) else {
            return;
        };
        let resp = match goals.get_mut(&req.goal_id) {
            None => GetResultResponse {
                status: status::UNKNOWN,
                result: SeparateResult::default(),
            },
            Some(g) => match &g.result {
                Some((result, _)) => GetResultResponse {
                    status: g.status,
                    result: result.clone(),
                },
                None => {
                    g.waiting.push((r.id, framing));
                    return;
                }
            },
        };
        let _ = self.get_result.reply(r.id, framing, &resp).await;
    }

    /// What the node loop tells of the running goal: its feedback (published while it
    /// executes) and its end (result and status, waiting `get_result` requests answered).
    async fn event(&self, goals: &mut Goals, e: Event) {
        match e {
            Event::Feedback(command_id, feedback) => {
                let executing = goals
                    .running(command_id)
                    .filter(|g| g.status == status::EXECUTING);
                if let Some(g) = executing {
                    let goal_id = g.info.goal_id;
                    let _ = self.feedback.publish(FeedbackMessage { goal_id, feedback });
                }
            }
            Event::Finished(command_id, r) => {
                let Some(g) = goals.running(command_id) else {
                    return;
                };
                g.status = if r.outcome == ClearanceStatus::CANCELED {
                    status::CANCELED
                } else {
                    status::SUCCEEDED
                };
                g.result = Some((r.clone(), Instant::now()));
                let resp = GetResultResponse {
                    status: g.status,
                    result: r,
                };
                let waiting = std::mem::take(&mut g.waiting);
                for (rid, framing) in waiting {
                    let _ = self.get_result.reply(rid, framing, &resp).await;
                }
                self.publish_status(goals);
            }
        }
    }
}

async fn serve(
    server: Server,
    requests: mpsc::UnboundedSender<Request>,
    mut events: mpsc::UnboundedReceiver<Event>,
) {
    let mut goals = Goals::default();
    let mut expiry = tokio::time::interval(Duration::from_secs(1));
    expiry.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
    loop {
        tokio::select! {
            // Each `next` completes without a further await once a request is taken, so
            // dropping one when another branch wins loses nothing.
            r = server.send_goal.next() => {
                if !server.send_goal(&mut goals, &requests, r).await {
                    return;
                }
            }
            r = server.cancel_goal.next() => {
                if !server.cancel_goal(&mut goals, &mut events, &requests, r).await {
                    return;
                }
            }
            r = server.get_result.next() => server.get_result(&mut goals, r).await,
            e = events.recv() => match e {
                None => return,
                Some(e) => server.event(&mut goals, e).await,
            },
            _ = expiry.tick() => {
                if goals.expire(Instant::now(), RESULT_TIMEOUT, KEPT_GOALS) {
                    server.publish_status(&goals);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn goal(n: u8, sec: i32, status: i8, ended: Option<Instant>) -> Goal {
        Goal {
            info: GoalInfo {
                goal_id: GoalId([n; 16]),
                stamp: Time { sec, nanosec: 0 },
            },
            command_id: n.into(),
            status,
            result: ended.map(|t| (SeparateResult::default(), t)),
            waiting: vec![],
        }
    }

    fn req(n: u8, sec: i32) -> GoalInfo {
        GoalInfo {
            goal_id: GoalId([n; 16]),
            stamp: Time { sec, nanosec: 0 },
        }
    }

    /// The four cases of `rcl_action_process_cancel_request` (rcl_action `action_server.c`).
    #[test]
    fn cancel_requests_follow_rcl_actions_rules() {
        let t = Instant::now();
        let goals = Goals {
            goals: vec![
                goal(1, 10, status::SUCCEEDED, Some(t)),
                goal(2, 20, status::EXECUTING, None),
                goal(3, 30, status::CANCELING, None),
            ],
        };
        let id = |n: u8| GoalId([n; 16]);
        // One goal by id: cancelable, ended, canceling (not cancelable), unknown.
        assert_eq!(
            goals.to_cancel(&req(2, 0)),
            (vec![id(2)], cancel::ERROR_NONE)
        );
        assert_eq!(
            goals.to_cancel(&req(1, 0)),
            (vec![], cancel::ERROR_GOAL_TERMINATED)
        );
        assert_eq!(
            goals.to_cancel(&req(3, 0)),
            (vec![], cancel::ERROR_GOAL_TERMINATED)
        );
        assert_eq!(
            goals.to_cancel(&req(9, 0)),
            (vec![], cancel::ERROR_UNKNOWN_GOAL_ID)
        );
        // Zero id and stamp: every cancelable goal.
        assert_eq!(
            goals.to_cancel(&req(0, 0)),
            (vec![id(2)], cancel::ERROR_NONE)
        );
        // Zero id, a stamp: those accepted at or before it.
        assert_eq!(goals.to_cancel(&req(0, 19)), (vec![], cancel::ERROR_NONE));
        assert_eq!(
            goals.to_cancel(&req(0, 20)),
            (vec![id(2)], cancel::ERROR_NONE)
        );
        // An id and a stamp: that goal and those at or before the stamp.
        assert_eq!(
            goals.to_cancel(&req(2, 5)),
            (vec![id(2)], cancel::ERROR_NONE)
        );
    }

    #[test]
    fn ended_goals_expire_after_the_timeout_and_beyond_the_bound() {
        let t0 = Instant::now();
        let timeout = RESULT_TIMEOUT;
        let mut goals = Goals {
            goals: vec![
                goal(1, 1, status::SUCCEEDED, Some(t0)),
                goal(2, 2, status::CANCELED, Some(t0 + Duration::from_secs(5))),
                goal(3, 3, status::EXECUTING, None),
            ],
        };
        assert!(!goals.expire(t0 + timeout, timeout, 64));
        assert_eq!(goals.goals.len(), 3);
        // 1 is older than the timeout; the running goal stays whatever its age.
        assert!(goals.expire(t0 + timeout + Duration::from_secs(1), timeout, 64));
        let left: Vec<u8> = goals.goals.iter().map(|g| g.info.goal_id.0[0]).collect();
        assert_eq!(left, [2, 3]);
        // A bound of 0 ended goals keeps only the running one.
        assert!(goals.expire(t0, timeout, 0));
        assert_eq!(goals.goals.len(), 1);
        assert_eq!(
            goals.status_array().status_list[0].status,
            status::EXECUTING
        );
    }

    /// The service payloads as rosidl lays them out: a UUID is 16 octets, a GoalInfo 24, a
    /// SendGoal response 12 (bool, padding, Time).
    #[test]
    fn action_payloads_have_rosidls_layout() {
        let mut out = Vec::new();
        cdr_encoding::to_writer::<_, byteorder::LittleEndian, _>(
            &mut out,
            &GetResultRequest {
                goal_id: GoalId([7; 16]),
            },
        )
        .unwrap();
        assert_eq!(out, [7; 16]);
        out.clear();
        cdr_encoding::to_writer::<_, byteorder::LittleEndian, _>(
            &mut out,
            &CancelGoalRequest {
                goal_info: req(1, 2),
            },
        )
        .unwrap();
        assert_eq!(out.len(), 24);
        assert_eq!(&out[16..20], &2i32.to_le_bytes());
        out.clear();
        cdr_encoding::to_writer::<_, byteorder::LittleEndian, _>(
            &mut out,
            &SendGoalResponse {
                accepted: true,
                stamp: Time { sec: 3, nanosec: 4 },
            },
        )
        .unwrap();
        assert_eq!(out, [1, 0, 0, 0, 3, 0, 0, 0, 4, 0, 0, 0]);
    }

    /// A send_goal request behind rmw_cyclonedds_cpp's header is read as such, not as a goal
    /// whose id is the header (the hazard of one server for both mappings).
    #[test]
    fn a_framed_goal_is_not_misread_as_a_bare_one() {
        let goal = SendGoalRequest {
            goal_id: GoalId(*b"\x9e\x11goal-id-bytes!"),
            goal: SeparateGoal {
                id: 7,
                delta_v: 23.1648,
                free_flight: true,
                ..SeparateGoal::default()
            },
        };
        let mut body = Vec::new();
        cdr_encoding::to_writer::<_, byteorder::LittleEndian, _>(&mut body, &goal).unwrap();
        let raw = |bytes: Vec<u8>| super::super::service::Raw {
            bytes,
            big_endian: false,
        };
        let (f, got) = decode_request::<SendGoalRequest>(&raw(body.clone())).unwrap();
        assert_eq!((f, &got), (Framing::Plain, &goal));
        let guid = 0x0110_f00d_cafe_0001u64;
        let framed = [
            guid.to_le_bytes().to_vec(),
            5i64.to_le_bytes().to_vec(),
            body,
        ]
        .concat();
        let (f, got) = decode_request::<SendGoalRequest>(&raw(framed)).unwrap();
        assert_eq!((f, &got), (Framing::Cyclone { guid, seq: 5 }, &goal));
    }

    /// A goal accepted before the previous run's end was taken: each event goes to its own
    /// separation's goal, the older first; a cancel is for the newest open goal.
    #[test]
    fn events_go_to_their_own_separations_goal() {
        let mut goals = Goals {
            goals: vec![
                goal(1, 1, status::EXECUTING, None),
                goal(2, 2, status::EXECUTING, None),
            ],
        };
        assert_eq!(goals.running(1).unwrap().info.goal_id, GoalId([1; 16]));
        assert_eq!(goals.running(2).unwrap().info.goal_id, GoalId([2; 16]));
        assert!(goals.running(3).is_none());
        assert_eq!(goals.current(), Some(GoalId([2; 16])));
        // The same separation id twice: the older goal's run is the one that ends first.
        goals.goals[1].command_id = 1;
        assert_eq!(goals.running(1).unwrap().info.goal_id, GoalId([1; 16]));
        goals.goals[0].result = Some((SeparateResult::default(), Instant::now()));
        assert_eq!(goals.running(1).unwrap().info.goal_id, GoalId([2; 16]));
    }
}
