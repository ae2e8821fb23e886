//! One ROS 2 action client that runs one goal at a time, every wait on its server bounded:
//! discovery, the goal and cancel answers, and — while the goal runs — the server's silence (no
//! feedback and no status) and its disappearance from the graph. The Nav2 navigator, the tool
//! changer and the cleaner are this client with their own messages and error mapping.

use std::pin::pin;
use std::sync::Arc;
use std::time::{Duration, Instant};

use futures::{FutureExt, StreamExt};
use ros2_client::action::{
    ActionClient, CancelGoalResponse, GoalId, GoalStatusEnum, SendGoalRequest,
};
use ros2_client::action_msgs::CancelGoalResponseEnum;
use ros2_client::service::CallServiceError;
use ros2_client::{Message, ReadError, builtin_interfaces};
use tokio_util::sync::CancellationToken;
use tracing::{debug, warn};

use super::config::Deadlines;
use super::node::NodeHandle;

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

/// The server cannot be reached: not discovered in time, silent, gone, or not answering. The
/// text names the action.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct ServerLost(pub String);

/// What an action's result says beyond its final status.
pub(crate) trait GoalResult {
    /// Whether the result itself reports success (a `success` field; `true` for results
    /// without one, whose final status says it all).
    fn success(&self) -> bool;
    /// The server's reason, for a goal that failed.
    fn message(&self) -> &str;
}

/// How a goal ended, before the caller maps it onto its own action's end.
#[derive(Debug, Clone, PartialEq)]
pub(crate) enum GoalEnd<R> {
    /// The goal succeeded; with its result unless only the final status arrived.
    Succeeded(Option<R>),
    /// The server aborted the goal, canceled it on someone else's request, or reported no
    /// success; with its result unless only the final status arrived, and why in words.
    Failed {
        /// The server's result.
        result: Option<R>,
        /// Why, naming the action when the server gave no reason.
        message: String,
    },
    /// The server rejected the goal.
    Rejected,
    /// The server was lost before or during the goal.
    Lost(ServerLost),
    /// The caller canceled the goal (and the server was asked to stop it).
    Canceled,
}

/// An action client with its name, deadlines and the node it lives on.
pub(crate) struct GoalClient<G, R, F>
where
    G: Message + Clone,
    R: Message + Clone,
    F: Message,
{
    client: ActionClient<G, R, F>,
    /// The action's name as configured (relative names resolve in the node's namespace).
    pub(crate) name: String,
    deadlines: Deadlines,
    /// Held while a goal runs: one goal at a time.
    one_goal: tokio::sync::Mutex<()>,
    node: Arc<NodeHandle>,
}

fn call_error(e: CallServiceError<()>) -> String {
    match e {
        CallServiceError::WriteError(w) => w.to_string(),
        CallServiceError::ReadError(r) => r.to_string(),
    }
}

impl<G, R, F> GoalClient<G, R, F>
where
    G: Message + Clone + Send + Sync + 'static,
    R: Message + Clone + GoalResult + Send + Sync + 'static,
    F: Message + Send + Sync + 'static,
{
    /// A client for `name`, waiting on its server as long as `deadlines` say.
    pub(crate) fn new(
        client: ActionClient<G, R, F>,
        name: &str,
        deadlines: &Deadlines,
        node: Arc<NodeHandle>,
    ) -> Self {
        Self {
            client,
            name: name.to_owned(),
            deadlines: deadlines.clone(),
            one_goal: tokio::sync::Mutex::new(()),
            node,
        }
    }

    /// Waits until the action server's goal, result and cancel services are all matched, or
    /// fails with "no NAME server after N s".
    pub(crate) async fn wait_for_server(&self) -> Result<(), ServerLost> {
        let node = &self.node.node;
        let deadline = Instant::now() + self.deadlines.discovery;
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
                    return Err(ServerLost(format!(
                        "no {} server after {} s",
                        self.name,
                        self.deadlines.discovery.as_secs_f64()
                    )));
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

    /// Runs one goal to its end: waits for its turn and for the server, sends the goal and
    /// follows it, handing every feedback message to `on_feedback`. A cancel of `cancel` asks
    /// the server to cancel the goal and waits (bounded) for it to end.
    pub(crate) async fn run(
        &self,
        goal: G,
        cancel: &CancellationToken,
        on_feedback: &mut (dyn FnMut(F) + Send),
    ) -> GoalEnd<R> {
        let _one = tokio::select! {
            guard = self.one_goal.lock() => guard,
            () = cancel.cancelled() => return GoalEnd::Canceled,
        };
        tokio::select! {
            found = self.wait_for_server() => {
                if let Err(lost) = found {
                    return GoalEnd::Lost(lost);
                }
            }
            () = cancel.cancelled() => return GoalEnd::Canceled,
        }
        match self.send_goal(goal, cancel).await {
            Ok(goal_id) => self.follow(goal_id, cancel, on_feedback).await,
            Err(end) => end,
        }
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
                    warn!(action = %self.name, code = ?resp.return_code, "cancel not accepted");
                }
                Some(resp)
            }
            Ok(Err(e)) => {
                warn!(action = %self.name, error = %call_error(e), "cancel request failed");
                None
            }
            Err(_) => {
                warn!(action = %self.name, "no answer to the cancel request");
                None
            }
        }
    }

    /// Sends the goal and waits for the server to accept or reject it; returns the id of the
    /// accepted goal. An unanswered request is sent again under a new id (the old id is
    /// canceled in case the server did take it) until the response deadline.
    async fn send_goal(&self, goal: G, cancel: &CancellationToken) -> Result<GoalId, GoalEnd<R>> {
        let deadline = Instant::now() + self.deadlines.response;
        let mut unanswered = Vec::new();
        loop {
            let goal_id = GoalId::new_random();
            let call = self
                .client
                .goal_client()
                .async_call_service(SendGoalRequest {
                    goal_id,
                    goal: goal.clone(),
                });
            let slice = deadline
                .saturating_duration_since(Instant::now())
                .min(GOAL_RETRY);
            let answer = tokio::select! {
                answer = tokio::time::timeout(slice, call) => answer,
                () = cancel.cancelled() => {
                    unanswered.push(goal_id);
                    self.forget_goals(&unanswered);
                    return Err(GoalEnd::Canceled);
                }
            };
            match answer {
                Err(_) => {
                    unanswered.push(goal_id);
                    if Instant::now() >= deadline {
                        self.forget_goals(&unanswered);
                        return Err(GoalEnd::Lost(ServerLost(format!(
                            "{} did not answer the goal request within {} s",
                            self.name,
                            self.deadlines.response.as_secs_f64()
                        ))));
                    }
                    debug!(action = %self.name, "no answer to the goal request yet, sending it again");
                }
                Ok(Err(e)) => {
                    self.forget_goals(&unanswered);
                    return Err(GoalEnd::Lost(ServerLost(format!(
                        "sending the goal to {} failed: {}",
                        self.name,
                        call_error(e)
                    ))));
                }
                Ok(Ok(response)) => {
                    self.forget_goals(&unanswered);
                    return if response.accepted {
                        Ok(goal_id)
                    } else {
                        Err(GoalEnd::Rejected)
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
                warn!(action = %self.name, error = %e, "cannot cancel an unanswered goal");
            }
        }
    }

    /// Follows an accepted goal to its end.
    async fn follow(
        &self,
        goal_id: GoalId,
        cancel: &CancellationToken,
        on_feedback: &mut (dyn FnMut(F) + Send),
    ) -> GoalEnd<R> {
        // Ask for the result at once (servers forget results some time after the end).
        let mut result = self.client.async_request_result(goal_id).boxed();
        // The end the server reported (status, when), and when the result was last asked for.
        let mut ended: Option<(GoalStatusEnum, Instant)> = None;
        let mut asked = Instant::now();
        let mut feedback_stream = pin!(self.client.feedback_stream(goal_id));
        let mut status_stream = pin!(self.client.status_stream(goal_id));
        let mut watch = tokio::time::interval(WATCH_PERIOD);
        let mut last_heard = Instant::now();
        // Whether the server's feedback or status writer was ever seen; anything received from
        // them proves it, so a server that leaves between two watch ticks is still noticed.
        let mut writers_seen = self.server_writers_matched();
        let mut feedback = |fb: Result<F, ReadError>| match fb {
            Ok(msg) => on_feedback(msg),
            Err(e) => warn!(action = %self.name, error = %e, "unreadable feedback"),
        };
        loop {
            tokio::select! {
                r = &mut result => {
                    // Feedback and result travel on different topics: pass on feedback that
                    // arrived alongside the result, so the caller knows the latest state.
                    while let Some(Some(fb)) = feedback_stream.next().now_or_never() {
                        feedback(fb);
                    }
                    return finish(&self.name, r);
                }
                Some(fb) = feedback_stream.next() => {
                    last_heard = Instant::now();
                    writers_seen = true;
                    feedback(fb);
                }
                Some(status) = status_stream.next() => {
                    last_heard = Instant::now();
                    writers_seen = true;
                    if let Ok(s) = status {
                        debug!(action = %self.name, status = ?s.status, "goal status");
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
                            return end_without_result(&self.name, status);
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
                        return GoalEnd::Lost(ServerLost(format!(
                            "the {} server left the ROS graph during the goal",
                            self.name
                        )));
                    }
                    writers_seen |= matched;
                    if last_heard.elapsed() > self.deadlines.server_silence {
                        return GoalEnd::Lost(ServerLost(format!(
                            "no feedback or status from {} for {} s during the goal",
                            self.name,
                            self.deadlines.server_silence.as_secs_f64()
                        )));
                    }
                }
                () = cancel.cancelled() => {
                    self.request_cancel(goal_id).await;
                    // Wait (bounded) for the server to end the goal, so the robot has stopped.
                    match tokio::time::timeout(self.deadlines.cancel, &mut result).await {
                        Ok(Ok((status, _))) => debug!(action = %self.name, ?status, "goal ended after cancel"),
                        Ok(Err(e)) => warn!(action = %self.name, error = %call_error(e), "no result after cancel"),
                        Err(_) => warn!(action = %self.name, "the server did not end the goal after cancel"),
                    }
                    return GoalEnd::Canceled;
                }
            }
        }
    }
}

/// The goal's end from the answer to the result request.
fn finish<R: GoalResult>(
    name: &str,
    result: Result<(GoalStatusEnum, R), CallServiceError<()>>,
) -> GoalEnd<R> {
    let failed = |r: R, why: &str| GoalEnd::Failed {
        message: if r.message().is_empty() {
            format!("{name} {why}")
        } else {
            r.message().to_owned()
        },
        result: Some(r),
    };
    match result {
        Err(e) => GoalEnd::Lost(ServerLost(format!(
            "no result from {name}: {}",
            call_error(e)
        ))),
        Ok((GoalStatusEnum::Succeeded, r)) if r.success() => GoalEnd::Succeeded(Some(r)),
        Ok((GoalStatusEnum::Succeeded, r)) => failed(r, "reported no success"),
        Ok((GoalStatusEnum::Aborted, r)) => failed(r, "aborted the goal"),
        Ok((GoalStatusEnum::Canceled, r)) => GoalEnd::Failed {
            message: format!("the goal was canceled by someone else: {}", r.message()),
            result: Some(r),
        },
        Ok((status, _)) => GoalEnd::Lost(ServerLost(format!(
            "{name} ended the goal with status {status:?} (it does not know the goal)"
        ))),
    }
}

/// The end of a goal whose final status arrived but whose result never did.
fn end_without_result<R>(name: &str, status: GoalStatusEnum) -> GoalEnd<R> {
    match status {
        GoalStatusEnum::Succeeded => GoalEnd::Succeeded(None),
        other => GoalEnd::Failed {
            result: None,
            message: format!("{name} ended the goal as {other:?}, but its result never arrived"),
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, Clone, PartialEq)]
    struct Answer(bool, &'static str);

    impl GoalResult for Answer {
        fn success(&self) -> bool {
            self.0
        }
        fn message(&self) -> &str {
            self.1
        }
    }

    fn failed(message: &str, result: Option<Answer>) -> GoalEnd<Answer> {
        GoalEnd::Failed {
            result,
            message: message.into(),
        }
    }

    #[test]
    fn results_map_onto_goal_ends() {
        let end = |status, answer: Answer| finish("clean", Ok((status, answer)));
        let ok = Answer(true, "");
        assert_eq!(
            end(GoalStatusEnum::Succeeded, ok.clone()),
            GoalEnd::Succeeded(Some(ok))
        );
        let no = Answer(false, "brush jammed");
        assert_eq!(
            end(GoalStatusEnum::Succeeded, no.clone()),
            failed("brush jammed", Some(no))
        );
        let silent = Answer(false, "");
        assert_eq!(
            end(GoalStatusEnum::Succeeded, silent.clone()),
            failed("clean reported no success", Some(silent.clone()))
        );
        assert_eq!(
            end(GoalStatusEnum::Aborted, silent.clone()),
            failed("clean aborted the goal", Some(silent.clone()))
        );
        assert_eq!(
            end(GoalStatusEnum::Canceled, Answer(true, "operator")),
            failed(
                "the goal was canceled by someone else: operator",
                Some(Answer(true, "operator"))
            )
        );
        assert_eq!(
            end(GoalStatusEnum::Unknown, silent),
            GoalEnd::Lost(ServerLost(
                "clean ended the goal with status Unknown (it does not know the goal)".into()
            ))
        );
    }

    #[test]
    fn a_final_status_without_result_decides_alone() {
        assert_eq!(
            end_without_result::<Answer>("change_tool", GoalStatusEnum::Succeeded),
            GoalEnd::Succeeded(None)
        );
        assert_eq!(
            end_without_result::<Answer>("change_tool", GoalStatusEnum::Aborted),
            failed(
                "change_tool ended the goal as Aborted, but its result never arrived",
                None
            )
        );
    }
}
