//! Room-sequence benchmark.
//!
//! 1. Tour quality: the heuristic (nearest neighbour + 2-opt + Or-opt) against the exact
//!    Held-Karp optimum on many random instances of 4–13 rooms: uniform and clustered points
//!    (Euclidean), and path lengths between random points of random maze-like buildings.
//! 2. Speed: inflation, distance matrix and tour for a 30-room building, at two sizes (one as
//!    large as the biggest test map, office_g, 2050 × 2314 cells).
//!
//! Run: `cargo run --release -p roomtour-behaviors --example tour_bench [-- INSTANCES_PER_SIZE]`.
//! Prints Markdown tables.

#![allow(clippy::unwrap_used, clippy::expect_used, missing_docs)]

use std::time::Instant;

use roomtour_behaviors::inflation::{InflatedMap, InflationOptions, LiveObstacle};
use roomtour_behaviors::tour::matrix::{DistanceMatrix, MatrixOptions, path_matrix};
use roomtour_behaviors::tour::{TourOptions, held_karp, heuristic, plan_tour, solve};
use roomtour_robot::Pose2D;
use roomtour_robot::grid::{Cell, OccupancyGrid};

/// CPU time of this thread (s), from the scheduler: unlike wall time it does not grow when
/// other processes share the cores. Falls back to wall time where /proc is missing.
fn cpu_s(wall: Instant) -> f64 {
    std::fs::read_to_string("/proc/thread-self/schedstat")
        .ok()
        .and_then(|s| s.split_whitespace().next()?.parse::<u64>().ok())
        .map_or_else(|| wall.elapsed().as_secs_f64(), |ns| ns as f64 / 1e9)
}

/// Seconds of CPU that `f` takes, and its result.
fn timed<T>(f: impl FnOnce() -> T) -> (f64, T) {
    let epoch = Instant::now();
    let t0 = cpu_s(epoch);
    let out = f();
    (cpu_s(epoch) - t0, out)
}

/// SplitMix64.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() * n as f64) as usize % n
    }
}

fn euclidean(points: &[(f64, f64)]) -> DistanceMatrix {
    DistanceMatrix::from_fn(points.len(), |i, j| {
        (points[i].0 - points[j].0).hypot(points[i].1 - points[j].1)
    })
    .unwrap()
}

/// A 160 × 160 cell (8 × 8 m) maze-like building: a grid of walls with random doors and
/// random pillars.
fn maze(rng: &mut Rng) -> OccupancyGrid {
    let n = 160;
    let mut g = OccupancyGrid::filled(n, n, Cell::Free, 0.05, Pose2D::default()).unwrap();
    for r in 0..n {
        for c in 0..n {
            if r < 2 || c < 2 || r >= n - 2 || c >= n - 2 {
                g.set(c, r, Cell::Occupied);
            }
        }
    }
    for k in 1..4 {
        let at = k * 40;
        for i in 0..n {
            for t in 0..2 {
                g.set(at + t, i, Cell::Occupied);
                g.set(i, at + t, Cell::Occupied);
            }
        }
    }
    // Open doors (14 cells) in most walls between cells of the 4 × 4 grid.
    for k in 1..4 {
        for j in 0..4 {
            for vertical in [true, false] {
                if rng.next() < 0.25 {
                    continue;
                }
                let start = j * 40 + 4 + rng.below(20);
                for i in start..start + 14 {
                    for t in 0..2 {
                        if vertical {
                            g.set(k * 40 + t, i, Cell::Free);
                        } else {
                            g.set(i, k * 40 + t, Cell::Free);
                        }
                    }
                }
            }
        }
    }
    for _ in 0..12 {
        let (c, r) = (4 + rng.below(n - 12), 4 + rng.below(n - 12));
        for dr in 0..5 {
            for dc in 0..5 {
                g.set(c + dc, r + dr, Cell::Occupied);
            }
        }
    }
    g
}

struct Gaps {
    gaps: Vec<f64>,
    exact_s: f64,
    heur_s: f64,
}

impl Gaps {
    fn new() -> Self {
        Self {
            gaps: Vec::new(),
            exact_s: 0.0,
            heur_s: 0.0,
        }
    }
    fn add(&mut self, m: &DistanceMatrix) {
        let (t, exact) = timed(|| held_karp::solve(m).unwrap().length);
        self.exact_s += t;
        let (t, h) = timed(|| heuristic::solve(m).length);
        self.heur_s += t;
        self.gaps
            .push(if exact > 0.0 { h / exact - 1.0 } else { 0.0 });
    }
    fn row(&self, label: &str) {
        let n = self.gaps.len() as f64;
        let mean = self.gaps.iter().sum::<f64>() / n * 100.0;
        let max = self.gaps.iter().copied().fold(0.0, f64::max) * 100.0;
        let optimal = self.gaps.iter().filter(|g| **g < 1e-9).count() as f64 / n * 100.0;
        let within = self.gaps.iter().filter(|g| **g <= 0.01).count() as f64 / n * 100.0;
        println!(
            "| {label} | {} | {mean:.4} | {max:.3} | {optimal:.2} | {within:.2} | {:.3} | {:.3} |",
            self.gaps.len(),
            self.exact_s * 1000.0 / n,
            self.heur_s * 1000.0 / n,
        );
    }
}

fn quality(per_size: usize) {
    println!("## Heuristic vs exact (Held-Karp), rooms 4–13\n");
    println!(
        "| instances | count | mean gap % | max gap % | optimal % | within 1 % | exact ms | heuristic ms |"
    );
    println!("| --- | --- | --- | --- | --- | --- | --- | --- |");
    let mut rng = Rng(2024);
    let mut all = Gaps::new();
    for kind in ["uniform", "clustered", "maze paths"] {
        let mut g = Gaps::new();
        let mut rooms_13 = Gaps::new();
        for rooms in 4..=13 {
            let count = if kind == "maze paths" {
                per_size / 5
            } else {
                per_size
            };
            for _ in 0..count {
                let m = match kind {
                    "uniform" => euclidean(
                        &(0..=rooms)
                            .map(|_| (rng.next() * 60.0, rng.next() * 40.0))
                            .collect::<Vec<_>>(),
                    ),
                    "clustered" => euclidean(
                        &(0..=rooms)
                            .map(|_| {
                                let cx = (rng.next() * 4.0).floor() * 25.0;
                                let cy = (rng.next() * 2.0).floor() * 25.0;
                                (cx + rng.next() * 6.0, cy + rng.next() * 6.0)
                            })
                            .collect::<Vec<_>>(),
                    ),
                    _ => {
                        let grid = maze(&mut rng);
                        let map = InflatedMap::new(
                            &grid,
                            InflationOptions {
                                robot_radius: 0.2,
                                unknown_is_obstacle: true,
                            },
                        )
                        .unwrap();
                        let pts: Vec<(f64, f64)> = (0..=rooms)
                            .map(|_| {
                                loop {
                                    let (c, r) = (rng.below(160), rng.below(160));
                                    if map.is_free_cell(c, r) {
                                        break map.cell_center(c, r);
                                    }
                                }
                            })
                            .collect();
                        let pm = path_matrix(
                            &map,
                            &pts,
                            MatrixOptions {
                                coarse_factor: 1,
                                snap_m: 0.5,
                            },
                        )
                        .unwrap();
                        let keep: Vec<usize> = (0..pts.len())
                            .filter(|&j| pm.matrix.get(0, j).is_finite())
                            .collect();
                        pm.matrix.select(&keep)
                    }
                };
                g.add(&m);
                all.add(&m);
                if m.size() == 14 {
                    rooms_13.add(&m);
                }
            }
        }
        g.row(kind);
        rooms_13.row(&format!("{kind}, 13 rooms only"));
    }
    all.row("all");
}

/// A building of `bands` corridors, each with `per_side` rooms above and below; rooms are
/// `room_w × room_h` cells, walls 4 cells, doors 18 cells, corridors `corridor` cells.
fn building(
    per_side: usize,
    bands: usize,
    room_w: usize,
    room_h: usize,
    corridor: usize,
) -> OccupancyGrid {
    let wall = 4;
    let w = per_side * (room_w + wall) + wall;
    let band_h = 2 * room_h + corridor + 3 * wall;
    let h = bands * (band_h - wall) + wall;
    let mut g = OccupancyGrid::filled(w, h, Cell::Occupied, 0.05, Pose2D::default()).unwrap();
    for b in 0..bands {
        let top = b * (band_h - wall);
        let corridor_top = top + wall + room_h + wall;
        for r in corridor_top..corridor_top + corridor {
            for c in wall..w - wall {
                g.set(c, r, Cell::Free);
            }
        }
        for k in 0..per_side {
            let left = wall + k * (room_w + wall);
            for (room_top, door_row) in [
                (top + wall, top + wall + room_h),
                (corridor_top + corridor + wall, corridor_top + corridor),
            ] {
                for r in room_top..room_top + room_h {
                    for c in left..left + room_w {
                        g.set(c, r, Cell::Free);
                    }
                }
                let door_c = left + room_w / 2 - 9;
                for r in door_row..door_row + wall {
                    for c in door_c..door_c + 18 {
                        g.set(c, r, Cell::Free);
                    }
                }
            }
        }
        // Stairs between the bands' corridors, at the left end.
        if b + 1 < bands {
            let next_corridor = corridor_top + (band_h - wall);
            for r in corridor_top..next_corridor {
                for c in wall..wall + 30 {
                    g.set(c, r, Cell::Free);
                }
            }
        }
    }
    g
}

fn room_centres(
    g: &OccupancyGrid,
    per_side: usize,
    bands: usize,
    room_w: usize,
    room_h: usize,
    corridor: usize,
) -> Vec<(f64, f64)> {
    let wall = 4;
    let band_h = 2 * room_h + corridor + 3 * wall;
    let mut out = Vec::new();
    for b in 0..bands {
        let top = b * (band_h - wall);
        let corridor_top = top + wall + room_h + wall;
        for k in 0..per_side {
            let cx = wall + k * (room_w + wall) + room_w / 2;
            out.push(g.cell_center(cx, top + wall + room_h / 2));
            out.push(g.cell_center(cx, corridor_top + corridor + wall + room_h / 2));
        }
    }
    out
}

fn speed() {
    println!("\n## 30-room building: CPU time of each step (release, 1 thread)\n");
    println!(
        "| building | cells | inflate ms | matrix ms (factor) | tour ms | solver | tour m | tour paths ms |"
    );
    println!("| --- | --- | --- | --- | --- | --- | --- | --- |");
    let sizes = [
        ("5 × 6 m rooms", 100, 120, 40),
        ("20 × 16.5 m rooms (office_g's size)", 405, 330, 60),
    ];
    for (name, room_w, room_h, corridor) in sizes {
        let g = building(5, 3, room_w, room_h, corridor);
        let rooms = room_centres(&g, 5, 3, room_w, room_h, corridor);
        assert_eq!(rooms.len(), 30);
        let start = g.cell_center(20, 4 + room_h + 4 + corridor / 2);
        let (inflate, map) = timed(|| InflatedMap::new(&g, InflationOptions::default()).unwrap());
        let points: Vec<(f64, f64)> = std::iter::once(start)
            .chain(rooms.iter().copied())
            .collect();
        for factor in [2, 1] {
            let mut opts = TourOptions::for_resolution(0.05);
            opts.matrix.coarse_factor = factor;
            let (matrix, pm) = timed(|| path_matrix(&map, &points, opts.matrix).unwrap());
            assert_eq!(pm.factor, factor);
            // The scheduler's CPU clock ticks coarsely: time 10 solves.
            let (tour, _) = timed(|| {
                for _ in 0..10 {
                    std::hint::black_box(solve(&pm.matrix, opts.exact_limit));
                }
            });
            let tour = tour / 10.0;
            let plan = plan_tour(&map, start, &rooms, opts).unwrap();
            assert!(plan.unreachable.is_empty());
            let (paths, legs) = timed(|| plan.paths(&map).unwrap());
            assert_eq!(legs.len(), 31);
            println!(
                "| {name} | {}×{} | {:.1} | {:.1} ({factor}) | {:.1} | {:?} | {:.1} | {:.1} |",
                g.width(),
                g.height(),
                inflate * 1000.0,
                matrix * 1000.0,
                tour * 1000.0,
                plan.solver,
                plan.length_m,
                paths * 1000.0,
            );
        }
    }
}

/// Live obstacles: local stamping against a full re-inflation with the distance transform.
fn obstacles() {
    println!("\n## Live obstacles on the office_g-sized building (CPU time)\n");
    println!("| step | ms |");
    println!("| --- | --- |");
    let g = building(5, 3, 405, 330, 60);
    let (full, mut map) = timed(|| InflatedMap::new(&g, InflationOptions::default()).unwrap());
    let mut rng = Rng(9);
    let spots: Vec<(f64, f64)> = (0..1000)
        .map(|_| g.cell_center(10 + rng.below(2000), 10 + rng.below(2100)))
        .collect();
    let (add, ids) = timed(|| {
        spots
            .iter()
            .map(|&(x, y)| {
                map.add_obstacle(LiveObstacle { x, y, radius: 0.3 })
                    .unwrap()
            })
            .collect::<Vec<_>>()
    });
    assert!(map.check_points(&spots).iter().all(|f| !f));
    let (check, _) = timed(|| {
        for _ in 0..1000 {
            std::hint::black_box(map.check_points(&spots));
        }
    });
    let (clear, _) = timed(|| {
        for id in ids {
            map.clear_obstacle(id);
        }
    });
    println!(
        "| full inflation (distance transform of 4.5 M cells) | {:.1} |",
        full * 1000.0
    );
    println!("| add one 0.3 m obstacle (mean of 1000) | {:.4} |", add);
    println!("| clear one obstacle (mean of 1000) | {:.4} |", clear);
    println!(
        "| check_points, 1000 points (mean of 1000 calls) | {:.4} |",
        check
    );
}

fn main() {
    let per_size = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(200);
    quality(per_size);
    speed();
    obstacles();
}
