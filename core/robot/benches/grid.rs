//! Speed of the grid primitives on an office_g-sized synthetic building (2050 × 2314 cells):
//! distance transform, Dijkstra to all cells, A* across the building, coarse grid + Dijkstra.
//! Run: `cargo bench -p roomtour-robot --bench grid`. Prints one line per primitive.

#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

use std::time::Instant;

use roomtour_robot::Pose2D;
use roomtour_robot::grid::distance::{distance_to_mask, distance_to_obstacles};
use roomtour_robot::grid::path::{CoarseGrid, PassMask, SearchGrid, astar, dijkstra};
use roomtour_robot::grid::{Cell, OccupancyGrid};

/// A building of 8 × 9 rooms (walls 4 cells thick every 250 cells, 20-cell doors).
fn building(w: usize, h: usize) -> OccupancyGrid {
    let mut g = OccupancyGrid::filled(w, h, Cell::Free, 0.05, Pose2D::default()).unwrap();
    for r in 0..h {
        for c in 0..w {
            let wall_c = c % 250 < 4 || c >= w - 4;
            let wall_r = r % 250 < 4 || r >= h - 4;
            let door_c = (r % 250).abs_diff(125) < 10 && c > 4 && c < w - 4;
            let door_r = (c % 250).abs_diff(125) < 10 && r > 4 && r < h - 4;
            if (wall_c && !door_c) || (wall_r && !door_r) {
                g.set(c, r, Cell::Occupied);
            }
        }
    }
    g
}

/// CPU time of this thread (ns), from the scheduler: unlike wall time it does not grow when
/// other processes share the cores (the build machine runs several builds at once).
fn cpu_ns() -> Option<u64> {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    s.split_whitespace().next()?.parse().ok()
}

/// Runs `f` `runs` times after one warm-up; prints the mean CPU time and the fastest wall time.
fn time<T>(label: &str, runs: usize, mut f: impl FnMut() -> T) -> T {
    let mut out = f();
    let mut best_wall = f64::INFINITY;
    let cpu0 = cpu_ns();
    for _ in 0..runs {
        let t = Instant::now();
        out = f();
        best_wall = best_wall.min(t.elapsed().as_secs_f64() * 1000.0);
    }
    let cpu = match (cpu0, cpu_ns()) {
        (Some(a), Some(b)) => format!("{:>9.1}", (b - a) as f64 / 1e6 / runs as f64),
        _ => "        -".to_string(),
    };
    println!("| {label:<40} | {cpu} | {best_wall:>9.1} |");
    out
}

fn main() {
    let (w, h) = (2050, 2314);
    let g = building(w, h);
    println!("grid {w}x{h} = {} cells, {} free\n", w * h, g.free_count());
    println!("| step | CPU ms | best wall ms |");
    println!("| --- | --- | --- |");
    let field = time("distance_to_obstacles", 10, || distance_to_obstacles(&g));
    let mask: Vec<bool> = field.values().iter().map(|&d| d > 6.0).collect();
    time("distance_to_mask", 10, || {
        distance_to_mask(w, h, &mask).unwrap()
    });
    let m = PassMask::new(w, h, &mask).unwrap();
    let start = (130, 130);
    let far = (w - 130, h - 130);
    let tree = time("dijkstra (all cells)", 3, || dijkstra(&m, start).unwrap());
    let sg = time("SearchGrid::new", 3, || SearchGrid::new(&m));
    time("dijkstra on a prepared SearchGrid", 3, || {
        sg.dijkstra(start).unwrap()
    });
    time("astar across the building", 3, || {
        astar(&m, start, far).unwrap()
    });
    time("astar on a prepared SearchGrid", 3, || {
        sg.astar(start, far).unwrap()
    });
    let exact = tree.distance(far.0, far.1).unwrap();
    println!("\nfull-resolution path length corner to corner: {exact:.1} cells");
    for factor in [2, 4] {
        let label = format!("CoarseGrid::new (factor {factor})");
        let c = time(&label, 3, || CoarseGrid::new(&m, factor).unwrap());
        let s = c.to_coarse(start.0, start.1);
        let label = format!("dijkstra on coarse (factor {factor})");
        let t = time(&label, 3, || dijkstra(&c, s).unwrap());
        let (fc, fr) = c.to_coarse(far.0, far.1);
        let len = t.distance(fc, fr).unwrap() * factor as f64;
        println!(
            "factor {factor}: length × factor {len:.1} cells ({:+.2} %)",
            (len / exact - 1.0) * 100.0
        );
    }
}
