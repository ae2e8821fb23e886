//! Sources of the robot's map and pose.

use async_trait::async_trait;

use super::{Pose2D, RobotError};
use crate::grid::OccupancyGrid;

/// Provides the static map.
#[async_trait]
pub trait MapSource: Send + Sync {
    /// The current static map.
    async fn map(&self) -> Result<OccupancyGrid, RobotError>;
}

/// Provides the robot's pose in the map frame.
#[async_trait]
pub trait PoseSource: Send + Sync {
    /// The latest pose.
    async fn pose(&self) -> Result<Pose2D, RobotError>;
}
