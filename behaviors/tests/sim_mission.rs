//! The behaviours together against the simulator: a whole cleaning mission on the two-room map
//! (rooms go, detection on, inspect, detection off; change tool; each dirt spot go, clean,
//! look again), checked against the simulator's ground truth.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use std::sync::Arc;

use common::*;
use roomtour_adapters::sim::{
    DirtSpot as SimDirt, Marker as SimMarker, SimConfig, Simulator, StartPose, Wagon, World,
};
use roomtour_behaviors::mission::{DirtLedger, DirtStatus, RoomLedger, RoomStatus};
use roomtour_behaviors::states::*;
use roomtour_core::{Executor, StateMachine};

fn world(cleaning_failure: f64) -> World {
    let mut w = World {
        seed: 3,
        start: Some(StartPose {
            x: 2.0,
            y: 3.0,
            yaw: 0.0,
        }),
        dirt: [(1.0, 1.2), (3.5, 4.6), (7.0, 2.0), (8.6, 5.0)]
            .iter()
            .map(|&(x, y)| SimDirt { x, y, radius: 0.05 })
            .collect(),
        markers: vec![SimMarker {
            label: "marker/wagon".into(),
            x: 9.0,
            y: 1.0,
            z: 0.5,
            yaw: std::f64::consts::PI,
        }],
        wagon: Some(Wagon {
            x: 9.0,
            y: 1.0,
            yaw: 0.0,
            tools: vec!["vacuum".into(), "mop".into()],
        }),
        ..World::default()
    };
    w.robot.initial_tool = Some("mop".into());
    w.robot.cleaning_tool = Some("vacuum".into());
    w.failures.cleaning = cleaning_failure;
    w
}

/// The cleaning mission, built by hand the way a mission file describes it.
fn mission(ctx: &Arc<MissionContext>) -> StateMachine {
    let change_tool: ChangeToolParams = serde_json::from_value(serde_json::json!({
        "tool": "vacuum", "wagon_marker": "marker/wagon"
    }))
    .unwrap();
    StateMachine::builder("CLEAN")
        .outcomes(["done", "failed"])
        .add(
            "GO_ROOM",
            GoToNextUnprocessedRoom::new(Default::default(), ctx.clone()).unwrap(),
            [
                ("succeeded", "DETECT_ON"),
                ("no_rooms_left", "CHANGE_TOOL"),
                ("aborted", "failed"),
            ],
        )
        .add(
            "DETECT_ON",
            DetectionOn::new(Default::default(), ctx.clone()).unwrap(),
            [("succeeded", "INSPECT"), ("aborted", "failed")],
        )
        .add(
            "INSPECT",
            InspectRoom::new(Default::default(), ctx.clone()).unwrap(),
            [("succeeded", "DETECT_OFF"), ("aborted", "failed")],
        )
        .add(
            "DETECT_OFF",
            DetectionOff::new(Default::default(), ctx.clone()).unwrap(),
            [("succeeded", "GO_ROOM"), ("aborted", "failed")],
        )
        .add(
            "CHANGE_TOOL",
            ChangeTool::new(change_tool, ctx.clone()).unwrap(),
            [("succeeded", "GO_DIRT"), ("aborted", "failed")],
        )
        .add(
            "GO_DIRT",
            GoToNextUnprocessedDirt::new(Default::default(), ctx.clone()).unwrap(),
            [
                ("succeeded", "CLEAN"),
                ("no_dirt_left", "done"),
                ("aborted", "failed"),
            ],
        )
        .add(
            "CLEAN",
            Clean::new(CleanParams::default(), ctx.clone()).unwrap(),
            [("succeeded", "VERIFY"), ("aborted", "GO_DIRT")],
        )
        .add(
            "VERIFY",
            GoToInspectLocation::new(Default::default(), ctx.clone()).unwrap(),
            [
                ("cleaned", "GO_DIRT"),
                ("dirty", "GO_DIRT"),
                ("aborted", "failed"),
            ],
        )
        .build()
        .unwrap()
}

async fn run_mission(w: World) -> (Simulator, roomtour_core::Finished<StateMachine>) {
    let (map, _) = two_room_map();
    let camera = w.robot.camera.model;
    let sim = Simulator::new(map, w, SimConfig::default()).unwrap();
    let ctx = MissionContext::new(
        sim.robot(),
        MissionSettings {
            robot_radius_m: 0.25,
            seed: 1,
            camera,
        },
    );
    let finished = Executor::new(mission(&ctx))
        .with_userdata(planned_userdata())
        .spawn()
        .unwrap()
        .await
        .unwrap();
    (sim, finished)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_whole_mission_finds_cleans_and_verifies_every_spot() {
    let (sim, finished) = run_mission(world(0.0)).await;
    assert_eq!(finished.outcome.unwrap(), "done");
    let rooms: RoomLedger = finished.userdata.get(&keys::ROOMS).unwrap();
    assert!(
        rooms
            .rooms
            .iter()
            .all(|r| r.status == RoomStatus::Inspected)
    );
    assert!(
        rooms
            .rooms
            .iter()
            .all(|r| r.poses_reached() == r.poses_planned())
    );
    let dirt: DirtLedger = finished.userdata.get(&keys::DIRT).unwrap();
    assert_eq!(dirt.spots.len(), 4, "{dirt:#?}");
    for s in &dirt.spots {
        assert_eq!(s.status, DirtStatus::Cleaned, "{s:?}");
        assert!(s.verified);
    }
    let truth = sim.ground_truth();
    assert!(
        truth.dirt.iter().all(|d| d.cleaned_at_s.is_some()),
        "{truth:#?}"
    );
    assert_eq!(truth.mounted_tool.as_deref(), Some("vacuum"));
    // Every spot found lies within 0.3 m of a real one.
    for s in &dirt.spots {
        let near = truth
            .dirt
            .iter()
            .map(|d| (d.x - s.x).hypot(d.y - s.y))
            .fold(f64::INFINITY, f64::min);
        assert!(
            near < 0.3,
            "spot at ({}, {}) is {near} m from dirt",
            s.x,
            s.y
        );
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn spots_cleaning_cannot_remove_end_failed_after_the_attempts() {
    let (sim, finished) = run_mission(world(1.0)).await;
    assert_eq!(finished.outcome.unwrap(), "done");
    let dirt: DirtLedger = finished.userdata.get(&keys::DIRT).unwrap();
    assert_eq!(dirt.spots.len(), 4);
    assert!(dirt.spots.iter().all(|s| s.status == DirtStatus::Failed));
    assert!(
        sim.ground_truth()
            .dirt
            .iter()
            .all(|d| d.cleaned_at_s.is_none())
    );
}
