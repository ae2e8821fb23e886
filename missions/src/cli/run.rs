//! `roomtour run MISSION`: load a mission, run it against the simulator (default), the mock or
//! ROS 2, show progress, and write the report, trace, picture and journal.
//!
//! The run is split so that other front ends (the live viewer) can hook in: [`prepare`] makes
//! a [`Session`] (backend, mission, journal, initial userdata), [`Session::spawn`] starts the
//! executor and returns its handle (events, preempt, pause), and [`Session::finish`] turns the
//! final userdata into the report.

use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};
use std::time::Instant;

use roomtour_adapters::mock::MockRobot;
use roomtour_adapters::sim::{MAX_WORLD_OBJECTS, SimConfig, SimSpeed, Simulator, World};
use roomtour_behaviors::fleet::selection::RoomSelection;
use roomtour_behaviors::map::{LoadOptions, load_map, load_map_bytes};
use roomtour_behaviors::mission::{DirtLedger, RoomLedger};
use roomtour_behaviors::states::MissionSettings;
use roomtour_core::input::excerpt;
use roomtour_core::limits::{MAX_MISSION_CELLS, PROBABILITY};
use roomtour_core::{EventKind, ExecutionHandle, Executor, StateMachine, Userdata};
use roomtour_robot::CameraModel;
use roomtour_robot::grid::OccupancyGrid;

use super::CliError;
use super::common::RunInputs;
use crate::mission::build::BuiltMission;
use crate::mission::catalog;
use crate::mission::load::load_with;
use crate::output::journal::{self, Header, Journal, Recovered};
use crate::output::report::{
    DirtStatus, FOUND_RADIUS_M, Report, RoomStatus, SimReport, count_found,
};
use crate::scenario::Scenario;
use crate::scenario::script::Scripted;

/// The built-in default building (map) shipped with roomtour.
pub const DEFAULT_MAP: &str = "default-building.yaml (built in)";
/// The default building's map YAML, built into the binary so the default run works anywhere.
const DEFAULT_MAP_YAML: &str = include_str!("../../maps/default-building.yaml");
/// The default building's map image.
const DEFAULT_MAP_IMAGE: &[u8] = include_bytes!("../../maps/default-building.pgm");
/// The default building's world file, built in.
const DEFAULT_WORLD_YAML: &str = include_str!("../../worlds/default-building.yaml");
/// The simulator world of the default building.
pub const DEFAULT_WORLD: &str = "default-building world (built in)";
/// Dirt spots scattered on a map given without a world.
pub const DEFAULT_DIRT: usize = 20;

/// Where the robot is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Nav {
    /// The built-in 2D simulator.
    Sim,
    /// A scripted mock whose every action succeeds at once (for scripted tests).
    Mock,
    /// A ROS 2 robot running Nav2.
    Ros2,
}

/// Arguments of `roomtour run`.
#[derive(Debug, Clone, clap::Args)]
pub struct Args {
    /// The mission file.
    pub mission: PathBuf,
    /// A directory `include:` may also resolve into (besides the mission's own); repeatable.
    #[arg(long = "include-path", value_name = "DIR")]
    pub include_path: Vec<PathBuf>,
    /// The map (ROS map_server YAML, PGM or PNG); default: the built-in default building.
    #[arg(long)]
    pub map: Option<PathBuf>,
    /// The simulator's world file (dirt, markers, tool wagon, failures); default: the default
    /// building's world with the default map, none otherwise.
    #[arg(long)]
    pub world: Option<PathBuf>,
    /// Scatter N dirt spots on free cells (replaces the world's dirt).
    #[arg(long)]
    pub dirt: Option<usize>,
    /// The robot backend.
    #[arg(long, value_enum, default_value = "sim")]
    pub nav: Nav,
    /// Seed of the simulator and of the behaviours' random choices.
    #[arg(long)]
    pub seed: Option<u64>,
    /// With `--nav mock` or `--nav ros2`: the robot's camera, which inspection plans with and
    /// the live coverage grid marks with, as FIELD=VALUE pairs changing the default camera.
    #[arg(long, value_name = "FIELD=VALUE,...", long_help = camera_help())]
    pub camera: Option<CameraModel>,
    /// With `--nav mock`: the scenario file (map, start, wagon, markers, dirt, scripted
    /// replies, injected detections, preempts); see `roomtour schema --scenario`.
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// Simulated time: `max` (as fast as possible, the default) or a factor of real time.
    #[arg(long)]
    pub speed: Option<SimSpeed>,
    /// Probability that a navigation goal fails part-way in the simulator (0..1).
    #[arg(long)]
    pub nav_failure_rate: Option<f64>,
    /// Write the mission report (JSON) here.
    #[arg(long)]
    pub report: Option<PathBuf>,
    /// Write every executor event (JSON lines) here.
    #[arg(long)]
    pub trace: Option<PathBuf>,
    /// Draw the map, rooms, path and dirt to this PNG.
    #[arg(long)]
    pub picture: Option<PathBuf>,
    /// Journal the mission's progress in this directory (synced after every finished room and
    /// cleaned spot).
    #[arg(long)]
    pub journal: Option<PathBuf>,
    /// Go on from the journal in `--journal DIR` instead of starting afresh.
    #[arg(long, requires = "journal")]
    pub resume: bool,
    /// Print only the summary (no progress, no log lines).
    #[arg(long, short)]
    pub quiet: bool,
    /// Run N simulated robots in one world, each with its own instance of the mission, the
    /// rooms split among them (the world's `robots:` names them instead).
    #[arg(long, value_name = "N")]
    pub robots: Option<usize>,
    /// Visit only these rooms: ids of the map's segmentation (as `roomtour segment` numbers
    /// them), comma-separated, e.g. `3,7,9`; the others are left alone.
    #[arg(long, value_name = "ID,...", value_delimiter = ',')]
    pub rooms: Option<Vec<u32>>,
    /// Refuse to run unless the map's rooms checksum (grid and segmentation method, as
    /// `roomtour fleet --check` prints it) is this one: the rooms are the ones meant.
    #[arg(long, value_name = "SUM")]
    pub map_checksum: Option<String>,
    /// The live viewer (`--viewer [ADDR]`, `--viewer-token TOKEN`).
    #[command(flatten)]
    pub viewer: super::view::RunViewerArgs,
    /// The ROS 2 robot (`--nav ros2`): domain, namespace, timeout, detection topics.
    #[command(flatten, next_help_heading = "ROS 2 (--nav ros2)")]
    pub ros2: super::run_ros2::Ros2Args,
}

/// `--camera`'s long help: the fields and the default camera's values.
fn camera_help() -> String {
    let d = CameraModel::default();
    format!(
        "With `--nav mock` or `--nav ros2`: the robot's camera, which inspection plans with and \
         the live coverage grid marks with, as comma-separated FIELD=VALUE pairs changing the \
         default camera (range_m={}, fov_deg={}, mount.x={}, mount.y={}, mount.yaw={} rad, \
         height_m={}), e.g. `--camera range_m=4,fov_deg=70`. The simulator's camera is its \
         world's robot.camera.",
        d.range_m, d.fov_deg, d.mount.x, d.mount.y, d.mount.yaw, d.height_m
    )
}

/// The robot the mission runs against.
pub enum Backend {
    /// The simulator (ground truth for the report).
    Sim(Simulator),
    /// The mock, with the scenario scripting it (if any).
    Mock(MockRobot, Option<Box<Scenario>>),
    /// A ROS 2 robot running Nav2.
    Ros2(super::run_ros2::Ros2Backend),
}

/// A mission ready to start.
pub struct Session {
    /// The arguments it was made from.
    pub args: Args,
    /// The backend.
    pub backend: Backend,
    /// The static map.
    pub map: Arc<OccupancyGrid>,
    /// The built mission.
    pub mission: BuiltMission,
    /// What a resumed journal recorded.
    pub recovered: Option<Recovered>,
}

fn input(e: impl std::fmt::Display) -> CliError {
    CliError::Input(e.to_string())
}

pub(super) fn load_world(args: &Args, map: &OccupancyGrid) -> Result<World, CliError> {
    let builtin = args.world.is_none() && args.map.is_none();
    let path = args.world.clone();
    let mut world = match &path {
        Some(p) => World::load(p).map_err(input)?,
        None if builtin => World::parse(DEFAULT_WORLD_YAML, DEFAULT_WORLD).map_err(input)?,
        None => World::default(),
    };
    let scatter = match (args.dirt, path.is_some() || builtin) {
        (Some(n), _) => Some(n),
        (None, false) => Some(DEFAULT_DIRT),
        (None, true) => None,
    };
    if let Some(n) = scatter {
        if let Some(seed) = args.seed {
            world.seed = seed;
        }
        world.dirt.clear();
        world.scatter_dirt(map, n).map_err(input)?;
    }
    if path.is_none() && !builtin {
        add_default_wagon(args, map, &mut world)?;
    }
    if let Some(rate) = args.nav_failure_rate {
        world.failures.navigation = rate;
    }
    Ok(world)
}

/// A map given without a world gets the tool wagon the mission asks for (its tools, its
/// marker, its position if it gives one; see [`World::add_default_wagon`]), so that a mission
/// that changes tools runs on any map. A mission that does not load gets none: loading it
/// later reports why.
fn add_default_wagon(args: &Args, map: &OccupancyGrid, world: &mut World) -> Result<(), CliError> {
    let Ok(file) = crate::mission::parse::load_file_with(&args.mission, &args.include_path) else {
        return Ok(());
    };
    let needs = crate::mission::wagon::WagonNeeds::of(&file);
    if needs.any() {
        let tools = needs.tools.join(", ");
        let at = world
            .add_default_wagon(map, needs.tools, needs.marker, needs.position)
            .map_err(input)?;
        if !args.quiet {
            eprintln!(
                "no world file: the tool wagon ({tools}) stands at ({:.2}, {:.2})",
                at.x, at.y
            );
        }
    }
    Ok(())
}

/// Loads everything `run` needs; any problem is invalid input (exit status 2). For `--nav
/// ros2`, connect first ([`super::run_ros2::connect`]) and use [`prepare_with`].
pub fn prepare(args: &Args) -> Result<Session, CliError> {
    prepare_with(args, None)
}

/// [`prepare`] with the ROS 2 robot already connected (`--nav ros2`).
///
/// Every input is checked before the journal is touched: options and output paths first,
/// then the map (its size from the image header before anything is allocated), the world,
/// the journal to resume (read only, its checksums compared with this run's), the mission;
/// only then is the journal opened for writing ([`Journal::open`]).
pub fn prepare_with(
    args: &Args,
    mut ros2: Option<super::run_ros2::Connection>,
) -> Result<Session, CliError> {
    check_options(args)?;
    check_outputs(args)?;
    let map_options = LoadOptions {
        max_cells: MAX_MISSION_CELLS,
        ..LoadOptions::default()
    };
    let scenario = match (&args.scenario, args.nav) {
        (Some(path), Nav::Mock) => Some(crate::scenario::load(path).map_err(|d| {
            for p in d.iter() {
                eprintln!("{p}");
            }
            CliError::Input(format!(
                "{}: invalid scenario; nothing was run",
                path.display()
            ))
        })?),
        (Some(_), _) => {
            return Err(CliError::Input(
                "--scenario scripts the mock: use it with --nav mock".into(),
            ));
        }
        (None, _) => None,
    };
    let scenario_map = scenario.as_ref().and_then(|s| s.map.clone());
    let map = match (&ros2, &args.map, scenario_map) {
        (Some(c), _, _) => Ok(c.map.clone()),
        (None, Some(path), _) => load_map(path, &map_options),
        (None, None, Some(m)) => Ok(m),
        (None, None, None) => load_map_bytes(
            Path::new(DEFAULT_MAP),
            DEFAULT_MAP_YAML,
            DEFAULT_MAP_IMAGE,
            &map_options,
        ),
    }
    .map_err(input)?;
    let cells = map.width().saturating_mul(map.height()) as u64;
    if cells > MAX_MISSION_CELLS {
        return Err(CliError::Input(format!(
            "the map has {} x {} cells, more than the {MAX_MISSION_CELLS} cells a mission may run on",
            map.width(),
            map.height()
        )));
    }
    let world = match args.nav {
        // A scenario is the mock's world.
        Nav::Mock if scenario.is_some() => Some(World::default()),
        Nav::Sim | Nav::Mock => Some(load_world(args, &map)?),
        Nav::Ros2 => None,
    };
    let map_sum = map_checksum(&map);
    let world_sum = match &world {
        Some(w) => journal::checksum(serde_json::to_vec(w).map_err(input)?),
        None => "none".to_string(),
    };
    let (journal, recovered) = match (&args.journal, args.resume) {
        (Some(dir), true) => {
            let (j, r) = Journal::pending_resume(dir).map_err(input)?;
            (Some(j), Some(r))
        }
        (Some(dir), false) => (Some(Journal::pending(dir).map_err(input)?), None),
        (None, _) => (None, None),
    };
    // The map and world are checked now, before the journal changes the world.
    if let (Some(j), Some(r)) = (&journal, &recovered)
        && let Some(found) = &r.header
    {
        let partial = Header::new(found.mission.clone(), map_sum.clone(), world_sum.clone());
        partial.check(j.path(), Some(found)).map_err(input)?;
    }
    let seed = args
        .seed
        .or(scenario.as_ref().and_then(|s| s.spec.seed))
        .unwrap_or(0);
    if let Some(camera) = &args.camera {
        if args.nav == Nav::Sim {
            return Err(CliError::Input(
                "--camera is for --nav mock and --nav ros2: the simulator's camera is its world's robot.camera".into(),
            ));
        }
        if let Some(message) = camera.range_cells_problem(map.resolution()) {
            return Err(CliError::Input(format!("--camera range_m: {message}")));
        }
    }
    // The live inflated map the robot feeds, if it does (ROS 2 costmaps).
    let mut live = None;
    let (backend, robot, radius, camera) = match (args.nav, world) {
        (Nav::Sim, Some(mut world)) => {
            if let Some(r) = &recovered {
                forget_cleaned_dirt(&mut world, r);
            }
            let radius = world.robot.radius_m;
            let camera = world.robot.camera.model;
            let sim = Simulator::new(
                map.clone(),
                world,
                SimConfig {
                    speed: args.speed.unwrap_or_default(),
                    seed: args.seed,
                },
            )
            .map_err(|e| match (&e, &args.world) {
                (roomtour_adapters::sim::SimError::World { .. }, Some(w)) => {
                    CliError::Input(format!("{}: {e}", w.display()))
                }
                _ => input(e),
            })?;
            let robot = sim.robot();
            (Backend::Sim(sim), robot, radius, camera)
        }
        (Nav::Mock, Some(world)) => {
            // The mock starts where the scenario, else the world, says (else at the origin).
            let start = match &scenario {
                Some(sc) => sc.start(),
                None => world.start.map(|s| s.pose()).unwrap_or_default(),
            };
            let mock = MockRobot::at(map.clone(), start);
            let robot = mock.robot();
            let defaults = MissionSettings::default();
            (
                Backend::Mock(mock, scenario.map(Box::new)),
                robot,
                defaults.robot_radius_m,
                args.camera.unwrap_or(defaults.camera),
            )
        }
        _ => {
            let Some(c) = ros2.take() else {
                return Err(CliError::Input(
                    "--nav ros2: connect to the robot first (run_ros2::connect)".into(),
                ));
            };
            let defaults = MissionSettings::default();
            live = Some(c.live_map(defaults.robot_radius_m)?);
            (
                Backend::Ros2(c.backend),
                c.robot,
                defaults.robot_radius_m,
                args.camera.unwrap_or(defaults.camera),
            )
        }
    };
    let settings = MissionSettings {
        robot_radius_m: radius,
        seed,
        camera,
    };
    let env = match live {
        // The costmaps feed the same inflated map the behaviours check goals against.
        Some(inflated) => catalog::env_with_maps(robot, settings, Arc::new(map.clone()), inflated),
        None => catalog::env_for(robot, settings),
    };
    env.mission.select_rooms(RoomSelection {
        rooms: args.rooms.clone(),
        map_checksum: args.map_checksum.clone(),
    });
    let sink = journal.map(|j| Arc::new(Mutex::new(j)));
    let registry = catalog::standard();
    let (_, mut mission) = load_with(
        &args.mission,
        &args.include_path,
        &registry,
        &env,
        sink.clone(),
    )
    .map_err(|d| super::invalid_mission(&args.mission, &d))?;
    let header = Header::new(mission_checksum(&mission)?, map_sum, world_sum);
    if let Some(r) = &recovered {
        if let Some(sink) = &sink {
            let j = sink
                .lock()
                .map_err(|_| CliError::Failed("journal: lock poisoned".into()))?;
            header.check(j.path(), r.header.as_ref()).map_err(input)?;
        }
        restore(&mut mission, r)?;
    }
    check_viewer_address(args)?;
    // Every input is valid: only now may the journal change on disk.
    if let Some(sink) = &sink {
        sink.lock()
            .map_err(|_| CliError::Failed("journal: lock poisoned".into()))?
            .open(&header)
            .map_err(input)?;
    }
    Ok(Session {
        args: args.clone(),
        backend,
        map: Arc::new(map),
        mission,
        recovered,
    })
}

/// Checks the options that need no file: ranges the parser cannot express.
pub(super) fn check_options(args: &Args) -> Result<(), CliError> {
    if let Some(rate) = args.nav_failure_rate
        && !PROBABILITY.contains(rate)
    {
        return Err(CliError::Input(format!(
            "--nav-failure-rate {rate}: expected a probability between 0 and 1"
        )));
    }
    if let Some(n) = args.dirt
        && n > MAX_WORLD_OBJECTS
    {
        return Err(CliError::Input(format!(
            "--dirt {n}: at most {MAX_WORLD_OBJECTS} spots"
        )));
    }
    Ok(())
}

/// Checks that `--report`, `--picture` and `--trace` can be written, before the mission
/// runs: the folder exists and takes a new file, the path is not a folder.
pub(super) fn check_outputs(args: &Args) -> Result<(), CliError> {
    for (flag, path) in [
        ("--report", &args.report),
        ("--picture", &args.picture),
        ("--trace", &args.trace),
    ] {
        let Some(path) = path else { continue };
        let bad = |why: String| CliError::Input(format!("{flag} {}: {why}", path.display()));
        if path.is_dir() {
            return Err(bad("is a directory".into()));
        }
        if let Ok(meta) = std::fs::metadata(path) {
            if !meta.is_file() {
                return Err(bad("is not a regular file".into()));
            }
            if meta.permissions().readonly() {
                return Err(bad("is read-only".into()));
            }
        }
        let parent = match path.parent() {
            Some(p) if !p.as_os_str().is_empty() => p,
            _ => Path::new("."),
        };
        if !parent.is_dir() {
            return Err(bad(format!(
                "the folder {} does not exist",
                parent.display()
            )));
        }
        // A probe file shows that the folder takes new files (permissions, read-only mounts).
        let probe = parent.join(format!(".roomtour-probe-{}", std::process::id()));
        match std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&probe)
        {
            Ok(_) => {
                let _ = std::fs::remove_file(&probe);
            }
            Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {}
            Err(e) => {
                return Err(bad(format!(
                    "cannot create files in {}: {e}",
                    parent.display()
                )));
            }
        }
    }
    Ok(())
}

/// Checks that the viewer's address can be listened on (an address of another machine, a
/// port in use), before the journal is opened; the viewer binds again when it starts.
fn check_viewer_address(args: &Args) -> Result<(), CliError> {
    let Some(addr) = args.viewer.viewer else {
        return Ok(());
    };
    std::net::TcpListener::bind(addr)
        .map(drop)
        .map_err(|e| CliError::Input(format!("--viewer {addr}: cannot listen there: {e}")))
}

/// The map's checksum for the journal: size, resolution, origin and every cell.
fn map_checksum(map: &OccupancyGrid) -> String {
    let o = map.origin();
    let head: Vec<u8> = [map.width() as u64, map.height() as u64]
        .into_iter()
        .chain([map.resolution(), o.x, o.y, o.yaw].map(f64::to_bits))
        .flat_map(u64::to_le_bytes)
        .collect();
    journal::checksum(head.into_iter().chain(map.cells().iter().map(|&c| c as u8)))
}

/// The mission's checksum for the journal: its name and structure (states, transitions,
/// outcomes, keys, parameters as the structure shows them).
fn mission_checksum(mission: &BuiltMission) -> Result<String, CliError> {
    let structure = roomtour_core::State::describe(&mission.root, &mission.name);
    let json = serde_json::to_vec(&structure)
        .map_err(|e| CliError::Failed(format!("cannot serialise the structure: {e}")))?;
    Ok(journal::checksum(json))
}

/// The simulated world of a resumed mission: the spots the journal says were cleaned are
/// gone already.
fn forget_cleaned_dirt(world: &mut World, recovered: &Recovered) {
    let Some(dirt) = recovered
        .values
        .get("dirt")
        .and_then(|v| serde_json::from_value::<DirtLedger>(v.clone()).ok())
    else {
        return;
    };
    let cleaned: Vec<(f64, f64)> = dirt
        .spots
        .iter()
        .filter(|s| s.status == roomtour_behaviors::mission::DirtStatus::Cleaned)
        .map(|s| (s.x, s.y))
        .collect();
    world.dirt.retain(|d| {
        !cleaned
            .iter()
            .any(|(x, y)| (d.x - x).hypot(d.y - y) <= FOUND_RADIUS_M)
    });
}

/// Puts the journaled values into the initial userdata, typed by the mission's keys.
fn restore(mission: &mut BuiltMission, recovered: &Recovered) -> Result<(), CliError> {
    for (key, value) in &recovered.values {
        let Some(spec) = mission.keys.iter().find(|k| k.name() == key) else {
            return Err(CliError::Input(format!(
                "the journal holds key `{}`, which this mission does not use: was it written by another mission?",
                excerpt(key)
            )));
        };
        mission
            .userdata
            .insert_json(spec, value.clone())
            .map_err(|e| CliError::Input(format!("journal: {}", excerpt(&e.to_string()))))?;
    }
    Ok(())
}

impl Session {
    /// Starts the mission on the current tokio runtime.
    pub fn spawn(&mut self) -> Result<ExecutionHandle<StateMachine>, CliError> {
        Ok(self.spawn_with_events(0)?.0)
    }

    /// Starts the mission with `receivers` event receivers subscribed before it starts (so
    /// they see every event, `started` included).
    pub fn spawn_with_events(
        &mut self,
        receivers: usize,
    ) -> Result<
        (
            ExecutionHandle<StateMachine>,
            Vec<roomtour_core::EventReceiver>,
        ),
        CliError,
    > {
        let root = std::mem::replace(
            &mut self.mission.root,
            // Never run: the real root is moved into the executor.
            placeholder_machine()?,
        );
        let mut executor = Executor::new(root)
            .with_name(self.mission.name.clone())
            .with_userdata(std::mem::take(&mut self.mission.userdata))
            .with_event_capacity(64 * 1024);
        // Events carry the simulated time they happened at: the same on every run of a seed.
        if let Backend::Sim(sim) = &self.backend {
            executor = executor.with_clock(sim.clock());
        }
        let events = (0..receivers).map(|_| executor.events()).collect();
        let scripted = match &self.backend {
            Backend::Mock(mock, Some(scenario)) => Some((
                Scripted::install(scenario, mock, executor.events()),
                executor.events(),
            )),
            _ => None,
        };
        let handle = executor
            .spawn()
            .map_err(|e| CliError::Input(format!("{}: {e}", self.args.mission.display())))?;
        if let Some((scripted, watch)) = scripted {
            scripted.intervene(handle.controller(), watch);
        }
        Ok((handle, events))
    }

    /// The report of the run that ended as `finished`, `wall_time_s` after it started: its
    /// outcome (`error` when a state failed, said on stderr) and why.
    pub fn final_report(
        &self,
        finished: &roomtour_core::Finished<StateMachine>,
        wall_time_s: f64,
    ) -> Report {
        let outcome = match &finished.outcome {
            Ok(o) => o.to_string(),
            Err(e) => {
                eprintln!("roomtour: the mission failed: {e}");
                "error".to_string()
            }
        };
        let reason = outcome_reason(finished);
        self.report(&outcome, reason, &finished.userdata, wall_time_s)
    }

    /// The report of a finished mission; `reason` is why it ended other than `succeeded`.
    pub fn report(
        &self,
        outcome: &str,
        reason: Option<String>,
        userdata: &Userdata,
        wall_time_s: f64,
    ) -> Report {
        let sim = match &self.backend {
            Backend::Sim(sim) => {
                let truth = sim.ground_truth();
                let r = sim.report();
                let dirt: DirtLedger = userdata
                    .get_ref::<DirtLedger>("dirt")
                    .cloned()
                    .unwrap_or_default();
                let true_spots: Vec<(f64, f64)> = truth.dirt.iter().map(|d| (d.x, d.y)).collect();
                let seen: Vec<(f64, f64)> = dirt.spots.iter().map(|s| (s.x, s.y)).collect();
                Some(SimReport {
                    dirt_total: u32::try_from(r.dirt_total).unwrap_or(u32::MAX),
                    dirt_found: count_found(&true_spots, &seen),
                    dirt_cleaned: u32::try_from(r.dirt_cleaned).unwrap_or(u32::MAX),
                    coverage: r.coverage,
                    path_length_m: r.path_length_m,
                    sim_time_s: r.sim_time_s,
                })
            }
            Backend::Mock(..) | Backend::Ros2(_) => None,
        };
        Report::from_userdata(outcome, reason, userdata, sim, wall_time_s)
    }
}

/// A one-state machine that stands in for the root once the executor owns it.
fn placeholder_machine() -> Result<StateMachine, CliError> {
    StateMachine::builder("none")
        .outcomes(["done"])
        .add(
            "NONE",
            roomtour_core::FnState::new(["done"], |_| Ok(roomtour_core::Outcome::from("done"))),
            [("done", "done")],
        )
        .build()
        .map_err(|e| CliError::Failed(e.to_string()))
}

/// Runs `roomtour run` with one robot (several: [`super::run_fleet`]; `main` picks).
pub fn run(args: &Args) -> Result<(), CliError> {
    // The mock runs on paused tokio time: scripted delays are simulated, not waited for (the
    // live viewer needs real time).
    let runtime = if args.nav == Nav::Mock && args.viewer.options().is_none() {
        tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .start_paused(true)
            .build()
    } else {
        tokio::runtime::Builder::new_multi_thread()
            .worker_threads(2)
            .enable_all()
            .build()
    }
    .map_err(|e| CliError::Failed(format!("cannot start the runtime: {e}")))?;
    runtime.block_on(run_async(args))
}

impl Args {
    /// The simulator-only options given, as spelled on the command line.
    fn sim_only_given(&self) -> Vec<&'static str> {
        [
            ("--world", self.world.is_some()),
            ("--dirt", self.dirt.is_some()),
            ("--nav-failure-rate", self.nav_failure_rate.is_some()),
            ("--speed", self.speed.is_some()),
        ]
        .into_iter()
        .filter_map(|(flag, given)| given.then_some(flag))
        .collect()
    }

    /// What the modules around `run` read of it.
    fn inputs<'a>(&'a self, sim_only: &'a [&'static str]) -> RunInputs<'a> {
        RunInputs {
            mission: &self.mission,
            map: self.map.as_deref(),
            sim_only,
        }
    }
}

async fn run_async(args: &Args) -> Result<(), CliError> {
    let started = Instant::now();
    // The viewer's options are checked before anything is opened or runs.
    if let Some(options) = args.viewer.options() {
        options
            .check(true)
            .map_err(|e| CliError::Input(e.to_string()))?;
    }
    let sim_only = args.sim_only_given();
    let inputs = args.inputs(&sim_only);
    let ros2 = match args.nav {
        Nav::Ros2 => Some(super::run_ros2::connect(&inputs, &args.ros2).await?),
        _ => None,
    };
    let mut session = prepare_with(args, ros2)?;
    if let Some(r) = &session.recovered {
        if r.dropped_torn_line {
            // Said even with --quiet: a line of the journal is being thrown away.
            eprintln!(
                "note: the journal's last line was cut off (the run was killed while writing it); it is dropped and that step is done again"
            );
        }
        if !args.quiet {
            eprintln!("resuming from {} journal entries", r.entries);
        }
    }
    let viewer_options = args.viewer.options();
    let ros2_status = matches!(session.backend, Backend::Ros2(_));
    let (handle, mut receivers) = session
        .spawn_with_events(1 + usize::from(viewer_options.is_some()) + usize::from(ros2_status))?;
    let events = receivers.remove(0);
    super::interrupt::on_ctrl_c(handle.controller());
    let status = match &session.backend {
        Backend::Ros2(b) => receivers
            .pop()
            .map(|rx| super::run_ros2::publish_status(b, rx, None)),
        _ => None,
    };
    let clock = match &session.backend {
        Backend::Sim(sim) => Some(sim.clock() as Arc<dyn roomtour_robot::Clock>),
        Backend::Mock(..) => None,
        Backend::Ros2(_) => Some(super::run_ros2::clock()),
    };
    let viewer = match (viewer_options, receivers.pop()) {
        (Some(options), Some(rx)) => {
            let live =
                super::view::start_live(options, &handle, rx, &session.map, clock.clone()).await;
            match live {
                Ok(v) => {
                    eprintln!("{}", v.banner());
                    Some(v)
                }
                Err(e) => {
                    handle.preempt();
                    return Err(e);
                }
            }
        }
        _ => None,
    };
    let trace = match &args.trace {
        Some(p) => match super::view::create_trace(p, &handle, &inputs, &session.map) {
            Ok(w) => Some(w),
            Err(e) => {
                handle.preempt();
                return Err(e);
            }
        },
        None => None,
    };
    let progress = tokio::spawn(follow(events, trace, clock, args.quiet));
    let finished = handle
        .await
        .map_err(|e| CliError::Failed(format!("mission aborted: {e}")))?;
    let follow_result = progress.await;
    if let Some(v) = viewer {
        v.finish().await;
    }
    if let Some(s) = status {
        s.finish().await;
    }
    let report = session.final_report(&finished, started.elapsed().as_secs_f64());
    let outcome = report.outcome.clone();
    let followed = match follow_result {
        Ok(Ok(f)) => f,
        Ok(Err(e)) => {
            eprintln!("roomtour: trace: {e}");
            Followed::default()
        }
        Err(_) => Followed::default(),
    };
    print_summary(&report, followed.returned.as_ref());
    if let Some(p) = &args.report {
        write_json(p, &report)?;
    }
    if let Some(p) = &args.picture {
        let sim = match &session.backend {
            Backend::Sim(s) => Some(s),
            Backend::Mock(..) | Backend::Ros2(_) => None,
        };
        crate::output::picture::draw(p, &session.map, &finished.userdata, sim)
            .map_err(|e| CliError::Failed(format!("picture {}: {e}", p.display())))?;
    }
    if let (Backend::Ros2(b), false) = (&session.backend, outcome == "succeeded") {
        b.explain_failure();
    }
    if outcome == "succeeded" {
        Ok(())
    } else {
        Err(CliError::Failed(match &report.outcome_reason {
            Some(reason) => format!("mission ended with outcome `{outcome}`: {reason}"),
            None => format!("mission ended with outcome `{outcome}`"),
        }))
    }
}

pub use crate::output::report::outcome_reason;

pub(super) fn write_json(path: &Path, report: &Report) -> Result<(), CliError> {
    let text = serde_json::to_string_pretty(report)
        .map_err(|e| CliError::Failed(format!("report: {e}")))?;
    std::fs::write(path, text + "\n")
        .map_err(|e| CliError::Failed(format!("cannot write report {}: {e}", path.display())))
}

/// Prints what a run did: outcome, rooms, dirt, each fleet robot (with several robots), the
/// simulator's ground truth, the return to the start (`returned`, when the mission returns).
pub(super) fn print_summary(r: &Report, returned: Option<&Result<(), String>>) {
    let inspected = r
        .rooms
        .iter()
        .filter(|x| x.status == RoomStatus::Inspected)
        .count();
    let mut others = String::new();
    for status in [
        RoomStatus::Unreachable,
        RoomStatus::Incomplete,
        RoomStatus::NotAttempted,
    ] {
        let ids: Vec<String> = r
            .rooms
            .iter()
            .filter(|x| x.status == status)
            .map(|x| x.id.to_string())
            .collect();
        if !ids.is_empty() {
            others.push_str(&format!(
                ", {}: {}",
                status.as_str().replace('_', " "),
                ids.join(", ")
            ));
        }
    }
    let cleaned = r
        .dirt
        .iter()
        .filter(|d| d.status == DirtStatus::Cleaned)
        .count();
    match &r.outcome_reason {
        Some(reason) => println!("mission outcome: {} ({reason})", r.outcome),
        None => println!("mission outcome: {}", r.outcome),
    }
    println!("rooms: {inspected} of {} inspected{others}", r.rooms.len());
    println!("dirt: {} spots found, {cleaned} cleaned", r.dirt.len());
    if let Some(f) = &r.fleet {
        for robot in &f.robots {
            println!(
                "  {}: {} rooms, path {:.1} m, busy {:.0} s, finished at {:.0} s ({})",
                robot.name,
                robot.rooms.len(),
                robot.path_length_m,
                robot.busy_s,
                robot.finish_s,
                robot.outcome
            );
        }
        println!(
            "fleet: makespan {:.0} s, {} reallocations, {} footprint overlaps",
            f.makespan_s,
            f.reallocations.len(),
            f.overlaps.unwrap_or(0)
        );
    }
    if let Some(s) = &r.sim {
        let whose = if r.fleet.is_some() {
            " (all robots)"
        } else {
            ""
        };
        println!(
            "simulator: {}/{} dirt found, {} cleaned, coverage {:.0} %, path {:.1} m{whose}, {:.0} s simulated",
            s.dirt_found,
            s.dirt_total,
            s.dirt_cleaned,
            s.coverage * 100.0,
            s.path_length_m,
            s.sim_time_s
        );
    }
    match returned {
        Some(Ok(())) => println!("return to the start: done"),
        Some(Err(reason)) => println!("return to the start: FAILED ({reason})"),
        None => {}
    }
    println!("wall time: {:.2} s", r.wall_time_s);
}

/// Follows the event stream: writes the trace, shows progress (a bar on a terminal, plain
/// log lines otherwise).
async fn follow(
    mut events: roomtour_core::EventReceiver,
    mut writer: Option<crate::viewer::TraceWriter<std::io::BufWriter<std::fs::File>>>,
    clock: Option<Arc<dyn roomtour_robot::Clock>>,
    quiet: bool,
) -> std::io::Result<Followed> {
    let mut followed = Followed::default();
    let tty = std::io::stderr().is_terminal();
    let mut rooms_done = 0usize;
    let mut rooms_total = 0usize;
    let mut dirt_cleaned = 0usize;
    let mut dirt_total = 0usize;
    while let Some(ev) = events.recv().await {
        if let Some(w) = &mut writer {
            w.write(&ev, clock.as_ref().map(|c| c.now()))?;
        }
        if let EventKind::Domain { name, data } = &ev.kind {
            match name.as_str() {
                "returned" => followed.returned = Some(Ok(())),
                "return_failed" => {
                    let reason = data["reason"].as_str().unwrap_or("unknown").to_string();
                    followed.returned = Some(Err(reason));
                }
                _ => {}
            }
        }
        if quiet {
            continue;
        }
        if let EventKind::Write { key, value, .. } = &ev.kind {
            match key.as_str() {
                "rooms" => {
                    if let Some(l) = value.read::<RoomLedger>() {
                        let done = l.done_count();
                        if done != rooms_done && !tty {
                            eprintln!("rooms done: {done}/{}", l.rooms.len());
                        }
                        rooms_done = done;
                        rooms_total = l.rooms.len();
                    }
                }
                "dirt" => {
                    if let Some(l) = value.read::<DirtLedger>() {
                        let cleaned = l.count(roomtour_behaviors::mission::DirtStatus::Cleaned);
                        if cleaned != dirt_cleaned && !tty {
                            eprintln!("dirt cleaned: {cleaned}/{}", l.spots.len());
                        }
                        dirt_cleaned = cleaned;
                        dirt_total = l.spots.len();
                    }
                }
                _ => {}
            }
            if tty {
                let width = 30usize;
                let filled = (rooms_done * width).checked_div(rooms_total).unwrap_or(0);
                eprint!(
                    "\r[{}{}] rooms {rooms_done}/{rooms_total}  dirt cleaned {dirt_cleaned}/{dirt_total}   ",
                    "#".repeat(filled),
                    "-".repeat(width - filled)
                );
                let _ = std::io::stderr().flush();
            }
        }
    }
    if tty && !quiet {
        eprintln!();
    }
    if let Some(w) = writer {
        w.finish()?;
    }
    if events.lost() > 0 && !quiet {
        eprintln!(
            "note: {} events were dropped by the progress display",
            events.lost()
        );
    }
    Ok(followed)
}

/// What the event stream told that the report does not hold.
#[derive(Debug, Default)]
struct Followed {
    /// How the return to the start ended, when the mission has a return leg.
    returned: Option<Result<(), String>>,
}
