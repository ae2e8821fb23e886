//! Navigation: drive to a goal pose in the map frame (Nav2 `NavigateToPose` in spirit).

use serde::{Deserialize, Serialize};
use thiserror::Error;

use super::Pose2D;
use roomtour_core::action::Action;

/// Progress of a navigation goal.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct NavFeedback {
    /// Where the robot is now.
    pub pose: Pose2D,
    /// Path length still to go, metres.
    pub distance_remaining: f64,
    /// Estimated time to arrival, seconds.
    pub eta_s: f64,
}

/// Why navigation was aborted.
#[derive(Debug, Clone, Error, PartialEq, Serialize, Deserialize)]
pub enum NavError {
    /// The goal lies in an obstacle, in unknown space or outside the map.
    #[error("goal ({x:.2}, {y:.2}) is not in free space")]
    GoalBlocked {
        /// Goal x.
        x: f64,
        /// Goal y.
        y: f64,
    },
    /// No path leads to the goal.
    #[error("no path to ({x:.2}, {y:.2})")]
    Unreachable {
        /// Goal x.
        x: f64,
        /// Goal y.
        y: f64,
    },
    /// The navigation stack rejected the goal.
    #[error("goal rejected: {0}")]
    Rejected(String),
    /// The navigation stack failed while driving (e.g. Nav2 `error_code`).
    #[error("navigation failed (code {code}): {message}")]
    Failed {
        /// Backend error code (Nav2 `error_code`, 0 when none).
        code: u16,
        /// Backend message.
        message: String,
    },
    /// The navigation server did not answer in time or went away.
    #[error("navigation server lost: {0}")]
    ServerLost(String),
}

/// Drives the robot to a goal pose in the map frame.
pub trait Navigator:
    Action<Goal = Pose2D, Feedback = NavFeedback, Output = Pose2D, Error = NavError>
{
}

impl<T> Navigator for T where
    T: Action<Goal = Pose2D, Feedback = NavFeedback, Output = Pose2D, Error = NavError> + ?Sized
{
}
