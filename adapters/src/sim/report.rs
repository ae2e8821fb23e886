//! What the simulator records for the mission report: the trajectory, path length, simulated
//! time, coverage and dirt totals, plus the ground truth to score a mission against.

use roomtour_robot::Pose2D;
use serde::{Deserialize, Serialize};

use super::world::{Marker, Wagon};

/// A dirt spot as it really is.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DirtTruth {
    /// Map-frame x, m.
    pub x: f64,
    /// Map-frame y, m.
    pub y: f64,
    /// Radius, m.
    pub radius: f64,
    /// How many detections of it the camera reported.
    pub detections: u64,
    /// Simulated time it was cleaned at, if it was.
    pub cleaned_at_s: Option<f64>,
}

/// The true state of the world, to score a mission against.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GroundTruth {
    /// Every dirt spot, in world order.
    pub dirt: Vec<DirtTruth>,
    /// The markers.
    pub markers: Vec<Marker>,
    /// The tool wagon.
    pub wagon: Option<Wagon>,
    /// The robot's true pose now.
    pub pose: Pose2D,
    /// The tool mounted now.
    pub mounted_tool: Option<String>,
}

/// One sample of the robot's trajectory.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TrajectoryPoint {
    /// Simulated time, s.
    pub t: f64,
    /// Map-frame x, m.
    pub x: f64,
    /// Map-frame y, m.
    pub y: f64,
    /// Heading, rad.
    pub yaw: f64,
}

/// Counts of actions by how they ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct ActionCounts {
    /// Goals received.
    pub goals: u64,
    /// Goals that succeeded.
    pub succeeded: u64,
    /// Goals that were aborted.
    pub aborted: u64,
    /// Goals that were canceled.
    pub canceled: u64,
}

impl ActionCounts {
    pub(crate) fn count(&mut self, end: Ending) {
        match end {
            Ending::Succeeded => self.succeeded += 1,
            Ending::Aborted => self.aborted += 1,
            Ending::Canceled => self.canceled += 1,
        }
    }
}

/// How one action ended, for [`ActionCounts`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Ending {
    Succeeded,
    Aborted,
    Canceled,
}

/// The simulator's record of a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SimReport {
    /// Simulated seconds since the start.
    pub sim_time_s: f64,
    /// Distance the robot drove, m.
    pub path_length_m: f64,
    /// Fraction of the floor the robot can reach that the camera saw (detector on).
    pub coverage: f64,
    /// Reachable floor cells the camera saw.
    pub floor_cells_seen: usize,
    /// Reachable floor cells.
    pub floor_cells: usize,
    /// Camera frames taken.
    pub camera_frames: u64,
    /// Detections reported.
    pub detections: u64,
    /// Dirt spots in the world.
    pub dirt_total: usize,
    /// Dirt spots the camera reported at least once.
    pub dirt_detected: usize,
    /// Dirt spots cleaned.
    pub dirt_cleaned: usize,
    /// Navigation goals.
    pub navigation: ActionCounts,
    /// Tool changes.
    pub tool_changes: ActionCounts,
    /// Cleaning actions.
    pub cleaning: ActionCounts,
    /// The robot's poses, one per simulation step, starting with the start pose.
    pub trajectory: Vec<TrajectoryPoint>,
}

/// Accumulates the trajectory and action counts while the simulation runs.
#[derive(Debug, Default)]
pub(crate) struct Recorder {
    pub(crate) trajectory: Vec<TrajectoryPoint>,
    pub(crate) path_length_m: f64,
    pub(crate) camera_frames: u64,
    pub(crate) detections: u64,
    pub(crate) navigation: ActionCounts,
    pub(crate) tool_changes: ActionCounts,
    pub(crate) cleaning: ActionCounts,
}

impl Recorder {
    /// Records that the robot is at `pose` at time `t`, having come from the last point.
    pub(crate) fn record(&mut self, t: f64, pose: Pose2D) {
        if let Some(last) = self.trajectory.last() {
            self.path_length_m += (pose.x - last.x).hypot(pose.y - last.y);
        }
        self.trajectory.push(TrajectoryPoint {
            t,
            x: pose.x,
            y: pose.y,
            yaw: pose.yaw,
        });
    }
}
