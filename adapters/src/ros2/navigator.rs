//! Nav2's `navigate_to_pose` action (`nav2_msgs/action/NavigateToPose`) as a [`Navigator`].
//!
//! One goal runs at a time (Nav2 itself runs one navigation goal at a time, and the action
//! client's feedback and result readers are shared). Every wait on the server is bounded:
//! discovery, the goal and cancel answers, and — while the goal runs — the server's silence
//! (no feedback and no status) and its disappearance from the graph both end the goal with
//! [`NavError::ServerLost`].

use std::pin::pin;
use std::sync::Arc;
use std::time::{Duration, Instant};

use async_trait::async_trait;
use futures::{FutureExt, StreamExt};
use roomtour_core::action::{Action, ActionEnd, FeedbackSender};
use roomtour_core::robot::{NavError, NavFeedback, Pose2D};
use ros2_client::action::{
    ActionClient, CancelGoalResponse, GoalId, GoalStatusEnum, SendGoalRequest,
};
use ros2_client::action_msgs::CancelGoalResponseEnum;
use ros2_client::builtin_interfaces;
use ros2_client::service::CallServiceError;
use tokio_util::sync::CancellationToken;
use tracing::{debug, warn};

use super::config::Deadlines;
use super::geometry::{pose_of, pose2d_of};
use super::messages::{
    Header, NavigateToPoseFeedback, NavigateToPoseGoal, NavigateToPoseResult, PoseStamped,
};
use super::node::NodeHandle;

/// The action client type for `NavigateToPose`.
pub(crate) type NavClient =
    ActionClient<NavigateToPoseGoal, NavigateToPoseResult, NavigateToPoseFeedback>;

/// How often a running goal checks the server's liveness.
const WATCH_PERIOD: Duration = Duration::from_millis(200);
/// How long one discovery wait lasts before the match table is looked at again.
const DISCOVERY_SLICE: Duration = Duration::from_millis(250);
/// How long to wait for the answer to one goal request before sending it again: just after
/// discovery the server may not have matched our request writer yet and never see the first.
const GOAL_RETRY: Duration = Duration::from_secs(1);
/// After the server reported the goal's end, how long to wait for the result before asking
/// again (the first result request can be lost the same way).
const RESULT_RETRY: Duration = Duration::from_secs(1);

/// Drives the robot through Nav2's `navigate_to_pose`.
pub struct Ros2Navigator {
    pub(crate) client: NavClient,
    pub(crate) action_name: String,
    pub(crate) map_frame: String,
    pub(crate) behavior_tree: String,
    pub(crate) deadlines: Deadlines,
    pub(crate) one_goal: tokio::sync::Mutex<()>,
    pub(crate) node: Arc<NodeHandle>,
}

impl std::fmt::Debug for Ros2Navigator {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Ros2Navigator")
            .field("action", &self.action_name)
            .finish_non_exhaustive()
    }
}

/// Converts Nav2 feedback; `None` when its pose is not a finite pose.
pub fn feedback_from_msg(msg: &NavigateToPoseFeedback) -> Option<NavFeedback> {
    Some(NavFeedback {
        pose: pose2d_of(&msg.current_pose.pose)?,
        distance_remaining: f64::from(msg.distance_remaining),
        eta_s: msg.estimated_time_remaining.as_secs_f64(),
    })
}

/// The `NavigateToPose` goal for a pose in `frame`. The stamp is zero, which tf reads as "the
/// latest transform", so Nav2 never waits for a transform at a future time.
pub fn goal_msg(goal: &Pose2D, frame: &str, behavior_tree: &str) -> NavigateToPoseGoal {
    NavigateToPoseGoal {
        pose: PoseStamped {
            header: Header {
                stamp: Default::default(),
                frame_id: frame.to_owned(),
            },
            pose: pose_of(goal),
        },
        behavior_tree: behavior_tree.to_owned(),
    }
}

fn call_error(e: CallServiceError<()>) -> String {
    match e {
        CallServiceError::WriteError(w) => w.to_string(),
        CallServiceError::ReadError(r) => r.to_string(),
    }
}

impl Ros2Navigator {
    /// The action's name as configured.
    pub fn action_name(&self) -> &str {
        &self.action_name
    }

    /// Waits until the action server's goal, result and cancel services are all matched, or
    /// fails with "no navigate_to_pose server after N s".
    pub async fn wait_for_server(&self) -> Result<(), NavError> {
        let node = &self.node.node;
        let deadline = Instant::now() + self.deadlines.discovery;
        let lost = || {
            NavError::ServerLost(format!(
                "no {} server after {} s",
                self.action_name,
                self.deadlines.discovery.as_secs_f64()
            ))
        };
        // ros2-client's wait_for_service only wakes on discovery events, which it drops when
        // many arrive at once; a fresh call looks at the match table first, so retry in slices.
        let wait_one = |which: usize| match which {
            0 => self.client.goal_client().wait_for_service(node).boxed(),
            1 => self.client.result_client().wait_for_service(node).boxed(),
            _ => self.client.cancel_client().wait_for_service(node).boxed(),
        };
        for which in 0..3 {
            loop {
                let left = deadline.saturating_duration_since(Instant::now());
                if left.is_zero() {
                    return Err(lost());
                }
                if tokio::time::timeout(left.min(DISCOVERY_SLICE), wait_one(which))
                    .await
                    .is_ok()
                {
                    break;
                }
            }
        }
        Ok(())
    }

    /// Whether any of the server's topic writers (feedback, status) is still matched.
    fn server_writers_matched(&self) -> bool {
        let node = &self.node.node;
        self.client
            .feedback_subscription()
            .get_publisher_count(node)
            > 0
            || self.client.status_subscription().get_publisher_count(node) > 0
    }

    /// Asks the server to cancel `goal_id`, bounded by the response deadline; never fails
    /// (the goal is given up either way), but says what happened in the log.
    async fn request_cancel(&self, goal_id: GoalId) -> Option<CancelGoalResponse> {
        let call = self
            .client
            .async_cancel_goal(goal_id, builtin_interfaces::Time::ZERO);
        match tokio::time::timeout(self.deadlines.response, call).await {
            Ok(Ok(resp)) => {
                if resp.return_code != CancelGoalResponseEnum::None {
                    warn!(action = %self.action_name, code = ?resp.return_code, "cancel not accepted");
                }
                Some(resp)
            }
            Ok(Err(e)) => {
                warn!(action = %self.action_name, error = %call_error(e), "cancel request failed");
                None
            }
            Err(_) => {
                warn!(action = %self.action_name, "no answer to the cancel request");
                None
            }
        }
    }

    /// Sends the goal and waits for the server to accept or reject it; returns the id of the
    /// accepted goal. An unanswered request is sent again under a new id (the old id is
    /// canceled in case the server did take it) until the response deadline.
    async fn send_goal(
        &self,
        goal: &Pose2D,
        cancel: &CancellationToken,
    ) -> Result<GoalId, ActionEnd<Pose2D, NavError>> {
        let msg = goal_msg(goal, &self.map_frame, &self.behavior_tree);
        let deadline = Instant::now() + self.deadlines.response;
        let mut unanswered = Vec::new();
        loop {
            let goal_id = GoalId::new_random();
            let call = self
                .client
                .goal_client()
                .async_call_service(SendGoalRequest {
                    goal_id,
                    goal: msg.clone(),
                });
            let slice = deadline
                .saturating_duration_since(Instant::now())
                .min(GOAL_RETRY);
            let answer = tokio::select! {
                answer = tokio::time::timeout(slice, call) => answer,
                () = cancel.cancelled() => {
                    unanswered.push(goal_id);
                    self.forget_goals(&unanswered);
                    return Err(ActionEnd::Canceled);
                }
            };
            match answer {
                Err(_) => {
                    unanswered.push(goal_id);
                    if Instant::now() >= deadline {
                        self.forget_goals(&unanswered);
                        return Err(ActionEnd::Aborted(NavError::ServerLost(format!(
                            "{} did not answer the goal request within {} s",
                            self.action_name,
                            self.deadlines.response.as_secs_f64()
                        ))));
                    }
                    debug!(action = %self.action_name, "no answer to the goal request yet, sending it again");
                }
                Ok(Err(e)) => {
                    self.forget_goals(&unanswered);
                    return Err(ActionEnd::Aborted(NavError::ServerLost(format!(
                        "sending the goal to {} failed: {}",
                        self.action_name,
                        call_error(e)
                    ))));
                }
                Ok(Ok(response)) => {
                    self.forget_goals(&unanswered);
                    return if response.accepted {
                        Ok(goal_id)
                    } else {
                        Err(ActionEnd::Aborted(NavError::Rejected(format!(
                            "{} rejected the goal ({:.2}, {:.2}, yaw {:.2})",
                            self.action_name, goal.x, goal.y, goal.yaw
                        ))))
                    };
                }
            }
        }
    }

    /// Sends cancel requests for goals whose acceptance we never heard of, without waiting for
    /// the answers (the server may have accepted them; nobody follows them).
    fn forget_goals(&self, ids: &[GoalId]) {
        for id in ids {
            if let Err(e) = self.client.cancel_goal(*id) {
                warn!(action = %self.action_name, error = %e, "cannot cancel an unanswered goal");
            }
        }
    }

    /// Follows an accepted goal to its end.
    async fn follow(
        &self,
        goal_id: GoalId,
        goal: Pose2D,
        feedback: FeedbackSender<NavFeedback>,
        cancel: CancellationToken,
    ) -> ActionEnd<Pose2D, NavError> {
        // Ask for the result at once (Nav2 forgets results some time after the end).
        let mut result = self.client.async_request_result(goal_id).boxed();
        // The end the server reported (status, when), and when the result was last asked for.
        let mut ended: Option<(GoalStatusEnum, Instant)> = None;
        let mut asked = Instant::now();
        let mut feedback_stream = pin!(self.client.feedback_stream(goal_id));
        let mut status_stream = pin!(self.client.status_stream(goal_id));
        let mut watch = tokio::time::interval(WATCH_PERIOD);
        let mut last_heard = Instant::now();
        let mut last_pose = None;
        let mut writers_seen = self.server_writers_matched();
        loop {
            tokio::select! {
                r = &mut result => {
                    // Feedback and result travel on different topics: pass on feedback that
                    // arrived alongside the result, so the end pose is the latest known.
                    while let Some(Some(fb)) = feedback_stream.next().now_or_never() {
                        self.on_feedback(fb, &feedback, &mut last_pose);
                    }
                    return self.finish(r, goal, last_pose);
                }
                Some(fb) = feedback_stream.next() => {
                    last_heard = Instant::now();
                    self.on_feedback(fb, &feedback, &mut last_pose);
                }
                Some(status) = status_stream.next() => {
                    last_heard = Instant::now();
                    if let Ok(s) = status {
                        debug!(action = %self.action_name, status = ?s.status, "goal status");
                        let terminal = matches!(
                            s.status,
                            GoalStatusEnum::Succeeded | GoalStatusEnum::Aborted | GoalStatusEnum::Canceled
                        );
                        if terminal && ended.is_none() {
                            ended = Some((s.status, Instant::now()));
                            asked = Instant::now();
                        }
                    }
                }
                _ = watch.tick() => {
                    if let Some((status, at)) = ended {
                        if at.elapsed() > self.deadlines.response {
                            return self.end_without_result(status, goal, last_pose);
                        }
                        if asked.elapsed() > RESULT_RETRY {
                            // The result request may have been lost: ask again (the server keeps
                            // results for a while and answers every request).
                            asked = Instant::now();
                            result = self.client.async_request_result(goal_id).boxed();
                        }
                        continue;
                    }
                    let matched = self.server_writers_matched();
                    if writers_seen && !matched {
                        return ActionEnd::Aborted(NavError::ServerLost(format!(
                            "the {} server left the ROS graph during the goal",
                            self.action_name
                        )));
                    }
                    writers_seen |= matched;
                    if last_heard.elapsed() > self.deadlines.server_silence {
                        return ActionEnd::Aborted(NavError::ServerLost(format!(
                            "no feedback or status from {} for {} s during the goal",
                            self.action_name,
                            self.deadlines.server_silence.as_secs_f64()
                        )));
                    }
                }
                () = cancel.cancelled() => {
                    self.request_cancel(goal_id).await;
                    // Wait (bounded) for the server to end the goal, so the robot has stopped.
                    match tokio::time::timeout(self.deadlines.cancel, &mut result).await {
                        Ok(Ok((status, _))) => debug!(action = %self.action_name, ?status, "goal ended after cancel"),
                        Ok(Err(e)) => warn!(action = %self.action_name, error = %call_error(e), "no result after cancel"),
                        Err(_) => warn!(action = %self.action_name, "the server did not end the goal after cancel"),
                    }
                    return ActionEnd::Canceled;
                }
            }
        }
    }

    /// Converts and forwards one feedback message, remembering its pose.
    fn on_feedback(
        &self,
        fb: Result<NavigateToPoseFeedback, ros2_client::ReadError>,
        feedback: &FeedbackSender<NavFeedback>,
        last_pose: &mut Option<Pose2D>,
    ) {
        match fb.map(|msg| feedback_from_msg(&msg)) {
            Ok(Some(f)) => {
                *last_pose = Some(f.pose);
                feedback.send(f);
            }
            Ok(None) => {
                warn!(action = %self.action_name, "feedback with a non-finite pose ignored")
            }
            Err(e) => warn!(action = %self.action_name, error = %e, "unreadable feedback"),
        }
    }

    /// The end of a goal whose final status arrived but whose result never did.
    fn end_without_result(
        &self,
        status: GoalStatusEnum,
        goal: Pose2D,
        last_pose: Option<Pose2D>,
    ) -> ActionEnd<Pose2D, NavError> {
        match status {
            GoalStatusEnum::Succeeded => ActionEnd::Succeeded(last_pose.unwrap_or(goal)),
            other => ActionEnd::Aborted(NavError::Failed {
                code: 0,
                message: format!(
                    "{} ended the goal as {other:?}, but its result never arrived",
                    self.action_name
                ),
            }),
        }
    }

    /// Maps the action result onto the goal's end.
    fn finish(
        &self,
        result: Result<(GoalStatusEnum, NavigateToPoseResult), CallServiceError<()>>,
        goal: Pose2D,
        last_pose: Option<Pose2D>,
    ) -> ActionEnd<Pose2D, NavError> {
        match result {
            Err(e) => ActionEnd::Aborted(NavError::ServerLost(format!(
                "no result from {}: {}",
                self.action_name,
                call_error(e)
            ))),
            Ok((GoalStatusEnum::Succeeded, _)) => ActionEnd::Succeeded(last_pose.unwrap_or(goal)),
            Ok((GoalStatusEnum::Aborted, r)) => ActionEnd::Aborted(NavError::Failed {
                code: r.error_code,
                message: r.error_msg,
            }),
            Ok((GoalStatusEnum::Canceled, r)) => ActionEnd::Aborted(NavError::Failed {
                code: r.error_code,
                message: format!("the goal was canceled by someone else: {}", r.error_msg),
            }),
            Ok((status, _)) => ActionEnd::Aborted(NavError::ServerLost(format!(
                "{} ended the goal with status {status:?} (it does not know the goal)",
                self.action_name
            ))),
        }
    }
}

#[async_trait]
impl Action for Ros2Navigator {
    type Goal = Pose2D;
    type Feedback = NavFeedback;
    type Output = Pose2D;
    type Error = NavError;

    /// Navigates to `goal` (in the map frame). Succeeds with the latest pose Nav2 reported by
    /// the time the result came (the goal itself if it reported none); Nav2 may send its last
    /// feedback after the result, so this can trail the true end pose slightly.
    async fn run(
        &self,
        goal: Pose2D,
        feedback: FeedbackSender<NavFeedback>,
        cancel: CancellationToken,
    ) -> ActionEnd<Pose2D, NavError> {
        let _one = tokio::select! {
            guard = self.one_goal.lock() => guard,
            () = cancel.cancelled() => return ActionEnd::Canceled,
        };
        tokio::select! {
            found = self.wait_for_server() => {
                if let Err(e) = found {
                    return ActionEnd::Aborted(e);
                }
            }
            () = cancel.cancelled() => return ActionEnd::Canceled,
        }
        match self.send_goal(&goal, &cancel).await {
            Ok(goal_id) => self.follow(goal_id, goal, feedback, cancel).await,
            Err(end) => end,
        }
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;
    use crate::ros2::messages::Duration as RosDuration;

    #[test]
    fn goal_carries_frame_pose_and_tree() {
        let g = goal_msg(&Pose2D::new(1.0, -2.0, 0.5), "map", "tree.xml");
        assert_eq!(g.pose.header.frame_id, "map");
        assert_eq!(g.pose.header.stamp.sec, 0);
        assert_eq!(
            (g.pose.pose.position.x, g.pose.pose.position.y),
            (1.0, -2.0)
        );
        assert!((g.pose.pose.orientation.z - 0.25f64.sin()).abs() < 1e-12);
        assert_eq!(g.behavior_tree, "tree.xml");
    }

    #[test]
    fn feedback_converts() {
        let mut msg = NavigateToPoseFeedback {
            distance_remaining: 2.5,
            estimated_time_remaining: RosDuration {
                sec: 4,
                nanosec: 250_000_000,
            },
            ..Default::default()
        };
        msg.current_pose.pose = pose_of(&Pose2D::new(0.5, 0.25, 1.0));
        let f = feedback_from_msg(&msg).unwrap();
        assert_eq!(f.distance_remaining, 2.5);
        assert_eq!(f.eta_s, 4.25);
        assert!((f.pose.yaw - 1.0).abs() < 1e-9);
        msg.current_pose.pose.position.y = f64::NAN;
        assert!(feedback_from_msg(&msg).is_none());
    }
}
