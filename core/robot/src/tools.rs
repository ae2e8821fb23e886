//! Tool changing and cleaning.

use serde::{Deserialize, Serialize};
use thiserror::Error;

use super::Pose2D;
use roomtour_core::action::Action;

/// Why a tool change was aborted.
#[derive(Debug, Clone, Error, PartialEq, Serialize, Deserialize)]
pub enum ToolError {
    /// No such tool on the wagon.
    #[error("unknown tool {0:?}")]
    UnknownTool(String),
    /// The robot is not at the tool wagon.
    #[error("not at the tool wagon ({distance_m:.2} m away)")]
    NotAtWagon {
        /// Distance to the wagon.
        distance_m: f64,
    },
    /// The changer failed.
    #[error("tool change failed: {0}")]
    Failed(String),
    /// The tool changer cannot be reached (not found, stopped answering, or left).
    #[error("tool changer lost: {0}")]
    ServerLost(String),
}

/// Why cleaning was aborted.
#[derive(Debug, Clone, Error, PartialEq, Serialize, Deserialize)]
pub enum CleanError {
    /// The cleaning tool is not mounted.
    #[error("wrong tool mounted: {mounted:?}")]
    WrongTool {
        /// What is mounted.
        mounted: Option<String>,
    },
    /// Cleaning failed.
    #[error("cleaning failed: {0}")]
    Failed(String),
    /// The cleaner cannot be reached (not found, stopped answering, or left).
    #[error("cleaner lost: {0}")]
    ServerLost(String),
}

/// Changes to a named tool (goal: the tool name; output: the tool now mounted).
pub trait ToolChanger:
    Action<Goal = String, Feedback = (), Output = String, Error = ToolError>
{
}

impl<T> ToolChanger for T where
    T: Action<Goal = String, Feedback = (), Output = String, Error = ToolError> + ?Sized
{
}

/// Cleans the floor around a pose in the map frame (output: metres² cleaned).
pub trait Cleaner: Action<Goal = Pose2D, Feedback = (), Output = f64, Error = CleanError> {}

impl<T> Cleaner for T where
    T: Action<Goal = Pose2D, Feedback = (), Output = f64, Error = CleanError> + ?Sized
{
}
