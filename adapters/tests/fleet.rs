#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]
//! Simulated fleets: robots progress side by side on one clock, the wagon serves one robot at
//! a time, robots meeting head-on in a corridor give way without touching, loss.

mod common;

use roomtour_adapters::sim::{
    Fleet, FleetRobotSpec, RobotLoss, SimConfig, SimError, StartPose, Wagon, World,
};
use roomtour_core::action::{ActionEnd, FeedbackSender};
use roomtour_robot::grid::Cell;
use roomtour_robot::{Clock, Pose2D, Robot};
use tokio_util::sync::CancellationToken;

fn named(name: &str, x: f64, y: f64) -> FleetRobotSpec {
    FleetRobotSpec {
        name: name.into(),
        start: Some(StartPose { x, y, yaw: 0.0 }),
        camera: None,
    }
}

async fn go(robot: &Robot, x: f64, y: f64) -> ActionEnd<Pose2D, roomtour_robot::NavError> {
    robot
        .navigator
        .run(
            Pose2D::new(x, y, 0.0),
            FeedbackSender::discard(),
            CancellationToken::new(),
        )
        .await
}

/// Runs each robot's future as its own task and marks it finished after.
async fn side_by_side<F>(fleet: &Fleet, f: impl Fn(usize, Robot) -> F) -> Vec<F::Output>
where
    F: std::future::Future + Send + 'static,
    F::Output: Send + 'static,
{
    let mut tasks = Vec::new();
    for (i, sim) in fleet.robots().iter().enumerate() {
        let link = fleet.link().clone();
        let fut = f(i, sim.robot());
        tasks.push(tokio::spawn(async move {
            let out = fut.await;
            link.finish(i);
            out
        }));
    }
    let mut outs = Vec::new();
    for t in tasks {
        outs.push(t.await.unwrap());
    }
    outs
}

#[tokio::test(flavor = "current_thread")]
async fn robots_drive_at_the_same_time_on_one_clock() {
    let world = World {
        robots: vec![named("a", 1.0, 1.0), named("b", 1.0, 4.0)],
        ..World::default()
    };
    let fleet = Fleet::new(common::room(10.0, 6.0), world, SimConfig::default(), None).unwrap();
    let ends = side_by_side(&fleet, |i, robot| async move {
        let y = if i == 0 { 1.0 } else { 4.0 };
        go(&robot, 5.0, y).await.is_succeeded()
    })
    .await;
    assert_eq!(ends, vec![true, true]);
    // 4 m each at 0.5 m/s, side by side: 8 s, not 16.
    let now = fleet.clock().now();
    assert!((now - 8.0).abs() < 1e-6, "clock {now}");
    assert_eq!(fleet.link().overlaps(), 0);
    assert!((fleet.link().busy_s(0) - 8.0).abs() < 1e-6);
}

#[tokio::test(flavor = "current_thread")]
async fn the_wagon_serves_one_robot_at_a_time() {
    let world = World {
        robots: vec![named("a", 2.0, 2.0), named("b", 2.0, 3.5)],
        wagon: Some(Wagon {
            x: 2.6,
            y: 2.75,
            yaw: 0.0,
            tools: vec!["vacuum".into()],
        }),
        ..World::default()
    };
    let fleet = Fleet::new(common::room(6.0, 6.0), world, SimConfig::default(), None).unwrap();
    let change_s = fleet.robots()[0].world().robot.tool_change_s;
    let ends = side_by_side(&fleet, |_, robot| async move {
        let end = robot
            .tools
            .run(
                "vacuum".into(),
                FeedbackSender::discard(),
                CancellationToken::new(),
            )
            .await;
        (end.is_succeeded(), robot.clock.now())
    })
    .await;
    assert!(ends.iter().all(|e| e.0), "{ends:?}");
    // The second change waited for the first.
    assert!((ends[0].1 - change_s).abs() < 1e-6, "{ends:?}");
    assert!((ends[1].1 - 2.0 * change_s).abs() < 1e-6, "{ends:?}");
}

#[tokio::test(flavor = "current_thread")]
async fn robots_meeting_head_on_give_way_without_touching() {
    // A 12 m corridor 1.2 m wide with a 2 m bay halfway: two robots swap ends.
    let mut map = common::room(12.0, 4.0);
    common::paint(&mut map, 0.0, 0.0, 12.0, 1.4, Cell::Occupied);
    common::paint(&mut map, 0.0, 2.6, 5.0, 4.0, Cell::Occupied);
    common::paint(&mut map, 7.0, 2.6, 12.0, 4.0, Cell::Occupied);
    let world = World {
        robots: vec![named("a", 1.0, 2.0), named("b", 11.0, 2.0)],
        ..World::default()
    };
    let fleet = Fleet::new(map, world, SimConfig::default(), None).unwrap();
    let ends = side_by_side(&fleet, |i, robot| async move {
        let x = if i == 0 { 11.0 } else { 1.0 };
        go(&robot, x, 2.0).await
    })
    .await;
    for e in &ends {
        assert!(e.is_succeeded(), "{ends:?}");
    }
    assert_eq!(fleet.link().overlaps(), 0);
}

#[tokio::test(flavor = "current_thread")]
async fn a_lost_robot_stops_and_leaves_the_world() {
    let world = World {
        robots: vec![named("a", 1.0, 1.0), named("b", 1.0, 4.0)],
        failures: roomtour_adapters::sim::Failures {
            robot_loss: Some(RobotLoss {
                robot: "b".into(),
                at_s: 2.0,
            }),
            ..Default::default()
        },
        ..World::default()
    };
    let fleet = Fleet::new(common::room(10.0, 6.0), world, SimConfig::default(), None).unwrap();
    let lost = std::sync::Arc::new(std::sync::Mutex::new(Vec::new()));
    let seen = lost.clone();
    fleet.link().on_loss(Box::new(move |r, at, poses| {
        seen.lock().unwrap().push((r, at, poses[r].is_none()));
    }));
    let ends = side_by_side(&fleet, |i, robot| async move {
        let y = if i == 0 { 1.0 } else { 4.0 };
        go(&robot, 9.0, y).await.is_succeeded()
    })
    .await;
    assert_eq!(ends, vec![true, false]);
    assert_eq!(*lost.lock().unwrap(), vec![(1, 2.0, true)]);
    assert_eq!(fleet.link().lost_at_s(1), Some(2.0));
    assert!(fleet.link().is_lost(1));
}

#[test]
fn bad_fleets_are_refused() {
    let map = common::room(6.0, 6.0);
    let too_close = World {
        robots: vec![named("a", 2.0, 2.0), named("b", 2.2, 2.0)],
        ..World::default()
    };
    let e = Fleet::new(map.clone(), too_close, SimConfig::default(), None).unwrap_err();
    assert!(
        matches!(&e, SimError::World { field, .. } if field == "robots[1].start"),
        "{e}"
    );
    let e = Fleet::new(map.clone(), World::default(), SimConfig::default(), Some(0)).unwrap_err();
    assert!(e.to_string().contains("a fleet has 1 to 16"), "{e}");
    // Default starts keep apart.
    let fleet = Fleet::new(map, World::default(), SimConfig::default(), Some(3)).unwrap();
    let poses: Vec<Pose2D> = fleet.robots().iter().map(|r| r.pose()).collect();
    for (i, a) in poses.iter().enumerate() {
        for b in &poses[..i] {
            assert!(a.distance(b) >= 2.0 * 0.25 + 0.3 - 1e-9, "{poses:?}");
        }
    }
    assert_eq!(fleet.link().names(), ["r1", "r2", "r3"]);
}
