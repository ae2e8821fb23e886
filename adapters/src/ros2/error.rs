//! Errors of setting up and using the ROS 2 connection (the robot traits' own calls return
//! core's `RobotError` / `NavError`).

use thiserror::Error;

/// Why the ROS 2 adapter could not be set up or could not publish.
#[derive(Debug, Clone, Error, PartialEq)]
pub enum Ros2Error {
    /// Called outside a tokio runtime; the adapter runs its DDS tasks on the caller's runtime.
    #[error("the ROS 2 adapter must be created inside a tokio runtime")]
    NoRuntime,
    /// A node, topic or endpoint name is not a valid ROS name.
    #[error("invalid ROS name {name:?} (config field {field}): {reason}")]
    BadName {
        /// The config field holding the name.
        field: String,
        /// The name as given.
        name: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A setting is out of its range.
    #[error("config field {field}: {reason}")]
    BadConfig {
        /// The config field.
        field: String,
        /// What was expected.
        reason: String,
    },
    /// The DDS layer refused to create something (socket, participant, reader, writer).
    #[error("cannot create {what}: {reason}")]
    Create {
        /// What was being created.
        what: String,
        /// The DDS layer's reason.
        reason: String,
    },
    /// Publishing failed.
    #[error("cannot publish on {topic}: {reason}")]
    Publish {
        /// The topic.
        topic: String,
        /// The DDS layer's reason.
        reason: String,
    },
    /// A peer did not appear in time.
    #[error("no {what} after {seconds} s")]
    Discovery {
        /// What was waited for (e.g. `navigate_to_pose server`).
        what: String,
        /// The deadline in seconds.
        seconds: f64,
    },
}

impl Ros2Error {
    /// A [`Ros2Error::Create`] from any DDS error.
    pub(crate) fn create(what: impl Into<String>, reason: impl std::fmt::Display) -> Self {
        Self::Create {
            what: what.into(),
            reason: reason.to_string(),
        }
    }
}
