#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]
//! The mock robot: scripts, recording, fed sources.

mod common;

use std::time::Duration;

use nalgebra::Isometry3;
use roomtour_adapters::mock::{MockRobot, Reply};
use roomtour_core::action::{Action, ActionEnd, FeedbackSender};
use roomtour_robot::grid::{Cell, OccupancyGrid};
use roomtour_robot::{
    CleanError, Detection, Detector, MapSource, NavError, Pose2D, PoseSource, RobotError, ToolError,
};
use tokio::sync::mpsc;
use tokio_util::sync::CancellationToken;

fn map() -> OccupancyGrid {
    OccupancyGrid::filled(20, 10, Cell::Free, 0.1, Pose2D::default()).unwrap()
}

fn p(x: f64, y: f64) -> Pose2D {
    Pose2D::new(x, y, 0.0)
}

async fn go(mock: &MockRobot, goal: Pose2D) -> ActionEnd<Pose2D, NavError> {
    mock.navigator
        .run(goal, FeedbackSender::discard(), CancellationToken::new())
        .await
}

#[tokio::test(start_paused = true)]
async fn rules_then_queue_then_default() {
    let mock = MockRobot::new(map());
    let unreachable = NavError::Unreachable { x: 9.0, y: 9.0 };
    mock.navigator
        .on_goal(|g| g.x > 8.0, Reply::fail(unreachable.clone()));
    mock.navigator
        .push(Reply::fail(NavError::Rejected("first".into())));
    mock.navigator.set_default(Reply::succeed_with(p(0.5, 0.5)));

    assert_eq!(
        go(&mock, p(9.0, 9.0)).await,
        ActionEnd::Aborted(unreachable.clone())
    );
    assert_eq!(
        go(&mock, p(1.0, 1.0)).await,
        ActionEnd::Aborted(NavError::Rejected("first".into()))
    );
    assert_eq!(
        go(&mock, p(2.0, 1.0)).await,
        ActionEnd::Succeeded(p(0.5, 0.5))
    );
    // The rule still applies after the queue is used up.
    assert_eq!(
        go(&mock, p(9.5, 1.0)).await,
        ActionEnd::Aborted(unreachable)
    );

    let calls = mock.navigator.calls();
    assert_eq!(calls.len(), 4);
    assert_eq!(
        mock.navigator.goals(),
        vec![p(9.0, 9.0), p(1.0, 1.0), p(2.0, 1.0), p(9.5, 1.0)]
    );
    assert!(calls.iter().all(|c| c.end.is_some() && c.ended.is_some()));
}

#[tokio::test(start_paused = true)]
async fn success_moves_the_pose_and_sends_feedback() {
    let mock = MockRobot::at(map(), p(1.0, 1.0));
    let (tx, mut rx) = mpsc::channel(4);
    let end = mock
        .navigator
        .run(
            p(4.0, 5.0),
            FeedbackSender::new(tx),
            CancellationToken::new(),
        )
        .await;
    assert_eq!(end, ActionEnd::Succeeded(p(4.0, 5.0)));
    let fb = rx.recv().await.unwrap();
    assert_eq!(fb.pose, p(1.0, 1.0));
    assert!((fb.distance_remaining - 5.0).abs() < 1e-9);
    assert_eq!(mock.pose.pose().await.unwrap(), p(4.0, 5.0));
    assert_eq!(mock.pose.call_count(), 1);

    // A failed goal leaves the pose where it was.
    mock.navigator
        .push(Reply::fail(NavError::Rejected("no".into())));
    go(&mock, p(0.0, 0.0)).await;
    assert_eq!(mock.pose.current(), Some(p(4.0, 5.0)));
}

#[tokio::test(start_paused = true)]
async fn delay_runs_on_tokio_time_and_is_recorded() {
    let mock = MockRobot::new(map());
    mock.navigator
        .push(Reply::succeed().after(Duration::from_secs(30)));
    let end = go(&mock, p(1.0, 0.0)).await;
    assert!(end.is_succeeded());
    let call = &mock.navigator.calls()[0];
    let took = call.ended.unwrap() - call.started;
    assert!((took - 30.0).abs() < 0.01, "took {took}");
}

#[tokio::test(start_paused = true)]
async fn hang_ends_only_when_canceled() {
    let mock = MockRobot::new(map());
    mock.navigator.push(Reply::hang());
    let cancel = CancellationToken::new();
    let nav = mock.navigator.clone();
    let token = cancel.clone();
    let task =
        tokio::spawn(async move { nav.run(p(1.0, 0.0), FeedbackSender::discard(), token).await });
    tokio::time::sleep(Duration::from_secs(3600)).await;
    assert!(!task.is_finished());
    assert!(mock.navigator.calls()[0].end.is_none());
    common::canceled_within(&cancel, task, Duration::from_millis(10)).await;
    assert_eq!(mock.navigator.calls()[0].end, Some(ActionEnd::Canceled));
}

#[tokio::test(start_paused = true)]
async fn cancel_interrupts_a_delay() {
    let mock = MockRobot::new(map());
    mock.cleaner
        .push(Reply::fail(CleanError::Failed("late".into())).after(Duration::from_secs(100)));
    let cancel = CancellationToken::new();
    let c2 = cancel.clone();
    tokio::spawn(async move {
        tokio::time::sleep(Duration::from_secs(1)).await;
        c2.cancel();
    });
    let end = mock
        .cleaner
        .run(p(0.0, 0.0), FeedbackSender::discard(), cancel)
        .await;
    assert_eq!(end, ActionEnd::Canceled);
    let call = &mock.cleaner.calls()[0];
    assert!(call.ended.unwrap() - call.started < 2.0);
}

#[tokio::test(start_paused = true)]
async fn tools_and_cleaner_default_outputs() {
    let mock = MockRobot::new(map());
    let robot = mock.robot();
    let end = robot
        .tools
        .run(
            "mop".into(),
            FeedbackSender::discard(),
            CancellationToken::new(),
        )
        .await;
    assert_eq!(end, ActionEnd::Succeeded("mop".to_string()));
    mock.tools.on_goal(
        |t| t == "laser",
        Reply::fail(ToolError::UnknownTool("laser".into())),
    );
    let end = robot
        .tools
        .run(
            "laser".into(),
            FeedbackSender::discard(),
            CancellationToken::new(),
        )
        .await;
    assert_eq!(
        end,
        ActionEnd::Aborted(ToolError::UnknownTool("laser".into()))
    );
    let end = robot
        .cleaner
        .run(
            p(1.0, 1.0),
            FeedbackSender::discard(),
            CancellationToken::new(),
        )
        .await;
    assert_eq!(
        end,
        ActionEnd::Succeeded(roomtour_adapters::mock::MOCK_CLEANED_AREA_M2)
    );
    assert_eq!(
        mock.tools.goals(),
        vec!["mop".to_string(), "laser".to_string()]
    );
    assert_eq!(mock.cleaner.goals(), vec![p(1.0, 1.0)]);
}

fn detection(label: &str) -> Detection {
    Detection {
        label: label.into(),
        pose: Isometry3::identity(),
        frame_id: "camera".into(),
        stamp: 1.0,
        to_map: vec![],
    }
}

#[tokio::test(start_paused = true)]
async fn detector_emits_only_while_enabled_and_records_switches() {
    let mock = MockRobot::new(map());
    let mut rx = mock.detector.subscribe();
    assert!(!mock.detector.emit(detection("dirt")));
    mock.detector.set_enabled(true).await.unwrap();
    assert!(mock.detector.emit(detection("marker/3")));
    assert_eq!(rx.recv().await.unwrap().label, "marker/3");
    mock.detector
        .fail_next_toggle(RobotError::Unavailable("camera unplugged".into()));
    assert!(mock.detector.set_enabled(false).await.is_err());
    assert!(mock.detector.is_enabled());
    mock.detector.set_enabled(false).await.unwrap();
    assert_eq!(mock.detector.toggles(), vec![true, false]);
    assert!(!mock.detector.emit(detection("dirt")));
    assert!(rx.try_recv().is_err());
}

#[tokio::test(start_paused = true)]
async fn map_source_is_fed_by_the_test() {
    let mock = MockRobot::new(map());
    assert_eq!(mock.map.map().await.unwrap().width(), 20);
    let mut other = map();
    other.set(0, 0, Cell::Occupied);
    mock.map.set(other.clone());
    assert_eq!(mock.map.map().await.unwrap(), other);
    mock.map.set_error(RobotError::Timeout {
        what: "map".into(),
        seconds: 10.0,
    });
    assert!(matches!(
        mock.map.map().await,
        Err(RobotError::Timeout { .. })
    ));
    assert_eq!(mock.map.call_count(), 3);
}

#[tokio::test(start_paused = true)]
async fn call_rules_see_the_index_and_may_decline() {
    let mock = MockRobot::new(map());
    // The second goal fails; the others fall through to the default.
    mock.navigator
        .on_call(|_, i| (i == 1).then(|| Reply::fail(NavError::Rejected("second".into()))));
    assert!(matches!(
        go(&mock, p(1.0, 1.0)).await,
        ActionEnd::Succeeded(_)
    ));
    assert!(matches!(
        go(&mock, p(1.0, 1.0)).await,
        ActionEnd::Aborted(NavError::Rejected(_))
    ));
    assert!(matches!(
        go(&mock, p(1.0, 1.0)).await,
        ActionEnd::Succeeded(_)
    ));
}

#[tokio::test(start_paused = true)]
async fn goals_take_their_duration_and_can_be_canceled_from_outside() {
    let mock = MockRobot::new(map());
    mock.navigator
        .set_duration(|g| Duration::from_secs_f64(g.x));
    let start = tokio::time::Instant::now();
    assert!(matches!(
        go(&mock, p(1.5, 0.0)).await,
        ActionEnd::Succeeded(_)
    ));
    assert_eq!(start.elapsed(), Duration::from_millis(1500));
    mock.navigator.push(Reply::hang());
    let nav = std::sync::Arc::clone(&mock.navigator);
    let hung = tokio::spawn(async move {
        nav.run(
            p(0.0, 0.0),
            FeedbackSender::discard(),
            CancellationToken::new(),
        )
        .await
    });
    tokio::task::yield_now().await;
    assert!(mock.navigator.is_running());
    assert_eq!(mock.navigator.cancel_running(), 1);
    assert_eq!(hung.await.unwrap(), ActionEnd::Canceled);
    assert!(!mock.navigator.is_running());
}

#[tokio::test(start_paused = true)]
async fn toggle_rules_fail_chosen_switches() {
    let mock = MockRobot::new(map());
    mock.detector
        .on_toggle(|on, _| (!on).then(|| RobotError::Unavailable("stuck".into())));
    assert!(mock.detector.set_enabled(true).await.is_ok());
    assert!(mock.detector.set_enabled(false).await.is_err());
    assert!(mock.detector.is_enabled());
}

#[tokio::test(start_paused = true)]
async fn the_scene_is_seen_on_arrival_and_dirt_is_cleaned_away() {
    use roomtour_adapters::mock::{MockScene, MockWagon, SceneObject};
    let mut scene = MockScene::new(vec![
        SceneObject::dirt("dirt", 1.0, 0.5),
        SceneObject::marker("marker/wagon", p(1.8, 0.5), 0.5),
    ]);
    scene.sight_m = 1.0;
    scene.wagon = Some(MockWagon {
        x: 1.8,
        y: 0.5,
        tools: vec!["vacuum".into()],
        reach_m: 0.5,
    });
    let scene = std::sync::Arc::new(scene);
    let mock = MockRobot::new(map()).with_scene(scene.clone());
    let mut rx = mock.detector.subscribe();
    mock.detector.set_enabled(true).await.unwrap();
    go(&mock, p(0.5, 0.5)).await;
    let seen: Vec<String> = std::iter::from_fn(|| rx.try_recv().ok())
        .map(|d| d.label)
        .collect();
    assert_eq!(seen, ["dirt"]);
    let tool = |t: &str| {
        mock.tools.run(
            t.to_owned(),
            FeedbackSender::discard(),
            CancellationToken::new(),
        )
    };
    assert!(matches!(
        tool("vacuum").await,
        ActionEnd::Aborted(ToolError::NotAtWagon { .. })
    ));
    go(&mock, p(1.5, 0.5)).await;
    assert!(matches!(
        tool("mop").await,
        ActionEnd::Aborted(ToolError::UnknownTool(_))
    ));
    assert!(matches!(tool("vacuum").await, ActionEnd::Succeeded(_)));
    let clean = mock
        .cleaner
        .run(
            p(1.0, 0.5),
            FeedbackSender::discard(),
            CancellationToken::new(),
        )
        .await;
    assert!(matches!(clean, ActionEnd::Succeeded(_)));
    assert_eq!(
        scene.objects().len(),
        1,
        "the dirt is gone, the marker stays"
    );
}
