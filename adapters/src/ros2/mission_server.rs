//! The `roomtour_interfaces/action/RunMission` action server of `roomtour serve`: goals come in,
//! one at a time is accepted and executed (the caller decides), feedback and the result go out,
//! cancel requests are handed to the caller. It lives on the robot's node, so the missions it
//! runs share that node's endpoints.

use std::sync::Arc;
use std::time::Duration;

use ros2_client::action::{
    AsyncActionServer, CancelHandle, ExecutingGoalHandle, GoalEndStatus, GoalError, NewGoalHandle,
};
use ros2_client::action_msgs::GoalId;

use super::error::Ros2Error;
use super::messages::{RunMissionFeedback, RunMissionGoal, RunMissionResult};
use super::node::NodeHandle;

/// The rclpy/rclcpp action server over ros2-client's.
type Server = AsyncActionServer<RunMissionGoal, RunMissionResult, RunMissionFeedback>;

/// How a goal ended, as the action's status says it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GoalEnd {
    /// The mission succeeded.
    Succeeded,
    /// The mission failed, or could not start (status `ABORTED`).
    Aborted,
    /// The goal was canceled by its client (status `CANCELED`).
    Canceled,
}

/// A goal received and not answered yet: accept or reject it.
pub struct NewGoal {
    handle: NewGoalHandle<RunMissionGoal>,
    /// What the client asked for.
    pub goal: RunMissionGoal,
}

/// A goal accepted and executing: send feedback, then finish it.
#[derive(Clone)]
pub struct RunningGoal {
    handle: ExecutingGoalHandle<RunMissionGoal>,
}

impl RunningGoal {
    /// The goal's id, for matching cancel requests.
    pub fn id(&self) -> GoalId {
        self.handle.goal_id()
    }
}

/// A cancel request: the goals it names that are accepted or executing.
pub struct CancelRequest {
    handle: CancelHandle,
}

impl CancelRequest {
    /// Whether the request names `goal`.
    pub fn names(&self, goal: &RunningGoal) -> bool {
        self.handle.contains_goal(&goal.id())
    }
}

/// The `RunMission` action server.
pub struct MissionServer {
    pub(crate) server: Server,
    /// The resolved action name, for messages.
    pub(crate) name: String,
    /// Keeps the node alive.
    pub(crate) _node: Arc<NodeHandle>,
}

debug_by_name!(MissionServer, "action" => name);

fn goal_error<T>(what: &str, name: &str, e: GoalError<T>) -> Ros2Error {
    let reason = match e {
        GoalError::NoSuchGoal => "no such goal".to_string(),
        GoalError::WrongGoalState => "the goal is in the wrong state".to_string(),
        GoalError::DDSReadError(e) => e.to_string(),
        GoalError::DDSWriteError(e) => e.to_string(),
    };
    Ros2Error::Publish {
        topic: format!("{name} ({what})"),
        reason,
    }
}

impl MissionServer {
    /// The action's resolved name (e.g. `/robot1/roomtour/run_mission`).
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Waits for the next goal.
    pub async fn next_goal(&self) -> Result<NewGoal, Ros2Error> {
        loop {
            let handle = self
                .server
                .receive_new_goal()
                .await
                .map_err(|e| goal_error::<()>("receive goal", &self.name, e.into()))?;
            // `None` only for a duplicate goal id the server already dropped.
            if let Some(goal) = self.server.get_new_goal(handle.clone()) {
                return Ok(NewGoal { handle, goal });
            }
        }
    }

    /// Rejects `goal` (the client's goal response says not accepted).
    pub async fn reject(&self, goal: NewGoal) -> Result<(), Ros2Error> {
        self.server
            .reject_goal(goal.handle)
            .await
            .map_err(|e| goal_error("reject goal", &self.name, e))
    }

    /// Accepts `goal` and starts executing it.
    pub async fn accept(&self, goal: NewGoal) -> Result<RunningGoal, Ros2Error> {
        let accepted = self
            .server
            .accept_goal(goal.handle)
            .await
            .map_err(|e| goal_error("accept goal", &self.name, e))?;
        let handle = self
            .server
            .start_executing_goal(accepted)
            .await
            .map_err(|e| goal_error("execute goal", &self.name, e))?;
        Ok(RunningGoal { handle })
    }

    /// Publishes one feedback message (the status document) for `goal`.
    pub async fn feedback(&self, goal: &RunningGoal, status: String) -> Result<(), Ros2Error> {
        self.server
            .publish_feedback(goal.handle.clone(), RunMissionFeedback { status })
            .await
            .map_err(|e| goal_error("feedback", &self.name, e))
    }

    /// Waits for the next cancel request.
    pub async fn next_cancel(&self) -> Result<CancelRequest, Ros2Error> {
        self.server
            .receive_cancel_request()
            .await
            .map(|handle| CancelRequest { handle })
            .map_err(|e| goal_error::<()>("receive cancel", &self.name, e.into()))
    }

    /// Answers `request`: `goal` starts canceling when given, otherwise the request is refused.
    pub async fn answer_cancel(
        &self,
        request: &CancelRequest,
        goal: Option<&RunningGoal>,
    ) -> Result<(), Ros2Error> {
        self.server
            .respond_to_cancel_requests(&request.handle, goal.map(RunningGoal::id).into_iter())
            .await
            .map_err(|e| Ros2Error::Publish {
                topic: format!("{} (cancel response)", self.name),
                reason: e.to_string(),
            })
    }

    /// Ends `goal` with `end` and `result`. The result goes out when the client asks for it;
    /// a client that does not ask within `wait` (it left) is given up on.
    pub async fn finish(
        &self,
        goal: RunningGoal,
        end: GoalEnd,
        result: RunMissionResult,
        wait: Duration,
    ) -> Result<(), Ros2Error> {
        let status = match end {
            GoalEnd::Succeeded => GoalEndStatus::Succeeded,
            GoalEnd::Aborted => GoalEndStatus::Aborted,
            GoalEnd::Canceled => GoalEndStatus::Canceled,
        };
        let handle = goal.handle.clone();
        match tokio::time::timeout(
            wait,
            self.server
                .send_result_response(goal.handle, status, result),
        )
        .await
        {
            Ok(sent) => sent.map_err(|e| goal_error("result", &self.name, e)),
            Err(_) => {
                // Ends the goal on the status topic, so the server forgets it.
                let _ = self.server.abort_executing_goal(handle).await;
                Err(Ros2Error::Discovery {
                    what: format!("result request from the client of {}", self.name),
                    seconds: wait.as_secs_f64(),
                })
            }
        }
    }
}
