//! The rooms of one building split among several robots: one closed tour per robot (from its
//! start, through its rooms, back to its start), minimising the **makespan** — the time at
//! which the last robot is back.
//!
//! A robot's time is its travel (path length / speed) plus the work of its rooms (inspection
//! path and time at viewpoints, estimated by the caller).
//!
//! * [`exact`]: the optimum by dynamic programming over room subsets, up to
//!   [`exact::MAX_ROOMS`] rooms;
//! * [`auction`]: above that, an auction (each room goes to the robot whose finish time grows
//!   least, as Open-RMF's default bid rule does) improved by moving and swapping rooms between
//!   robots, then each robot's order is re-planned by [`crate::tour::solve`].
//!
//! Rooms no robot can reach are listed in [`Allocation::unreachable`], never dropped. When a
//! robot drops out, call [`allocate`] again with the others' current positions and the rooms
//! not yet done: that is the re-auction.

pub mod auction;
pub mod exact;
pub mod finds;
pub mod ledger;
pub mod selection;

use thiserror::Error;

use crate::tour::matrix::DistanceMatrix;

/// The work time per m² of a room's floor assumed when nothing better is known (s/m²): a
/// rough inspection rate (sweep and viewpoint stops), for `roomtour plan --robots`.
pub const DEFAULT_WORK_S_PER_M2: f64 = 1.0;

/// Time comparisons below this (s) count as ties, so searches end.
const EPS_S: f64 = 1e-9;

/// Errors of fleet allocation.
#[derive(Debug, Clone, Error, PartialEq)]
pub enum FleetError {
    /// No robot to allocate to.
    #[error("a fleet needs at least one robot")]
    NoRobots,
    /// The matrix does not have one node per robot start and per room.
    #[error("the distance matrix has {got} nodes; expected {robots} robot starts + {rooms} rooms")]
    MatrixSize {
        /// Robots.
        robots: usize,
        /// Rooms (from the work list).
        rooms: usize,
        /// Nodes in the matrix.
        got: usize,
    },
    /// A room's work estimate is negative, infinite or NaN.
    #[error("room {room}: work estimate {value} s; expected a finite time >= 0")]
    Work {
        /// Room index.
        room: usize,
        /// The value given.
        value: f64,
    },
    /// The speed is not a positive finite number.
    #[error("robot speed {0} m/s; expected a finite speed > 0")]
    Speed(f64),
}

/// What to allocate: robots' starts and rooms as nodes of one distance matrix.
#[derive(Debug, Clone, PartialEq)]
pub struct FleetProblem {
    matrix: DistanceMatrix,
    robots: usize,
    work_s: Vec<f64>,
    speed_mps: f64,
}

impl FleetProblem {
    /// `matrix` has the robots' starts as nodes `0..robots` and room `i` as node `robots + i`
    /// (path lengths in m, infinite = no path); `work_s[i]` is room `i`'s work time; robots
    /// drive at `speed_mps`.
    pub fn new(
        matrix: DistanceMatrix,
        robots: usize,
        work_s: Vec<f64>,
        speed_mps: f64,
    ) -> Result<Self, FleetError> {
        if robots == 0 {
            return Err(FleetError::NoRobots);
        }
        if matrix.size() != robots + work_s.len() {
            return Err(FleetError::MatrixSize {
                robots,
                rooms: work_s.len(),
                got: matrix.size(),
            });
        }
        if let Some(room) = work_s.iter().position(|w| !(w.is_finite() && *w >= 0.0)) {
            return Err(FleetError::Work {
                room,
                value: work_s[room],
            });
        }
        if !(speed_mps.is_finite() && speed_mps > 0.0) {
            return Err(FleetError::Speed(speed_mps));
        }
        Ok(Self {
            matrix,
            robots,
            work_s,
            speed_mps,
        })
    }

    /// Number of robots.
    pub fn robots(&self) -> usize {
        self.robots
    }

    /// Number of rooms.
    pub fn rooms(&self) -> usize {
        self.work_s.len()
    }

    /// The matrix node of room `room`.
    fn node(&self, room: usize) -> usize {
        self.robots + room
    }

    /// Whether robot `robot` can reach room `room` (and come back).
    pub fn reaches(&self, robot: usize, room: usize) -> bool {
        let n = self.node(room);
        self.matrix.get(robot, n).is_finite() && self.matrix.get(n, robot).is_finite()
    }

    /// Path length of robot `robot`'s closed tour through `rooms` in that order (m).
    pub fn travel_m(&self, robot: usize, rooms: &[usize]) -> f64 {
        let mut at = robot;
        let mut len = 0.0;
        for &r in rooms {
            let n = self.node(r);
            len += self.matrix.get(at, n);
            at = n;
        }
        len + self.matrix.get(at, robot)
    }

    /// The time robot `robot` needs for `rooms` in that order (s): travel plus work.
    pub fn finish_s(&self, robot: usize, rooms: &[usize]) -> f64 {
        self.travel_m(robot, rooms) / self.speed_mps
            + rooms.iter().map(|&r| self.work_s[r]).sum::<f64>()
    }

    /// Path length between two matrix nodes (m).
    fn dist(&self, a: usize, b: usize) -> f64 {
        self.matrix.get(a, b)
    }
}

/// One robot's share.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct RobotTour {
    /// Room indices in visiting order.
    pub rooms: Vec<usize>,
    /// Length of the closed tour (m).
    pub travel_m: f64,
    /// When the robot is back at its start (s): travel plus work.
    pub finish_s: f64,
}

/// Which solver made an allocation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FleetSolver {
    /// Dynamic programming over room subsets: the least makespan.
    Exact,
    /// Auction plus moves between robots.
    Auction,
}

/// The rooms split among the robots.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct Allocation {
    /// One tour per robot, in robot order (possibly empty).
    pub tours: Vec<RobotTour>,
    /// Rooms no robot can reach.
    pub unreachable: Vec<usize>,
    /// The latest finish (s).
    pub makespan_s: f64,
    /// The solver used.
    pub solver: FleetSolver,
}

impl Allocation {
    /// Builds the allocation of `orders` (room orders per robot).
    fn of(
        p: &FleetProblem,
        orders: Vec<Vec<usize>>,
        unreachable: Vec<usize>,
        solver: FleetSolver,
    ) -> Self {
        let tours: Vec<RobotTour> = orders
            .into_iter()
            .enumerate()
            .map(|(r, rooms)| RobotTour {
                travel_m: if rooms.is_empty() {
                    0.0
                } else {
                    p.travel_m(r, &rooms)
                },
                finish_s: if rooms.is_empty() {
                    0.0
                } else {
                    p.finish_s(r, &rooms)
                },
                rooms,
            })
            .collect();
        let makespan_s = tours.iter().map(|t| t.finish_s).fold(0.0, f64::max);
        Self {
            tours,
            unreachable,
            makespan_s,
            solver,
        }
    }
}

/// Splits the rooms of `p` among its robots: exact up to `exact_limit` reachable rooms (at most
/// [`exact::MAX_ROOMS`]), by auction above.
pub fn allocate(p: &FleetProblem, exact_limit: usize) -> Allocation {
    let (reachable, unreachable): (Vec<usize>, Vec<usize>) =
        (0..p.rooms()).partition(|&room| (0..p.robots()).any(|r| p.reaches(r, room)));
    if reachable.len() <= exact_limit
        && let Some(orders) = exact::solve(p, &reachable)
    {
        return Allocation::of(p, orders, unreachable, FleetSolver::Exact);
    }
    let orders = auction::solve(p, &reachable);
    Allocation::of(p, orders, unreachable, FleetSolver::Auction)
}

#[cfg(test)]
mod tests;
