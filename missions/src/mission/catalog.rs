//! The standard behaviour catalogue: every behaviour of roomtour-behaviors under the name
//! mission files use, and the offline robot that `check` and `graph` build missions with.

use std::sync::Arc;

use roomtour_adapters::mock::MockRobot;
use roomtour_behaviors::inflation::SharedInflatedMap;
use roomtour_behaviors::states::{
    AnalyzeMap, ChangeTool, Clean, DetectionOff, DetectionOn, GoToInspectLocation,
    GoToNextUnprocessedDirt, GoToNextUnprocessedRoom, GoToStart, InspectRoom, MissionContext,
    MissionSettings, ParamError,
};
use roomtour_robot::grid::{Cell, OccupancyGrid};
use roomtour_robot::{Pose2D, Robot};

use crate::mission::registry::{BoxedState, Env, Registry};

/// Boxes a constructed behaviour.
fn boxed<S: roomtour_core::State + 'static>(
    r: Result<S, ParamError>,
) -> Result<BoxedState, ParamError> {
    r.map(|s| Box::new(s) as BoxedState)
}

/// The registry of every standard behaviour.
pub fn standard() -> Registry {
    let mut r = Registry::new();
    r.register(
        "AnalyzeMap",
        "Segment the robot's map into rooms and plan the order to visit them (writes room_plan, rooms).",
        |p, env: &Env| boxed(AnalyzeMap::new(p, env.mission.clone())),
    );
    r.register(
        "GoToNextUnprocessedRoom",
        "Drive into the next room not done yet: its centre, else random free spots in it; marks unreachable rooms (outcome no_rooms_left at the end).",
        |p, env: &Env| boxed(GoToNextUnprocessedRoom::new(p, env.mission.clone())),
    );
    r.register(
        "InspectRoom",
        "Visit the current room's inspection poses, cheapest next, skipping blocked or unreachable ones.",
        |p, env: &Env| boxed(InspectRoom::new(p, env.mission.clone())),
    );
    r.register(
        "DetectionOn",
        "Switch detection on and collect dirt and marker detections in the map frame.",
        |p, env: &Env| boxed(DetectionOn::new(p, env.mission.clone())),
    );
    r.register(
        "DetectionOff",
        "Switch detection off and merge what was seen into the dirt and marker lists.",
        |p, env: &Env| boxed(DetectionOff::new(p, env.mission.clone())),
    );
    r.register(
        "ChangeTool",
        "Drive to the tool wagon (a perimeter pose facing it) and change to the named tool.",
        |p, env: &Env| boxed(ChangeTool::new(p, env.mission.clone())),
    );
    r.register(
        "GoToNextUnprocessedDirt",
        "Approach the nearest dirt spot not done yet, on a perimeter pose facing it (outcome no_dirt_left at the end).",
        |p, env: &Env| boxed(GoToNextUnprocessedDirt::new(p, env.mission.clone())),
    );
    r.register("Clean", "Clean the current dirt spot.", |p, env: &Env| {
        boxed(Clean::new(p, env.mission.clone()))
    });
    r.register(
        "GoToInspectLocation",
        "Look at the current spot again from a perimeter pose: outcome cleaned or dirty.",
        |p, env: &Env| boxed(GoToInspectLocation::new(p, env.mission.clone())),
    );
    r.register(
        "GoToStart",
        "Return to the start pose (room_plan's, or `pose`), else to a free pose next to it; aborted when neither is reached.",
        |p, env: &Env| boxed(GoToStart::new(p, env.mission.clone())),
    );
    r
}

/// The environment behaviours of a mission on `robot` are made with.
pub fn env_for(robot: Robot, settings: MissionSettings) -> Env {
    Env {
        mission: MissionContext::new(robot.clone(), settings),
        robot,
    }
}

/// [`env_for`] with the mission's static map and its live inflated map given (shared with
/// whoever feeds the live map, e.g. the ROS 2 costmaps).
pub fn env_with_maps(
    robot: Robot,
    settings: MissionSettings,
    map: Arc<OccupancyGrid>,
    inflated: SharedInflatedMap,
) -> Env {
    Env {
        mission: MissionContext::with_maps(robot.clone(), settings, map, inflated),
        robot,
    }
}

/// An environment for loading a mission without a robot (`check`, `graph`, `schema`):
/// behaviours are made but never run.
pub fn offline_env() -> Env {
    #[allow(clippy::expect_used)]
    // A 1×1 grid at resolution 1 is always valid.
    let map = OccupancyGrid::filled(1, 1, Cell::Unknown, 1.0, Pose2D::default())
        .expect("a 1x1 grid is valid");
    env_for(MockRobot::new(map).robot(), MissionSettings::default())
}

/// Keeps `Arc` in use for callers that share one environment.
pub type SharedEnv = Arc<Env>;
