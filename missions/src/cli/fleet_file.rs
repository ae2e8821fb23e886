//! Fleet files (`roomtour fleet FLEET.yaml`): the robots of a fleet (names, ROS 2 namespaces,
//! starts, per-robot goal parameters), the map they share and the mission each one runs on its
//! share of the rooms. Everything is checked before anything moves; every problem is reported
//! at once as `FILE:LINE:COLUMN: message`, like mission files.
//!
//! ```yaml
//! version: 1
//! map: maps/office.yaml          # relative to this file
//! mission: inspect-rooms.yaml    # a file of each robot's `roomtour serve --missions` folder
//! missions: ../missions          # the same folder here, where the mission is checked
//! robots:
//!   - name: r1                   # namespace /r1 unless given
//!     start: [0.5, 2.0]          # else the robot's amcl_pose
//!     parameters: {seed: 1}
//!   - {name: r2, namespace: /fleet/r2}
//! ```

use std::path::{Path, PathBuf};
use std::sync::Arc;

use roomtour_behaviors::map::{LoadOptions, load_map};
use roomtour_behaviors::segmentation::Method;
use roomtour_core::limits;
use roomtour_robot::grid::OccupancyGrid;
use serde::Deserialize;

use super::serve_goal::{MissionSource, Parameters};
use crate::mission::catalog;
use crate::mission::diagnostic::{Diagnostic, Diagnostics, Loc};
use crate::mission::load::load_with;
use crate::mission::yaml::{self, Node, NodeDeserializer};

/// The fleet file format version this roomtour reads.
pub const VERSION: u32 = 1;
/// Most robots one fleet file may name.
pub const MAX_ROBOTS: usize = 64;
/// The robots' driving speed assumed for allocation when the file gives none, m/s.
pub const DEFAULT_SPEED_MPS: f64 = 0.5;
/// Goal parameters the fleet sets itself (a robot's `parameters` may not).
const FLEET_PARAMETERS: [&str; 2] = ["rooms", "map_checksum"];

/// The file as written.
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct FleetSpec {
    version: u32,
    map: String,
    mission: String,
    #[serde(default)]
    missions: Option<String>,
    #[serde(default)]
    method: Option<String>,
    #[serde(default)]
    speed_mps: Option<f64>,
    #[serde(default)]
    work_s_per_m2: Option<f64>,
    robots: Vec<RobotSpec>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RobotSpec {
    name: String,
    #[serde(default)]
    namespace: Option<String>,
    #[serde(default)]
    start: Option<[f64; 2]>,
    #[serde(default)]
    parameters: Option<serde_json::Map<String, serde_json::Value>>,
}

/// A fleet file read and checked.
#[derive(Debug, Clone)]
pub struct Fleet {
    /// The map the robots share (loaded).
    pub map: OccupancyGrid,
    /// Its path.
    pub map_path: PathBuf,
    /// The mission as goals name it: a file of each robot's missions folder.
    pub mission: String,
    /// The same file here (checked before anything is sent).
    pub mission_path: PathBuf,
    /// The segmentation method (the one the mission's `AnalyzeMap` uses; the rooms checksum
    /// tells a mismatch).
    pub method: Method,
    /// Driving speed for allocation, m/s.
    pub speed_mps: f64,
    /// Work time per m² of room floor for allocation, s/m².
    pub work_s_per_m2: f64,
    /// The robots, in file order.
    pub robots: Vec<FleetRobot>,
}

/// One robot of the fleet.
#[derive(Debug, Clone, PartialEq)]
pub struct FleetRobot {
    /// Its name (reports, log lines).
    pub name: String,
    /// Its ROS 2 namespace: its `roomtour serve` and Nav2 live there.
    pub namespace: String,
    /// Where it starts `[x, y]`; `None`: its `amcl_pose`.
    pub start: Option<[f64; 2]>,
    /// Goal parameters of its missions (`seed`, `camera`), checked as `serve` checks them.
    pub parameters: serde_json::Map<String, serde_json::Value>,
}

/// Whether `name` is a ROS name token: letters, digits and `_`, not starting with a digit.
fn is_token(name: &str) -> bool {
    let mut chars = name.chars();
    matches!(chars.next(), Some(c) if c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
}

/// Whether `ns` is an absolute ROS namespace (`/a/b`).
fn is_namespace(ns: &str) -> bool {
    ns.strip_prefix('/')
        .is_some_and(|rest| rest.split('/').all(is_token))
}

/// The node at `path` (keys and sequence indices) under `node`, or `node` itself.
fn at<'a>(node: &'a Node, path: &[&str]) -> &'a Node {
    let mut n = node;
    for step in path {
        let next = match step.parse::<usize>() {
            Ok(i) => n.as_seq().and_then(|s| s.get(i)),
            Err(_) => n.get(step),
        };
        match next {
            Some(x) => n = x,
            None => break,
        }
    }
    n
}

/// `rel` relative to the folder of `file`.
fn beside(file: &Path, rel: &str) -> PathBuf {
    let p = Path::new(rel);
    if p.is_absolute() {
        p.to_path_buf()
    } else {
        file.parent().unwrap_or(Path::new(".")).join(p)
    }
}

/// Reads and checks the fleet file at `path`: every problem, located.
pub fn load(path: &Path) -> Result<Fleet, Diagnostics> {
    let name: Arc<str> = Arc::from(path.display().to_string());
    let one = |d: Diagnostic| Diagnostics(vec![d]);
    let text = std::fs::read_to_string(path).map_err(|e| {
        one(Diagnostic::new(
            Loc::file_start(name.clone()),
            format!("cannot read the fleet file: {e}"),
        ))
    })?;
    let node = yaml::parse(&text, &name).map_err(one)?;
    let spec: FleetSpec = NodeDeserializer::read(&node).map_err(|e| {
        one(Diagnostic::new(
            e.loc.clone().unwrap_or_else(|| node.loc.clone()),
            format!("fleet: {}", e.message),
        ))
    })?;
    let mut problems = Diagnostics::default();
    let mut bad = |p: &[&str], message: String| {
        problems.push(Diagnostic::new(at(&node, p).loc.clone(), message));
    };
    if spec.version != VERSION {
        bad(
            &["version"],
            format!("version {}; expected {VERSION}", spec.version),
        );
    }
    let method = match spec.method.as_deref().map(str::parse::<Method>) {
        None => Method::default(),
        Some(Ok(m)) => m,
        Some(Err(e)) => {
            bad(&["method"], format!("method: {e}"));
            Method::default()
        }
    };
    let speed_mps = spec.speed_mps.unwrap_or(DEFAULT_SPEED_MPS);
    if !(speed_mps.is_finite() && speed_mps > 0.0) {
        bad(
            &["speed_mps"],
            format!("speed_mps {speed_mps}; expected a speed > 0 m/s"),
        );
    }
    let work_s_per_m2 = spec
        .work_s_per_m2
        .unwrap_or(roomtour_behaviors::fleet::DEFAULT_WORK_S_PER_M2);
    if !(work_s_per_m2.is_finite() && work_s_per_m2 >= 0.0) {
        bad(
            &["work_s_per_m2"],
            format!("work_s_per_m2 {work_s_per_m2}; expected seconds per m² >= 0"),
        );
    }
    if spec.robots.is_empty() {
        bad(
            &["robots"],
            "robots: empty; expected at least one robot".into(),
        );
    }
    if spec.robots.len() > MAX_ROBOTS {
        bad(
            &["robots"],
            format!(
                "robots: {} robots; a fleet file may name at most {MAX_ROBOTS}",
                spec.robots.len()
            ),
        );
    }
    let mut robots: Vec<FleetRobot> = Vec::with_capacity(spec.robots.len());
    for (i, r) in spec.robots.into_iter().enumerate() {
        let idx = i.to_string();
        let here = |field: &'static str| ["robots", idx.as_str(), field];
        if !is_token(&r.name) {
            bad(
                &here("name"),
                format!(
                    "robots[{i}].name {:?}: expected letters, digits and _ (not starting with a digit)",
                    r.name
                ),
            );
        } else if robots.iter().any(|o| o.name == r.name) {
            bad(
                &here("name"),
                format!("robots[{i}].name {:?}: another robot has this name", r.name),
            );
        }
        // A namespace made of a bad name is that name's problem, said once.
        let derived = r.namespace.is_none();
        let namespace = r.namespace.unwrap_or_else(|| format!("/{}", r.name));
        if derived && !is_token(&r.name) {
        } else if !is_namespace(&namespace) {
            bad(
                &here("namespace"),
                format!(
                    "robots[{i}].namespace {namespace:?}: expected an absolute ROS namespace such as /r1"
                ),
            );
        } else if robots.iter().any(|o| o.namespace == namespace) {
            bad(
                &here("namespace"),
                format!("robots[{i}].namespace {namespace:?}: another robot uses it"),
            );
        }
        if let Some([x, y]) = r.start
            && !(limits::COORDINATE_M.contains(x) && limits::COORDINATE_M.contains(y))
        {
            bad(
                &here("start"),
                format!("robots[{i}].start [{x}, {y}]: expected finite map coordinates in metres"),
            );
        }
        let parameters = r.parameters.unwrap_or_default();
        if let Some(k) = parameters
            .keys()
            .find(|k| FLEET_PARAMETERS.contains(&k.as_str()))
        {
            bad(
                &here("parameters"),
                format!(
                    "robots[{i}].parameters.{k}: the fleet sets {} itself",
                    FLEET_PARAMETERS.join(" and ")
                ),
            );
        } else if let Err(e) =
            Parameters::parse(&serde_json::Value::Object(parameters.clone()).to_string())
        {
            bad(
                &here("parameters"),
                format!("robots[{i}].{}: {}", e.field, e.message),
            );
        }
        robots.push(FleetRobot {
            name: r.name,
            namespace,
            start: r.start,
            parameters,
        });
    }
    let map_path = beside(path, &spec.map);
    let map = match load_map(&map_path, &LoadOptions::default()) {
        Ok(m) => Some(m),
        Err(e) => {
            bad(&["map"], format!("map {}: {e}", map_path.display()));
            None
        }
    };
    let missions_dir = beside(path, spec.missions.as_deref().unwrap_or("."));
    // Named as serve names it, so what passes here passes there.
    let mission_path = match MissionSource::of(&spec.mission, &missions_dir) {
        Ok(MissionSource::File(p)) => Some(p),
        Ok(MissionSource::Text(_)) => {
            bad(
                &["mission"],
                "mission: expected a mission file name, not YAML text".into(),
            );
            None
        }
        Err(e) => {
            bad(&["mission"], e.to_string());
            None
        }
    };
    if let Some(file) = &mission_path {
        // The mission is checked here, offline, as `roomtour check` does; its own problems
        // point into the mission file.
        let registry = catalog::standard();
        let env = catalog::offline_env();
        if let Err(d) = load_with(file, &[], &registry, &env, None) {
            problems.0.extend(d.0);
        }
    }
    if !problems.is_empty() {
        problems.sort();
        return Err(problems);
    }
    match (map, mission_path) {
        (Some(map), Some(mission_path)) => Ok(Fleet {
            map,
            map_path,
            mission: spec.mission.trim().to_string(),
            mission_path,
            method,
            speed_mps,
            work_s_per_m2,
            robots,
        }),
        // Both are Some when no problem was recorded.
        _ => Err(one(Diagnostic::new(
            node.loc.clone(),
            "fleet: map or mission missing",
        ))),
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn names_and_namespaces_are_ros_names() {
        assert!(is_token("r1") && is_token("_x") && !is_token("1r") && !is_token("a-b"));
        assert!(is_namespace("/r1") && is_namespace("/fleet/r_2"));
        assert!(!is_namespace("r1") && !is_namespace("/") && !is_namespace("/a//b"));
    }
}
