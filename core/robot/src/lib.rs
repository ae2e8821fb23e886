//! roomtour-robot: the robot interface (poses, and the traits through which missions drive a
//! robot) and the occupancy [`grid`] with its spatial primitives, on top of the executor
//! (`roomtour-core`), which knows nothing of robots.
//!
//! Adapters (mock, simulator, ROS 2) implement these traits; behaviours use only these traits,
//! so the same mission runs against any backend. Long-running operations are [`Action`]s
//! (goal → feedback → end, cancellable); the rest are plain async calls.
//!
//! [`Action`]: roomtour_core::action::Action

mod camera;
mod error;
pub mod grid;
pub mod live_map;
mod navigation;
mod perception;
mod pose;
mod sources;
mod tools;

pub use camera::{CameraModel, CameraSpecError};
pub use error::RobotError;
pub use navigation::{NavError, NavFeedback, Navigator};
pub use perception::{Detection, Detector, ProgressWatch, ReadProgress};
pub use pose::Pose2D;
/// The executor's time source, which the robot lives on too.
pub use roomtour_core::{Clock, WallClock};
pub use sources::{MapSource, PoseSource};
pub use tools::{CleanError, Cleaner, ToolChanger, ToolError};

use std::sync::Arc;

/// The robot's footprint radius (m) when nobody says otherwise: the simulator's robot, the
/// map inflation of the behaviours (mock and ROS 2 runs) and `roomtour plan`.
pub const DEFAULT_ROBOT_RADIUS_M: f64 = 0.25;

/// Everything a mission needs from a robot, as shared trait objects.
#[derive(Clone)]
pub struct Robot {
    /// Drives to poses.
    pub navigator: Arc<dyn Navigator>,
    /// The static map.
    pub map: Arc<dyn MapSource>,
    /// Where the robot is.
    pub pose: Arc<dyn PoseSource>,
    /// Dirt and marker detection.
    pub detector: Arc<dyn Detector>,
    /// Changes the cleaning tool.
    pub tools: Arc<dyn ToolChanger>,
    /// Cleans at a pose.
    pub cleaner: Arc<dyn Cleaner>,
    /// The clock the robot lives on (simulated or wall time).
    pub clock: Arc<dyn Clock>,
}

impl std::fmt::Debug for Robot {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Robot").finish_non_exhaustive()
    }
}
