//! Errors of robot calls that are not actions.

use thiserror::Error;

/// Why a call to the robot failed.
#[derive(Debug, Clone, Error, PartialEq)]
pub enum RobotError {
    /// The peer did not answer before the deadline.
    #[error("{what}: no answer after {seconds} s")]
    Timeout {
        /// What was asked.
        what: String,
        /// The deadline in seconds.
        seconds: f64,
    },
    /// The backend is not connected or has gone away.
    #[error("robot backend unavailable: {0}")]
    Unavailable(String),
    /// The backend answered with something unusable.
    #[error("bad data from the robot: {0}")]
    BadData(String),
}
