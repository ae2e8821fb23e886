#![allow(clippy::unwrap_used, clippy::expect_used)]

use super::matrix::{DistanceMatrix, MatrixOptions};
use super::*;
use crate::inflation::{InflatedMap, InflationOptions};
use crate::test_rng::Rng;
use proptest::prelude::*;
use roomtour_robot::Pose2D;
use roomtour_robot::grid::{Cell, OccupancyGrid};

fn euclidean(points: &[(f64, f64)]) -> DistanceMatrix {
    DistanceMatrix::from_fn(points.len(), |i, j| {
        (points[i].0 - points[j].0).hypot(points[i].1 - points[j].1)
    })
    .unwrap()
}

fn brute_force(m: &DistanceMatrix) -> f64 {
    fn go(m: &DistanceMatrix, at: usize, left: &mut Vec<usize>, len: f64, best: &mut f64) {
        if left.is_empty() {
            *best = best.min(len + m.get(at, 0));
            return;
        }
        for k in 0..left.len() {
            let n = left.swap_remove(k);
            go(m, n, left, len + m.get(at, n), best);
            left.push(n);
            let last = left.len() - 1;
            left.swap(k, last);
        }
    }
    let mut best = f64::INFINITY;
    go(m, 0, &mut (1..m.size()).collect(), 0.0, &mut best);
    if m.size() <= 1 { 0.0 } else { best }
}

fn is_permutation(order: &[usize], n: usize) -> bool {
    let mut seen = vec![false; n];
    order.len() + 1 == n
        && order
            .iter()
            .all(|&k| k >= 1 && k < n && !std::mem::replace(&mut seen[k], true))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn held_karp_equals_brute_force(
        size in 1usize..8,
        values in proptest::collection::vec(0.0f64..100.0, 64),
    ) {
        // Asymmetric on purpose: Held-Karp does not assume symmetry.
        let m = DistanceMatrix::from_fn(size, |i, j| values[i * 8 + j]).unwrap();
        let t = held_karp::solve(&m).unwrap();
        prop_assert!(is_permutation(&t.order, size));
        prop_assert!((t.length - m.tour_length(&t.order)).abs() < 1e-9);
        prop_assert!((t.length - brute_force(&m)).abs() < 1e-9);
    }

    #[test]
    fn heuristic_gives_a_valid_tour_never_shorter_than_the_optimum(
        points in proptest::collection::vec((0.0f64..50.0, 0.0f64..50.0), 1..10),
    ) {
        let m = euclidean(&points);
        let h = heuristic::solve(&m);
        prop_assert!(is_permutation(&h.order, m.size()));
        prop_assert!((h.length - m.tour_length(&h.order)).abs() < 1e-9);
        prop_assert!(h.length + 1e-9 >= held_karp::solve(&m).unwrap().length);
    }
}

#[test]
fn heuristic_within_one_percent_of_exact_on_fixed_instances() {
    // 40 fixed instances of 4–13 rooms, uniform and clustered points; the bench
    // (examples/tour_bench.rs) measures thousands.
    let mut rng = Rng(7);
    let mut worst: f64 = 0.0;
    for k in 0..40 {
        let rooms = 4 + k % 10;
        let clustered = k % 2 == 1;
        let points: Vec<(f64, f64)> = (0..=rooms)
            .map(|_| {
                if clustered {
                    let cx = (rng.next() * 3.0).floor() * 20.0;
                    (cx + rng.next() * 5.0, rng.next() * 5.0)
                } else {
                    (rng.next() * 60.0, rng.next() * 40.0)
                }
            })
            .collect();
        let m = euclidean(&points);
        let exact = held_karp::solve(&m).unwrap().length;
        let h = heuristic::solve(&m).length;
        worst = worst.max(h / exact - 1.0);
    }
    assert!(worst <= 0.01, "worst gap {:.3} %", worst * 100.0);
}

#[test]
fn exact_limit_chooses_the_solver() {
    let mut rng = Rng(3);
    let pts: Vec<(f64, f64)> = (0..15)
        .map(|_| (rng.next() * 10.0, rng.next() * 10.0))
        .collect();
    let m = euclidean(&pts);
    assert_eq!(solve(&m, 13).1, Solver::Heuristic);
    assert_eq!(solve(&m, 14).1, Solver::Exact);
    assert_eq!(
        solve(&m.select(&(0..14).collect::<Vec<_>>()), 13).1,
        Solver::Exact
    );
    assert!(matches!(
        held_karp::solve(&euclidean(&vec![(0.0, 0.0); 18])),
        Err(TourError::TooManyForExact { rooms: 17, .. })
    ));
}

#[test]
fn bad_matrices_are_errors() {
    assert!(matches!(
        DistanceMatrix::new(2, vec![0.0; 3]),
        Err(TourError::MatrixSize { size: 2, got: 3 })
    ));
    assert!(matches!(
        DistanceMatrix::new(2, vec![0.0, -1.0, 1.0, 0.0]),
        Err(TourError::MatrixValue { row: 0, col: 1, .. })
    ));
}

/// A building (0.05 m cells) of three rooms in a row, 60 × 60 cells each, joined by doors
/// `door` cells wide, plus a closed fourth room below the first.
fn building(door: usize) -> OccupancyGrid {
    let (w, h) = (190, 130);
    let mut g = OccupancyGrid::filled(w, h, Cell::Free, 0.05, Pose2D::default()).unwrap();
    for r in 0..h {
        for c in 0..w {
            let wall_c = c < 4 || c >= w - 4 || (c % 62 < 4 && c > 0);
            let wall_r = r < 4 || r >= h - 4 || (64..68).contains(&r);
            let door_open = wall_c && r >= 30 && r < 30 + door && c > 4 && c < w - 4;
            if (wall_c && !door_open) || wall_r {
                g.set(c, r, Cell::Occupied);
            }
        }
    }
    g
}

fn inflated(g: &OccupancyGrid) -> InflatedMap {
    InflatedMap::new(
        g,
        InflationOptions {
            robot_radius: 0.2,
            unknown_is_obstacle: true,
        },
    )
    .unwrap()
}

#[test]
fn plans_a_building_and_reports_the_closed_room() {
    let g = building(20);
    let map = inflated(&g);
    let centre = |c: usize, r: usize| g.cell_center(c, r);
    // Rooms (by index): the far room, the closed room below, the middle room.
    let rooms = [centre(155, 34), centre(34, 98), centre(96, 34)];
    let start = centre(20, 20);
    let opts = TourOptions::for_resolution(0.05);
    let plan = plan_tour(&map, start, &rooms, opts).unwrap();
    assert_eq!(plan.unreachable, vec![1]);
    assert!(plan.order == vec![2, 0] || plan.order == vec![0, 2]);
    assert_eq!(plan.solver, Solver::Exact);
    assert_eq!(plan.factor, 2);
    assert!(plan.matrix.get(0, 2).is_infinite() && plan.matrix.get(2, 3).is_infinite());
    // Start → far room ≈ (155 − 20) cells along x, detours at the doors: ≥ the straight line.
    let straight = ((155.0f64 - 20.0).powi(2) + 14.0f64.powi(2)).sqrt() * 0.05;
    let d = plan.matrix.get(0, 1);
    assert!(
        d >= straight - 0.15 && d < straight * 1.15,
        "{d} vs {straight}"
    );
    // The legs follow real paths: start → room → room → start, all on free cells.
    let legs = plan.paths(&map).unwrap();
    assert_eq!(legs.len(), 3);
    for leg in &legs {
        assert!(leg.cells.iter().all(|&(c, r)| map.is_free_cell(c, r)));
    }
    let fine: f64 = legs.iter().map(|l| l.length_m(0.05)).sum();
    assert!(
        (fine - plan.length_m).abs() < 0.3,
        "coarse {} vs fine {fine}",
        plan.length_m
    );
}

#[test]
fn coarse_lengths_match_full_resolution() {
    let g = building(20);
    let map = inflated(&g);
    let pts = [
        g.cell_center(20, 20),
        g.cell_center(96, 34),
        g.cell_center(155, 50),
    ];
    let coarse = matrix::path_matrix(
        &map,
        &pts,
        MatrixOptions {
            coarse_factor: 2,
            snap_m: 0.5,
        },
    )
    .unwrap();
    let fine = matrix::path_matrix(
        &map,
        &pts,
        MatrixOptions {
            coarse_factor: 1,
            snap_m: 0.5,
        },
    )
    .unwrap();
    assert_eq!(coarse.factor, 2);
    for i in 0..3 {
        for j in 0..3 {
            let (a, b) = (coarse.matrix.get(i, j), fine.matrix.get(i, j));
            assert!((a - b).abs() <= 0.15, "({i}, {j}): coarse {a} vs fine {b}");
        }
    }
}

#[test]
fn narrow_door_falls_back_to_full_resolution() {
    // Door of 13 cells with a 0.3 m radius leaves a gap of 1 cell: impassable for 4×4
    // blocks, passable at full resolution.
    let g = building(13);
    let map = InflatedMap::new(
        &g,
        InflationOptions {
            robot_radius: 0.3,
            unknown_is_obstacle: true,
        },
    )
    .unwrap();
    let pts = [g.cell_center(30, 36), g.cell_center(96, 36)];
    let pm = matrix::path_matrix(
        &map,
        &pts,
        MatrixOptions {
            coarse_factor: 4,
            snap_m: 0.5,
        },
    )
    .unwrap();
    assert_eq!(pm.factor, 1, "fell back");
    assert!(pm.matrix.get(0, 1).is_finite());
}

#[test]
fn blocked_start_is_an_error_and_no_rooms_is_an_empty_tour() {
    let g = building(20);
    let map = inflated(&g);
    let opts = TourOptions::for_resolution(0.05);
    assert!(matches!(
        plan_tour(&map, (-10.0, -10.0), &[], opts),
        Err(TourError::StartBlocked { .. })
    ));
    // Start next to a wall (inside the inflation zone) is snapped.
    let plan = plan_tour(&map, g.cell_center(5, 30), &[], opts).unwrap();
    assert!(plan.order.is_empty() && plan.unreachable.is_empty());
    assert_eq!(plan.length_m, 0.0);
}
