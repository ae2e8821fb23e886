//! The robot's tool changer and cleaner as clients of roomtour's own actions
//! (`roomtour_interfaces/action/ChangeTool` and `Clean`, adapters/ros2/roomtour_interfaces),
//! with the deadlines, cancel and server-lost handling of every goal client ([`GoalClient`]).

use async_trait::async_trait;
use roomtour_core::action::{Action, ActionEnd, FeedbackSender};
use roomtour_robot::{CleanError, Pose2D, ToolError};
use tokio_util::sync::CancellationToken;
use tracing::debug;

use super::activity::{ActivityBoard, RobotActivity};
use super::geometry::stamped;
use super::goal_client::{GoalClient, GoalEnd, GoalResult, ServerLost};
use super::messages::{
    ChangeToolFeedback, ChangeToolGoal, ChangeToolResult, CleanFeedback, CleanGoal, CleanResult,
};

/// The action client for `ChangeTool`.
pub(crate) type ToolClient = GoalClient<ChangeToolGoal, ChangeToolResult, ChangeToolFeedback>;
/// The action client for `Clean`.
pub(crate) type CleanClient = GoalClient<CleanGoal, CleanResult, CleanFeedback>;

impl GoalResult for ChangeToolResult {
    fn success(&self) -> bool {
        self.success
    }

    fn message(&self) -> &str {
        &self.message
    }
}

impl GoalResult for CleanResult {
    fn success(&self) -> bool {
        self.success
    }

    fn message(&self) -> &str {
        &self.message
    }
}

/// Changes tools through the robot's `change_tool` action.
pub struct Ros2ToolChanger {
    pub(crate) goals: ToolClient,
    /// Where its feedback is shown.
    pub(crate) activity: ActivityBoard,
}

/// Cleans through the robot's `clean` action.
pub struct Ros2Cleaner {
    pub(crate) goals: CleanClient,
    pub(crate) map_frame: String,
    pub(crate) radius_m: f64,
    /// Where its feedback is shown.
    pub(crate) activity: ActivityBoard,
}

debug_by_name!(Ros2ToolChanger, "action" => goals.name);

debug_by_name!(Ros2Cleaner, "action" => goals.name);

impl Ros2ToolChanger {
    /// The action's name as configured.
    pub fn action_name(&self) -> &str {
        &self.goals.name
    }

    /// Waits (within the discovery deadline) for the `change_tool` server; the error names it.
    pub async fn wait_for_server(&self) -> Result<(), ToolError> {
        self.goals
            .wait_for_server()
            .await
            .map_err(|ServerLost(why)| ToolError::ServerLost(why))
    }
}

impl Ros2Cleaner {
    /// The action's name as configured.
    pub fn action_name(&self) -> &str {
        &self.goals.name
    }

    /// Waits (within the discovery deadline) for the `clean` server; the error names it.
    pub async fn wait_for_server(&self) -> Result<(), CleanError> {
        self.goals
            .wait_for_server()
            .await
            .map_err(|ServerLost(why)| CleanError::ServerLost(why))
    }
}

#[async_trait]
impl Action for Ros2ToolChanger {
    type Goal = String;
    type Feedback = ();
    type Output = String;
    type Error = ToolError;

    /// Mounts `tool`; succeeds with its name.
    async fn run(
        &self,
        tool: String,
        _feedback: FeedbackSender<()>,
        cancel: CancellationToken,
    ) -> ActionEnd<String, ToolError> {
        let name = &self.goals.name;
        let goal = ChangeToolGoal { tool: tool.clone() };
        let end = self
            .goals
            .run(goal, &cancel, &mut |fb| {
                debug!(action = %name, phase = %fb.phase, "tool change");
                self.activity.show(Some(RobotActivity {
                    action: name.clone(),
                    phase: Some(fb.phase.clone()),
                    progress: None,
                }));
            })
            .await;
        self.activity.show(None);
        match end {
            GoalEnd::Succeeded(_) => ActionEnd::Succeeded(tool),
            GoalEnd::Failed { message, .. } => ActionEnd::Aborted(ToolError::Failed(message)),
            GoalEnd::Rejected => ActionEnd::Aborted(ToolError::Failed(format!(
                "{name} rejected the goal (tool {tool:?})"
            ))),
            GoalEnd::Lost(ServerLost(why)) => ActionEnd::Aborted(ToolError::ServerLost(why)),
            GoalEnd::Canceled => ActionEnd::Canceled,
        }
    }
}

#[async_trait]
impl Action for Ros2Cleaner {
    type Goal = Pose2D;
    type Feedback = ();
    type Output = f64;
    type Error = CleanError;

    /// Cleans around `at` (map frame); succeeds with the area the cleaner reports.
    async fn run(
        &self,
        at: Pose2D,
        _feedback: FeedbackSender<()>,
        cancel: CancellationToken,
    ) -> ActionEnd<f64, CleanError> {
        let name = &self.goals.name;
        let goal = CleanGoal {
            target: stamped(&at, &self.map_frame),
            radius: self.radius_m,
        };
        let end = self
            .goals
            .run(goal, &cancel, &mut |fb| {
                debug!(action = %name, progress = fb.progress, "cleaning");
                self.activity.show(Some(RobotActivity {
                    action: name.clone(),
                    phase: None,
                    progress: Some(fb.progress),
                }));
            })
            .await;
        self.activity.show(None);
        match end {
            // A cleaner whose result was lost after it said it succeeded cleaned an unknown
            // area: 0 says "unknown" without inventing a figure.
            GoalEnd::Succeeded(result) => {
                ActionEnd::Succeeded(result.map_or(0.0, |r| r.cleaned_area))
            }
            GoalEnd::Failed { message, .. } => ActionEnd::Aborted(CleanError::Failed(message)),
            GoalEnd::Rejected => ActionEnd::Aborted(CleanError::Failed(format!(
                "{name} rejected the goal ({:.2}, {:.2})",
                at.x, at.y
            ))),
            GoalEnd::Lost(ServerLost(why)) => ActionEnd::Aborted(CleanError::ServerLost(why)),
            GoalEnd::Canceled => ActionEnd::Canceled,
        }
    }
}
