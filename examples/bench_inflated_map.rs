//! Benchmark of the inflated map's answers to the rest of the robot: `check_points` for
//! 10 000 points on a 2000 × 2000 map (the budget of issue #18 is 20 ms), through the map
//! itself and through the shared live map the ROS 2 services call ([`LiveMap`]), plus what a
//! costmap message and `get_inflated_map` cost on the same map. Prints a Markdown table.
//! With `--serve DOMAIN`, it then offers the same map over ROS 2 (`/bench/roomtour/check_points`
//! and the other inflated-map endpoints) for `scripts/bench_check_points_client.py` to measure
//! the round trip, until stdin closes (at most [`SERVE_LIMIT`]). `scripts/bench-inflated-map.sh`
//! runs both, the ROS 2 part inside a loopback-only network namespace.
//!
//! ```sh
//! cargo run --release -p roomtour-missions --example bench_inflated_map [-- RUNS [--serve DOMAIN]]
//! ```

use std::sync::Arc;
use std::time::{Duration, Instant};

use rand::rngs::StdRng;
use rand::{Rng, SeedableRng};
use roomtour_adapters::ros2::{Ros2Config, Ros2Robot};
use roomtour_behaviors::inflation::{InflatedMap, InflationOptions, SharedInflatedMap};
use roomtour_robot::Pose2D;
use roomtour_robot::grid::{Cell, OccupancyGrid};
use roomtour_robot::live_map::{LiveMap, ObstacleLayer};

/// Cells per side of the map.
const SIDE: usize = 2000;
/// Metres per cell (a 100 m square building).
const RESOLUTION: f64 = 0.05;
/// Points per `check_points` call.
const POINTS: usize = 10_000;
/// The answer time issue #18 asks for, milliseconds.
const BUDGET_MS: f64 = 20.0;
/// Room size in cells: walls every this many cells, with a door in each.
const ROOM: usize = 200;
/// Lethal cells of the simulated global costmap (chairs, boxes the static map lacks).
const COSTMAP_OBSTACLES: usize = 5_000;
/// The longest `--serve` keeps serving.
const SERVE_LIMIT: Duration = Duration::from_secs(300);
/// The ROS namespace `--serve` uses.
const SERVE_NAMESPACE: &str = "/bench";

/// A building of 10 × 10 rooms, 10 m each, with one-cell walls and 1 m doors.
fn building() -> OccupancyGrid {
    let mut cells = vec![Cell::Free; SIDE * SIDE];
    for r in 0..SIDE {
        for c in 0..SIDE {
            let door = |i: usize| (ROOM / 2..ROOM / 2 + 20).contains(&(i % ROOM));
            let wall = (c % ROOM == 0 && !door(r)) || (r % ROOM == 0 && !door(c));
            if wall || c == SIDE - 1 || r == SIDE - 1 {
                cells[r * SIDE + c] = Cell::Occupied;
            }
        }
    }
    // SIDE × SIDE cells, a positive resolution: the grid is valid.
    #[allow(clippy::expect_used)]
    OccupancyGrid::from_cells(SIDE, SIDE, cells, RESOLUTION, Pose2D::default())
        .expect("a 2000 x 2000 grid is valid")
}

/// Milliseconds of each of `runs` calls of `f`, sorted.
fn times(runs: usize, mut f: impl FnMut()) -> Vec<f64> {
    let mut t: Vec<f64> = (0..runs)
        .map(|_| {
            let start = Instant::now();
            f();
            start.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    t.sort_by(f64::total_cmp);
    t
}

fn row(what: &str, t: &[f64], budget: Option<f64>) {
    let median = t[t.len() / 2];
    let max = t[t.len() - 1];
    let ratio = budget.map_or("-".to_owned(), |b| format!("{:.3}", max / b));
    println!(
        "| {what} | {} | {:.3} | {median:.3} | {max:.3} | {ratio} |",
        t.len(),
        t[0]
    );
}

#[tokio::main]
async fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let runs: usize = args.first().map_or(Ok(50), |a| a.parse())?;
    let runs = runs.max(1);
    let serve: Option<u16> = match args.get(1).map(String::as_str) {
        Some("--serve") => Some(
            args.get(2)
                .ok_or("--serve DOMAIN: the ROS domain id is missing")?
                .parse()?,
        ),
        Some(other) => return Err(format!("unknown argument {other:?}").into()),
        None => None,
    };
    let grid = building();
    let built = Instant::now();
    let map = InflatedMap::new(&grid, InflationOptions::default())?;
    let inflate_ms = built.elapsed().as_secs_f64() * 1e3;
    let extent = SIDE as f64 * RESOLUTION;
    let mut rng = StdRng::seed_from_u64(18);
    let points: Vec<(f64, f64)> = (0..POINTS)
        .map(|_| (rng.gen_range(0.0..extent), rng.gen_range(0.0..extent)))
        .collect();
    let layer = ObstacleLayer {
        cell_radius_m: RESOLUTION / 2.0,
        obstacles: (0..COSTMAP_OBSTACLES)
            .map(|_| (rng.gen_range(0.0..extent), rng.gen_range(0.0..extent)))
            .collect(),
        blocked: Vec::new(),
    };
    let shared = SharedInflatedMap::new(map.clone());
    shared.set_layer("global_costmap/costmap", &layer)?;

    println!("| call | runs | min ms | median ms | max ms | max / {BUDGET_MS} ms budget |");
    println!("| --- | --- | --- | --- | --- | --- |");
    let (mut answers, mut cells) = (0, 0);
    row(
        &format!("`InflatedMap::check_points`, {POINTS} points"),
        &times(runs, || answers = map.check_points(&points).len()),
        Some(BUDGET_MS),
    );
    row(
        &format!(
            "`LiveMap::check_points` (shared map, {COSTMAP_OBSTACLES} costmap obstacles), {POINTS} points"
        ),
        &times(runs, || {
            answers = LiveMap::check_points(&shared, &points).len()
        }),
        Some(BUDGET_MS),
    );
    let mut m = map.clone();
    row(
        &format!("`set_layer`: a costmap with {COSTMAP_OBSTACLES} lethal cells replaces the last"),
        &times(runs, || {
            // Propagating the error would need a Result in the closure; it cannot fail here
            // (the layer's radius is finite), so the value is simply kept.
            let _ = m.set_layer("global_costmap/costmap", &layer);
        }),
        None,
    );
    row(
        "`blocked_grid` (what `get_inflated_map` copies)",
        &times(runs, || cells = shared.blocked_grid().blocked.len()),
        None,
    );
    println!();
    println!(
        "Map {SIDE} × {SIDE} cells at {RESOLUTION} m (10 × 10 rooms), robot radius {} m, \
         inflated in {inflate_ms:.0} ms; {answers} answers per call, {cells} cells per map copy.",
        InflationOptions::default().robot_radius
    );
    if let Some(domain_id) = serve {
        let config = Ros2Config {
            node_name: "roomtour_bench".into(),
            namespace: SERVE_NAMESPACE.into(),
            domain_id,
            costmaps: Vec::new(),
            ..Ros2Config::default()
        };
        let ros = Ros2Robot::connect(&config)?;
        ros.costmaps.attach(Arc::new(shared));
        println!("SERVING {SERVE_NAMESPACE}/roomtour/check_points");
        // Serve until stdin closes (the bench script holds it open), bounded.
        let stdin = tokio::task::spawn_blocking(|| {
            std::io::copy(&mut std::io::stdin(), &mut std::io::sink())
        });
        let _ = tokio::time::timeout(SERVE_LIMIT, stdin).await;
    }
    Ok(())
}
