//! The built-in deterministic 2D simulator: a robot on an occupancy grid with a camera, a tool
//! wagon, dirt to find and clean, markers to read and areas that get blocked, on a simulated
//! clock.
//!
//! [`Simulator::new`] takes the map, a [`World`] and a [`SimConfig`]; [`Simulator::robot`] is
//! the [`Robot`] a mission drives; [`Simulator::report`] and [`Simulator::ground_truth`] are
//! what the mission report needs. Every random draw comes from one ChaCha8 generator seeded by
//! the world's (or the config's) seed, so the same mission on the same world replays exactly.
//!
//! Only one body action (navigation, tool change, cleaning) runs at a time: a second one waits
//! for the first, as on a real robot.
//!
//! ```
//! # #![allow(clippy::unwrap_used)]
//! use roomtour_adapters::sim::{SimConfig, Simulator, World};
//! use roomtour_core::action::{FeedbackSender};
//! use roomtour_robot::grid::{Cell, OccupancyGrid};
//! use roomtour_robot::{Clock, Pose2D};
//! use tokio_util::sync::CancellationToken;
//!
//! # tokio::runtime::Builder::new_current_thread().enable_all().build().unwrap().block_on(async {
//! // A 6 m × 4 m room with a 0.1 m wall all round.
//! let mut map = OccupancyGrid::filled(120, 80, Cell::Free, 0.05, Pose2D::default()).unwrap();
//! for (c, r) in (0..120).flat_map(|c| (0..80).map(move |r| (c, r))) {
//!     if c < 2 || r < 2 || c >= 118 || r >= 78 {
//!         map.set(c, r, Cell::Occupied);
//!     }
//! }
//! let world = World::parse("start: {x: 1.0, y: 2.0}\ndirt: [{x: 4.0, y: 2.5}]\n", "world.yaml").unwrap();
//! let sim = Simulator::new(map, world, SimConfig::default()).unwrap();
//! let robot = sim.robot();
//! let mut detections = robot.detector.subscribe();
//! robot.detector.set_enabled(true).await.unwrap();
//! let end = robot.navigator.run(Pose2D::new(3.0, 2.0, 0.0), FeedbackSender::discard(), CancellationToken::new()).await;
//! assert!(end.is_succeeded());
//! assert!((robot.clock.now() - 4.0).abs() < 1e-6); // 2 m at 0.5 m/s, simulated
//! let seen = detections.try_recv().unwrap();
//! assert_eq!((seen.label.as_str(), seen.frame_id.as_str()), ("dirt", "camera"));
//! let report = sim.report();
//! assert!(report.coverage > 0.0 && (report.path_length_m - 2.0).abs() < 1e-6);
//! # });
//! ```

mod camera;
mod clock;
mod detector;
mod fleet;
mod floor;
mod give_way;
mod layout;
mod locate;
mod navigation;
mod report;
mod route;
mod sources;
mod tools;
mod world;

pub use camera::{CAMERA_FRAME, DIRT_LABEL};
pub use clock::{Interrupted, SimClock, SimSpeed, SpeedParseError};
pub use detector::SimDetector;
pub use fleet::{Fleet, FleetLink, LossHandler, ROBOT_CLEARANCE_M, START_GAP_M};
pub use navigation::SimNavigator;
pub use report::{ActionCounts, DirtTruth, GroundTruth, SimReport, TrajectoryPoint};
pub use sources::{SimMapSource, SimPoseSource};
pub use tools::{SimCleaner, SimToolChanger};
pub use world::{
    BlockedArea, CameraConfig, DEFAULT_MARKER_Z_M, DirtSpot, Failures, FleetRobotSpec,
    MAX_FLEET_ROBOTS, MAX_WORLD_FILE_BYTES, MAX_WORLD_OBJECTS, Marker, RobotConfig, RobotLoss,
    StartPose, Wagon, World, WorldError, default_marker_z, default_robot_name,
};

use std::sync::{Arc, Mutex, MutexGuard, PoisonError};

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use roomtour_robot::grid::OccupancyGrid;
use roomtour_robot::{Clock, Detection, Pose2D, ProgressWatch, ReadProgress, Robot};
use serde::{Deserialize, Serialize};
use thiserror::Error;
use tokio::sync::broadcast;
use tokio_util::sync::CancellationToken;

use camera::Camera;
use layout::Layout;
use report::Recorder;

/// Maps larger than this many cells are refused ([`roomtour_core::limits::MAX_MISSION_CELLS`]).
pub const MAX_SIM_CELLS: usize = roomtour_core::limits::MAX_MISSION_CELLS as usize;

/// Detections a subscriber may fall behind by before it loses the oldest.
const DETECTION_CHANNEL_CAPACITY: usize = 16 * 1024;

/// How the simulator runs (the world says what is simulated).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct SimConfig {
    /// Simulated time against wall time.
    pub speed: SimSpeed,
    /// Overrides the world's seed.
    pub seed: Option<u64>,
}

/// Why a simulator could not be built.
#[derive(Debug, Clone, Error, PartialEq)]
pub enum SimError {
    /// The map has too many cells.
    #[error("map of {width}x{height} cells is larger than the simulator's {max} cells")]
    MapTooLarge {
        /// Width in cells.
        width: usize,
        /// Height in cells.
        height: usize,
        /// The limit.
        max: usize,
    },
    /// The world is invalid (map-independent checks).
    #[error("world: {field}: {message}")]
    World {
        /// The offending field, e.g. `dirt[3]`.
        field: String,
        /// What is wrong.
        message: String,
    },
    /// The map has no place for the robot.
    #[error("no place for the robot: no free cell is {radius_m} m away from every obstacle")]
    NoFreeSpace {
        /// The robot radius.
        radius_m: f64,
    },
}

/// The simulation's mutable state, behind one lock that is never held across an `await`.
pub(crate) struct SimState {
    layout: Layout,
    camera: Camera,
    dirt: Vec<DirtTruth>,
    markers: Vec<world::Marker>,
    pose: Pose2D,
    mounted: Option<String>,
    detector_on: bool,
    rng: ChaCha8Rng,
    recorder: Recorder,
    /// Detections sent on the channel so far.
    detections_sent: u64,
    /// Paced readers ([`Detector::subscribe_paced`](roomtour_robot::Detector::subscribe_paced)) with the count sent before they came.
    paced: Vec<(ProgressWatch, u64)>,
    /// The fleet's cleanings applied to this robot's dirt so far.
    fleet_cleaned: usize,
}

/// What every part of the simulated robot shares.
pub(crate) struct Shared {
    state: Mutex<SimState>,
    clock: Arc<SimClock>,
    /// Held by the body action running now.
    body: tokio::sync::Mutex<()>,
    detections: broadcast::Sender<Detection>,
    robot: RobotConfig,
    failures: Failures,
    wagon: Option<Wagon>,
    /// The robot's fleet, when it has one.
    member: Option<fleet::Member>,
}

impl Shared {
    fn lock(&self) -> MutexGuard<'_, SimState> {
        // Every update keeps the state consistent before it can panic, so a poisoned lock
        // still guards valid state.
        self.state.lock().unwrap_or_else(PoisonError::into_inner)
    }

    /// Waits for the body to be free (or cancellation).
    async fn take_body(
        &self,
        cancel: &CancellationToken,
    ) -> Result<tokio::sync::MutexGuard<'_, ()>, Interrupted> {
        tokio::select! {
            biased;
            () = cancel.cancelled() => Err(Interrupted),
            guard = self.body.lock() => Ok(guard),
        }
    }

    /// Lets `dt` simulated seconds pass while the robot moves to `pose`, then records the
    /// pose, updates the blocked areas and takes a camera frame if detection is on. Returns
    /// whether the map changed.
    async fn step(
        &self,
        dt: f64,
        pose: Pose2D,
        cancel: &CancellationToken,
    ) -> Result<bool, Interrupted> {
        match &self.member {
            Some(m) => {
                if let Err(e) = m.link.advance(m.index, dt, cancel).await {
                    m.link.step_cut(m.index);
                    return Err(e);
                }
            }
            None => self.clock.advance(dt, cancel).await?,
        }
        let t = self.clock.now();
        if let Some(m) = &self.member {
            m.link.moved(m.index, pose);
        }
        let (changed, found) = {
            let mut state = self.lock();
            state.pose = pose;
            state.recorder.record(t, pose);
            if let Some(m) = &self.member {
                let (spots, upto) = m.link.cleaned_since(state.fleet_cleaned);
                state.fleet_cleaned = upto;
                let radius = self.robot.clean_radius_m;
                for (x, y) in spots {
                    mark_cleaned(&mut state.dirt, x, y, radius, t);
                }
            }
            let changed = state.layout.update(t);
            if changed {
                state.camera.map_changed();
            }
            let found = if state.detector_on {
                self.take_frame(&mut state, t)
            } else {
                Vec::new()
            };
            (changed, found)
        };
        self.publish(found).await;
        Ok(changed)
    }

    /// Sends a frame's detections. At full speed ([`SimSpeed::Max`]) simulated time waits for
    /// the paced readers (the mission's detection collector): before every part of at most
    /// half the channel, and after the last, each has dealt with everything sent, so none
    /// falls behind the channel and what they see does not depend on thread timing. At a
    /// real-time factor nothing waits (a real camera would not).
    async fn publish(&self, found: Vec<Detection>) {
        let pace = self.clock.speed() == SimSpeed::Max;
        let mut found = found.into_iter().peekable();
        while found.peek().is_some() {
            if pace {
                self.readers_caught_up().await;
            }
            // Sent under the state lock, with the count, so a new reader's start is exact.
            let mut state = self.lock();
            for d in found.by_ref().take(DETECTION_CHANNEL_CAPACITY / 2) {
                // No subscriber is fine: nobody is listening.
                let _ = self.detections.send(d);
                state.detections_sent += 1;
            }
        }
        if pace {
            self.readers_caught_up().await;
        }
    }

    /// Waits until every paced reader still alive has dealt with every detection sent.
    async fn readers_caught_up(&self) {
        loop {
            let behind = {
                let mut state = self.lock();
                let sent = state.detections_sent;
                state.paced.retain(|(watch, _)| !watch.is_gone());
                state.paced.iter().find_map(|(watch, start)| {
                    let due = sent - start;
                    (watch.done() < due).then(|| (watch.clone(), due))
                })
            };
            match behind {
                Some((watch, due)) => watch.reached(due).await,
                None => return,
            }
        }
    }

    /// A paced subscription (see [`Detector::subscribe_paced`](roomtour_robot::Detector::subscribe_paced)).
    pub(crate) fn subscribe_paced(&self) -> (broadcast::Receiver<Detection>, ReadProgress) {
        let mut state = self.lock();
        let rx = self.detections.subscribe();
        let progress = ReadProgress::new();
        let start = state.detections_sent;
        state.paced.push((progress.watch(), start));
        (rx, progress)
    }

    /// Stands still for `seconds`, taking camera frames at the camera's frame rate.
    async fn stand(&self, seconds: f64, cancel: &CancellationToken) -> Result<(), Interrupted> {
        let period = 1.0 / self.robot.camera.frame_rate_hz;
        let mut left = seconds;
        while left > 0.0 {
            let dt = left.min(period);
            let pose = self.lock().pose;
            self.step(dt, pose, cancel).await?;
            left -= dt;
        }
        Ok(())
    }

    /// Takes a camera frame and returns its detections (to [`Shared::publish`]).
    fn take_frame(&self, state: &mut SimState, t: f64) -> Vec<Detection> {
        let SimState {
            layout,
            camera,
            dirt,
            markers,
            pose,
            rng,
            recorder,
            ..
        } = state;
        let found = camera.frame(
            layout.grid(),
            *pose,
            t,
            dirt,
            markers,
            self.failures.detection_miss,
            rng,
        );
        recorder.camera_frames += 1;
        recorder.detections += found.len() as u64;
        found
    }
}

/// The simulator. Cheap to clone handles to it come from [`Simulator::robot`].
#[derive(Clone)]
pub struct Simulator {
    shared: Arc<Shared>,
    world: Arc<World>,
}

impl std::fmt::Debug for Simulator {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Simulator")
            .field("sim_time_s", &self.shared.clock.now())
            .finish_non_exhaustive()
    }
}

impl Simulator {
    /// A simulator of `world` on `map`, at simulated time zero.
    pub fn new(map: OccupancyGrid, world: World, config: SimConfig) -> Result<Self, SimError> {
        Self::build(map, world, config, None)
    }

    /// A simulator, alone or as `member` of a fleet (then on the fleet's clock).
    fn build(
        map: OccupancyGrid,
        world: World,
        config: SimConfig,
        member: Option<fleet::Member>,
    ) -> Result<Self, SimError> {
        let (w, h) = (map.width(), map.height());
        if w.saturating_mul(h) > MAX_SIM_CELLS {
            return Err(SimError::MapTooLarge {
                width: w,
                height: h,
                max: MAX_SIM_CELLS,
            });
        }
        world
            .validate()
            .map_err(|(field, message)| SimError::World { field, message })?;
        check_on_map(&map, &world)?;
        check_camera_cells(&map, &world)?;
        let robot = world.robot.clone();
        let floor = floor::Floor::compute(&map, world.start.map(|s| s.pose()), robot.radius_m)
            .ok_or(SimError::NoFreeSpace {
                radius_m: robot.radius_m,
            })?;
        let start = floor.start;

        let dirt: Vec<DirtTruth> = world
            .dirt
            .iter()
            .map(|d| DirtTruth {
                x: d.x,
                y: d.y,
                radius: d.radius,
                detections: 0,
                cleaned_at_s: None,
            })
            .collect();
        let camera = Camera::new(robot.camera, &map, floor.floor, &dirt, &world.markers);
        let layout = Layout::new(map, floor.passable, world.blocked.clone(), robot.radius_m);
        let mut recorder = Recorder::default();
        recorder.record(0.0, start);
        let state = SimState {
            layout,
            camera,
            dirt,
            markers: world.markers.clone(),
            pose: start,
            mounted: robot.initial_tool.clone(),
            detector_on: false,
            rng: ChaCha8Rng::seed_from_u64(config.seed.unwrap_or(world.seed)),
            recorder,
            detections_sent: 0,
            paced: Vec::new(),
            fleet_cleaned: 0,
        };
        let clock = match &member {
            Some(m) => m.link.clock.clone(),
            None => Arc::new(SimClock::new(config.speed)),
        };
        let shared = Shared {
            state: Mutex::new(state),
            clock,
            body: tokio::sync::Mutex::new(()),
            detections: broadcast::channel(DETECTION_CHANNEL_CAPACITY).0,
            robot,
            failures: world.failures.clone(),
            wagon: world.wagon.clone(),
            member,
        };
        Ok(Self {
            shared: Arc::new(shared),
            world: Arc::new(world),
        })
    }

    /// The robot a mission drives.
    pub fn robot(&self) -> Robot {
        Robot {
            navigator: Arc::new(self.navigator()),
            map: Arc::new(SimMapSource::new(self.shared.clone())),
            pose: Arc::new(SimPoseSource::new(self.shared.clone())),
            detector: Arc::new(self.detector()),
            tools: Arc::new(SimToolChanger::new(self.shared.clone())),
            cleaner: Arc::new(SimCleaner::new(self.shared.clone())),
            clock: self.shared.clock.clone(),
        }
    }

    /// The navigator alone.
    pub fn navigator(&self) -> SimNavigator {
        SimNavigator::new(self.shared.clone())
    }

    /// The detector alone.
    pub fn detector(&self) -> SimDetector {
        SimDetector::new(self.shared.clone())
    }

    /// The simulated clock.
    pub fn clock(&self) -> Arc<SimClock> {
        self.shared.clock.clone()
    }

    /// The world as given.
    pub fn world(&self) -> &World {
        &self.world
    }

    /// The robot's true pose.
    pub fn pose(&self) -> Pose2D {
        self.shared.lock().pose
    }

    /// The map as it is now (static map plus the blocked areas active now).
    pub fn current_map(&self) -> OccupancyGrid {
        self.shared.lock().layout.grid().clone()
    }

    /// The static map.
    pub fn static_map(&self) -> OccupancyGrid {
        self.shared.lock().layout.static_map().clone()
    }

    /// Cells the camera has seen, and the reachable floor coverage is measured against
    /// (both in image order), e.g. to draw them.
    pub fn seen_cells(&self) -> (Vec<bool>, Vec<bool>) {
        let state = self.shared.lock();
        (state.camera.seen(), state.camera.floor())
    }

    /// The true state of dirt, markers, wagon, robot and tool.
    pub fn ground_truth(&self) -> GroundTruth {
        let state = self.shared.lock();
        GroundTruth {
            dirt: state.dirt.clone(),
            markers: state.markers.clone(),
            wagon: self.shared.wagon.clone(),
            pose: state.pose,
            mounted_tool: state.mounted.clone(),
        }
    }

    /// Puts the robot at `pose` without time passing or a trajectory segment, e.g. where a
    /// resumed mission's journal says it was. Refused (returns `false`) outside free space.
    pub fn restore_pose(&self, pose: Pose2D) -> bool {
        let mut state = self.shared.lock();
        let free = pose.yaw.is_finite()
            && state
                .layout
                .grid()
                .cell_at(pose.x, pose.y)
                .is_some_and(|(c, r)| state.layout.grid().is_free(c, r));
        if free {
            state.pose = pose;
            let t = self.shared.clock.now();
            state.recorder.trajectory.push(report::TrajectoryPoint {
                t,
                x: pose.x,
                y: pose.y,
                yaw: pose.yaw,
            });
        }
        free
    }

    /// Marks the dirt a cleaning at (`x`, `y`) would remove as cleaned, without time passing,
    /// e.g. the spots a resumed mission's journal says were cleaned. Returns how many it marked.
    pub fn restore_cleaned(&self, x: f64, y: f64) -> usize {
        let now = self.shared.clock.now();
        let radius = self.shared.robot.clean_radius_m;
        let mut state = self.shared.lock();
        mark_cleaned(&mut state.dirt, x, y, radius, now)
    }

    /// What happened so far.
    pub fn report(&self) -> SimReport {
        let state = self.shared.lock();
        let (floor_cells_seen, floor_cells) = state.camera.floor_counts();
        let r = &state.recorder;
        SimReport {
            sim_time_s: self.shared.clock.now(),
            path_length_m: r.path_length_m,
            coverage: state.camera.coverage(),
            floor_cells_seen,
            floor_cells,
            camera_frames: r.camera_frames,
            detections: r.detections,
            dirt_total: state.dirt.len(),
            dirt_detected: state.dirt.iter().filter(|d| d.detections > 0).count(),
            dirt_cleaned: state
                .dirt
                .iter()
                .filter(|d| d.cleaned_at_s.is_some())
                .count(),
            navigation: r.navigation,
            tool_changes: r.tool_changes,
            cleaning: r.cleaning,
            trajectory: r.trajectory.clone(),
        }
    }
}

/// Marks the dirt within `radius` of (`x`, `y`) cleaned at `now`; returns how many spots.
fn mark_cleaned(dirt: &mut [DirtTruth], x: f64, y: f64, radius: f64, now: f64) -> usize {
    let mut marked = 0;
    for spot in dirt.iter_mut().filter(|d| d.cleaned_at_s.is_none()) {
        if (spot.x - x).hypot(spot.y - y) <= radius {
            spot.cleaned_at_s = Some(now);
            marked += 1;
        }
    }
    marked
}

/// Checks that the camera's range spans a bounded number of the map's cells (its rays are
/// precomputed in cells).
fn check_camera_cells(map: &OccupancyGrid, world: &World) -> Result<(), SimError> {
    match world
        .robot
        .camera
        .model
        .range_cells_problem(map.resolution())
    {
        Some(message) => Err(SimError::World {
            field: "robot.camera.range_m".into(),
            message,
        }),
        None => Ok(()),
    }
}

/// Checks that what the world places lies on the map.
fn check_on_map(map: &OccupancyGrid, world: &World) -> Result<(), SimError> {
    let err = |field: String, message: String| Err(SimError::World { field, message });
    let outside = |x: f64, y: f64| format!("({x:.2}, {y:.2}) is outside the map");
    for (i, d) in world.dirt.iter().enumerate() {
        match map.cell_at(d.x, d.y) {
            None => return err(format!("dirt[{i}]"), outside(d.x, d.y)),
            Some((c, r)) if !map.is_free(c, r) => {
                return err(
                    format!("dirt[{i}]"),
                    format!("({:.2}, {:.2}) is not on a free cell of the map", d.x, d.y),
                );
            }
            Some(_) => {}
        }
    }
    for (i, m) in world.markers.iter().enumerate() {
        if map.cell_at(m.x, m.y).is_none() {
            return err(format!("markers[{i}]"), outside(m.x, m.y));
        }
    }
    if let Some(w) = &world.wagon
        && map.cell_at(w.x, w.y).is_none()
    {
        return err("wagon".into(), outside(w.x, w.y));
    }
    if let Some(s) = &world.start {
        match map.cell_at(s.x, s.y) {
            None => return err("start".into(), outside(s.x, s.y)),
            Some((c, r)) if !map.is_free(c, r) => {
                return err(
                    "start".into(),
                    format!("({:.2}, {:.2}) is not on a free cell of the map", s.x, s.y),
                );
            }
            Some(_) => {}
        }
    }
    Ok(())
}
