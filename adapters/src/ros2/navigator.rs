//! Nav2's `navigate_to_pose` action (`nav2_msgs/action/NavigateToPose`) as a [`Navigator`].
//!
//! One goal runs at a time (Nav2 itself runs one navigation goal at a time, and the action
//! client's feedback and result readers are shared). Every wait on the server is bounded (see
//! [`GoalClient`]): a server that is not found, goes silent or leaves the graph ends the goal
//! with [`NavError::ServerLost`].
//!
//! [`Navigator`]: roomtour_robot::Navigator

use async_trait::async_trait;
use roomtour_core::action::{Action, ActionEnd, FeedbackSender};
use roomtour_robot::{NavError, NavFeedback, Pose2D};
use tokio_util::sync::CancellationToken;
use tracing::warn;

use super::geometry::{pose2d_of, stamped};
use super::goal_client::{GoalClient, GoalEnd, GoalResult};
use super::messages::{NavigateToPoseFeedback, NavigateToPoseGoal, NavigateToPoseResult};

/// The action client for `NavigateToPose`.
pub(crate) type NavClient =
    GoalClient<NavigateToPoseGoal, NavigateToPoseResult, NavigateToPoseFeedback>;

/// Drives the robot through Nav2's `navigate_to_pose`.
pub struct Ros2Navigator {
    pub(crate) goals: NavClient,
    pub(crate) map_frame: String,
    pub(crate) behavior_tree: String,
}

debug_by_name!(Ros2Navigator, "action" => goals.name);

impl GoalResult for NavigateToPoseResult {
    /// Nav2 says success by the final status alone.
    fn success(&self) -> bool {
        true
    }

    fn message(&self) -> &str {
        &self.error_msg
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

/// The `NavigateToPose` goal for a pose in `frame` (stamped zero, see [`stamped`]).
pub fn goal_msg(goal: &Pose2D, frame: &str, behavior_tree: &str) -> NavigateToPoseGoal {
    NavigateToPoseGoal {
        pose: stamped(goal, frame),
        behavior_tree: behavior_tree.to_owned(),
    }
}

impl Ros2Navigator {
    /// The action's name as configured.
    pub fn action_name(&self) -> &str {
        &self.goals.name
    }

    /// Waits until the action server's goal, result and cancel services are all matched, or
    /// fails with "no navigate_to_pose server after N s".
    pub async fn wait_for_server(&self) -> Result<(), NavError> {
        self.goals
            .wait_for_server()
            .await
            .map_err(|lost| NavError::ServerLost(lost.0))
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
        let mut last_pose = None;
        let msg = goal_msg(&goal, &self.map_frame, &self.behavior_tree);
        let end = self
            .goals
            .run(msg, &cancel, &mut |fb| match feedback_from_msg(&fb) {
                Some(f) => {
                    last_pose = Some(f.pose);
                    feedback.send(f);
                }
                None => {
                    warn!(action = %self.goals.name, "feedback with a non-finite pose ignored")
                }
            })
            .await;
        match end {
            GoalEnd::Succeeded(_) => ActionEnd::Succeeded(last_pose.unwrap_or(goal)),
            GoalEnd::Failed { result, message } => ActionEnd::Aborted(NavError::Failed {
                code: result.map_or(0, |r| r.error_code),
                message,
            }),
            GoalEnd::Rejected => ActionEnd::Aborted(NavError::Rejected(format!(
                "{} rejected the goal ({:.2}, {:.2}, yaw {:.2})",
                self.goals.name, goal.x, goal.y, goal.yaw
            ))),
            GoalEnd::Lost(lost) => ActionEnd::Aborted(NavError::ServerLost(lost.0)),
            GoalEnd::Canceled => ActionEnd::Canceled,
        }
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;
    use crate::ros2::geometry::pose_of;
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
