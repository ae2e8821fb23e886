//! The shared mission context every behaviour is built with: the robot, mission-wide settings,
//! the static and the live inflated map, and the running detection session.

use std::sync::{Arc, Mutex};

use roomtour_robot::grid::OccupancyGrid;
use roomtour_robot::{CameraModel, Pose2D, Robot, RobotError};
use thiserror::Error;
use tokio::sync::OnceCell;

use super::detection_session::DetectionSession;
use crate::coverage::{SeenGrid, ViewRays};
use crate::fleet::ledger::FleetLedger;
use crate::fleet::selection::RoomSelection;
use crate::inflation::{InflatedMap, InflationError, InflationOptions, SharedInflatedMap};

/// Mission-wide settings shared by the behaviours.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MissionSettings {
    /// Robot footprint radius, metres: the map is inflated by this much for every reachability
    /// check (inspection poses, approach poses, random room locations).
    pub robot_radius_m: f64,
    /// Seed of every random choice the behaviours make (random room locations), so a mission
    /// replays exactly.
    pub seed: u64,
    /// The robot's camera: what inspection plans with and what the live coverage grid marks
    /// (the simulator's `robot.camera`; for other robots as configured).
    pub camera: CameraModel,
}

impl Default for MissionSettings {
    fn default() -> Self {
        Self {
            robot_radius_m: roomtour_robot::DEFAULT_ROBOT_RADIUS_M,
            seed: 0,
            camera: CameraModel::default(),
        }
    }
}

/// Why the context could not provide a map.
#[derive(Debug, Clone, Error, PartialEq)]
pub enum ContextError {
    /// The robot's map source failed.
    #[error("cannot get the map from the robot: {0}")]
    Map(#[from] RobotError),
    /// The map could not be inflated.
    #[error("cannot inflate the map: {0}")]
    Inflation(#[from] InflationError),
}

/// A state that cannot get its map fails with the reason (so `?` on [`MissionContext::map`]
/// and [`MissionContext::inflated`] ends the state as `StateError::Failed`).
impl From<ContextError> for roomtour_core::StateError {
    fn from(e: ContextError) -> Self {
        roomtour_core::StateError::failed(e.to_string())
    }
}

/// What all behaviours of one mission share. Build one per mission run and hand it (in an
/// [`Arc`]) to every behaviour's constructor.
pub struct MissionContext {
    robot: Robot,
    settings: MissionSettings,
    map: OnceCell<Arc<OccupancyGrid>>,
    inflated: OnceCell<SharedInflatedMap>,
    detection: DetectionSession,
    seen: Mutex<Option<SeenGrid>>,
    fleet: Option<FleetSeat>,
    /// The rooms this mission visits (a fleet robot's share); every room by default.
    selection: Mutex<Arc<RoomSelection>>,
    /// The camera's rays on the map's grid, made once per mission.
    rays: std::sync::OnceLock<Arc<ViewRays>>,
}

/// A robot's seat in a fleet: the ledger the fleet's robots share and the robot's index in
/// it. With one, `GoToNextUnprocessedRoom` takes the rooms of this robot's share, detection
/// merges into the fleet's markers and dirt, and `GoToNextUnprocessedDirt` holds the spot it
/// goes for; the robots share one thread (`AnalyzeMap` runs in place).
#[derive(Debug, Clone)]
pub struct FleetSeat {
    /// The fleet's ledger.
    pub ledger: Arc<FleetLedger>,
    /// This robot's index in the fleet.
    pub robot: usize,
}

impl MissionContext {
    /// A context for `robot`.
    pub fn new(robot: Robot, settings: MissionSettings) -> Arc<Self> {
        Self::build(robot, settings, OnceCell::new(), OnceCell::new(), None)
    }

    /// A context for `robot` as one robot of a fleet (see [`FleetSeat`]).
    pub fn in_fleet(robot: Robot, settings: MissionSettings, seat: FleetSeat) -> Arc<Self> {
        Self::build(
            robot,
            settings,
            OnceCell::new(),
            OnceCell::new(),
            Some(seat),
        )
    }

    /// The robot's seat in its fleet, if it is one of a fleet.
    pub fn fleet(&self) -> Option<&FleetSeat> {
        self.fleet.as_ref()
    }

    /// A context whose live inflated map is `inflated` (shared with whoever adds live obstacles
    /// to it); `map` is the static map it was made from.
    pub fn with_maps(
        robot: Robot,
        settings: MissionSettings,
        map: Arc<OccupancyGrid>,
        inflated: SharedInflatedMap,
    ) -> Arc<Self> {
        Self::build(
            robot,
            settings,
            OnceCell::new_with(Some(map)),
            OnceCell::new_with(Some(inflated)),
            None,
        )
    }

    fn build(
        robot: Robot,
        settings: MissionSettings,
        map: OnceCell<Arc<OccupancyGrid>>,
        inflated: OnceCell<SharedInflatedMap>,
        fleet: Option<FleetSeat>,
    ) -> Arc<Self> {
        Arc::new(Self {
            robot,
            settings,
            map,
            inflated,
            detection: DetectionSession::default(),
            seen: Mutex::new(None),
            fleet,
            selection: Mutex::new(Arc::new(RoomSelection::all())),
            rays: std::sync::OnceLock::new(),
        })
    }

    /// The robot.
    pub fn robot(&self) -> &Robot {
        &self.robot
    }

    /// The mission-wide settings.
    pub fn settings(&self) -> &MissionSettings {
        &self.settings
    }

    /// The static map, fetched from the robot's map source on first use.
    pub async fn map(&self) -> Result<Arc<OccupancyGrid>, ContextError> {
        self.map
            .get_or_try_init(|| async { self.robot.map.map().await.map(Arc::new) })
            .await
            .cloned()
            .map_err(ContextError::from)
    }

    /// The live inflated map (static map inflated by the robot radius, plus live obstacles),
    /// made on first use.
    pub async fn inflated(&self) -> Result<SharedInflatedMap, ContextError> {
        let map = self.map().await?;
        self.inflated
            .get_or_try_init(|| async {
                let options = InflationOptions {
                    robot_radius: self.settings.robot_radius_m,
                    ..InflationOptions::default()
                };
                InflatedMap::new(&map, options).map(SharedInflatedMap::new)
            })
            .await
            .cloned()
            .map_err(ContextError::from)
    }

    /// Limits the mission to some rooms of the map and/or checks the map's rooms checksum:
    /// `AnalyzeMap` plans only these rooms (set before the mission runs).
    pub fn select_rooms(&self, selection: RoomSelection) {
        *self.selection.lock().unwrap_or_else(|e| e.into_inner()) = Arc::new(selection);
    }

    /// The rooms this mission visits ([`MissionContext::select_rooms`]).
    pub fn room_selection(&self) -> Arc<RoomSelection> {
        self.selection
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .clone()
    }

    /// The detection session (switched by `DetectionOn` / `DetectionOff`).
    pub fn detection(&self) -> &DetectionSession {
        &self.detection
    }

    /// Marks in the live coverage grid what the camera sees with the robot at `robot`, if
    /// detection is running (the camera looks only then). The grid is made on first use.
    pub async fn observe(&self, robot: Pose2D) {
        if !self.detection.is_running() {
            return;
        }
        let Ok(map) = self.map().await else {
            return;
        };
        let mut seen = self.seen.lock().unwrap_or_else(|e| e.into_inner());
        seen.get_or_insert_with(|| {
            let rays = self.rays(&map);
            SeenGrid::new(map, rays)
        })
        .observe(robot);
    }

    /// The camera's rays on `map`'s grid (the mission's map: one resolution), made on first
    /// use and shared by the live coverage grid and every room's coverage plan.
    pub fn rays(&self, map: &OccupancyGrid) -> Arc<ViewRays> {
        self.rays
            .get_or_init(|| Arc::new(ViewRays::new(self.settings.camera, map.resolution())))
            .clone()
    }

    /// Runs `f` on the live coverage grid (`None` until the camera saw something).
    pub fn with_seen<T>(&self, f: impl FnOnce(Option<&SeenGrid>) -> T) -> T {
        let seen = self.seen.lock().unwrap_or_else(|e| e.into_inner());
        f(seen.as_ref())
    }
}

impl std::fmt::Debug for MissionContext {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("MissionContext")
            .field("settings", &self.settings)
            .finish_non_exhaustive()
    }
}
