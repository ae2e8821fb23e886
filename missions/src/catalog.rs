//! The standard behaviour catalogue: every behaviour of roomtour-behaviors under the name
//! mission files use, and the offline robot that `check` and `graph` build missions with.

use roomtour_adapters::mock::MockRobot;
use roomtour_core::grid::{Cell, OccupancyGrid};
use roomtour_core::robot::Pose2D;

use crate::registry::{Env, Registry};

/// The registry of every standard behaviour.
pub fn standard() -> Registry {
    Registry::new()
}

/// An environment for loading a mission without a robot (`check`, `graph`, `schema`):
/// behaviours are made but never run.
pub fn offline_env() -> Env {
    #[allow(clippy::expect_used)]
    // A 1×1 grid at resolution 1 is always valid.
    let map = OccupancyGrid::filled(1, 1, Cell::Unknown, 1.0, Pose2D::default())
        .expect("a 1x1 grid is valid");
    Env {
        robot: MockRobot::new(map).robot(),
    }
}
