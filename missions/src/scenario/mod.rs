//! Scenario files: the world of the mock robot (`--nav mock`) and how its actions answer.
//!
//! A scenario gives the map (a file or a small inline grid), the start pose, the tool wagon,
//! markers and dirt the robot sees when it stops close by, per action (navigate, change tool,
//! clean, switch detection) an ordered list of rules that match a goal and give a reply, the
//! detections to inject, and preempts or soft cancels at a time or on an event. The format is
//! [`format::ScenarioFile`] (`roomtour schema --scenario`); problems are reported as
//! `FILE:LINE:COLUMN: error: …` like mission files, all at once.
//!
//! [`load`] reads a file (following `extends:`), [`Scenario::from_node`] an inline scenario of
//! a test file; [`script::Scripted::install`] puts a scenario on a [`MockRobot`].
//!
//! [`MockRobot`]: roomtour_adapters::mock::MockRobot

pub mod format;
pub mod script;
mod validate;

use std::path::{Path, PathBuf};
use std::sync::Arc;

use roomtour_behaviors::map::{LoadOptions, load_map};
use roomtour_robot::Pose2D;
use roomtour_robot::grid::{Cell, OccupancyGrid};

use crate::mission::diagnostic::{Diagnostic, Diagnostics, Loc};
use crate::mission::yaml::{self, Node, NodeDeserializer};
pub use format::ScenarioFile;
pub(crate) use validate::loc;

/// Default cell size of an inline map, metres.
pub const INLINE_RESOLUTION_M: f64 = 0.1;
/// Default simulated-time limit of a run, seconds (ten hours).
pub const DEFAULT_MAX_SIM_TIME_S: f64 = 36_000.0;
/// Deepest chain of `extends:` followed.
pub const MAX_EXTENDS: usize = 8;

/// A scenario read and checked: its fields (bases merged in) and its map, if it names one.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// The fields, after `extends:`.
    pub spec: ScenarioFile,
    /// The map, when the scenario gives one.
    pub map: Option<OccupancyGrid>,
    /// Where the scenario came from (a file, or `FILE:LINE` of an inline scenario).
    pub origin: String,
}

impl Scenario {
    /// The start pose (the origin when not given).
    pub fn start(&self) -> Pose2D {
        match self.spec.start.as_deref() {
            Some([x, y]) => Pose2D::new(*x, *y, 0.0),
            Some([x, y, yaw]) => Pose2D::new(*x, *y, *yaw),
            _ => Pose2D::default(),
        }
    }

    /// The simulated-time limit, seconds.
    pub fn max_sim_time_s(&self) -> f64 {
        self.spec.max_sim_time_s.unwrap_or(DEFAULT_MAX_SIM_TIME_S)
    }

    /// A scenario written inline (in a test file): `node` is its mapping, `dir` the directory
    /// relative paths start from.
    pub fn from_node(node: &Node, dir: &Path) -> Result<Self, Diagnostics> {
        let origin = format!("{}:{}", node.loc.file, node.loc.line);
        let (spec, map) = read_node(node, dir, false, 0)?;
        Ok(Self { spec, map, origin })
    }
}

/// Reads the scenario file at `path`, following `extends:`.
pub fn load(path: &Path) -> Result<Scenario, Diagnostics> {
    let (spec, map) = read_file(path, 0)?;
    Ok(Scenario {
        spec,
        map,
        origin: path.display().to_string(),
    })
}

fn one(d: Diagnostic) -> Diagnostics {
    Diagnostics(vec![d])
}

/// Parses a YAML file into a located tree (size limits as for mission files).
pub fn parse_file(path: &Path) -> Result<Node, Diagnostics> {
    let name: Arc<str> = path.display().to_string().into();
    let text = std::fs::read_to_string(path).map_err(|e| {
        one(Diagnostic::new(
            Loc::file_start(name.clone()),
            format!("cannot read the file: {e}"),
        ))
    })?;
    yaml::parse(&text, &name).map_err(one)
}

fn read_file(
    path: &Path,
    depth: usize,
) -> Result<(ScenarioFile, Option<OccupancyGrid>), Diagnostics> {
    let node = parse_file(path)?;
    let dir = path.parent().unwrap_or(Path::new("."));
    read_node(&node, dir, true, depth)
}

fn read_node(
    node: &Node,
    dir: &Path,
    is_file: bool,
    depth: usize,
) -> Result<(ScenarioFile, Option<OccupancyGrid>), Diagnostics> {
    let spec: ScenarioFile = NodeDeserializer::read(node).map_err(|e| {
        one(Diagnostic::new(
            e.loc.clone().unwrap_or_else(|| node.loc.clone()),
            format!("scenario: {}", e.message),
        ))
    })?;
    let mut problems = validate::check(node, &spec, is_file);
    // A map whose fields are wrong is not built (its error would repeat theirs).
    let map = match spec.map.as_ref().filter(|_| problems.is_empty()) {
        Some(m) => match make_map(node, m, dir) {
            Ok(grid) => Some(grid),
            Err(d) => {
                problems.push(d);
                None
            }
        },
        None => None,
    };
    if !problems.is_empty() {
        problems.sort();
        return Err(problems);
    }
    let Some(base) = spec.extends.clone() else {
        return Ok((spec, map));
    };
    let at = validate::loc(node, &["extends"]);
    if depth >= MAX_EXTENDS {
        return Err(one(Diagnostic::new(
            at,
            format!("`extends` chains deeper than {MAX_EXTENDS} files (a cycle?)"),
        )));
    }
    let base_path = dir.join(&base);
    let (base_spec, base_map) = read_file(&base_path, depth + 1).map_err(|mut d| {
        d.push(Diagnostic::new(
            at,
            format!("in the scenario `{base}` this one extends"),
        ));
        d
    })?;
    Ok((merge(base_spec, spec), map.or(base_map)))
}

/// `over`'s fields replace `base`'s.
fn merge(base: ScenarioFile, over: ScenarioFile) -> ScenarioFile {
    macro_rules! pick {
        ($($f:ident),*) => { ScenarioFile { $($f: over.$f.or(base.$f)),* } };
    }
    pick!(
        version,
        extends,
        description,
        map,
        start,
        seed,
        speed_m_s,
        tool_change_s,
        clean_s,
        sight_m,
        clean_radius_m,
        wagon,
        markers,
        dirt,
        navigate,
        change_tool,
        clean,
        detector,
        map_fails,
        detections,
        interventions,
        max_sim_time_s
    )
}

/// The map a scenario names: a file relative to `dir`, or the inline grid.
fn make_map(node: &Node, spec: &format::MapSpec, dir: &Path) -> Result<OccupancyGrid, Diagnostic> {
    if let Some(file) = &spec.file {
        let path: PathBuf = dir.join(file);
        return load_map(&path, &LoadOptions::default()).map_err(|e| {
            Diagnostic::new(
                validate::loc(node, &["map", "file"]),
                format!("map: cannot load `{}`: {e}", path.display()),
            )
        });
    }
    let rows = spec.rows.as_deref().unwrap_or_default();
    let width = rows.first().map_or(0, |r| r.chars().count());
    let mut cells = Vec::with_capacity(width * rows.len());
    for row in rows {
        for c in row.chars() {
            cells.push(match c {
                '#' => Cell::Occupied,
                '?' => Cell::Unknown,
                _ => Cell::Free,
            });
        }
    }
    let [ox, oy] = spec.origin.unwrap_or([0.0, 0.0]);
    OccupancyGrid::from_cells(
        width,
        rows.len(),
        cells,
        spec.resolution.unwrap_or(INLINE_RESOLUTION_M),
        Pose2D::new(ox, oy, 0.0),
    )
    .map_err(|e| Diagnostic::new(validate::loc(node, &["map"]), format!("map: {e}")))
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;

    fn inline(text: &str) -> Result<Scenario, Diagnostics> {
        let node = yaml::parse(text, &"s.yaml".into()).unwrap();
        Scenario::from_node(&node, Path::new("."))
    }

    #[test]
    fn inline_grid_and_start() {
        let s =
            inline("map: {rows: ['####', '#..#', '####'], resolution: 0.5}\nstart: [1, 0.75]\n")
                .unwrap();
        let map = s.map.clone().unwrap();
        assert_eq!((map.width(), map.height()), (4, 3));
        assert!(map.is_free(1, 1) && !map.is_free(0, 0));
        assert_eq!(s.start(), Pose2D::new(1.0, 0.75, 0.0));
    }

    #[test]
    fn bad_fields_are_located() {
        let e = inline("navigate:\n  - {purpose: inspektion}\n").unwrap_err();
        let d = &e.0[0];
        assert_eq!((d.loc.line, d.loc.column), (2, 15), "{d}");
        let e = inline("change_tool:\n  - {purpose: inspection, reply: fail}\n").unwrap_err();
        assert_eq!(e.0[0].loc.line, 2, "{}", e.0[0]);
        assert!(e.0[0].message.contains("purpose"), "{}", e.0[0]);
        let e = inline("map: {rows: ['###', '#.']}\n").unwrap_err();
        assert!(e.0[0].message.contains("row 2"), "{}", e.0[0]);
    }

    #[test]
    fn extends_replaces_fields() {
        let dir = std::env::temp_dir().join(format!("roomtour-scenario-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(
            dir.join("base.yaml"),
            "version: 1\nstart: [1, 2]\nseed: 4\nnavigate: [{reply: fail}]\n",
        )
        .unwrap();
        std::fs::write(
            dir.join("case.yaml"),
            "version: 1\nextends: base.yaml\nseed: 5\n",
        )
        .unwrap();
        let s = load(&dir.join("case.yaml")).unwrap();
        assert_eq!(s.spec.seed, Some(5));
        assert_eq!(s.start(), Pose2D::new(1.0, 2.0, 0.0));
        assert_eq!(s.spec.navigate.as_ref().map(Vec::len), Some(1));
        std::fs::write(dir.join("loop.yaml"), "version: 1\nextends: loop.yaml\n").unwrap();
        let e = load(&dir.join("loop.yaml")).unwrap_err();
        assert!(e.to_string().contains("deeper"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
