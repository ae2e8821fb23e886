//! The simulated world: what lies on the map (dirt, fiducial markers, the tool wagon), what
//! appears later (blocked areas), how often things fail, the robot's build, and the seed.
//! Read from a YAML world file ([`World::load`]) or built in code; see the README section
//! "The simulator" for the format.

use std::path::Path;

use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use roomtour_core::input;
use roomtour_robot::grid::OccupancyGrid;
use roomtour_robot::{CameraModel, Pose2D};
use serde::{Deserialize, Serialize};
use thiserror::Error;

use super::floor::Floor;

/// World files larger than this are refused before parsing (a world is a few kilobytes).
pub const MAX_WORLD_FILE_BYTES: u64 = 16 * 1024 * 1024;
/// Most dirt spots, markers or blocked areas a world may hold (bounds memory and per-step work).
pub const MAX_WORLD_OBJECTS: usize = 100_000;
/// Most robots a simulated fleet may have.
pub const MAX_FLEET_ROBOTS: usize = 16;
/// Longest marker label or tool name, characters.
pub const MAX_NAME_CHARS: usize = 128;

/// Why a world could not be read or is not valid.
#[derive(Debug, Clone, Error, PartialEq)]
pub enum WorldError {
    /// The file could not be read.
    #[error("{file}: cannot read world file: {message}")]
    Read {
        /// The world file.
        file: String,
        /// The I/O error.
        message: String,
    },
    /// The YAML does not parse into a world (the message carries line and column).
    #[error("{file}: {message}")]
    Parse {
        /// The world file (`<string>` when parsed from text).
        file: String,
        /// What the parser said, with its location.
        message: String,
    },
    /// A field holds a value that makes no sense.
    #[error("{file}{}: {field}: {message}", at(*line, *column))]
    Invalid {
        /// The world file (`<string>` when parsed from text).
        file: String,
        /// 1-based line of the value, when the text is known.
        line: Option<u64>,
        /// 1-based column of the value, when the text is known.
        column: Option<u64>,
        /// The field's path, e.g. `dirt[3].x` or `failures.navigation`.
        field: String,
        /// What is wrong and what was expected.
        message: String,
    },
}

/// The index of a default robot name (`r1` is 0), `None` for other names.
pub fn robot_number(name: &str) -> Option<usize> {
    let n: usize = name.strip_prefix('r')?.parse().ok()?;
    (1..=MAX_FLEET_ROBOTS).contains(&n).then(|| n - 1)
}

/// `:LINE:COLUMN` when known.
fn at(line: Option<u64>, column: Option<u64>) -> String {
    match (line, column) {
        (Some(l), Some(c)) => format!(":{l}:{c}"),
        (Some(l), None) => format!(":{l}"),
        _ => String::new(),
    }
}

/// A dirt spot on the floor.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DirtSpot {
    /// Map-frame x, m.
    pub x: f64,
    /// Map-frame y, m.
    pub y: f64,
    /// Radius of the spot, m (cleaning must cover its centre).
    #[serde(default = "default_dirt_radius")]
    pub radius: f64,
}

fn default_dirt_radius() -> f64 {
    0.05
}

/// A labelled fiducial marker (e.g. on a wall or a door frame).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Marker {
    /// The label detections carry, e.g. `marker/7`.
    pub label: String,
    /// Map-frame x, m.
    pub x: f64,
    /// Map-frame y, m.
    pub y: f64,
    /// Height above the floor, m.
    #[serde(default = "default_marker_z")]
    pub z: f64,
    /// Direction the marker faces, rad.
    #[serde(default)]
    pub yaw: f64,
}

/// Height of a marker above the floor when a world or scenario file gives none, metres.
pub const DEFAULT_MARKER_Z_M: f64 = 0.5;

/// Serde's default for a marker's `z`.
pub fn default_marker_z() -> f64 {
    DEFAULT_MARKER_Z_M
}

/// The tool wagon: where tools are changed, and which tools it carries.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Wagon {
    /// Map-frame x, m.
    pub x: f64,
    /// Map-frame y, m.
    pub y: f64,
    /// Heading of the wagon, rad.
    #[serde(default)]
    pub yaw: f64,
    /// Tool names on the wagon.
    #[serde(default = "default_tools")]
    pub tools: Vec<String>,
}

fn default_tools() -> Vec<String> {
    vec!["vacuum".to_string()]
}

impl Wagon {
    /// The wagon's pose.
    pub fn pose(&self) -> Pose2D {
        Pose2D::new(self.x, self.y, self.yaw)
    }
}

/// An axis-aligned rectangle of the map that becomes an obstacle at `at_s` simulated seconds
/// (and stays until `until_s`, if given).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BlockedArea {
    /// Simulated time at which the area is blocked, s.
    #[serde(default)]
    pub at_s: f64,
    /// Simulated time at which it is free again, s (never when absent).
    #[serde(default)]
    pub until_s: Option<f64>,
    /// Lower-left corner `[x, y]`, m.
    pub min: [f64; 2],
    /// Upper-right corner `[x, y]`, m.
    pub max: [f64; 2],
}

impl BlockedArea {
    /// Whether the area is blocked at simulated time `t`.
    pub fn active_at(&self, t: f64) -> bool {
        t >= self.at_s && self.until_s.is_none_or(|u| t < u)
    }

    /// Whether map-frame point (`x`, `y`) lies inside.
    pub fn contains(&self, x: f64, y: f64) -> bool {
        x >= self.min[0] && x <= self.max[0] && y >= self.min[1] && y <= self.max[1]
    }
}

/// Probabilities (0–1) that an action fails, drawn once per goal from the seeded generator,
/// and the loss of a fleet's robot.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Failures {
    /// A navigation goal is aborted part-way (`NavError::Failed`).
    #[serde(default)]
    pub navigation: f64,
    /// A tool change fails.
    #[serde(default)]
    pub tool_change: f64,
    /// A cleaning action fails and leaves the dirt.
    #[serde(default)]
    pub cleaning: f64,
    /// A dirt spot or marker in view is missed in one camera frame.
    #[serde(default)]
    pub detection_miss: f64,
    /// A robot of a simulated fleet drops out (taken out of the building) at a given time.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robot_loss: Option<RobotLoss>,
}

/// `failures.robot_loss`: which robot of the fleet drops out, and when.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobotLoss {
    /// The robot's name (`robots[].name`, or `r1`, `r2`... for `--robots N`).
    pub robot: String,
    /// Simulated time of the loss, s.
    pub at_s: f64,
}

/// One robot of a simulated fleet (`robots:` in a world file); the rest of its build is
/// `robot:`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FleetRobotSpec {
    /// The robot's name in reports and logs.
    pub name: String,
    /// Where it starts; when absent, a free spot near the world's start (see
    /// [`super::Fleet::new`]).
    #[serde(default)]
    pub start: Option<StartPose>,
    /// Its camera, when it differs from `robot.camera`.
    #[serde(default)]
    pub camera: Option<CameraConfig>,
}

/// The names of the robots a fleet of `count` robots gets when the world names none.
pub fn default_robot_name(index: usize) -> String {
    format!("r{}", index + 1)
}

/// The simulated camera: the robot's [`CameraModel`] (range, field of view, mount, height) plus
/// what only the simulator has. In a world file its fields sit side by side under
/// `robot.camera` (`range_m`, `fov_deg`, `mount`, `height_m`, `noise_m`, `frame_rate_hz`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(from = "CameraFile", into = "CameraFile")]
pub struct CameraConfig {
    /// What the camera sees: range, field of view, mount and height (defaults there).
    pub model: CameraModel,
    /// Standard deviation of the position noise of a detection, m.
    pub noise_m: f64,
    /// Camera frames per simulated second while the robot stands still (cleaning, changing a
    /// tool); while driving it also takes a frame every `robot.step_m` / `robot.step_rad`.
    pub frame_rate_hz: f64,
}

impl Default for CameraConfig {
    fn default() -> Self {
        Self {
            model: CameraModel::default(),
            noise_m: 0.03,
            frame_rate_hz: 2.0,
        }
    }
}

/// `robot.camera` as written in a world file: the model's fields and the simulator's, flat.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
struct CameraFile {
    range_m: f64,
    fov_deg: f64,
    mount: Pose2D,
    height_m: f64,
    noise_m: f64,
    frame_rate_hz: f64,
}

impl Default for CameraFile {
    fn default() -> Self {
        CameraConfig::default().into()
    }
}

impl From<CameraFile> for CameraConfig {
    fn from(f: CameraFile) -> Self {
        Self {
            model: CameraModel {
                range_m: f.range_m,
                fov_deg: f.fov_deg,
                mount: f.mount,
                height_m: f.height_m,
            },
            noise_m: f.noise_m,
            frame_rate_hz: f.frame_rate_hz,
        }
    }
}

impl From<CameraConfig> for CameraFile {
    fn from(c: CameraConfig) -> Self {
        let m = c.model;
        Self {
            range_m: m.range_m,
            fov_deg: m.fov_deg,
            mount: m.mount,
            height_m: m.height_m,
            noise_m: c.noise_m,
            frame_rate_hz: c.frame_rate_hz,
        }
    }
}

/// The simulated robot's build and timings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RobotConfig {
    /// Footprint radius, m: the map is inflated by this much for planning.
    pub radius_m: f64,
    /// Top driving speed, m/s.
    pub max_linear_m_s: f64,
    /// Top turning speed, rad/s.
    pub max_angular_rad_s: f64,
    /// Longest straight move between two simulation steps (camera frames, feedback), m.
    pub step_m: f64,
    /// Largest turn between two simulation steps, rad.
    pub step_rad: f64,
    /// How long a tool change takes, s.
    pub tool_change_s: f64,
    /// Farthest the robot may be from the wagon to change tools, m.
    pub wagon_reach_m: f64,
    /// How long one cleaning action takes, s.
    pub clean_s: f64,
    /// Radius of the floor disc one cleaning action cleans around its goal, m.
    pub clean_radius_m: f64,
    /// Farthest the cleaning goal may be from the robot, m.
    pub clean_reach_m: f64,
    /// The tool that cleans (any mounted tool when absent).
    pub cleaning_tool: Option<String>,
    /// The tool mounted at the start.
    pub initial_tool: Option<String>,
    /// The camera.
    pub camera: CameraConfig,
}

impl Default for RobotConfig {
    fn default() -> Self {
        Self {
            radius_m: roomtour_robot::DEFAULT_ROBOT_RADIUS_M,
            max_linear_m_s: 0.5,
            max_angular_rad_s: 1.0,
            step_m: 0.25,
            step_rad: 0.35,
            tool_change_s: 20.0,
            wagon_reach_m: 1.0,
            clean_s: 10.0,
            clean_radius_m: 0.3,
            clean_reach_m: 1.0,
            cleaning_tool: None,
            initial_tool: None,
            camera: CameraConfig::default(),
        }
    }
}

/// Where the robot starts (heading optional in the file).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StartPose {
    /// Map-frame x, m.
    pub x: f64,
    /// Map-frame y, m.
    pub y: f64,
    /// Heading, rad.
    #[serde(default)]
    pub yaw: f64,
}

impl StartPose {
    /// As a pose.
    pub fn pose(&self) -> Pose2D {
        Pose2D::new(self.x, self.y, self.yaw)
    }
}

/// Everything the simulator puts on the map.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct World {
    /// Seed of every random draw (noise, failures, scattering).
    #[serde(default)]
    pub seed: u64,
    /// Where the robot starts; when absent, the free spot nearest the map centre.
    #[serde(default)]
    pub start: Option<StartPose>,
    /// Dirt spots.
    #[serde(default)]
    pub dirt: Vec<DirtSpot>,
    /// Fiducial markers.
    #[serde(default)]
    pub markers: Vec<Marker>,
    /// The tool wagon (no tool changes possible without one).
    #[serde(default)]
    pub wagon: Option<Wagon>,
    /// Areas that become obstacles at given times.
    #[serde(default)]
    pub blocked: Vec<BlockedArea>,
    /// Failure probabilities.
    #[serde(default)]
    pub failures: Failures,
    /// The robot's build, speeds, timings and camera.
    #[serde(default)]
    pub robot: RobotConfig,
    /// The robots of a simulated fleet (`roomtour run --robots N` without this: `r1`..`rN`).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub robots: Vec<FleetRobotSpec>,
}

impl World {
    /// Reads and checks a world file (a regular file of at most [`MAX_WORLD_FILE_BYTES`]).
    pub fn load(path: &Path) -> Result<Self, WorldError> {
        let file = path.display().to_string();
        let text = input::read_text(path, MAX_WORLD_FILE_BYTES, "a world file").map_err(|e| {
            WorldError::Read {
                file: file.clone(),
                message: match &e {
                    input::ReadError::Io { source, .. } => source.to_string(),
                    // The path is already named up front.
                    other => other.to_string().replacen(&format!("{file}: "), "", 1),
                },
            }
        })?;
        Self::parse(&text, &file)
    }

    /// Parses and checks world YAML; `file` names the source in errors, which carry the
    /// line and column of the offending value.
    pub fn parse(text: &str, file: &str) -> Result<Self, WorldError> {
        let world: World = serde_saphyr::from_str(text).map_err(|e| WorldError::Parse {
            file: file.to_string(),
            // Without the snippet: the file's lines are not echoed.
            message: e.without_snippet().to_string(),
        })?;
        world.validate().map_err(|(field, message)| {
            let at = super::locate::locate(text, &field);
            WorldError::Invalid {
                file: file.to_string(),
                line: at.map(|a| a.0),
                column: at.map(|a| a.1),
                field,
                message,
            }
        })?;
        Ok(world)
    }

    /// Checks what can be checked without the map: every number against its range in
    /// [`roomtour_core::limits`], names free of control characters; the error names the field.
    pub fn validate(&self) -> Result<(), (String, String)> {
        use roomtour_core::limits::{
            ACTION_S, ANGLE_RAD, ANGULAR_SPEED_RAD_S, COORDINATE_M, DIRT_RADIUS_M, FRAME_RATE_HZ,
            HEIGHT_M, LINEAR_SPEED_M_S, NOISE_M, PROBABILITY, REACH_M, ROBOT_SIZE_M, SIM_TIME_S,
            STEP_M, STEP_RAD,
        };
        let mut check = Check::default();
        for (name, len) in [
            ("dirt", self.dirt.len()),
            ("markers", self.markers.len()),
            ("blocked", self.blocked.len()),
        ] {
            if len > MAX_WORLD_OBJECTS {
                return Err((
                    name.to_string(),
                    format!("{len} entries, at most {MAX_WORLD_OBJECTS} allowed"),
                ));
            }
        }
        if let Some(s) = &self.start {
            check.range("start.x", s.x, &COORDINATE_M);
            check.range("start.y", s.y, &COORDINATE_M);
            check.range("start.yaw", s.yaw, &ANGLE_RAD);
        }
        for (i, d) in self.dirt.iter().enumerate() {
            check.range(&format!("dirt[{i}].x"), d.x, &COORDINATE_M);
            check.range(&format!("dirt[{i}].y"), d.y, &COORDINATE_M);
            check.range(&format!("dirt[{i}].radius"), d.radius, &DIRT_RADIUS_M);
        }
        for (i, m) in self.markers.iter().enumerate() {
            check.name(&format!("markers[{i}].label"), &m.label);
            check.range(&format!("markers[{i}].x"), m.x, &COORDINATE_M);
            check.range(&format!("markers[{i}].y"), m.y, &COORDINATE_M);
            check.range(&format!("markers[{i}].z"), m.z, &HEIGHT_M);
            check.range(&format!("markers[{i}].yaw"), m.yaw, &ANGLE_RAD);
        }
        if let Some(w) = &self.wagon {
            check.range("wagon.x", w.x, &COORDINATE_M);
            check.range("wagon.y", w.y, &COORDINATE_M);
            check.range("wagon.yaw", w.yaw, &ANGLE_RAD);
            if w.tools.is_empty() {
                check.fail("wagon.tools", "the wagon must carry at least one tool");
            }
            for (i, t) in w.tools.iter().enumerate() {
                check.name(&format!("wagon.tools[{i}]"), t);
            }
        }
        for (i, b) in self.blocked.iter().enumerate() {
            check.range(&format!("blocked[{i}].at_s"), b.at_s, &SIM_TIME_S);
            if let Some(u) = b.until_s {
                check.range(&format!("blocked[{i}].until_s"), u, &SIM_TIME_S);
                if u <= b.at_s {
                    check.fail(
                        &format!("blocked[{i}].until_s"),
                        &format!("{u} must be later than at_s ({})", b.at_s),
                    );
                }
            }
            for k in 0..2 {
                check.range(&format!("blocked[{i}].min[{k}]"), b.min[k], &COORDINATE_M);
                check.range(&format!("blocked[{i}].max[{k}]"), b.max[k], &COORDINATE_M);
                if b.max[k] < b.min[k] {
                    check.fail(
                        &format!("blocked[{i}].max[{k}]"),
                        &format!("{} is smaller than min[{k}] ({})", b.max[k], b.min[k]),
                    );
                }
            }
        }
        if self.robots.len() > MAX_FLEET_ROBOTS {
            return Err((
                "robots".to_string(),
                format!(
                    "{} robots, at most {MAX_FLEET_ROBOTS} allowed",
                    self.robots.len()
                ),
            ));
        }
        for (i, r) in self.robots.iter().enumerate() {
            check.name(&format!("robots[{i}].name"), &r.name);
            if self.robots[..i].iter().any(|o| o.name == r.name) {
                check.fail(
                    &format!("robots[{i}].name"),
                    &format!("\"{}\" names two robots; names must be unique", r.name),
                );
            }
            if let Some(s) = &r.start {
                check.range(&format!("robots[{i}].start.x"), s.x, &COORDINATE_M);
                check.range(&format!("robots[{i}].start.y"), s.y, &COORDINATE_M);
                check.range(&format!("robots[{i}].start.yaw"), s.yaw, &ANGLE_RAD);
            }
            if let Some(c) = &r.camera {
                for (field, message) in c.model.problems() {
                    check.fail(&format!("robots[{i}].camera.{field}"), &message);
                }
                check.range(&format!("robots[{i}].camera.noise_m"), c.noise_m, &NOISE_M);
                check.range(
                    &format!("robots[{i}].camera.frame_rate_hz"),
                    c.frame_rate_hz,
                    &FRAME_RATE_HZ,
                );
            }
        }
        let f = &self.failures;
        if let Some(loss) = &f.robot_loss {
            check.range("failures.robot_loss.at_s", loss.at_s, &SIM_TIME_S);
            check.name("failures.robot_loss.robot", &loss.robot);
            let known = if self.robots.is_empty() {
                robot_number(&loss.robot).is_some()
            } else {
                self.robots.iter().any(|r| r.name == loss.robot)
            };
            if !known {
                let names: Vec<&str> = self.robots.iter().map(|r| r.name.as_str()).collect();
                check.fail(
                    "failures.robot_loss.robot",
                    &if names.is_empty() {
                        format!(
                            "\"{}\" is not a robot: without `robots:` the fleet's robots are r1, r2, ...",
                            input::excerpt(&loss.robot)
                        )
                    } else {
                        format!(
                            "\"{}\" is not a robot of `robots:` ({})",
                            input::excerpt(&loss.robot),
                            names.join(", ")
                        )
                    },
                );
            }
        }
        check.range("failures.navigation", f.navigation, &PROBABILITY);
        check.range("failures.tool_change", f.tool_change, &PROBABILITY);
        check.range("failures.cleaning", f.cleaning, &PROBABILITY);
        check.range("failures.detection_miss", f.detection_miss, &PROBABILITY);
        let r = &self.robot;
        check.range("robot.radius_m", r.radius_m, &ROBOT_SIZE_M);
        check.range("robot.max_linear_m_s", r.max_linear_m_s, &LINEAR_SPEED_M_S);
        check.range(
            "robot.max_angular_rad_s",
            r.max_angular_rad_s,
            &ANGULAR_SPEED_RAD_S,
        );
        check.range("robot.step_m", r.step_m, &STEP_M);
        check.range("robot.step_rad", r.step_rad, &STEP_RAD);
        check.range("robot.tool_change_s", r.tool_change_s, &ACTION_S);
        check.range("robot.wagon_reach_m", r.wagon_reach_m, &REACH_M);
        check.range("robot.clean_s", r.clean_s, &ACTION_S);
        check.range("robot.clean_radius_m", r.clean_radius_m, &ROBOT_SIZE_M);
        check.range("robot.clean_reach_m", r.clean_reach_m, &REACH_M);
        for (field, tool) in [
            ("robot.cleaning_tool", &r.cleaning_tool),
            ("robot.initial_tool", &r.initial_tool),
        ] {
            if let Some(t) = tool {
                check.name(field, t);
            }
        }
        let c = &r.camera;
        // The model's own ranges (roomtour_core::limits), then the simulator's.
        for (field, message) in c.model.problems() {
            check.fail(&format!("robot.camera.{field}"), &message);
        }
        check.range("robot.camera.noise_m", c.noise_m, &NOISE_M);
        check.range(
            "robot.camera.frame_rate_hz",
            c.frame_rate_hz,
            &FRAME_RATE_HZ,
        );
        check.result()
    }
}

impl World {
    /// Puts a tool wagon carrying `tools` into the world, for maps run without a world file:
    /// at `position` when the mission gives one, else on the reachable floor spot nearest the
    /// start that is at least [`DEFAULT_WAGON_MIN_DISTANCE_M`] from it, in plain sight of it,
    /// and can be approached
    /// from several sides at [`DEFAULT_WAGON_APPROACH_M`]. With `marker`, a fiducial marker of
    /// that label sits on the wagon (0.5 m up), so a mission that locates the wagon by its
    /// marker finds it. Returns the wagon's pose.
    pub fn add_default_wagon(
        &mut self,
        map: &OccupancyGrid,
        tools: Vec<String>,
        marker: Option<String>,
        position: Option<[f64; 2]>,
    ) -> Result<Pose2D, WorldError> {
        let invalid = |message: String| WorldError::Invalid {
            file: "<default tool wagon>".to_string(),
            line: None,
            column: None,
            field: "wagon".to_string(),
            message,
        };
        let (x, y) = match position {
            Some([x, y]) => (x, y),
            None => default_wagon_spot(map, self.start.map(|s| s.pose()), self.robot.radius_m)
                .ok_or_else(|| {
                    invalid(
                        "the reachable floor has no spot for a tool wagon near the start"
                            .to_string(),
                    )
                })?,
        };
        let wagon = Wagon {
            x,
            y,
            yaw: 0.0,
            tools,
        };
        let pose = wagon.pose();
        self.wagon = Some(wagon);
        if let Some(label) = marker {
            self.markers.retain(|m| m.label != label);
            self.markers.push(Marker {
                label,
                x,
                y,
                z: default_marker_z(),
                yaw: 0.0,
            });
        }
        Ok(pose)
    }

    /// Adds `n` dirt spots scattered over the floor the robot can reach (at least
    /// [`SCATTER_CLEARANCE_M`] from obstacles), drawn from the world's seed; what `--dirt N`
    /// does without a world file.
    pub fn scatter_dirt(&mut self, map: &OccupancyGrid, n: usize) -> Result<(), WorldError> {
        let invalid = |message: String| WorldError::Invalid {
            file: "<scattered dirt>".to_string(),
            line: None,
            column: None,
            field: "dirt".to_string(),
            message,
        };
        if self.dirt.len().saturating_add(n) > MAX_WORLD_OBJECTS {
            return Err(invalid(format!(
                "{n} more spots would exceed the {MAX_WORLD_OBJECTS} a world may hold"
            )));
        }
        let Some(floor) = Floor::compute(map, self.start.map(|s| s.pose()), self.robot.radius_m)
        else {
            return Err(invalid(
                "the map has no floor the robot can reach".to_string(),
            ));
        };
        let min_cells = (SCATTER_CLEARANCE_M / map.resolution()) as f32;
        let cells = map.cells();
        let near = super::floor::within(
            map.width(),
            map.height(),
            |i| !cells[i].is_free(),
            min_cells,
            true,
        );
        // Cell indices as u32 (the list may hold most of a large map); maps are far smaller
        // than 2^32 cells (the loader's cell limit).
        let mut candidates: Vec<u32> = (0..floor.floor.len())
            .filter(|&i| floor.floor.get(i) && !near.get(i))
            .filter_map(|i| u32::try_from(i).ok())
            .collect();
        drop(near);
        if candidates.len() < n {
            return Err(invalid(format!(
                "{n} spots asked for, but the reachable floor has only {} cells for them",
                candidates.len()
            )));
        }
        // A stream of its own, so scattering does not shift the simulation's draws.
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed ^ SCATTER_STREAM);
        let (chosen, _) = candidates.partial_shuffle(&mut rng, n);
        let res = map.resolution();
        for &i in chosen.iter() {
            let i = i as usize;
            let (col, row) = (i % map.width(), i / map.width());
            let (x, y) = map.cell_center(col, row);
            self.dirt.push(DirtSpot {
                x: x + rng.gen_range(-0.4..0.4) * res,
                y: y + rng.gen_range(-0.4..0.4) * res,
                radius: default_dirt_radius(),
            });
        }
        Ok(())
    }
}

/// Scattered dirt keeps at least this distance from obstacles, m.
pub const SCATTER_CLEARANCE_M: f64 = 0.1;

/// The default tool wagon stands at least this far from the start, m (not under the robot).
pub const DEFAULT_WAGON_MIN_DISTANCE_M: f64 = 1.0;
/// From this far the default wagon must be reachable on several sides, m: `ChangeTool`
/// approaches the wagon from 0.7 m by default.
pub const DEFAULT_WAGON_APPROACH_M: f64 = 0.7;
/// Of 16 directions around the default wagon, at least this many must give a reachable pose
/// at [`DEFAULT_WAGON_APPROACH_M`].
const DEFAULT_WAGON_FREE_SIDES: usize = 4;

/// Mixed into the seed for scattering.
const SCATTER_STREAM: u64 = 0x5ca7_7e12_d127_0000;

/// The spot for a default tool wagon (see [`World::add_default_wagon`]): the reachable cell
/// nearest the start (straight-line) that is far enough from it, in plain sight of it (free
/// cells all the way) and has enough reachable approach poses around it.
fn default_wagon_spot(
    map: &OccupancyGrid,
    start: Option<Pose2D>,
    radius_m: f64,
) -> Option<(f64, f64)> {
    let passable = super::floor::passable_mask(map, radius_m);
    let start_cell = match start {
        Some(p) => map.cell_at(p.x, p.y)?,
        None => super::floor::default_start(map, &passable)?,
    };
    let max_steps = (4.0 * radius_m / map.resolution()).ceil() as usize + 4;
    let entry =
        *super::floor::escape_route(map, |i| passable.get(i), start_cell, max_steps)?.last()?;
    let reachable =
        super::floor::reachable_from(map.width(), map.height(), |i| passable.get(i), entry);
    let (sx, sy) = start.map_or_else(
        || map.cell_center(start_cell.0, start_cell.1),
        |p| (p.x, p.y),
    );
    let reachable_at = |x: f64, y: f64| {
        map.cell_at(x, y)
            .is_some_and(|(c, r)| reachable.get(map.index(c, r)))
    };
    let mut candidates: Vec<(f64, usize)> = (0..reachable.len())
        .filter(|&i| reachable.get(i))
        .map(|i| {
            let (x, y) = map.cell_center(i % map.width(), i / map.width());
            ((x - sx).hypot(y - sy), i)
        })
        .filter(|(d, _)| *d >= DEFAULT_WAGON_MIN_DISTANCE_M)
        .collect();
    candidates.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    // In plain sight of the start: a mission that locates the wagon by its marker sees it from
    // the start's room.
    let in_sight = |x: f64, y: f64| {
        let steps = ((x - sx).hypot(y - sy) / (0.5 * map.resolution())).ceil() as usize;
        (0..=steps).all(|k| {
            let t = k as f64 / steps.max(1) as f64;
            map.cell_at(sx + t * (x - sx), sy + t * (y - sy))
                .and_then(|(c, r)| map.get(c, r))
                .is_some_and(|cell| cell.is_free())
        })
    };
    candidates.into_iter().find_map(|(_, i)| {
        let (x, y) = map.cell_center(i % map.width(), i / map.width());
        if !in_sight(x, y) {
            return None;
        }
        let sides = (0..16)
            .filter(|k| {
                let a = std::f64::consts::TAU * f64::from(*k) / 16.0;
                reachable_at(
                    x + DEFAULT_WAGON_APPROACH_M * a.cos(),
                    y + DEFAULT_WAGON_APPROACH_M * a.sin(),
                )
            })
            .count();
        (sides >= DEFAULT_WAGON_FREE_SIDES).then_some((x, y))
    })
}

/// Collects the first invalid field.
#[derive(Default)]
struct Check {
    first: Option<(String, String)>,
}

impl Check {
    fn fail(&mut self, field: &str, message: &str) {
        if self.first.is_none() {
            self.first = Some((field.to_string(), message.to_string()));
        }
    }

    fn range(&mut self, field: &str, v: f64, range: &roomtour_core::limits::Range) {
        if let Err(e) = range.check(v) {
            self.fail(field, &e.to_string());
        }
    }

    /// A label or tool name: not blank, no control characters (it reaches terminals,
    /// traces and the viewer), at most [`MAX_NAME_CHARS`] characters.
    fn name(&mut self, field: &str, v: &str) {
        if v.trim().is_empty() {
            self.fail(field, "must not be empty");
        } else if let Some(c) = input::control_char(v) {
            self.fail(
                field,
                &format!(
                    "\"{}\" holds the control character {}",
                    input::excerpt(v),
                    c.escape_default()
                ),
            );
        } else if v.chars().count() > MAX_NAME_CHARS {
            self.fail(
                field,
                &format!(
                    "\"{}\" is longer than {MAX_NAME_CHARS} characters",
                    input::excerpt(v)
                ),
            );
        }
    }

    fn result(self) -> Result<(), (String, String)> {
        self.first.map_or(Ok(()), Err)
    }
}
