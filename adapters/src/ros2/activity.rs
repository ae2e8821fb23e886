//! What the robot's tool changer or cleaner is doing, from its action's feedback: the part of
//! a running `change_tool` or `clean` goal the status document shows (Nav2's feedback reaches
//! the mission through the navigator; these actions have no feedback in the robot traits).

use std::sync::Arc;

use serde::Serialize;
use tokio::sync::watch;

/// The latest feedback of a running `change_tool` or `clean` goal.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RobotActivity {
    /// The action, as configured (e.g. `change_tool`, `clean`).
    pub action: String,
    /// The tool changer's `phase` (free text); `None` for the cleaner.
    pub phase: Option<String>,
    /// The cleaner's `progress`, 0..1; `None` for the tool changer.
    pub progress: Option<f32>,
}

/// Where the tool changer and cleaner put their feedback; `None` while neither runs a goal.
#[derive(Debug, Clone)]
pub struct ActivityBoard(Arc<watch::Sender<Option<RobotActivity>>>);

impl Default for ActivityBoard {
    fn default() -> Self {
        Self(Arc::new(watch::channel(None).0))
    }
}

impl ActivityBoard {
    /// Shows `activity` (the latest feedback), or nothing once the goal ended.
    pub(crate) fn show(&self, activity: Option<RobotActivity>) {
        self.0.send_replace(activity);
    }

    /// Follows the activity.
    pub fn watch(&self) -> watch::Receiver<Option<RobotActivity>> {
        self.0.subscribe()
    }
}
