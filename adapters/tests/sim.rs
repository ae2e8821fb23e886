#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]
//! The simulator: navigation outcomes, cancel, failures, determinism, camera, coverage,
//! tools, blocked areas and world files.

mod common;

use std::time::Duration;

use nalgebra::Isometry3;
use roomtour_adapters::sim::{
    BlockedArea, DirtSpot, Marker, SimConfig, SimError, SimSpeed, Simulator, StartPose, Wagon,
    World, WorldError,
};
use roomtour_core::action::{ActionEnd, FeedbackSender};
use roomtour_robot::grid::{Cell, OccupancyGrid};
use roomtour_robot::{CleanError, Detection, NavError, Pose2D, Robot, ToolError};
use tokio::sync::mpsc;
use tokio_util::sync::CancellationToken;

fn world_at(x: f64, y: f64) -> World {
    World {
        start: Some(StartPose { x, y, yaw: 0.0 }),
        ..World::default()
    }
}

fn sim(map: OccupancyGrid, world: World) -> Simulator {
    Simulator::new(map, world, SimConfig::default()).unwrap()
}

async fn go(robot: &Robot, x: f64, y: f64, yaw: f64) -> ActionEnd<Pose2D, NavError> {
    robot
        .navigator
        .run(
            Pose2D::new(x, y, yaw),
            FeedbackSender::discard(),
            CancellationToken::new(),
        )
        .await
}

fn in_map(d: &Detection) -> Isometry3<f64> {
    d.to_map[0] * d.to_map[1] * d.pose
}

#[tokio::test]
async fn goal_is_reached_at_the_configured_speeds() {
    let s = sim(common::room(10.0, 6.0), world_at(1.0, 3.0));
    let robot = s.robot();
    let (tx, mut rx) = mpsc::channel(1024);
    let end = robot
        .navigator
        .run(
            Pose2D::new(8.0, 3.0, std::f64::consts::FRAC_PI_2),
            FeedbackSender::new(tx),
            CancellationToken::new(),
        )
        .await;
    let ActionEnd::Succeeded(at) = end else {
        panic!("{end:?}")
    };
    assert!(at.distance(&Pose2D::new(8.0, 3.0, 0.0)) < 1e-9);
    assert!((at.yaw - std::f64::consts::FRAC_PI_2).abs() < 1e-9);
    assert_eq!(robot.pose.pose().await.unwrap(), at);
    let report = s.report();
    assert!(
        (report.path_length_m - 7.0).abs() < 1e-6,
        "{}",
        report.path_length_m
    );
    // 7 m at 0.5 m/s and a quarter turn at 1 rad/s.
    let expected = 7.0 / 0.5 + std::f64::consts::FRAC_PI_2 / 1.0;
    assert!(
        (robot.clock.now() - expected).abs() < 1e-6,
        "{}",
        robot.clock.now()
    );
    let mut feedback = Vec::new();
    while let Ok(f) = rx.try_recv() {
        feedback.push(f);
    }
    assert!(feedback.len() >= 28, "{} feedback messages", feedback.len());
    // Distance remaining shrinks to zero; the ETA matches it.
    assert!(
        feedback
            .windows(2)
            .all(|w| w[1].distance_remaining <= w[0].distance_remaining + 1e-9)
    );
    let first = &feedback[0];
    assert!((first.distance_remaining - 6.75).abs() < 1e-6);
    assert!((first.eta_s - first.distance_remaining / 0.5).abs() < 1e-9);
    assert!(feedback.last().unwrap().distance_remaining < 1e-9);
}

#[tokio::test]
async fn path_goes_around_obstacles_and_keeps_clear_of_walls() {
    let mut map = common::room(10.0, 6.0);
    // A wall across the middle with a gap at the top.
    common::paint(&mut map, 4.8, 0.0, 5.2, 4.5, Cell::Occupied);
    let s = sim(map.clone(), world_at(2.0, 1.0));
    let robot = s.robot();
    assert!(go(&robot, 8.0, 1.0, 0.0).await.is_succeeded());
    let report = s.report();
    // Around the wall: up to about y = 4.75 and down again (straight legs: about 9.9 m).
    assert!(
        report.path_length_m > 9.5 && report.path_length_m < 10.5,
        "{}",
        report.path_length_m
    );
    let top = report.trajectory.iter().map(|p| p.y).fold(0.0, f64::max);
    assert!(top > 4.5 && top < 5.5, "{top}");
    // Every pose keeps the robot radius (0.25 m) off the walls, give or take a cell.
    let clearance = roomtour_robot::grid::distance::distance_to_obstacles(&map);
    for p in &report.trajectory {
        let (c, r) = map.cell_at(p.x, p.y).unwrap();
        let d = clearance.get_m(c, r, map.resolution()).unwrap();
        assert!(d >= 0.25 - 0.05, "{p:?} is {d} m from a wall");
    }
}

#[tokio::test]
async fn goals_in_obstacles_outside_or_unreachable_abort_with_the_reason() {
    let mut map = common::room(10.0, 6.0);
    common::paint(&mut map, 4.8, 0.0, 5.2, 6.0, Cell::Occupied);
    let s = sim(map, world_at(2.0, 3.0));
    let robot = s.robot();
    assert_eq!(
        go(&robot, 5.0, 3.0, 0.0).await,
        ActionEnd::Aborted(NavError::GoalBlocked { x: 5.0, y: 3.0 })
    );
    // Free, but closer to the wall than the robot radius.
    assert_eq!(
        go(&robot, 4.65, 3.0, 0.0).await,
        ActionEnd::Aborted(NavError::GoalBlocked { x: 4.65, y: 3.0 })
    );
    assert_eq!(
        go(&robot, 50.0, 3.0, 0.0).await,
        ActionEnd::Aborted(NavError::GoalBlocked { x: 50.0, y: 3.0 })
    );
    assert!(matches!(
        go(&robot, f64::NAN, 3.0, 0.0).await,
        ActionEnd::Aborted(NavError::GoalBlocked { .. })
    ));
    assert_eq!(
        go(&robot, 8.0, 3.0, 0.0).await,
        ActionEnd::Aborted(NavError::Unreachable { x: 8.0, y: 3.0 })
    );
    // Nothing moved, no time passed.
    assert_eq!(robot.pose.pose().await.unwrap(), Pose2D::new(2.0, 3.0, 0.0));
    assert_eq!(robot.clock.now(), 0.0);
    let nav = s.report().navigation;
    assert_eq!((nav.goals, nav.aborted, nav.succeeded), (5, 5, 0));
}

#[tokio::test]
async fn cancel_stops_the_robot_promptly_at_max_speed() {
    let s = sim(common::room(30.0, 4.0), world_at(1.0, 2.0));
    let robot = s.robot();
    let cancel = CancellationToken::new();
    let (tx, mut rx) = mpsc::channel(1);
    let nav = robot.navigator.clone();
    let token = cancel.clone();
    let task = tokio::spawn(async move {
        nav.run(Pose2D::new(29.0, 2.0, 0.0), FeedbackSender::new(tx), token)
            .await
    });
    // The first feedback: it is driving.
    rx.recv().await.unwrap();
    common::canceled_within(&cancel, task, Duration::from_secs(1)).await;
    let x = s.pose().x;
    assert!(x < 28.0, "stopped at x = {x}");
    assert_eq!(s.report().navigation.canceled, 1);
}

#[tokio::test(start_paused = true)]
async fn cancel_stops_the_robot_promptly_in_real_time() {
    let config = SimConfig {
        speed: SimSpeed::Factor(1.0),
        seed: None,
    };
    let s = Simulator::new(common::room(30.0, 4.0), world_at(1.0, 2.0), config).unwrap();
    let robot = s.robot();
    let cancel = CancellationToken::new();
    let nav = robot.navigator.clone();
    let token = cancel.clone();
    let task = tokio::spawn(async move {
        nav.run(
            Pose2D::new(29.0, 2.0, 0.0),
            FeedbackSender::discard(),
            token,
        )
        .await
    });
    tokio::time::sleep(Duration::from_secs(10)).await;
    common::canceled_within(&cancel, task, Duration::from_millis(1)).await;
    // Ten seconds at 0.5 m/s, on the simulated clock paced at real time.
    let x = s.pose().x;
    assert!((x - 6.0).abs() <= 0.3, "x = {x}");
    assert!(
        (robot.clock.now() - 10.0).abs() < 0.01,
        "{}",
        robot.clock.now()
    );
}

#[tokio::test]
async fn random_navigation_failures_follow_the_configured_rate() {
    let mut world = world_at(1.0, 2.0);
    world.seed = 7;
    world.failures.navigation = 0.3;
    let s = sim(common::room(6.0, 4.0), world);
    let robot = s.robot();
    let mut failed = 0;
    for i in 0..200 {
        let x = if i % 2 == 0 { 4.5 } else { 1.5 };
        match go(&robot, x, 2.0, 0.0).await {
            ActionEnd::Succeeded(_) => {}
            ActionEnd::Aborted(NavError::Failed { code, message }) => {
                assert_eq!(code, 9000);
                assert!(message.contains("simulated"), "{message}");
                failed += 1;
            }
            other => panic!("{other:?}"),
        }
    }
    assert!((40..=80).contains(&failed), "{failed} of 200 failed");
    assert_eq!(s.report().navigation.aborted, failed);
}

fn inspection_world(seed: u64) -> World {
    World {
        seed,
        start: Some(StartPose {
            x: 1.0,
            y: 1.0,
            yaw: 0.0,
        }),
        dirt: vec![
            DirtSpot {
                x: 4.0,
                y: 1.2,
                radius: 0.05,
            },
            DirtSpot {
                x: 7.0,
                y: 4.5,
                radius: 0.05,
            },
        ],
        markers: vec![Marker {
            label: "marker/7".into(),
            x: 9.9,
            y: 3.0,
            z: 0.5,
            yaw: std::f64::consts::PI,
        }],
        ..World::default()
    }
}

async fn inspection_tour(s: &Simulator) -> Vec<Detection> {
    let robot = s.robot();
    let mut rx = robot.detector.subscribe();
    robot.detector.set_enabled(true).await.unwrap();
    for (x, y, yaw) in [
        (3.0, 1.0, 0.0),
        (8.0, 3.0, 0.0),
        (6.0, 4.0, 0.0),
        (2.0, 4.0, 3.1),
    ] {
        go(&robot, x, y, yaw).await;
    }
    robot.detector.set_enabled(false).await.unwrap();
    let mut out = Vec::new();
    while let Ok(d) = rx.try_recv() {
        out.push(d);
    }
    out
}

#[tokio::test]
async fn same_seed_same_run_different_seed_different_noise() {
    let mut world = inspection_world(3);
    world.failures.navigation = 0.2;
    let a = sim(common::room(10.0, 6.0), world.clone());
    let b = sim(common::room(10.0, 6.0), world.clone());
    let da = inspection_tour(&a).await;
    let db = inspection_tour(&b).await;
    assert!(!da.is_empty());
    assert_eq!(da, db);
    assert_eq!(a.report(), b.report());
    world.seed = 4;
    let c = sim(common::room(10.0, 6.0), world);
    let dc = inspection_tour(&c).await;
    assert_ne!(da, dc);
}

#[tokio::test]
async fn detections_transform_back_to_the_true_positions() {
    let s = sim(common::room(10.0, 6.0), inspection_world(1));
    let detections = inspection_tour(&s).await;
    let truth = s.ground_truth();
    let mut dirt_seen = [false; 2];
    let mut marker_seen = false;
    for d in &detections {
        assert_eq!(d.frame_id, "camera");
        assert_eq!(d.to_map.len(), 2);
        let p = in_map(d);
        let (x, y) = (p.translation.x, p.translation.y);
        // The raw camera-frame pose is not the map position: transforming is real work.
        assert!((d.pose.translation.x - x).hypot(d.pose.translation.y - y) > 0.1);
        // base_link ← camera is the mount: 0.15 m ahead, 0.4 m up.
        assert!((d.to_map[1].translation.x - 0.15).abs() < 1e-12);
        assert!((d.to_map[1].translation.z - 0.4).abs() < 1e-12);
        if d.label == "dirt" {
            let i = truth
                .dirt
                .iter()
                .position(|t| (t.x - x).hypot(t.y - y) < 0.15)
                .unwrap_or_else(|| panic!("detection at ({x}, {y}) matches no dirt"));
            dirt_seen[i] = true;
            assert!(p.translation.z.abs() < 1e-9);
        } else {
            assert_eq!(d.label, "marker/7");
            assert!((x - 9.9).hypot(y - 3.0) < 0.15, "({x}, {y})");
            assert!((p.translation.z - 0.5).abs() < 1e-9);
            let (_, _, yaw) = p.rotation.euler_angles();
            assert!((yaw.abs() - std::f64::consts::PI).abs() < 1e-6, "{yaw}");
            marker_seen = true;
        }
    }
    assert!(
        dirt_seen[0] && dirt_seen[1] && marker_seen,
        "{dirt_seen:?} {marker_seen}"
    );
    // Detections carry the simulated time they were taken at, in order.
    assert!(detections.windows(2).all(|w| w[0].stamp <= w[1].stamp));
    assert!(detections.iter().all(|d| d.stamp > 0.0));
    let mean_error = detections
        .iter()
        .filter(|d| d.label == "dirt")
        .map(|d| {
            let p = in_map(d);
            truth
                .dirt
                .iter()
                .map(|t| (t.x - p.translation.x).hypot(t.y - p.translation.y))
                .fold(f64::INFINITY, f64::min)
        })
        .sum::<f64>()
        / detections.iter().filter(|d| d.label == "dirt").count() as f64;
    // Noise σ = 0.03 m per axis: mean radial error about 0.038 m; it is noisy, not exact.
    assert!(mean_error > 0.01 && mean_error < 0.07, "{mean_error}");
}

#[tokio::test]
async fn walls_hide_what_is_behind_them() {
    let mut map = common::room(10.0, 6.0);
    common::paint(&mut map, 4.8, 0.0, 5.2, 6.0, Cell::Occupied);
    let mut world = world_at(2.0, 3.0);
    world.dirt.push(DirtSpot {
        x: 6.0,
        y: 3.0,
        radius: 0.05,
    });
    let s = sim(map, world);
    let robot = s.robot();
    let mut rx = robot.detector.subscribe();
    robot.detector.set_enabled(true).await.unwrap();
    // Facing the wall with the dirt 1.5 m behind it, well in range.
    go(&robot, 4.0, 3.0, 0.0).await;
    assert!(s.report().camera_frames > 0);
    assert!(rx.try_recv().is_err());
    assert_eq!(s.ground_truth().dirt[0].detections, 0);
}

#[tokio::test]
async fn coverage_grows_while_detection_is_on() {
    let s = sim(common::room(10.0, 6.0), inspection_world(1));
    let robot = s.robot();
    assert_eq!(s.report().coverage, 0.0);
    // Driving with detection off sees nothing.
    go(&robot, 3.0, 1.0, 0.0).await;
    assert_eq!(s.report().coverage, 0.0);
    assert_eq!(s.report().camera_frames, 0);
    robot.detector.set_enabled(true).await.unwrap();
    let mut last = 0.0;
    for (x, y, yaw) in [
        (5.0, 1.0, 0.0),
        (8.0, 3.0, 1.5),
        (5.0, 5.0, 3.1),
        (2.0, 3.0, -1.5),
    ] {
        go(&robot, x, y, yaw).await;
        let c = s.report().coverage;
        assert!(c > last, "coverage {c} did not grow from {last}");
        last = c;
    }
    let r = s.report();
    assert!(r.coverage > 0.6 && r.coverage <= 1.0, "{}", r.coverage);
    assert!(r.floor_cells > 0 && r.floor_cells_seen <= r.floor_cells);
    // The reachable floor is nearly all of the room's free cells (its footprint reaches the walls).
    let free = s.static_map().free_count();
    assert!(
        r.floor_cells as f64 > 0.95 * free as f64,
        "{} of {free}",
        r.floor_cells
    );
}

#[tokio::test]
async fn coverage_counts_only_floor_the_robot_can_reach() {
    let mut map = common::room(10.0, 6.0);
    // A closed-off closet on the right.
    common::paint(&mut map, 6.8, 0.0, 7.2, 6.0, Cell::Occupied);
    let s = sim(map.clone(), world_at(2.0, 3.0));
    let r = s.report();
    let left_free = (0..map.height())
        .flat_map(|row| (0..map.width()).map(move |col| (col, row)))
        .filter(|&(c, r)| map.is_free(c, r) && map.cell_center(c, r).0 < 6.8)
        .count();
    assert!(r.floor_cells <= left_free);
    assert!(r.floor_cells as f64 > 0.95 * left_free as f64);
}

fn tool_world() -> World {
    let mut world = world_at(2.0, 3.0);
    world.wagon = Some(Wagon {
        x: 1.0,
        y: 3.0,
        yaw: 0.0,
        tools: vec!["vacuum".into(), "mop".into()],
    });
    world.robot.cleaning_tool = Some("vacuum".into());
    world.dirt = vec![
        DirtSpot {
            x: 6.0,
            y: 3.0,
            radius: 0.05,
        },
        DirtSpot {
            x: 6.2,
            y: 3.1,
            radius: 0.05,
        },
        DirtSpot {
            x: 8.0,
            y: 1.0,
            radius: 0.05,
        },
    ];
    world
}

async fn change(robot: &Robot, tool: &str) -> ActionEnd<String, ToolError> {
    common::run_to_end(&*robot.tools, tool.into()).await
}

async fn clean(robot: &Robot, x: f64, y: f64) -> ActionEnd<f64, CleanError> {
    common::run_to_end(&*robot.cleaner, Pose2D::new(x, y, 0.0)).await
}

#[tokio::test]
async fn tools_change_at_the_wagon_and_cleaning_removes_covered_dirt() {
    let s = sim(common::room(10.0, 6.0), tool_world());
    let robot = s.robot();
    assert_eq!(
        clean(&robot, 2.5, 3.0).await,
        ActionEnd::Aborted(CleanError::WrongTool { mounted: None })
    );
    assert_eq!(
        change(&robot, "laser").await,
        ActionEnd::Aborted(ToolError::UnknownTool("laser".into()))
    );
    let t0 = robot.clock.now();
    assert_eq!(
        change(&robot, "mop").await,
        ActionEnd::Succeeded("mop".into())
    );
    assert!((robot.clock.now() - t0 - 20.0).abs() < 1e-6);
    assert_eq!(
        clean(&robot, 2.5, 3.0).await,
        ActionEnd::Aborted(CleanError::WrongTool {
            mounted: Some("mop".into())
        })
    );
    assert!(change(&robot, "vacuum").await.is_succeeded());
    go(&robot, 5.5, 3.0, 0.0).await;
    assert!(matches!(
        change(&robot, "mop").await,
        ActionEnd::Aborted(ToolError::NotAtWagon { distance_m }) if (distance_m - 4.5).abs() < 1e-6
    ));
    assert!(matches!(
        clean(&robot, 8.0, 1.0).await,
        ActionEnd::Aborted(CleanError::Failed(m)) if m.contains("reach")
    ));
    let t1 = robot.clock.now();
    let ActionEnd::Succeeded(area) = clean(&robot, 6.05, 3.0).await else {
        panic!()
    };
    assert!((area - std::f64::consts::PI * 0.09).abs() < 1e-9);
    assert!((robot.clock.now() - t1 - 10.0).abs() < 1e-6);
    let truth = s.ground_truth();
    assert!(truth.dirt[0].cleaned_at_s.is_some());
    assert!(truth.dirt[1].cleaned_at_s.is_some());
    assert!(truth.dirt[2].cleaned_at_s.is_none());
    assert_eq!(truth.mounted_tool.as_deref(), Some("vacuum"));
    let r = s.report();
    assert_eq!((r.dirt_total, r.dirt_cleaned), (3, 2));
    assert_eq!((r.cleaning.goals, r.cleaning.succeeded), (4, 1));
    assert_eq!((r.tool_changes.goals, r.tool_changes.succeeded), (4, 2));
}

#[tokio::test]
async fn cleaned_dirt_is_no_longer_seen() {
    let s = sim(common::room(10.0, 6.0), tool_world());
    let robot = s.robot();
    change(&robot, "vacuum").await;
    go(&robot, 5.5, 3.0, 0.0).await;
    let mut rx = robot.detector.subscribe();
    robot.detector.set_enabled(true).await.unwrap();
    assert!(clean(&robot, 6.1, 3.05).await.is_succeeded());
    // Frames were taken while cleaning (it saw the spots before they were gone)…
    assert!(rx.try_recv().is_ok());
    while rx.try_recv().is_ok() {}
    // …and none of the cleaned spots shows up afterwards.
    go(&robot, 5.0, 3.0, 0.0).await;
    while let Ok(d) = rx.try_recv() {
        let p = in_map(&d);
        assert!(
            (p.translation.x - 6.1).hypot(p.translation.y - 3.05) > 0.5,
            "saw cleaned dirt at {:?}",
            p.translation
        );
    }
}

#[tokio::test]
async fn tool_and_cleaning_failures_follow_the_world() {
    let mut world = tool_world();
    world.failures.tool_change = 1.0;
    world.failures.cleaning = 1.0;
    world.robot.initial_tool = Some("vacuum".into());
    let s = sim(common::room(10.0, 6.0), world);
    let robot = s.robot();
    assert!(matches!(
        change(&robot, "mop").await,
        ActionEnd::Aborted(ToolError::Failed(_))
    ));
    go(&robot, 5.5, 3.0, 0.0).await;
    assert!(matches!(
        clean(&robot, 6.0, 3.0).await,
        ActionEnd::Aborted(CleanError::Failed(m)) if m.contains("simulated")
    ));
    assert_eq!(s.report().dirt_cleaned, 0);
}

#[tokio::test]
async fn blocked_areas_appear_at_their_time() {
    let mut map = common::room(12.0, 6.0);
    // Two corridors past a wall block: y in [0.1, 2] and [4, 5.9].
    common::paint(&mut map, 4.0, 2.0, 8.0, 4.0, Cell::Occupied);
    let mut world = world_at(1.0, 3.0);
    world.blocked = vec![
        // The lower corridor closes after 3 s.
        BlockedArea {
            at_s: 3.0,
            until_s: None,
            min: [5.5, 0.0],
            max: [6.5, 2.0],
        },
        // A box appears in the open at 1000 s and goes at 2000 s.
        BlockedArea {
            at_s: 1000.0,
            until_s: Some(2000.0),
            min: [9.5, 2.5],
            max: [10.5, 3.5],
        },
    ];
    let s = sim(map, world);
    let robot = s.robot();
    let (c, r) = s.static_map().cell_at(6.0, 1.0).unwrap();
    assert!(robot.map.map().await.unwrap().is_free(c, r));
    // Heading for the lower corridor; it closes on the way, the robot takes the upper one.
    assert!(go(&robot, 10.0, 1.0, 0.0).await.is_succeeded());
    assert!(!robot.map.map().await.unwrap().is_free(c, r));
    let top = s
        .report()
        .trajectory
        .iter()
        .map(|p| p.y)
        .fold(0.0, f64::max);
    assert!(top > 4.0, "went through the upper corridor: max y {top}");
    // A goal inside the closed area is blocked.
    assert_eq!(
        go(&robot, 6.0, 1.0, 0.0).await,
        ActionEnd::Aborted(NavError::GoalBlocked { x: 6.0, y: 1.0 })
    );
    // The box: free before its time, blocked during, free after.
    assert!(go(&robot, 10.0, 3.0, 0.0).await.is_succeeded());
    go(&robot, 10.0, 1.0, 0.0).await;
    // Let time pass by driving back and forth.
    while robot.clock.now() < 1000.0 {
        go(&robot, 11.0, 1.0, 0.0).await;
        go(&robot, 9.0, 1.0, 0.0).await;
    }
    assert_eq!(
        go(&robot, 10.0, 3.0, 0.0).await,
        ActionEnd::Aborted(NavError::GoalBlocked { x: 10.0, y: 3.0 })
    );
    while robot.clock.now() < 2000.0 {
        go(&robot, 11.0, 1.0, 0.0).await;
        go(&robot, 9.0, 1.0, 0.0).await;
    }
    assert!(go(&robot, 10.0, 3.0, 0.0).await.is_succeeded());
}

#[tokio::test]
async fn closing_the_only_way_aborts_as_unreachable() {
    let map = common::room(12.0, 4.0);
    let mut world = world_at(1.0, 2.0);
    world.blocked = vec![BlockedArea {
        at_s: 2.0,
        until_s: None,
        min: [6.0, 0.0],
        max: [6.5, 4.0],
    }];
    let s = sim(map, world);
    let robot = s.robot();
    assert_eq!(
        go(&robot, 10.0, 2.0, 0.0).await,
        ActionEnd::Aborted(NavError::Unreachable { x: 10.0, y: 2.0 })
    );
    assert!(s.pose().x < 6.0);
}

const EXAMPLE_WORLD: &str = include_str!("data/world.yaml");

#[test]
fn the_example_world_file_parses() {
    let world = World::parse(EXAMPLE_WORLD, "world.yaml").unwrap();
    assert_eq!(world.seed, 42);
    assert_eq!(world.dirt.len(), 3);
    assert_eq!(world.markers[0].label, "marker/1");
    assert_eq!(world.wagon.as_ref().unwrap().tools, vec!["vacuum", "mop"]);
    assert_eq!(world.blocked[0].until_s, Some(900.0));
    assert_eq!(world.failures.navigation, 0.05);
    assert_eq!(world.robot.camera.model.range_m, 3.0);
    // Unset robot fields keep their defaults.
    assert_eq!(world.robot.max_linear_m_s, 0.5);
    let s = sim(common::room(10.0, 6.0), world);
    assert_eq!(s.pose(), Pose2D::new(1.0, 1.0, 0.0));
}

fn parse_err(text: &str) -> String {
    let e = World::parse(text, "w.yaml").unwrap_err();
    e.to_string()
}

#[test]
fn world_file_errors_name_the_field() {
    // Located: file, line and column of the value, then the field and its range.
    let e = parse_err("failures:\n  navigation: 1.5\n");
    assert!(e.starts_with("w.yaml:2:15: failures.navigation:"), "{e}");
    assert!(e.contains("outside the accepted range [0, 1]"), "{e}");

    let e = parse_err("dirt:\n  - {x: 1, y: 2}\n  - {x: 1, radius: 0.1}\n");
    assert!(
        e.contains("w.yaml") && e.contains('y') && e.contains("line 3"),
        "{e}"
    );

    let e = parse_err("dirt:\n  - {x: 1, y: 2, colour: brown}\n");
    assert!(e.contains("colour"), "{e}");

    let e = parse_err("robot:\n  camera:\n    fov_deg: 400\n");
    assert!(e.contains("robot.camera.fov_deg"), "{e}");

    let e = parse_err("blocked:\n  - {at_s: 10, until_s: 5, min: [0, 0], max: [1, 1]}\n");
    assert!(e.contains("blocked[0].until_s"), "{e}");

    let e = parse_err("markers:\n  - {label: '', x: 1, y: 1}\n");
    assert!(e.contains("markers[0].label"), "{e}");

    let e = parse_err("seed: [1, 2\n");
    assert!(e.starts_with("w.yaml:"), "{e}");

    let e = parse_err("wagon: {x: 1, y: 1, tools: []}\n");
    assert!(e.contains("wagon.tools"), "{e}");
}

#[test]
fn world_checks_against_the_map_name_the_field() {
    let mut world = world_at(1.0, 1.0);
    world.dirt.push(DirtSpot {
        x: 1.0,
        y: 1.0,
        radius: 0.05,
    });
    world.dirt.push(DirtSpot {
        x: 0.02,
        y: 1.0,
        radius: 0.05,
    });
    let e =
        Simulator::new(common::room(5.0, 5.0), world.clone(), SimConfig::default()).unwrap_err();
    assert!(
        matches!(&e, SimError::World { field, .. } if field == "dirt[1]"),
        "{e}"
    );
    world.dirt.pop();
    world.markers.push(Marker {
        label: "m".into(),
        x: 99.0,
        y: 1.0,
        z: 0.5,
        yaw: 0.0,
    });
    let e =
        Simulator::new(common::room(5.0, 5.0), world.clone(), SimConfig::default()).unwrap_err();
    assert!(
        e.to_string().contains("markers[0]") && e.to_string().contains("outside"),
        "{e}"
    );
    world.markers.clear();
    world.start = Some(StartPose {
        x: 0.02,
        y: 0.02,
        yaw: 0.0,
    });
    let e = Simulator::new(common::room(5.0, 5.0), world, SimConfig::default()).unwrap_err();
    assert!(e.to_string().contains("start"), "{e}");
}

#[test]
fn missing_world_file_names_the_file() {
    let e = World::load(std::path::Path::new("/nonexistent/w.yaml")).unwrap_err();
    assert!(matches!(e, WorldError::Read { .. }));
    assert!(e.to_string().contains("/nonexistent/w.yaml"), "{e}");
}

#[test]
fn scattered_dirt_is_deterministic_and_on_reachable_floor() {
    let mut map = common::room(10.0, 6.0);
    common::paint(&mut map, 6.8, 0.0, 7.2, 6.0, Cell::Occupied);
    let scatter = |seed| {
        let mut w = world_at(2.0, 3.0);
        w.seed = seed;
        w.scatter_dirt(&map, 50).unwrap();
        w.dirt
    };
    let a = scatter(5);
    assert_eq!(a.len(), 50);
    assert_eq!(a, scatter(5));
    assert_ne!(a, scatter(6));
    for d in &a {
        let (c, r) = map.cell_at(d.x, d.y).unwrap();
        assert!(map.is_free(c, r));
        // On the robot's side of the wall, off the walls.
        assert!(
            d.x < 6.76 && d.x > 0.15 && d.y > 0.15 && d.y < 5.85,
            "{d:?}"
        );
    }
    let mut w = World::default();
    assert!(w.scatter_dirt(&map, 1_000_000).is_err());
}

#[test]
fn default_start_is_free_and_central() {
    let s = sim(common::room(10.0, 6.0), World::default());
    let p = s.pose();
    assert!((p.x - 5.0).abs() < 0.1 && (p.y - 3.0).abs() < 0.1, "{p:?}");
    let mut blocked =
        OccupancyGrid::filled(20, 20, Cell::Occupied, 0.05, Pose2D::default()).unwrap();
    blocked.set(10, 10, Cell::Free);
    assert!(matches!(
        Simulator::new(blocked, World::default(), SimConfig::default()),
        Err(SimError::NoFreeSpace { .. })
    ));
}

#[test]
fn huge_maps_are_refused() {
    // 9000 × 9000 cells: refused before the simulator allocates anything per cell.
    let map = OccupancyGrid::filled(9000, 9000, Cell::Free, 0.05, Pose2D::default()).unwrap();
    assert!(matches!(
        Simulator::new(map, World::default(), SimConfig::default()),
        Err(SimError::MapTooLarge { .. })
    ));
}

#[test]
fn hostile_world_files_are_refused() {
    // An alias bomb: each level references the previous one ten times.
    let mut bomb = String::from("a0: &a0 [x, x, x, x, x, x, x, x, x, x]\n");
    for i in 1..12 {
        let refs = vec![format!("*a{}", i - 1); 10].join(", ");
        bomb.push_str(&format!("a{i}: &a{i} [{refs}]\n"));
    }
    assert!(World::parse(&bomb, "bomb.yaml").is_err());
    let deep = format!("dirt: {}{}\n", "[".repeat(100_000), "]".repeat(100_000));
    assert!(World::parse(&deep, "deep.yaml").is_err());
    // Too many objects for the simulator (checked on the parsed world).
    let world = World {
        dirt: vec![
            DirtSpot {
                x: 1.0,
                y: 1.0,
                radius: 0.05
            };
            roomtour_adapters::sim::MAX_WORLD_OBJECTS + 1
        ],
        ..World::default()
    };
    let (field, message) = world.validate().unwrap_err();
    assert_eq!(field, "dirt");
    assert!(message.contains("at most"), "{message}");
}

#[test]
fn the_readme_shows_the_example_world_file() {
    let readme = include_str!("../../README.md");
    assert!(
        readme.contains(EXAMPLE_WORLD),
        "README section \"The simulator\" must show adapters/tests/data/world.yaml verbatim"
    );
}

#[tokio::test]
async fn a_resumed_mission_restores_pose_and_cleaned_dirt() {
    let s = sim(common::room(10.0, 6.0), tool_world());
    assert!(!s.restore_pose(Pose2D::new(0.02, 3.0, 0.0)));
    assert!(s.restore_pose(Pose2D::new(5.0, 3.0, 1.0)));
    assert_eq!(
        s.robot().pose.pose().await.unwrap(),
        Pose2D::new(5.0, 3.0, 1.0)
    );
    assert_eq!(s.report().path_length_m, 0.0);
    assert_eq!(s.restore_cleaned(6.1, 3.0), 2);
    assert_eq!(s.report().dirt_cleaned, 2);
    // Navigation goes on from the restored pose.
    assert!(go(&s.robot(), 5.0, 1.0, 0.0).await.is_succeeded());
    assert!((s.report().path_length_m - 2.0).abs() < 1e-6);
}

#[tokio::test]
async fn a_default_wagon_stands_near_the_start_serves_the_missions_tools_and_wears_its_marker() {
    // A 10 m × 6 m room with a 1 m pillar right next to the start.
    let mut map = common::room(10.0, 6.0);
    common::paint(&mut map, 2.0, 2.5, 3.0, 3.5, Cell::Occupied);
    let mut world = world_at(1.0, 3.0);
    let pose = world
        .add_default_wagon(
            &map,
            vec!["vacuum".into(), "mop".into()],
            Some("marker/wagon".into()),
            None,
        )
        .unwrap();
    let d = (pose.x - 1.0).hypot(pose.y - 3.0);
    assert!(
        (1.0..2.0).contains(&d),
        "the wagon stands {d} m from the start"
    );
    assert!(
        map.cell_at(pose.x, pose.y)
            .and_then(|(c, r)| map.get(c, r))
            .is_some_and(|cell| cell.is_free())
    );
    let wagon = world.wagon.clone().unwrap();
    assert_eq!(wagon.tools, vec!["vacuum".to_string(), "mop".to_string()]);
    assert_eq!(world.markers.len(), 1);
    assert_eq!(world.markers[0].label, "marker/wagon");
    assert_eq!((world.markers[0].x, world.markers[0].y), (pose.x, pose.y));

    // The robot can drive next to it and change to a tool it carries, not to another one.
    let s = sim(map.clone(), world.clone());
    let robot = s.robot();
    let toward = (pose.y - 3.0).atan2(pose.x - 1.0);
    let (gx, gy) = (pose.x - 0.7 * toward.cos(), pose.y - 0.7 * toward.sin());
    assert!(matches!(
        go(&robot, gx, gy, toward).await,
        ActionEnd::Succeeded(_)
    ));
    assert!(matches!(
        change(&robot, "mop").await,
        ActionEnd::Succeeded(_)
    ));
    assert!(matches!(
        change(&robot, "broom").await,
        ActionEnd::Aborted(ToolError::UnknownTool(_))
    ));

    // A position the mission gives is used as it is.
    let mut given = world_at(1.0, 3.0);
    let at = given
        .add_default_wagon(&map, vec!["vacuum".into()], None, Some([8.0, 1.0]))
        .unwrap();
    assert_eq!((at.x, at.y), (8.0, 1.0));
    assert!(given.markers.is_empty());

    // A map with no floor near the start has no spot for it.
    let tiny = common::room(1.0, 1.0);
    assert!(matches!(
        world_at(0.5, 0.5).add_default_wagon(&tiny, vec!["vacuum".into()], None, None),
        Err(WorldError::Invalid { .. })
    ));
}
