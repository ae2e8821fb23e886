//! Clients of other robots' `RunMission` action servers (`roomtour serve`): what a dispatcher
//! (`roomtour fleet`) sends missions with. One node holds one action client per robot; each
//! goal is followed as every roomtour goal is ([`GoalClient`]): bounded discovery and answers,
//! and a server that goes silent or leaves the ROS graph ends the goal as
//! [`MissionEnd::Lost`].

use std::sync::Arc;
use std::time::Duration;

use roomtour_robot::Pose2D;
use tokio::runtime::Handle;
use tokio::sync::watch;
use tokio_util::sync::CancellationToken;

use super::config::Ros2Config;
use super::error::Ros2Error;
use super::goal_client::{GoalClient, GoalEnd, GoalResult};
use super::messages::{
    PoseWithCovarianceStamped, RunMissionFeedback, RunMissionGoal, RunMissionResult, type_names,
};
use super::node::NodeHandle;
use super::pose::pose_from_msg;
use super::qos;
use super::robot::{action_client, resolve_name, spawn_reader, start_node, subscribe};

/// The outcome a mission reports when it succeeded.
const SUCCEEDED: &str = "succeeded";

impl GoalResult for RunMissionResult {
    fn success(&self) -> bool {
        self.outcome == SUCCEEDED
    }

    fn message(&self) -> &str {
        &self.outcome_reason
    }
}

/// How a `RunMission` goal ended.
#[derive(Debug, Clone, PartialEq)]
pub enum MissionEnd {
    /// The mission ended `succeeded`; the result unless only the final status arrived.
    Succeeded(Option<RunMissionResult>),
    /// The mission ended otherwise (or the goal was aborted): the result, if it came, and why.
    Failed {
        /// The server's result.
        result: Option<RunMissionResult>,
        /// Why, in words.
        message: String,
    },
    /// The server did not accept the goal (it runs another mission).
    Rejected,
    /// The server was not found, went silent or left the ROS graph: why.
    Lost(String),
    /// The caller canceled the goal (and the server was asked to stop it).
    Canceled,
}

/// One robot a dispatcher sends missions to: where its `RunMission` server is and where its
/// pose is published.
#[derive(Debug, Clone, PartialEq)]
pub struct RobotEndpoints {
    /// The `RunMission` action (e.g. `/r1/roomtour/run_mission`).
    pub run_mission: String,
    /// The robot's localised pose, `geometry_msgs/PoseWithCovarianceStamped` in the map frame
    /// (e.g. `/r1/amcl_pose`).
    pub amcl_pose: String,
}

/// A client of one robot's `RunMission` server, with the robot's latest pose.
pub struct MissionClient {
    goals: GoalClient<RunMissionGoal, RunMissionResult, RunMissionFeedback>,
    pose: watch::Receiver<Option<Pose2D>>,
}

impl std::fmt::Debug for MissionClient {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MissionClient")
            .field("action", &self.goals.name)
            .finish_non_exhaustive()
    }
}

impl MissionClient {
    /// One client per robot of `robots` (relative names resolve in `config.namespace`), all
    /// on one node named by `config` (its domain, service mapping, map frame and deadlines).
    /// Must be called inside a tokio runtime.
    pub fn connect_all(
        config: &Ros2Config,
        robots: &[RobotEndpoints],
    ) -> Result<Vec<Self>, Ros2Error> {
        let rt = Handle::try_current().map_err(|_| Ros2Error::NoRuntime)?;
        let (mut node, spinner) = start_node(config, &rt)?;
        let mut tasks = vec![spinner];
        let mut parts = Vec::with_capacity(robots.len());
        for (i, robot) in robots.iter().enumerate() {
            let client = action_client(
                &mut node,
                config,
                &format!("robots[{i}].run_mission"),
                &robot.run_mission,
                &type_names::run_mission(),
            )?;
            let sub = subscribe::<PoseWithCovarianceStamped>(
                &mut node,
                &config.namespace,
                &format!("robots[{i}].amcl_pose"),
                &robot.amcl_pose,
                type_names::pose_with_covariance_stamped(),
                &qos::latched(),
            )?;
            let (tx, rx) = watch::channel(None);
            let frame = config.map_frame.clone();
            tasks.push(spawn_reader(
                &rt,
                sub,
                robot.amcl_pose.clone(),
                move |msg| {
                    // A pose in another frame is not where the robot stands on the map: skipped.
                    if let Ok(p) = pose_from_msg(&msg, &frame) {
                        tx.send_replace(Some(p.pose));
                    }
                },
            ));
            parts.push((
                client,
                resolve_name(&config.namespace, &robot.run_mission),
                rx,
            ));
        }
        let handle = Arc::new(NodeHandle { node, tasks });
        Ok(parts
            .into_iter()
            .map(|(client, name, pose)| Self {
                goals: GoalClient::new(client, &name, &config.deadlines, handle.clone()),
                pose,
            })
            .collect())
    }

    /// The robot's latest pose, if one came.
    pub fn pose(&self) -> Option<Pose2D> {
        *self.pose.borrow()
    }

    /// Waits up to `within` for the robot's first pose.
    pub async fn first_pose(&self, within: Duration) -> Option<Pose2D> {
        let mut rx = self.pose.clone();
        let found = tokio::time::timeout(within, rx.wait_for(Option::is_some)).await;
        match found {
            Ok(Ok(p)) => *p,
            _ => None,
        }
    }

    /// Waits until the robot's `RunMission` server is discovered, or says why not.
    pub async fn wait_for_server(&self) -> Result<(), String> {
        self.goals.wait_for_server().await.map_err(|lost| lost.0)
    }

    /// The action's full name.
    pub fn action_name(&self) -> &str {
        &self.goals.name
    }

    /// Runs `goal` to its end, handing every feedback message to `on_feedback`; a cancel of
    /// `cancel` cancels the goal on the server.
    pub async fn run(
        &self,
        goal: RunMissionGoal,
        cancel: &CancellationToken,
        on_feedback: &mut (dyn FnMut(RunMissionFeedback) + Send),
    ) -> MissionEnd {
        match self.goals.run(goal, cancel, on_feedback).await {
            GoalEnd::Succeeded(r) => MissionEnd::Succeeded(r),
            GoalEnd::Failed { result, message } => MissionEnd::Failed { result, message },
            GoalEnd::Rejected => MissionEnd::Rejected,
            GoalEnd::Lost(lost) => MissionEnd::Lost(lost.0),
            GoalEnd::Canceled => MissionEnd::Canceled,
        }
    }
}
