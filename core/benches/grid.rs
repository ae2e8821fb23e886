//! Speed of the grid primitives on an office_g-sized synthetic building (2050 × 2314 cells):
//! distance transform, Dijkstra to all cells, A* across the building, coarse grid + Dijkstra.
//! Run: `cargo bench -p roomtour-core --bench grid`. Prints one line per primitive.

#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

use std::time::Instant;

use roomtour_core::grid::distance::{distance_to_mask, distance_to_obstacles};
use roomtour_core::grid::path::{CoarseGrid, PassMask, astar, dijkstra};
use roomtour_core::grid::{Cell, OccupancyGrid};
use roomtour_core::robot::Pose2D;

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

fn time<T>(label: &str, runs: usize, mut f: impl FnMut() -> T) -> T {
    let mut out = f();
    let t = Instant::now();
    for _ in 0..runs {
        out = f();
    }
    let ms = t.elapsed().as_secs_f64() * 1000.0 / runs as f64;
    println!("{label:<44} {ms:>9.1} ms");
    out
}

fn main() {
    let (w, h) = (2050, 2314);
    let g = building(w, h);
    println!("grid {w}x{h} = {} cells, {} free", w * h, g.free_count());
    let field = time("distance_to_obstacles", 10, || distance_to_obstacles(&g));
    let mask: Vec<bool> = field.values().iter().map(|&d| d > 6.0).collect();
    time("distance_to_mask", 10, || {
        distance_to_mask(w, h, &mask).unwrap()
    });
    let m = PassMask::new(w, h, &mask).unwrap();
    let tree = time("dijkstra (all cells, inflated)", 3, || {
        dijkstra(&m, (130, 130)).unwrap()
    });
    let far = (w - 130, h - 130);
    println!(
        "  path length {:.1} cells",
        tree.distance(far.0, far.1).unwrap()
    );
    time("astar across the building", 3, || {
        astar(&m, (130, 130), far).unwrap()
    });
    for factor in [2, 4] {
        let c = time(&format!("CoarseGrid::new factor {factor}"), 3, || {
            CoarseGrid::new(&m, factor).unwrap()
        });
        let s = c.to_coarse(130, 130);
        let t = time(&format!("dijkstra on coarse (factor {factor})"), 3, || {
            dijkstra(&c, s).unwrap()
        });
        let (fc, fr) = c.to_coarse(far.0, far.1);
        println!(
            "  coarse length × factor {:.1} cells",
            t.distance(fc, fr).unwrap() * factor as f64
        );
    }
}
