//! Coverage-planning benchmark: how long `InspectRoom`'s coverage planner takes for the
//! largest room of building maps (segmented with the default method), and what it plans.
//!
//! Run: `cargo run --release -p roomtour-behaviors --example coverage_bench [-- MAP.png ...]`
//! (default: office_g and office_g_furnitures from `/work/shared/maps/ipa-dev` when present;
//! bare images are read at 0.05 m per cell). Prints a Markdown table; times are CPU time of
//! this thread, best of 5.

#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

use std::path::PathBuf;
use std::sync::Arc;
use std::time::Instant;

use roomtour_behaviors::coverage::{CoverageOptions, RoomViews, ViewRays};
use roomtour_behaviors::inflation::{InflatedMap, InflationOptions};
use roomtour_behaviors::map::{LoadOptions, load_map};
use roomtour_behaviors::mission::RoomLabels;
use roomtour_behaviors::segmentation::{Method, segment};
use roomtour_robot::{CameraModel, Pose2D};

const RUNS: usize = 5;

/// CPU time of this thread (s); wall time where /proc is missing.
fn cpu_s(wall: Instant) -> f64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse::<u64>().ok())
        .map_or_else(|| wall.elapsed().as_secs_f64(), |ns| ns as f64 / 1e9)
}

fn main() {
    let mut maps: Vec<PathBuf> = std::env::args().skip(1).map(PathBuf::from).collect();
    if maps.is_empty() {
        let dir = PathBuf::from("/work/shared/maps/ipa-dev");
        maps = ["office_g.png", "office_g_furnitures.png"]
            .iter()
            .map(|n| dir.join(n))
            .filter(|p| p.exists())
            .collect();
    }
    if maps.is_empty() {
        eprintln!("no maps: pass MAP.png arguments");
        return;
    }
    println!(
        "| map | room | area m² | floor cells | candidates | viewpoints | poses | predicted | views ms | plan ms | total ms |"
    );
    println!("| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |");
    for path in maps {
        let grid = load_map(&path, &LoadOptions::default()).expect("map loads");
        let seg = segment(&grid, Method::default());
        let room = seg
            .rooms
            .iter()
            .max_by(|a, b| a.area_m2.total_cmp(&b.area_m2))
            .expect("a room");
        let map = InflatedMap::new(
            &grid,
            InflationOptions {
                robot_radius: 0.25,
                ..InflationOptions::default()
            },
        )
        .expect("inflates");
        let camera = CameraModel::default();
        // Room labels as missions hold them: two bytes a cell.
        let labels = RoomLabels::new(seg.width, seg.height, *grid.transform(), seg.labels.clone())
            .expect("segmentation labels fit the grid");
        let grid = Arc::new(grid);
        let from = Pose2D::new(room.centre[0], room.centre[1], 0.0);
        let (mut best_views, mut best_plan) = (f64::INFINITY, f64::INFINITY);
        let mut last = None;
        for _ in 0..RUNS {
            let epoch = Instant::now();
            let t0 = cpu_s(epoch);
            let rays = Arc::new(ViewRays::new(camera, grid.resolution()));
            let views = RoomViews::new(
                grid.clone(),
                &map,
                labels.as_slice(),
                room.id,
                from,
                rays,
                CoverageOptions::default(),
            )
            .expect("plans")
            .expect("room has cells");
            let t1 = cpu_s(epoch);
            let plan = views.plan(from, |_| false);
            let t2 = cpu_s(epoch);
            best_views = best_views.min(t1 - t0);
            best_plan = best_plan.min(t2 - t1);
            last = Some((views.candidates(), plan));
        }
        let (candidates, plan) = last.expect("ran");
        let poses: usize = plan.viewpoints.iter().map(|v| v.yaws.len()).sum();
        let name = path
            .file_stem()
            .map_or_else(String::new, |s| s.to_string_lossy().into_owned());
        println!(
            "| {name} | {} | {:.1} | {} | {candidates} | {} | {poses} | {:.4} | {:.1} | {:.1} | {:.1} |",
            room.id,
            room.area_m2,
            plan.floor_cells,
            plan.viewpoints.len(),
            plan.predicted_cells as f64 / plan.floor_cells.max(1) as f64,
            best_views * 1e3,
            best_plan * 1e3,
            (best_views + best_plan) * 1e3,
        );
    }
}
