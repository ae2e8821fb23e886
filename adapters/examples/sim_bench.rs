//! Speed of the simulator: drives a tour of many goals over a generated 30-room building (go
//! to each room, detection on, four inspection poses, detection off; then change tool at the
//! wagon and clean every dirt spot the camera reported) and prints simulated time, wall time
//! and their ratio as JSON.
//!
//! Run: `cargo run --release -p roomtour-adapters --example sim_bench [-- --pgm OUT.pgm]`

#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

#[path = "../tests/common/mod.rs"]
mod common;

use std::time::Instant;

use roomtour_adapters::sim::{SimConfig, SimSpeed, Simulator, StartPose, Wagon, World};
use roomtour_core::action::{ActionEnd, FeedbackSender};
use roomtour_robot::{Detection, Pose2D};
use tokio_util::sync::CancellationToken;

fn to_map(d: &Detection) -> (f64, f64) {
    let iso = d
        .to_map
        .iter()
        .fold(nalgebra::Isometry3::identity(), |a, b| a * b)
        * d.pose;
    (iso.translation.x, iso.translation.y)
}

#[tokio::main]
async fn main() {
    let pgm = std::env::args()
        .skip_while(|a| a != "--pgm")
        .nth(1)
        .map(std::path::PathBuf::from);
    let t_build = Instant::now();
    let (map, centres) = common::building(5, 6, 5.0);
    if let Some(p) = &pgm {
        common::write_pgm(&map, p);
    }
    let (sx, sy) = (centres[0].0, centres[0].1);
    let mut world = World {
        seed: 42,
        start: Some(StartPose {
            x: sx,
            y: sy,
            yaw: 0.0,
        }),
        wagon: Some(Wagon {
            x: sx + 1.5,
            y: sy - 1.5,
            yaw: 0.0,
            tools: vec!["vacuum".into()],
        }),
        ..World::default()
    };
    world.failures.navigation = 0.05;
    world.scatter_dirt(&map, 60).unwrap();
    let cells = map.width() * map.height();
    let t_new = Instant::now();
    let sim = Simulator::new(
        map,
        world,
        SimConfig {
            speed: SimSpeed::Max,
            seed: None,
        },
    )
    .unwrap();
    let new_s = t_new.elapsed().as_secs_f64();
    let build_s = t_build.elapsed().as_secs_f64();
    let robot = sim.robot();
    let mut rx = robot.detector.subscribe();
    let go = |p: Pose2D| {
        let nav = robot.navigator.clone();
        async move {
            nav.run(p, FeedbackSender::discard(), CancellationToken::new())
                .await
        }
    };

    let wall = Instant::now();
    let mut goals = 0usize;
    let mut reached = 0usize;
    let mut found: Vec<(f64, f64)> = Vec::new();
    for &(cx, cy) in &centres {
        goals += 1;
        if go(Pose2D::new(cx, cy, 0.0)).await.is_succeeded() {
            reached += 1;
        }
        robot.detector.set_enabled(true).await.unwrap();
        for (k, (dx, dy)) in [(1.3, 1.3), (-1.3, 1.3), (-1.3, -1.3), (1.3, -1.3)]
            .into_iter()
            .enumerate()
        {
            goals += 1;
            let yaw = k as f64 * std::f64::consts::FRAC_PI_2;
            if go(Pose2D::new(cx + dx, cy + dy, yaw)).await.is_succeeded() {
                reached += 1;
            }
        }
        robot.detector.set_enabled(false).await.unwrap();
        while let Ok(d) = rx.try_recv() {
            if d.label == "dirt" {
                let p = to_map(&d);
                if found.iter().all(|q| (q.0 - p.0).hypot(q.1 - p.1) > 0.3) {
                    found.push(p);
                }
            }
        }
    }
    let wagon = sim.world().wagon.clone().unwrap();
    goals += 1;
    go(Pose2D::new(wagon.x - 0.6, wagon.y, 0.0)).await;
    let tool = robot
        .tools
        .run(
            "vacuum".into(),
            FeedbackSender::discard(),
            CancellationToken::new(),
        )
        .await;
    let mut cleaned_ok = 0;
    for &(x, y) in &found {
        goals += 1;
        // Approach from the free side: try four sides 0.5 m away, facing the spot.
        for (dx, dy) in [(0.5, 0.0), (-0.5, 0.0), (0.0, 0.5), (0.0, -0.5)] {
            let yaw = f64::atan2(-dy, -dx);
            if let ActionEnd::Succeeded(_) = go(Pose2D::new(x + dx, y + dy, yaw)).await {
                let end = robot
                    .cleaner
                    .run(
                        Pose2D::new(x, y, 0.0),
                        FeedbackSender::discard(),
                        CancellationToken::new(),
                    )
                    .await;
                if end.is_succeeded() {
                    cleaned_ok += 1;
                }
                break;
            }
        }
    }
    let wall_s = wall.elapsed().as_secs_f64();
    let report = sim.report();
    println!(
        "{}",
        serde_json::json!({
            "map_cells": cells,
            "rooms": centres.len(),
            "setup_s": build_s,
            "simulator_new_s": new_s,
            "goals": goals,
            "room_goals_reached": reached,
            "tool_change_ok": tool.is_succeeded(),
            "dirt_total": report.dirt_total,
            "dirt_found": found.len(),
            "dirt_detected": report.dirt_detected,
            "dirt_cleaned": report.dirt_cleaned,
            "cleanings_ok": cleaned_ok,
            "coverage": report.coverage,
            "path_length_m": report.path_length_m,
            "camera_frames": report.camera_frames,
            "detections": report.detections,
            "sim_time_s": report.sim_time_s,
            "wall_time_s": wall_s,
            "sim_to_wall_ratio": report.sim_time_s / wall_s,
            "navigation": report.navigation,
        })
    );
}
