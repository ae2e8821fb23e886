//! Map and pose sources that tests feed.

use std::sync::{Mutex, MutexGuard, PoisonError};

use async_trait::async_trait;
use roomtour_robot::grid::OccupancyGrid;
use roomtour_robot::{MapSource, Pose2D, PoseSource, RobotError};

fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    // The guarded values stay consistent even if a test panicked while holding the lock.
    m.lock().unwrap_or_else(PoisonError::into_inner)
}

/// A map source returning whatever the test last set (a map or an error).
#[derive(Debug)]
pub struct MockMap {
    answer: Mutex<Result<OccupancyGrid, RobotError>>,
    calls: Mutex<usize>,
}

impl MockMap {
    /// A source answering `map`.
    pub fn new(map: OccupancyGrid) -> Self {
        Self {
            answer: Mutex::new(Ok(map)),
            calls: Mutex::new(0),
        }
    }

    /// From now on answer `map`.
    pub fn set(&self, map: OccupancyGrid) {
        *lock(&self.answer) = Ok(map);
    }

    /// From now on answer `error`.
    pub fn set_error(&self, error: RobotError) {
        *lock(&self.answer) = Err(error);
    }

    /// How many times the map was asked for.
    pub fn call_count(&self) -> usize {
        *lock(&self.calls)
    }
}

#[async_trait]
impl MapSource for MockMap {
    async fn map(&self) -> Result<OccupancyGrid, RobotError> {
        *lock(&self.calls) += 1;
        lock(&self.answer).clone()
    }
}

/// A pose source returning whatever was last set (the mock navigator sets it on success).
#[derive(Debug)]
pub struct MockPose {
    answer: Mutex<Result<Pose2D, RobotError>>,
    calls: Mutex<usize>,
}

impl MockPose {
    /// A source answering `pose`.
    pub fn new(pose: Pose2D) -> Self {
        Self {
            answer: Mutex::new(Ok(pose)),
            calls: Mutex::new(0),
        }
    }

    /// From now on answer `pose`.
    pub fn set(&self, pose: Pose2D) {
        *lock(&self.answer) = Ok(pose);
    }

    /// From now on answer `error`.
    pub fn set_error(&self, error: RobotError) {
        *lock(&self.answer) = Err(error);
    }

    /// The pose last set, if the source is not set to fail.
    pub fn current(&self) -> Option<Pose2D> {
        lock(&self.answer).as_ref().ok().copied()
    }

    /// How many times the pose was asked for.
    pub fn call_count(&self) -> usize {
        *lock(&self.calls)
    }
}

#[async_trait]
impl PoseSource for MockPose {
    async fn pose(&self) -> Result<Pose2D, RobotError> {
        *lock(&self.calls) += 1;
        lock(&self.answer).clone()
    }
}
