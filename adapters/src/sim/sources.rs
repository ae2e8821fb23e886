//! The simulated robot's map and pose.

use std::sync::Arc;

use async_trait::async_trait;
use roomtour_robot::grid::OccupancyGrid;
use roomtour_robot::{MapSource, Pose2D, PoseSource, RobotError};

use super::Shared;

/// The map as it is now: the static map plus the blocked areas active at this simulated time
/// (a live map, as a robot's costmap would show them).
pub struct SimMapSource {
    shared: Arc<Shared>,
}

impl SimMapSource {
    pub(crate) fn new(shared: Arc<Shared>) -> Self {
        Self { shared }
    }
}

#[async_trait]
impl MapSource for SimMapSource {
    async fn map(&self) -> Result<OccupancyGrid, RobotError> {
        Ok(self.shared.lock().layout.grid().clone())
    }
}

/// The robot's true pose (the simulator has perfect localisation).
pub struct SimPoseSource {
    shared: Arc<Shared>,
}

impl SimPoseSource {
    pub(crate) fn new(shared: Arc<Shared>) -> Self {
        Self { shared }
    }
}

#[async_trait]
impl PoseSource for SimPoseSource {
    async fn pose(&self) -> Result<Pose2D, RobotError> {
        Ok(self.shared.lock().pose)
    }
}
