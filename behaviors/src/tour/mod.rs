//! The order of the rooms: a closed tour from the start through every reachable room centre
//! and back, on path lengths over the inflated map.
//!
//! * [`matrix`]: the distance matrix (one Dijkstra per node, on a downsampled grid where that
//!   is exact enough);
//! * [`held_karp`]: the exact tour, used up to [`TourOptions::exact_limit`] rooms (13);
//! * [`heuristic`]: nearest neighbour + 2-opt + Or-opt above that;
//! * [`neighbour_search`]: the heuristic's 2-opt and Or-opt for many rooms (moves towards each
//!   room's nearest rooms only);
//! * [`room_graph`]: the distance matrix through a graph of the segmented rooms, used by
//!   [`plan_tour_in_rooms`] where the tour is heuristic anyway (many rooms).
//!
//! Rooms that cannot be reached from the start (or whose centre has no free cell near it on
//! the inflated map) are listed in [`TourPlan::unreachable`], never dropped silently.

mod distance_matrix;
pub mod held_karp;
pub mod heuristic;
pub mod matrix;
pub mod neighbour_search;
pub mod room_graph;

use roomtour_robot::grid::path::{GridPath, PathError, SearchGrid};
use thiserror::Error;

use crate::inflation::InflatedMap;
use crate::segmentation::Segmentation;
use matrix::{DistanceMatrix, MatrixOptions, PathMatrix, path_matrix, path_matrix_in_rooms};

/// Errors of tour planning.
#[derive(Debug, Clone, Error, PartialEq)]
pub enum TourError {
    /// A matrix does not hold `size × size` values.
    #[error("distance matrix of size {size} needs size*size values, got {got}")]
    MatrixSize {
        /// Number of nodes.
        size: usize,
        /// Values supplied.
        got: usize,
    },
    /// A matrix entry is negative or NaN.
    #[error("distance matrix entry ({row}, {col}) is {value}; expected a length >= 0")]
    MatrixValue {
        /// Row.
        row: usize,
        /// Column.
        col: usize,
        /// The value.
        value: f64,
    },
    /// Too many rooms for the exact solver.
    #[error("{rooms} rooms are too many for the exact solver (at most {max})")]
    TooManyForExact {
        /// Rooms asked for.
        rooms: usize,
        /// The limit.
        max: usize,
    },
    /// The start has no free cell of the inflated map near it.
    #[error("start ({x}, {y}) has no free cell of the inflated map within {snap_m} m")]
    StartBlocked {
        /// Start x (m).
        x: f64,
        /// Start y (m).
        y: f64,
        /// The snap distance (m).
        snap_m: f64,
    },
    /// The room labels do not cover the map one per cell.
    #[error("room labels: {got} labels for a {width}x{height} map")]
    LabelsSize {
        /// Map width, cells.
        width: usize,
        /// Map height, cells.
        height: usize,
        /// Labels given.
        got: usize,
    },
    /// A path search failed.
    #[error(transparent)]
    Path(#[from] PathError),
}

/// From this many rooms on, [`plan_tour_in_rooms`] takes the distance matrix from the room
/// graph: below it the coarse-grid searches of [`path_matrix`] cost less (measured:
/// `examples/room_graph_bench.rs`: office_g's 34 rooms 0.30 CPU s against 1.65; the
/// 130-office building's 131 rooms 1.07 against 0.55).
pub const ROOM_GRAPH_MIN_ROOMS: usize = 64;

/// A closed tour: node 0 (the start), then `order`, then back to 0.
#[derive(Debug, Clone, PartialEq)]
pub struct Tour {
    /// The nodes after the start, in visiting order (indices into the matrix, never 0).
    pub order: Vec<usize>,
    /// Length of the closed tour.
    pub length: f64,
}

/// Which solver made a tour.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Solver {
    /// Held-Karp: the optimum.
    Exact,
    /// Nearest neighbour + 2-opt + Or-opt.
    Heuristic,
}

/// How to plan a tour.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TourOptions {
    /// Up to this many reachable rooms the tour is exact (at most [`held_karp::MAX_ROOMS`]).
    pub exact_limit: usize,
    /// How the distance matrix is searched.
    pub matrix: MatrixOptions,
}

impl TourOptions {
    /// Defaults for a map of `resolution` m/cell.
    pub fn for_resolution(resolution: f64) -> Self {
        Self {
            exact_limit: 13,
            matrix: MatrixOptions::for_resolution(resolution),
        }
    }
}

/// The shortest closed tour through all nodes of `m` from node 0: exact up to `exact_limit`
/// nodes besides the start, heuristic above.
pub fn solve(m: &DistanceMatrix, exact_limit: usize) -> (Tour, Solver) {
    let rooms = m.size().saturating_sub(1);
    if rooms <= exact_limit.min(held_karp::MAX_ROOMS)
        && let Ok(t) = held_karp::solve(m)
    {
        return (t, Solver::Exact);
    }
    (heuristic::solve(m), Solver::Heuristic)
}

/// A planned room tour.
#[derive(Debug, Clone, PartialEq)]
pub struct TourPlan {
    /// Indices into the rooms given to [`plan_tour`], in visiting order (reachable rooms only).
    pub order: Vec<usize>,
    /// Length of the closed tour (m).
    pub length_m: f64,
    /// Indices of rooms that cannot be reached from the start.
    pub unreachable: Vec<usize>,
    /// Path lengths (m) between all nodes: index 0 the start, index i room i − 1; infinite
    /// where there is no path.
    pub matrix: DistanceMatrix,
    /// The free cell used for each node (start first); `None` for a room without one.
    pub cells: Vec<Option<(usize, usize)>>,
    /// The solver that made the tour.
    pub solver: Solver,
    /// The downsampling factor of the distance matrix (1 = full resolution).
    pub factor: usize,
}

impl TourPlan {
    /// The grid paths of the closed tour, leg by leg (start → first room … last room → start),
    /// on the full-resolution inflated map.
    pub fn paths(&self, map: &InflatedMap) -> Result<Vec<GridPath>, TourError> {
        let mut nodes: Vec<usize> = Vec::with_capacity(self.order.len() + 2);
        nodes.push(0);
        nodes.extend(self.order.iter().map(|r| r + 1));
        nodes.push(0);
        let grid = SearchGrid::new(map);
        let mut out = Vec::with_capacity(nodes.len());
        for leg in nodes.windows(2) {
            let (Some(a), Some(b)) = (self.cells[leg[0]], self.cells[leg[1]]) else {
                continue;
            };
            if leg[0] != leg[1] {
                out.push(grid.astar(a, b)?);
            }
        }
        Ok(out)
    }
}

/// Plans the closed tour from `start` through the room centres `rooms` (map frame, metres).
pub fn plan_tour(
    map: &InflatedMap,
    start: (f64, f64),
    rooms: &[(f64, f64)],
    options: TourOptions,
) -> Result<TourPlan, TourError> {
    let points = with_start(start, rooms);
    let pm = path_matrix(map, &points, options.matrix)?;
    finish(pm, start, options)
}

/// [`plan_tour`] for rooms of a segmentation whose room id per map cell is `labels` (image
/// order, 0 = no room). From [`ROOM_GRAPH_MIN_ROOMS`] rooms on (and above
/// [`TourOptions::exact_limit`], so exact tours keep their matrix), the distance matrix comes
/// from the room graph ([`room_graph`]: far faster on large buildings, lengths a little
/// longer); otherwise from [`path_matrix`] as in [`plan_tour`].
pub fn plan_tour_in_rooms<L>(
    map: &InflatedMap,
    labels: &[L],
    start: (f64, f64),
    rooms: &[(f64, f64)],
    options: TourOptions,
) -> Result<TourPlan, TourError>
where
    L: Copy + Into<u32> + Sync,
{
    let points = with_start(start, rooms);
    let pm = if rooms.len() > options.exact_limit && rooms.len() >= ROOM_GRAPH_MIN_ROOMS {
        path_matrix_in_rooms(map, labels, &points, options.matrix)?
    } else {
        path_matrix(map, &points, options.matrix)?
    };
    finish(pm, start, options)
}

/// The start followed by the room centres: the nodes of the matrix.
fn with_start(start: (f64, f64), rooms: &[(f64, f64)]) -> Vec<(f64, f64)> {
    let mut points = Vec::with_capacity(rooms.len() + 1);
    points.push(start);
    points.extend_from_slice(rooms);
    points
}

/// The tour on the matrix `pm` of the start (node 0) and the rooms.
fn finish(pm: PathMatrix, start: (f64, f64), options: TourOptions) -> Result<TourPlan, TourError> {
    if pm.cells[0].is_none() {
        return Err(TourError::StartBlocked {
            x: start.0,
            y: start.1,
            snap_m: options.matrix.snap_m,
        });
    }
    let (reachable, unreachable): (Vec<usize>, Vec<usize>) =
        (1..pm.cells.len()).partition(|&j| pm.matrix.get(0, j).is_finite());
    let mut keep = Vec::with_capacity(reachable.len() + 1);
    keep.push(0);
    keep.extend_from_slice(&reachable);
    let sub = pm.matrix.select(&keep);
    let (tour, solver) = solve(&sub, options.exact_limit);
    Ok(TourPlan {
        order: tour.order.iter().map(|&k| keep[k] - 1).collect(),
        length_m: tour.length,
        unreachable: unreachable.iter().map(|j| j - 1).collect(),
        matrix: pm.matrix,
        cells: pm.cells,
        solver,
        factor: pm.factor,
    })
}

/// [`plan_tour_in_rooms`] through the centres of the rooms of `seg`, with its labels; indices
/// in the plan are into `seg.rooms` (room `seg.rooms[i]` has id `seg.rooms[i].id`).
pub fn plan_rooms(
    map: &InflatedMap,
    start: (f64, f64),
    seg: &Segmentation,
    options: TourOptions,
) -> Result<TourPlan, TourError> {
    let centres: Vec<(f64, f64)> = seg
        .rooms
        .iter()
        .map(|r| (r.centre[0], r.centre[1]))
        .collect();
    plan_tour_in_rooms(map, &seg.labels, start, &centres, options)
}

#[cfg(test)]
mod tests;
