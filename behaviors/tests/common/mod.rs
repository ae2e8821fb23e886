//! Shared set-up of the behaviour tests: a two-room map with a door, its room plan, a mock
//! robot and a one-state machine runner.
#![allow(clippy::unwrap_used, clippy::expect_used, dead_code)]

use std::sync::Arc;

use nalgebra::Isometry3;
use roomtour_adapters::mock::MockRobot;
use roomtour_behaviors::mission::{
    BoxM, PlannedRoom, RoomLabels, RoomLedger, RoomPlan, RoomStatus,
};
use roomtour_behaviors::states::{MissionContext, MissionSettings, keys};
use roomtour_core::{
    Event, EventKind, ExecutionHandle, Executor, Finished, Outcome, State, StateMachine, Userdata,
};
use roomtour_robot::grid::{Cell, OccupancyGrid};
use roomtour_robot::{Detection, Pose2D};

/// Metres per cell of the test map.
pub const RES: f64 = 0.1;
/// Width and height of the test map in cells (10 m × 6 m).
pub const W: usize = 100;
pub const H: usize = 60;

/// Room 1 is the west half, room 2 the east half; a wall at x = 5 m with a 1 m door at
/// y 2.5..3.5 m; a 1-cell occupied frame.
pub fn two_room_map() -> (OccupancyGrid, Vec<u32>) {
    let mut g = OccupancyGrid::filled(W, H, Cell::Free, RES, Pose2D::default()).unwrap();
    let mut labels = vec![0u32; W * H];
    for row in 0..H {
        for col in 0..W {
            let frame = col == 0 || row == 0 || col == W - 1 || row == H - 1;
            let wall = (49..51).contains(&col) && !(25..35).contains(&row);
            if frame || wall {
                g.set(col, row, Cell::Occupied);
            } else {
                labels[row * W + col] = if col < 50 { 1 } else { 2 };
            }
        }
    }
    (g, labels)
}

fn room(id: u32, x0: f64, x1: f64) -> PlannedRoom {
    PlannedRoom {
        id,
        centre: ((x0 + x1) / 2.0, 3.0),
        area_m2: (x1 - x0) * 5.8,
        bbox: BoxM {
            min_x: x0,
            min_y: 0.1,
            max_x: x1,
            max_y: 5.9,
        },
        neighbours: vec![3 - id],
    }
}

/// The plan of [`two_room_map`]: room 2 first, then room 1.
pub fn two_room_plan() -> RoomPlan {
    let (g, labels) = two_room_map();
    RoomPlan {
        rooms: vec![room(2, 5.1, 9.9), room(1, 0.1, 4.9)],
        unreachable: vec![],
        tour_length_m: 10.0,
        start: Pose2D::new(2.0, 3.0, 0.0),
        method: "test".into(),
        labels: RoomLabels::new(W, H, *g.transform(), labels).unwrap(),
    }
}

/// A mock robot at (2, 3) on the two-room map, and a mission context for it.
pub fn setup() -> (MockRobot, Arc<MissionContext>) {
    let (g, _) = two_room_map();
    let mock = MockRobot::at(g, Pose2D::new(2.0, 3.0, 0.0));
    let ctx = MissionContext::new(
        mock.robot(),
        MissionSettings {
            robot_radius_m: 0.2,
            seed: 7,
            ..MissionSettings::default()
        },
    );
    (mock, ctx)
}

/// Userdata with the two-room plan and a fresh ledger.
pub fn planned_userdata() -> Userdata {
    let plan = two_room_plan();
    let ledger = RoomLedger::from_plan(&plan);
    Userdata::new()
        .with(&keys::ROOM_PLAN, plan)
        .with(&keys::ROOMS, ledger)
}

/// [`planned_userdata`] with the robot visiting `room` (its status `Visiting`, the current
/// room), as the states inside a room expect.
pub fn in_room(room: u32) -> Userdata {
    let mut ud = planned_userdata();
    let mut l: RoomLedger = ud.get(&keys::ROOMS).unwrap();
    l.get_mut(room).unwrap().status = RoomStatus::Visiting;
    ud.insert(&keys::ROOMS, l);
    ud.insert(&keys::CURRENT_ROOM, room);
    ud
}

/// Waits until `calls()` (how often the action under test was asked) reaches `n`.
pub async fn until_called(n: usize, calls: impl Fn() -> usize) {
    while calls() < n {
        tokio::time::sleep(std::time::Duration::from_millis(1)).await;
    }
}

/// Preempts the run and waits (2 s at most) for it to end `preempted`.
pub async fn preempted<S>(handle: ExecutionHandle<S>) -> Finished<S> {
    handle.preempt();
    let finished = tokio::time::timeout(std::time::Duration::from_secs(2), handle)
        .await
        .unwrap()
        .unwrap();
    assert_eq!(finished.outcome.as_ref().unwrap(), &Outcome::PREEMPTED);
    finished
}

/// What one run of a single state gave.
pub struct Ran {
    pub outcome: Outcome,
    pub userdata: Userdata,
    pub events: Vec<Arc<Event>>,
}

impl Ran {
    /// The domain events, as (name, data).
    pub fn domain(&self) -> Vec<(String, serde_json::Value)> {
        self.events
            .iter()
            .filter_map(|e| match &e.kind {
                EventKind::Domain { name, data } => Some((name.clone(), data.clone())),
                _ => None,
            })
            .collect()
    }

    /// How many domain events are called `name`.
    pub fn count(&self, name: &str) -> usize {
        self.domain().iter().filter(|(n, _)| n == name).count()
    }
}

/// A machine holding only `state`, whose outcomes become the machine's.
pub fn machine<S: State + 'static>(state: S) -> StateMachine {
    let outcomes: Vec<Outcome> = state.outcomes();
    let transitions: Vec<(String, String)> = outcomes
        .iter()
        .map(|o| (o.to_string(), o.to_string()))
        .collect();
    StateMachine::builder("T")
        .outcomes(outcomes.iter().map(|o| o.to_string()))
        .add("S", state, transitions)
        .build()
        .unwrap()
}

/// Runs `state` once with `userdata`.
pub async fn run<S: State + 'static>(state: S, userdata: Userdata) -> Ran {
    let exec = Executor::new(machine(state)).with_userdata(userdata);
    let events = exec.events();
    let finished = exec.spawn().unwrap().await.unwrap();
    Ran {
        outcome: finished.outcome.unwrap(),
        userdata: finished.userdata,
        events: events.collect().await,
    }
}

/// A detection of `label` at map point (`x`, `y`), seen by a camera 1 m behind it on a robot
/// at (`x` − 1, `y`) facing +x: the chain of transforms is real work.
pub fn detection_at(label: &str, x: f64, y: f64) -> Detection {
    let robot = Pose2D::new(x - 1.5, y, 0.0).to_isometry3();
    let camera = Pose2D::new(0.5, 0.0, 0.0).to_isometry3();
    Detection {
        label: label.into(),
        pose: Isometry3::translation(1.0, 0.0, 0.0),
        frame_id: "camera".into(),
        stamp: 0.0,
        to_map: vec![robot, camera],
    }
}
