//! The scenario file format as serde types; `roomtour schema --scenario` prints their JSON
//! Schema. Every field is optional so that a scenario can `extends:` another and replace only
//! what it names (top-level fields replace the base's wholesale).

use roomtour_behaviors::mission::GoalPurpose;
use schemars::JsonSchema;
use serde::Deserialize;

/// A scenario: the world the mock robot lives in and how its actions answer.
#[derive(Debug, Clone, Default, PartialEq, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct ScenarioFile {
    /// Format version: 1 (required in scenario files, optional inline in test files).
    #[serde(default)]
    pub version: Option<u32>,
    /// A scenario file this one starts from (relative to this file); fields given here
    /// replace the base's.
    #[serde(default)]
    pub extends: Option<String>,
    /// What the scenario is for.
    #[serde(default)]
    pub description: Option<String>,
    /// The map: a map file, or a small grid written inline.
    #[serde(default)]
    pub map: Option<MapSpec>,
    /// The robot's start pose `[x, y]` or `[x, y, yaw]` (map frame, metres, radians); default
    /// the origin.
    #[serde(default)]
    pub start: Option<Vec<f64>>,
    /// Seed of the behaviours' random choices (default 0).
    #[serde(default)]
    pub seed: Option<u64>,
    /// The mock robot drives at this speed, m/s: a navigation goal takes its straight-line
    /// distance over it in simulated time (default: no time).
    #[serde(default)]
    pub speed_m_s: Option<f64>,
    /// A tool change takes this long, simulated seconds (0).
    #[serde(default)]
    pub tool_change_s: Option<f64>,
    /// Cleaning a spot takes this long, simulated seconds (0).
    #[serde(default)]
    pub clean_s: Option<f64>,
    /// The robot sees an object when it stops within this distance of it, metres (2.5).
    #[serde(default)]
    pub sight_m: Option<f64>,
    /// A successful clean removes dirt within this distance of its goal, metres (0.3).
    #[serde(default)]
    pub clean_radius_m: Option<f64>,
    /// The tool wagon: tool changes work within its reach; its marker is seen like any other.
    #[serde(default)]
    pub wagon: Option<WagonSpec>,
    /// Markers the robot sees when it stops close to them.
    #[serde(default)]
    pub markers: Option<Vec<MarkerSpec>>,
    /// Dirt spots the robot sees when it stops close to them, until they are cleaned.
    #[serde(default)]
    pub dirt: Option<Vec<DirtSpec>>,
    /// Rules for navigation goals, tried in order; the first that matches answers. Unmatched
    /// goals succeed at once.
    #[serde(default)]
    pub navigate: Option<Vec<Rule>>,
    /// Rules for tool changes (the goal is the tool's name).
    #[serde(default)]
    pub change_tool: Option<Vec<Rule>>,
    /// Rules for cleaning goals.
    #[serde(default)]
    pub clean: Option<Vec<Rule>>,
    /// Rules for switching detection on and off.
    #[serde(default)]
    pub detector: Option<Vec<DetectorRule>>,
    /// The map source fails with this reason (the map cannot be read).
    #[serde(default)]
    pub map_fails: Option<String>,
    /// Detections to inject.
    #[serde(default)]
    pub detections: Option<Vec<Injection>>,
    /// Preempts and soft cancels, at a time or on an event.
    #[serde(default)]
    pub interventions: Option<Vec<Intervention>>,
    /// The run is preempted when simulated time reaches this, seconds (default 36000): a
    /// goal that hangs and nothing cancels cannot hang the test.
    #[serde(default)]
    pub max_sim_time_s: Option<f64>,
}

/// The map of a scenario.
#[derive(Debug, Clone, PartialEq, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct MapSpec {
    /// A map file (ROS map_server YAML, PGM or PNG), relative to the scenario file.
    #[serde(default)]
    pub file: Option<String>,
    /// An inline grid, row 0 at the top: `#` occupied, `.` or space free, `?` unknown.
    #[serde(default)]
    pub rows: Option<Vec<String>>,
    /// Cell size of the inline grid, metres (0.1).
    #[serde(default)]
    pub resolution: Option<f64>,
    /// Map-frame position of the inline grid's bottom-left corner `[x, y]` (`[0, 0]`).
    #[serde(default)]
    pub origin: Option<[f64; 2]>,
}

/// The tool wagon.
#[derive(Debug, Clone, PartialEq, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct WagonSpec {
    /// Position, map frame, metres.
    pub x: f64,
    /// Position, map frame, metres.
    pub y: f64,
    /// Heading of its marker, radians (0).
    #[serde(default)]
    pub yaw: f64,
    /// The tools it holds (default: any tool).
    #[serde(default)]
    pub tools: Vec<String>,
    /// The label of its marker (`marker/wagon`).
    #[serde(default = "default_wagon_marker")]
    pub marker: String,
    /// How close the robot must be to change tools, metres (1.0).
    #[serde(default)]
    pub reach_m: Option<f64>,
}

fn default_wagon_marker() -> String {
    "marker/wagon".into()
}

/// A marker.
#[derive(Debug, Clone, PartialEq, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct MarkerSpec {
    /// Its label, e.g. `marker/3`.
    pub label: String,
    /// Position, map frame, metres.
    pub x: f64,
    /// Position, map frame, metres.
    pub y: f64,
    /// Height, metres ([`roomtour_adapters::sim::DEFAULT_MARKER_Z_M`]).
    #[serde(default = "roomtour_adapters::sim::default_marker_z")]
    pub z: f64,
    /// Heading, radians (0).
    #[serde(default)]
    pub yaw: f64,
}

/// A dirt spot.
#[derive(Debug, Clone, PartialEq, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct DirtSpec {
    /// Position, map frame, metres.
    pub x: f64,
    /// Position, map frame, metres.
    pub y: f64,
    /// Its detection label (`dirt`).
    #[serde(default = "default_dirt_label")]
    pub label: String,
}

fn default_dirt_label() -> String {
    "dirt".into()
}

/// How a rule answers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum ReplyKind {
    /// Succeed.
    #[default]
    Succeed,
    /// Fail (abort) with `reason`/`code`/`error`.
    Fail,
    /// Never end on its own: run until canceled.
    Hang,
}

/// The kind of navigation failure.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum NavFailure {
    /// The navigation stack failed while driving (`code`, `reason`).
    #[default]
    Failed,
    /// No path to the goal.
    Unreachable,
    /// The goal is in an obstacle.
    Blocked,
    /// The goal was rejected.
    Rejected,
    /// The navigation server is gone (the behaviours abort).
    ServerLost,
}

/// A rectangle, map frame: `min` and `max` corners `[x, y]`.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Region {
    /// Lower-left corner.
    pub min: [f64; 2],
    /// Upper-right corner.
    pub max: [f64; 2],
}

impl Region {
    /// Whether (`x`, `y`) lies inside (borders included).
    pub fn contains(&self, x: f64, y: f64) -> bool {
        x >= self.min[0] && x <= self.max[0] && y >= self.min[1] && y <= self.max[1]
    }
}

/// One rule of an action's script: what it matches (all given conditions) and the reply.
#[derive(Debug, Clone, PartialEq, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Rule {
    /// Navigation only: the goal's purpose (`room_entry`, `inspection`, `tool_wagon`,
    /// `dirt_approach`, `verify`, `return`), as the behaviours announce it on their `goal`
    /// event right before sending the goal.
    #[serde(default)]
    pub purpose: Option<GoalPurpose>,
    /// Navigation and cleaning: the goal lies in this room of the mission's room plan.
    #[serde(default)]
    pub room: Option<u32>,
    /// The goal lies in this rectangle.
    #[serde(default)]
    pub region: Option<Region>,
    /// The n-th goal of this action (1 = the first), counting every goal.
    #[serde(default)]
    pub call: Option<usize>,
    /// Tool changes only: the tool asked for.
    #[serde(default)]
    pub tool: Option<String>,
    /// The rule answers at most this many goals, then lets them pass to the next rules.
    #[serde(default)]
    pub times: Option<usize>,
    /// The answer (`succeed`).
    #[serde(default)]
    pub reply: ReplyKind,
    /// Navigation failures only: which kind (`failed`).
    #[serde(default)]
    pub error: Option<NavFailure>,
    /// Failures: the reason given.
    #[serde(default)]
    pub reason: Option<String>,
    /// Navigation `failed` only: the backend error code (1).
    #[serde(default)]
    pub code: Option<u16>,
    /// The answer comes after this many simulated seconds (a preempt cancels the wait).
    #[serde(default)]
    pub after_s: Option<f64>,
}

/// Switching detection on or off.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Switch {
    /// Switching on.
    On,
    /// Switching off.
    Off,
}

/// A rule for the detector: matching switches fail.
#[derive(Debug, Clone, PartialEq, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct DetectorRule {
    /// Only switching on, or off.
    #[serde(default)]
    pub switch: Option<Switch>,
    /// The n-th switch (1 = the first).
    #[serde(default)]
    pub call: Option<usize>,
    /// At most this many switches fail.
    #[serde(default)]
    pub times: Option<usize>,
    /// The reason given.
    #[serde(default)]
    pub reason: Option<String>,
}

/// The frame a detection's pose is given in.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Frame {
    /// The map frame.
    #[default]
    Map,
    /// The robot's frame at the moment of the detection (x forward, y left).
    Robot,
}

/// A detection to inject, once, when its condition first holds while detection is on.
#[derive(Debug, Clone, PartialEq, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Injection {
    /// The label (`dirt`, `marker/…`).
    pub label: String,
    /// The pose `[x, y]` or `[x, y, yaw]` in `frame`.
    pub pose: Vec<f64>,
    /// The frame of `pose` (`map`).
    #[serde(default)]
    pub frame: Frame,
    /// Height, metres (0).
    #[serde(default)]
    pub z: f64,
    /// When the robot stops within `within_m` of this point `[x, y]`.
    #[serde(default)]
    pub near: Option<[f64; 2]>,
    /// The distance for `near`, metres (1.0).
    #[serde(default)]
    pub within_m: Option<f64>,
    /// At this simulated time, seconds (lost if detection is off then, as with a camera).
    #[serde(default)]
    pub at_s: Option<f64>,
    /// Inject again every time the condition holds (default once).
    #[serde(default)]
    pub repeat: bool,
}

/// What an intervention does.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, JsonSchema)]
#[serde(rename_all = "snake_case")]
pub enum Act {
    /// Stop the whole mission (as a second Ctrl-C or the viewer's "Stop (preempt)" does).
    Preempt,
    /// Cancel the active state (as a first Ctrl-C or the viewer's "Cancel state" does): the
    /// mission follows its `preempted` transition.
    CancelState,
    /// Cancel the robot actions in flight, as the robot's own stack would: the mission sees
    /// them fail and goes on.
    SoftCancel,
}

/// A preempt, a cancel of the active state or a soft cancel of the robot's actions.
#[derive(Debug, Clone, PartialEq, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct Intervention {
    /// What to do.
    #[serde(rename = "do")]
    pub act: Act,
    /// At this simulated time, seconds.
    #[serde(default)]
    pub at_s: Option<f64>,
    /// When a state whose path ends with this is entered (e.g. `CLEAN_DIRT/CLEAN`).
    #[serde(default)]
    pub on_enter: Option<String>,
    /// When the behaviours report this domain event (e.g. `dirt_found`, `room_entered`).
    #[serde(default)]
    pub on_event: Option<String>,
    /// On the n-th such enter or event (1).
    #[serde(default)]
    pub nth: Option<usize>,
    /// This many simulated seconds after the trigger (0).
    #[serde(default)]
    pub after_s: Option<f64>,
}
