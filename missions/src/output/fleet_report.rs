//! The `fleet` section of a report: what each robot of a fleet did, for `roomtour run
//! --robots N` (simulated robots in one world) and `roomtour fleet` (robots over ROS 2).
//!
//! ```json
//! {"robots": [{"name": "r1", "outcome": "succeeded", "rooms": [3, 7], "path_length_m": 120.4,
//!              "busy_s": 410.0, "finish_s": 455.2, "lost_at_s": null}],
//!  "makespan_s": 455.2,
//!  "reallocations": [{"room": 7, "from": "r2", "to": "r1", "at_s": 300.0,
//!                     "reason": "r2 lost: navigation server gone"}],
//!  "overlaps": 0}
//! ```

use schemars::JsonSchema;
use serde::{Deserialize, Serialize};

/// One fleet run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct FleetReport {
    /// Every robot of the fleet, in the order the fleet names them.
    pub robots: Vec<FleetRobotReport>,
    /// When the last robot finished (s from the fleet's start; simulated time in the
    /// simulator).
    pub makespan_s: f64,
    /// Rooms moved from one robot to another while the fleet ran (a robot lost, a goal
    /// aborted), in the order they happened.
    pub reallocations: Vec<Reallocation>,
    /// Times two robots' footprints overlapped (simulator ground truth; `null` on other
    /// backends). There must be none.
    pub overlaps: Option<u32>,
}

/// What one robot of the fleet did.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct FleetRobotReport {
    /// The robot's name (its ROS 2 namespace without the slash, or `r1`, `r2`... in the
    /// simulator).
    pub name: String,
    /// The outcome of the robot's mission (`succeeded`, `aborted`, `preempted`, `lost`...).
    pub outcome: String,
    /// The rooms the robot inspected, in the order it finished them.
    pub rooms: Vec<u32>,
    /// Distance the robot drove, metres.
    pub path_length_m: f64,
    /// Seconds the robot was driving or working (not waiting).
    pub busy_s: f64,
    /// When the robot finished its last room and stopped (s from the fleet's start).
    pub finish_s: f64,
    /// When the robot dropped out (s from the fleet's start); `null` when it did not.
    pub lost_at_s: Option<f64>,
}

/// One room moved between robots.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Reallocation {
    /// The room's id in the segmentation.
    pub room: u32,
    /// The robot that had it.
    pub from: String,
    /// The robot that got it.
    pub to: String,
    /// When it moved (s from the fleet's start).
    pub at_s: f64,
    /// Why, e.g. `r2 lost: navigation server gone`.
    pub reason: String,
}
