//! `InspectRoom` with the coverage planner against the mock robot: the live coverage grid, the
//! per-room coverage, and the revisit pass after failed goals.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use std::sync::Arc;

use common::*;
use roomtour_adapters::mock::{MockRobot, Reply};
use roomtour_behaviors::mission::{PoseStatus, RoomLedger, RoomStatus};
use roomtour_behaviors::states::*;
use roomtour_core::Userdata;
use roomtour_core::robot::{NavError, Pose2D};

fn in_room(room: u32) -> Userdata {
    let mut ud = planned_userdata();
    let mut l: RoomLedger = ud.get(&keys::ROOMS).unwrap();
    l.get_mut(room).unwrap().status = RoomStatus::Visiting;
    ud.insert(&keys::ROOMS, l);
    ud.insert(&keys::CURRENT_ROOM, room);
    ud
}

/// Switches detection on (the live coverage grid marks only while it runs), then inspects
/// room 1 with `params`.
async fn inspect(mock: &MockRobot, ctx: &Arc<MissionContext>, params: InspectRoomParams) -> Ran {
    let _ = mock;
    let on = DetectionOn::new(DetectionOnParams::default(), ctx.clone()).unwrap();
    let ran = run(on, in_room(1)).await;
    assert_eq!(ran.outcome, "succeeded");
    assert!(ctx.detection().is_running());
    let state = InspectRoom::new(params, ctx.clone()).unwrap();
    run(state, ran.userdata).await
}

fn record(ran: &Ran) -> roomtour_behaviors::mission::RoomRecord {
    let l: RoomLedger = ran.userdata.get(&keys::ROOMS).unwrap();
    l.get(1).unwrap().clone()
}

#[tokio::test]
async fn the_coverage_planner_sees_the_room_and_reports_its_coverage() {
    let (mock, ctx) = setup();
    let ran = inspect(&mock, &ctx, InspectRoomParams::default()).await;
    assert_eq!(ran.outcome, "succeeded");
    let rec = record(&ran);
    assert_eq!(rec.status, RoomStatus::Inspected);
    let cov = rec.coverage.clone().expect("coverage measured");
    assert!(cov.total > 2000, "{cov:?}");
    assert!(cov.fraction() >= 0.97, "{}", cov.fraction());
    let unseen: u32 = cov.unseen.iter().map(|r| r[2]).sum();
    assert_eq!(unseen, cov.total - cov.seen);
    // Fewer stops than the 3 × 3 grid, several headings at some.
    let goals = mock.navigator.goals();
    let mut spots: Vec<Pose2D> = Vec::new();
    for g in &goals {
        if !spots.iter().any(|s| s.distance(g) < 1e-6) {
            spots.push(*g);
        }
    }
    assert!(spots.len() < 9, "{spots:?}");
    assert!(goals.len() > spots.len());
    assert_eq!(ran.count("room_inspected"), 1);
}

#[tokio::test]
async fn without_detection_there_is_no_coverage_to_report() {
    let (_mock, ctx) = setup();
    let state = InspectRoom::new(InspectRoomParams::default(), ctx.clone()).unwrap();
    let ran = run(state, in_room(1)).await;
    assert_eq!(ran.outcome, "succeeded");
    let rec = record(&ran);
    assert_eq!(rec.status, RoomStatus::Inspected);
    assert_eq!(rec.coverage, None);
    assert!(rec.poses_reached() > 0);
}

/// Every goal in the west half of room 1 fails: the planned viewpoints there are skipped,
/// and only the revisit pass, looking from the east half, sees the west floor.
async fn west_half_failing(revisits: u32) -> (MockRobot, Ran) {
    let (mock, ctx) = setup();
    mock.navigator.on_goal(
        |g| g.x < 2.45,
        Reply::fail(NavError::Failed {
            code: 1,
            message: "scripted".into(),
        }),
    );
    let params = InspectRoomParams {
        revisits,
        ..InspectRoomParams::default()
    };
    let ran = inspect(&mock, &ctx, params).await;
    (mock, ran)
}

#[tokio::test]
async fn the_revisit_pass_recovers_floor_left_by_failed_goals() {
    let (_, without) = west_half_failing(0).await;
    let (mock, with) = west_half_failing(3).await;
    let before = record(&without);
    let after = record(&with);
    assert!(before.count(PoseStatus::SkippedUnreachable) > 0);
    let lost = before.coverage.clone().unwrap().fraction();
    let got = after.coverage.clone().unwrap().fraction();
    assert!(lost < 0.9, "without revisits {lost}");
    assert!(got >= 0.97, "with revisits {got} (without {lost})");
    assert_eq!(after.status, RoomStatus::Inspected);
    // The revisit poses came after the planned ones and were reached in the east half.
    assert!(after.poses_planned() > before.poses_planned());
    assert!(
        after
            .poses
            .iter()
            .filter(|p| p.status == PoseStatus::Reached)
            .all(|p| p.pose.x >= 2.45)
    );
    assert!(with.count("inspection_planned") >= 2);
    assert!(mock.navigator.goals().iter().any(|g| g.x < 2.45));
}
