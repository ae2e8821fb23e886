//! The ROS 2 adapter against real rclpy peers (a fake Nav2 server, fake change_tool / clean
//! servers, map, pose, tf and detection publishers, a status listener). These open DDS sockets, so they are ignored by plain
//! `cargo test`; `tests/ros2/run.sh` starts the peers in a private network namespace and runs
//! them with `--ignored`.
#![cfg(feature = "ros2")]
#![allow(clippy::unwrap_used, clippy::expect_used)]

mod common;

use std::time::{Duration, Instant};

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion};
use roomtour_adapters::ros2::{DetectionTopic, Ros2Config, Ros2Robot, SensorFrame};
use roomtour_core::action::{Action, ActionEnd, FeedbackSender};
use roomtour_robot::grid::Cell;
use roomtour_robot::{
    CleanError, Detector, MapSource, NavError, NavFeedback, Pose2D, PoseSource, RobotError,
    ToolError,
};
use tokio::sync::mpsc;
use tokio_util::sync::CancellationToken;

fn env(name: &str) -> String {
    std::env::var(name).unwrap_or_else(|_| panic!("{name} is not set: run tests/ros2/run.sh"))
}

fn config(test: &str) -> Ros2Config {
    // RUST_LOG=debug (or e.g. roomtour_adapters=debug) shows what the adapter does.
    let _ = tracing_subscriber::fmt()
        .with_env_filter(tracing_subscriber::EnvFilter::from_default_env())
        .with_test_writer()
        .try_init();
    let mut c = Ros2Config {
        node_name: format!("roomtour_{test}"),
        domain_id: env("ROOMTOUR_ROS_DOMAIN").parse().unwrap(),
        ..Ros2Config::default()
    };
    c.deadlines.server_silence = Duration::from_millis(1500);
    c
}

fn feedback_channel() -> (FeedbackSender<NavFeedback>, mpsc::Receiver<NavFeedback>) {
    let (tx, rx) = mpsc::channel(100);
    (FeedbackSender::new(tx), rx)
}

fn drain(rx: &mut mpsc::Receiver<NavFeedback>) -> Vec<NavFeedback> {
    let mut out = Vec::new();
    while let Ok(f) = rx.try_recv() {
        out.push(f);
    }
    out
}

/// Polls `f` until it holds or `deadline` passes.
async fn eventually(deadline: Duration, mut f: impl FnMut() -> bool) -> bool {
    let start = Instant::now();
    while start.elapsed() < deadline {
        if f() {
            return true;
        }
        tokio::time::sleep(Duration::from_millis(50)).await;
    }
    f()
}

/// Runs a goal that the fake server keeps running (x = 99), and returns once feedback arrived.
async fn start_hanging_goal(
    robot: &Ros2Robot,
    cancel: CancellationToken,
) -> (
    tokio::task::JoinHandle<ActionEnd<Pose2D, NavError>>,
    mpsc::Receiver<NavFeedback>,
) {
    let (tx, mut rx) = feedback_channel();
    let nav = robot.navigator.clone();
    let run = tokio::spawn(async move { nav.run(Pose2D::new(99.0, 0.0, 0.0), tx, cancel).await });
    let first = tokio::time::timeout(Duration::from_secs(15), rx.recv()).await;
    assert!(
        matches!(first, Ok(Some(_))),
        "no feedback from the hanging goal"
    );
    (run, rx)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore = "needs the rclpy peers of tests/ros2/run.sh"]
async fn navigate_succeeds_with_feedback() {
    let robot = Ros2Robot::connect(&config("succeed")).unwrap();
    let (tx, mut rx) = feedback_channel();
    let goal = Pose2D::new(2.0, 1.0, 0.5);
    let end = robot
        .navigator
        .run(goal, tx, CancellationToken::new())
        .await;
    let ActionEnd::Succeeded(reached) = end else {
        panic!("expected success, got {end:?}")
    };
    // The latest feedback pose: the fake server "drives" there in 5 steps.
    assert!(
        reached.distance(&goal) < 0.5 && (reached.yaw - 0.5).abs() < 1e-6,
        "{reached:?}"
    );
    let fb = drain(&mut rx);
    assert!(fb.len() >= 3, "only {} feedback messages", fb.len());
    assert!(
        fb.windows(2)
            .all(|w| w[1].distance_remaining <= w[0].distance_remaining),
        "distance_remaining did not decrease: {fb:?}"
    );
    let last = fb.last().unwrap();
    assert_eq!(last.pose, reached);
    assert!(fb[0].eta_s > 0.0, "{:?}", fb[0]);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore = "needs the rclpy peers of tests/ros2/run.sh"]
async fn abort_carries_error_code_and_message() {
    let robot = Ros2Robot::connect(&config("abort")).unwrap();
    let (tx, mut rx) = feedback_channel();
    let end = robot
        .navigator
        .run(Pose2D::new(-1.0, 0.5, 0.0), tx, CancellationToken::new())
        .await;
    match end {
        ActionEnd::Aborted(NavError::Failed { code, message }) => {
            assert_eq!(code, 9100);
            assert_eq!(message, "fake nav2: no path to (-1.00, 0.50)");
        }
        other => panic!("expected Failed, got {other:?}"),
    }
    assert_eq!(drain(&mut rx).len(), 2);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore = "needs the rclpy peers of tests/ros2/run.sh"]
async fn wrong_goal_frame_is_reported_by_the_server() {
    let mut c = config("frame");
    c.map_frame = "odom".into();
    let robot = Ros2Robot::connect(&c).unwrap();
    let end = robot
        .navigator
        .run(
            Pose2D::new(1.0, 1.0, 0.0),
            FeedbackSender::discard(),
            CancellationToken::new(),
        )
        .await;
    match end {
        ActionEnd::Aborted(NavError::Failed { code, message }) => {
            assert_eq!(code, 9002, "TF_ERROR");
            assert!(message.contains("'odom'"), "{message}");
        }
        other => panic!("expected Failed, got {other:?}"),
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore = "needs the rclpy peers of tests/ros2/run.sh"]
async fn rejected_goal() {
    let robot = Ros2Robot::connect(&config("reject")).unwrap();
    let end = robot
        .navigator
        .run(
            Pose2D::new(1000.0, 0.0, 0.0),
            FeedbackSender::discard(),
            CancellationToken::new(),
        )
        .await;
    match end {
        ActionEnd::Aborted(NavError::Rejected(why)) => {
            assert!(
                why.contains("navigate_to_pose rejected the goal (1000.00, 0.00"),
                "{why}"
            )
        }
        other => panic!("expected Rejected, got {other:?}"),
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore = "needs the rclpy peers of tests/ros2/run.sh"]
async fn cancel_stops_the_goal_on_the_server() {
    let robot = Ros2Robot::connect(&config("cancel")).unwrap();
    let log = env("ROOMTOUR_NAV2_LOG");
    let canceled_before = std::fs::read_to_string(&log)
        .unwrap()
        .matches("CANCELED")
        .count();
    let cancel = CancellationToken::new();
    let (run, _rx) = start_hanging_goal(&robot, cancel.clone()).await;
    let asked = Instant::now();
    cancel.cancel();
    let end = tokio::time::timeout(Duration::from_secs(5), run)
        .await
        .unwrap()
        .unwrap();
    assert_eq!(end, ActionEnd::Canceled);
    assert!(
        asked.elapsed() < Duration::from_secs(3),
        "{:?}",
        asked.elapsed()
    );
    // The server itself ended the goal as canceled (run waits for that before returning).
    let canceled_after = std::fs::read_to_string(&log)
        .unwrap()
        .matches("CANCELED")
        .count();
    assert!(
        canceled_after > canceled_before,
        "the fake server never canceled the goal"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore = "needs the rclpy peers of tests/ros2/run.sh"]
async fn server_killed_mid_goal_is_lost_within_the_deadline() {
    let mut c = config("crash");
    c.topics.navigate_to_pose = "crash/navigate_to_pose".into();
    let silence = c.deadlines.server_silence;
    let robot = Ros2Robot::connect(&c).unwrap();
    let (run, _rx) = start_hanging_goal(&robot, CancellationToken::new()).await;
    let pid = env("ROOMTOUR_CRASH_PID");
    // SIGKILL: the server cannot say goodbye, only its silence tells.
    assert!(
        std::process::Command::new("kill")
            .args(["-KILL", &pid])
            .status()
            .unwrap()
            .success()
    );
    let killed = Instant::now();
    let end = tokio::time::timeout(Duration::from_secs(10), run)
        .await
        .unwrap()
        .unwrap();
    let took = killed.elapsed();
    match end {
        ActionEnd::Aborted(NavError::ServerLost(why)) => {
            assert!(why.contains("crash/navigate_to_pose"), "{why}")
        }
        other => panic!("expected ServerLost, got {other:?}"),
    }
    assert!(took < silence + Duration::from_secs(1), "took {took:?}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore = "needs the rclpy peers of tests/ros2/run.sh"]
async fn server_shut_down_mid_goal_is_lost_at_once() {
    let mut c = config("stop");
    c.topics.navigate_to_pose = "stop/navigate_to_pose".into();
    // A long silence deadline: only the server leaving the graph can end the goal this fast.
    c.deadlines.server_silence = Duration::from_secs(30);
    let robot = Ros2Robot::connect(&c).unwrap();
    let (run, _rx) = start_hanging_goal(&robot, CancellationToken::new()).await;
    let pid = env("ROOMTOUR_STOP_PID");
    assert!(
        std::process::Command::new("kill")
            .args(["-TERM", &pid])
            .status()
            .unwrap()
            .success()
    );
    let stopped = Instant::now();
    let end = tokio::time::timeout(Duration::from_secs(20), run)
        .await
        .unwrap()
        .unwrap();
    let took = stopped.elapsed();
    match end {
        ActionEnd::Aborted(NavError::ServerLost(why)) => {
            assert!(why.contains("stop/navigate_to_pose"), "{why}")
        }
        other => panic!("expected ServerLost, got {other:?}"),
    }
    assert!(took < Duration::from_secs(5), "took {took:?}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore = "needs the rclpy peers of tests/ros2/run.sh"]
async fn no_server_is_a_clear_discovery_timeout() {
    let mut c = config("nobody");
    c.topics.navigate_to_pose = "nobody/navigate_to_pose".into();
    c.deadlines.discovery = Duration::from_secs(2);
    let robot = Ros2Robot::connect(&c).unwrap();
    let start = Instant::now();
    let end = robot
        .navigator
        .run(
            Pose2D::new(1.0, 0.0, 0.0),
            FeedbackSender::discard(),
            CancellationToken::new(),
        )
        .await;
    let took = start.elapsed();
    assert_eq!(
        end,
        ActionEnd::Aborted(NavError::ServerLost(
            "no nobody/navigate_to_pose server after 2 s".into()
        ))
    );
    assert!(
        took >= Duration::from_secs(2) && took < Duration::from_secs(3),
        "{took:?}"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore = "needs the rclpy peers of tests/ros2/run.sh"]
async fn map_is_received_and_rows_flipped() {
    let robot = Ros2Robot::connect(&config("map")).unwrap();
    let grid = robot.map.map().await.unwrap();
    assert_eq!((grid.width(), grid.height()), (5, 4));
    assert_eq!(grid.resolution(), 0.25);
    assert_eq!(grid.origin(), Pose2D::new(-1.0, -2.0, 0.0));
    // ROS (x, y) is ours (x, 3 - y): occupied on the ROS diagonal, unknown in column 4.
    for y in 0..4 {
        for x in 0..5 {
            let want = if x == y {
                Cell::Occupied
            } else if x == 4 {
                Cell::Unknown
            } else {
                Cell::Free
            };
            assert_eq!(grid.get(x, 3 - y), Some(want), "ROS cell ({x}, {y})");
        }
    }
    // The bottom-left cell contains the origin's corner.
    let (col, row) = grid.cell_at(-0.9, -1.9).unwrap();
    assert_eq!((col, row, grid.get(col, row)), (0, 3, Some(Cell::Occupied)));
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore = "needs the rclpy peers of tests/ros2/run.sh"]
async fn missing_map_times_out() {
    let mut c = config("nomap");
    c.topics.map = "nobody/map".into();
    c.deadlines.map = Duration::from_secs(1);
    let robot = Ros2Robot::connect(&c).unwrap();
    let err = robot.map.map().await.unwrap_err();
    assert_eq!(
        err,
        RobotError::Timeout {
            what: "waiting for a map on nobody/map".into(),
            seconds: 1.0
        }
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore = "needs the rclpy peers of tests/ros2/run.sh"]
async fn pose_is_received() {
    let robot = Ros2Robot::connect(&config("pose")).unwrap();
    let p = robot.pose.stamped_pose().await.unwrap();
    assert_eq!(p.stamp, 1234.5);
    assert_eq!((p.pose.x, p.pose.y), (1.5, -0.5));
    assert!((p.pose.yaw - 0.3).abs() < 1e-9, "{p:?}");
    assert_eq!(robot.pose.pose().await.unwrap(), p.pose);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore = "needs the rclpy peers of tests/ros2/run.sh"]
async fn detections_are_received_per_label() {
    let mut c = config("detect");
    c.detections = vec![
        DetectionTopic::new("dirt", "roomtour/detections/dirt"),
        DetectionTopic::new("marker/7", "roomtour/detections/marker"),
    ];
    let camera =
        Isometry3::from_parts(Translation3::new(0.2, 0.0, 0.5), UnitQuaternion::identity());
    c.sensor_frames = vec![SensorFrame {
        frame_id: "camera".into(),
        base_from_sensor: camera,
    }];
    let robot = Ros2Robot::connect(&c).unwrap();
    let mut rx = robot.detector.subscribe();
    // Disabled: nothing comes through, even once the pose (needed for camera frames) is known.
    robot.pose.pose().await.unwrap();
    tokio::time::sleep(Duration::from_millis(800)).await;
    assert!(rx.try_recv().is_err(), "a detection arrived while disabled");

    robot.detector.set_enabled(true).await.unwrap();
    let (mut dirt, mut marker) = (None, None);
    let got = tokio::time::timeout(Duration::from_secs(10), async {
        while dirt.is_none() || marker.is_none() {
            let d = rx.recv().await.unwrap();
            match d.label.as_str() {
                // The first pose of a message comes first: keep it.
                "dirt" => drop(dirt.get_or_insert(d)),
                "marker/7" => marker = Some(d),
                other => panic!("unexpected label {other}"),
            }
        }
    })
    .await;
    assert!(got.is_ok(), "dirt: {dirt:?}, marker: {marker:?}");
    let (dirt, marker) = (dirt.unwrap(), marker.unwrap());

    assert_eq!(marker.frame_id, "map");
    assert!(marker.to_map.is_empty());
    assert_eq!(
        marker.pose.translation.vector,
        nalgebra::Vector3::new(3.0, 4.0, 1.2)
    );

    assert_eq!(dirt.frame_id, "camera");
    assert_eq!(dirt.to_map.len(), 2);
    let in_map = dirt.to_map[0] * dirt.to_map[1] * dirt.pose * Point3::origin();
    let robot_pose = Pose2D::new(1.5, -0.5, 0.3).to_isometry3();
    let want = robot_pose * camera * Point3::new(1.0, 0.0, -0.5);
    assert!((in_map - want).norm() < 1e-9, "{in_map} vs {want}");
    assert!(dirt.stamp > 0.0);
}

/// Where tf_publisher.py's landmarks are in the map (`A` seen in camera_optical, `B` in base_link).
const LANDMARK_A: [f64; 3] = [2.0, 1.0, 0.1];
const LANDMARK_B: [f64; 3] = [-0.5, 0.8, 0.0];

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore = "needs the rclpy peers of tests/ros2/run.sh"]
async fn detections_reach_the_map_through_tf() {
    let mut c = config("tf");
    c.detections = vec![
        DetectionTopic::new("landmark/a", "roomtour/detections/tf_camera"),
        DetectionTopic::new("landmark/b", "roomtour/detections/tf_base"),
        DetectionTopic::new("landmark/stale", "roomtour/detections/tf_stale"),
    ];
    let robot = Ros2Robot::connect(&c).unwrap();
    let mut rx = robot.detector.subscribe();
    robot.detector.set_enabled(true).await.unwrap();
    // Ten of each, placed through camera_optical → camera_link → base_link → odom → map (A) and
    // base_link → odom → map (B) at their stamps, while the robot drives a circle.
    let (mut a, mut b) = (Vec::new(), Vec::new());
    let got = tokio::time::timeout(Duration::from_secs(20), async {
        while a.len() < 10 || b.len() < 10 {
            let d = rx.recv().await.unwrap();
            let in_map = d.to_map.iter().fold(Isometry3::identity(), |m, t| m * t)
                * d.pose
                * Point3::origin();
            match d.label.as_str() {
                "landmark/a" => a.push((d.frame_id, d.to_map.len(), in_map)),
                "landmark/b" => b.push((d.frame_id, d.to_map.len(), in_map)),
                other => panic!("{other} placed: a detection 60 s older than tf's window"),
            }
        }
    })
    .await;
    assert!(got.is_ok(), "a: {a:?}, b: {b:?}");
    for (seen, want, frame) in [
        (&a, LANDMARK_A, "camera_optical"),
        (&b, LANDMARK_B, "base_link"),
    ] {
        let want = Point3::from(want);
        let mut worst = 0.0_f64;
        for (frame_id, chain, in_map) in seen {
            assert_eq!((frame_id.as_str(), *chain), (frame, 1));
            let off = (in_map - want).norm();
            assert!(off < 0.02, "{frame}: {in_map} is {off} m from {want}");
            worst = worst.max(off);
        }
        eprintln!(
            "{frame}: {} detections, worst {worst:.2e} m from the truth",
            seen.len()
        );
    }
    // The stale ones were dropped and counted (and the first camera ones, if they came before
    // /tf_static).
    assert!(robot.detector.dropped() >= 1);
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore = "needs the rclpy peers of tests/ros2/run.sh"]
async fn pose_from_tf_follows_map_to_base_link() {
    let mut c = config("tf_pose");
    c.pose_from_tf = true;
    let robot = Ros2Robot::connect(&c).unwrap();
    // tf_publisher.py: map ← odom (0.3, -0.2, yaw 0.1), odom ← base_link on a circle of 0.5 m
    // around (1, 0) at 0.5 rad/s, heading along it. (pose_publisher.py's amcl_pose, at
    // (1.5, -0.5), is not used.)
    for _ in 0..3 {
        let p = robot.pose.stamped_pose().await.unwrap();
        let a = 0.5 * p.stamp;
        let odom_base = Pose2D::new(
            1.0 + 0.5 * a.cos(),
            0.5 * a.sin(),
            a + std::f64::consts::FRAC_PI_2,
        );
        let want = Pose2D::from_isometry3(
            &(Pose2D::new(0.3, -0.2, 0.1).to_isometry3() * odom_base.to_isometry3()),
        );
        let off = (
            (p.pose.x - want.x).hypot(p.pose.y - want.y),
            (p.pose.yaw - want.yaw).sin(),
        );
        assert!(off.0 < 1e-3 && off.1.abs() < 1e-3, "{p:?} vs {want:?}");
        tokio::time::sleep(Duration::from_millis(300)).await;
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore = "needs the rclpy peers of tests/ros2/run.sh"]
async fn status_reaches_an_rclpy_listener() {
    let robot = Ros2Robot::connect(&config("status")).unwrap();
    let file = env("ROOMTOUR_STATUS_FILE");
    let json = format!(
        r#"{{"state":"cleaning","room":3,"run":{}}}"#,
        std::process::id()
    );
    // Discovery takes a moment; publish until the listener has written it.
    let seen = eventually(Duration::from_secs(10), || {
        robot.status.publish(json.clone()).unwrap();
        std::fs::read_to_string(&file)
            .unwrap_or_default()
            .lines()
            .any(|l| l == json)
    })
    .await;
    assert!(seen, "the listener never got {json}");
    assert!(robot.status.subscriber_count() >= 1);
}

/// A config whose tool changer and cleaner are fake_tools.py's under `prefix/`.
fn tools_config(test: &str, prefix: &str) -> Ros2Config {
    let mut c = config(test);
    c.topics.change_tool = format!("{prefix}/change_tool");
    c.topics.clean = format!("{prefix}/clean");
    c
}

async fn change_tool(robot: &Ros2Robot, tool: &str) -> ActionEnd<String, ToolError> {
    common::run_to_end(&*robot.tools, tool.into()).await
}

async fn clean(robot: &Ros2Robot, at: Pose2D) -> ActionEnd<f64, CleanError> {
    common::run_to_end(&*robot.cleaner, at).await
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore = "needs the rclpy peers of tests/ros2/run.sh"]
async fn tool_changes_succeed_or_fail_with_the_servers_reason() {
    let robot = Ros2Robot::connect(&tools_config("tools", "tools")).unwrap();
    assert_eq!(
        change_tool(&robot, "vacuum").await,
        ActionEnd::Succeeded("vacuum".into())
    );
    assert_eq!(
        change_tool(&robot, "broken").await,
        ActionEnd::Aborted(ToolError::Failed(
            "fake changer: broken does not latch".into()
        ))
    );
    // Succeeded, but the result says success false: a failed change.
    assert_eq!(
        change_tool(&robot, "jammed").await,
        ActionEnd::Aborted(ToolError::Failed("fake changer: jammed".into()))
    );
    assert_eq!(
        change_tool(&robot, "refused").await,
        ActionEnd::Aborted(ToolError::Failed(
            "tools/change_tool rejected the goal (tool \"refused\")".into()
        ))
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore = "needs the rclpy peers of tests/ros2/run.sh"]
async fn a_tool_changer_that_never_answers_is_lost_after_the_silence_deadline() {
    let c = tools_config("silent", "tools");
    let silence = c.deadlines.server_silence;
    let robot = Ros2Robot::connect(&c).unwrap();
    robot.tools.wait_for_server().await.unwrap();
    let start = Instant::now();
    let end = change_tool(&robot, "silent").await;
    let took = start.elapsed();
    assert_eq!(
        end,
        ActionEnd::Aborted(ToolError::ServerLost(
            "no feedback or status from tools/change_tool for 1.5 s during the goal".into()
        ))
    );
    assert!(
        took >= silence && took < silence + Duration::from_secs(2),
        "{took:?}"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore = "needs the rclpy peers of tests/ros2/run.sh"]
async fn a_tool_changer_that_dies_mid_goal_is_lost() {
    let c = tools_config("dying", "dying");
    let silence = c.deadlines.server_silence;
    let robot = Ros2Robot::connect(&c).unwrap();
    robot.tools.wait_for_server().await.unwrap();
    let start = Instant::now();
    let end = change_tool(&robot, "vacuum").await;
    // The server dies 0.5 s into the goal; its silence (or its leaving) ends the goal.
    let took = start.elapsed();
    match end {
        ActionEnd::Aborted(ToolError::ServerLost(why)) => {
            assert!(why.contains("dying/change_tool"), "{why}")
        }
        other => panic!("expected ServerLost, got {other:?}"),
    }
    assert!(took < silence + Duration::from_secs(3), "took {took:?}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore = "needs the rclpy peers of tests/ros2/run.sh"]
async fn cleaning_reports_the_area_or_the_servers_reason() {
    let mut c = tools_config("clean", "tools");
    c.clean_radius_m = 0.5;
    let robot = Ros2Robot::connect(&c).unwrap();
    match clean(&robot, Pose2D::new(2.0, 1.0, 0.3)).await {
        ActionEnd::Succeeded(area) => {
            assert!((area - std::f64::consts::PI * 0.25).abs() < 1e-9, "{area}")
        }
        other => panic!("expected success, got {other:?}"),
    }
    assert_eq!(
        clean(&robot, Pose2D::new(-1.0, 0.5, 0.0)).await,
        ActionEnd::Aborted(CleanError::Failed(
            "fake cleaner: cannot reach (-1.00, 0.50)".into()
        ))
    );
    // Radius 0: the cleaner's own (0.3 m for the fake).
    let robot = Ros2Robot::connect(&tools_config("clean_own_radius", "tools")).unwrap();
    match clean(&robot, Pose2D::new(2.0, 1.0, 0.3)).await {
        ActionEnd::Succeeded(area) => {
            assert!((area - std::f64::consts::PI * 0.09).abs() < 1e-9, "{area}")
        }
        other => panic!("expected success, got {other:?}"),
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore = "needs the rclpy peers of tests/ros2/run.sh"]
async fn cancel_stops_the_cleaning_on_the_server() {
    let robot = Ros2Robot::connect(&tools_config("clean_cancel", "tools")).unwrap();
    let log = env("ROOMTOUR_TOOLS_LOG");
    let canceled = || {
        std::fs::read_to_string(&log)
            .unwrap()
            .matches("CANCELED")
            .count()
    };
    let before = canceled();
    robot.cleaner.wait_for_server().await.unwrap();
    let cancel = CancellationToken::new();
    let cleaner = robot.cleaner.clone();
    let token = cancel.clone();
    let run = tokio::spawn(async move {
        cleaner
            .run(
                Pose2D::new(99.0, 0.0, 0.0),
                FeedbackSender::discard(),
                token,
            )
            .await
    });
    let accepted = eventually(Duration::from_secs(10), || {
        std::fs::read_to_string(&log)
            .unwrap()
            .lines()
            .filter(|l| *l == "ACCEPT clean")
            .count()
            > 0
    })
    .await;
    assert!(accepted, "the cleaner never got the goal");
    tokio::time::sleep(Duration::from_millis(500)).await;
    assert!(!run.is_finished(), "the hanging goal ended by itself");
    let asked = Instant::now();
    cancel.cancel();
    let end = tokio::time::timeout(Duration::from_secs(5), run)
        .await
        .unwrap()
        .unwrap();
    assert_eq!(end, ActionEnd::Canceled);
    assert!(
        asked.elapsed() < Duration::from_secs(3),
        "{:?}",
        asked.elapsed()
    );
    assert!(
        canceled() > before,
        "the fake cleaner never canceled the goal"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
#[ignore = "needs the rclpy peers of tests/ros2/run.sh"]
async fn no_cleaner_is_a_clear_discovery_timeout() {
    let mut c = tools_config("nocleaner", "nobody");
    c.deadlines.discovery = Duration::from_secs(2);
    let robot = Ros2Robot::connect(&c).unwrap();
    assert_eq!(
        clean(&robot, Pose2D::new(1.0, 0.0, 0.0)).await,
        ActionEnd::Aborted(CleanError::ServerLost(
            "no nobody/clean server after 2 s".into()
        ))
    );
    assert_eq!(
        robot.tools.wait_for_server().await,
        Err(ToolError::ServerLost(
            "no nobody/change_tool server after 2 s".into()
        ))
    );
}
