//! `InspectRoom` with the coverage planner against the mock robot: the live coverage grid, the
//! per-room coverage, and the revisit pass after failed goals.
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use std::sync::Arc;

use common::*;
use roomtour_adapters::mock::{MockRobot, Reply};
use roomtour_behaviors::mission::{PoseStatus, RoomLedger, RoomStatus};
use roomtour_behaviors::states::*;
use roomtour_robot::{NavError, Pose2D};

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
    // The unseen floor went out as it shrank, the last one as the report has it.
    let unseen: Vec<u64> = ran
        .domain()
        .iter()
        .filter(|(n, _)| n == "room_unseen")
        .map(|(_, d)| d["unseen_cells"].as_u64().unwrap())
        .collect();
    assert!(unseen.len() >= 2, "{unseen:?}");
    assert!(unseen.windows(2).all(|w| w[1] < w[0]), "{unseen:?}");
    assert_eq!(
        unseen.last().copied(),
        Some(u64::from(cov.total - cov.seen))
    );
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

/// The first planned viewpoint fails (its first goal and the one retry): the floor only it
/// was to see is left to the revisit pass.
async fn first_viewpoint_failing(revisits: u32) -> (MockRobot, Ran) {
    let (mock, ctx) = setup();
    for _ in 0..2 {
        mock.navigator.push(Reply::fail(NavError::Failed {
            code: 1,
            message: "scripted".into(),
        }));
    }
    let params = InspectRoomParams {
        revisits,
        ..InspectRoomParams::default()
    };
    let ran = inspect(&mock, &ctx, params).await;
    (mock, ran)
}

#[tokio::test]
async fn the_revisit_pass_recovers_floor_left_by_a_failed_goal() {
    let (_, without) = first_viewpoint_failing(0).await;
    let (mock, with) = first_viewpoint_failing(3).await;
    let before = record(&without);
    let after = record(&with);
    assert!(before.count(PoseStatus::SkippedUnreachable) > 0);
    let lost = before.coverage.clone().unwrap().fraction();
    let got = after.coverage.clone().unwrap().fraction();
    assert!(lost < 0.95, "without revisits {lost}");
    assert!(got >= 0.97, "with revisits {got} (without {lost})");
    assert_eq!(after.status, RoomStatus::Inspected);
    // The revisit poses came after the planned ones.
    assert!(after.poses_planned() > before.poses_planned());
    assert!(with.count("inspection_planned") >= 2);
    let failed = mock.navigator.goals()[0];
    assert!(
        after
            .poses
            .iter()
            .skip(before.poses_planned())
            .all(|p| p.pose.distance(&failed) > 1e-6),
        "the failed spot is not tried again"
    );
}
