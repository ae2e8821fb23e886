//! What the camera really saw: a grid of the map's cells, marked from the robot poses observed
//! while detection runs (navigation feedback), with the same ray model the planner uses.

use std::sync::Arc;

use roomtour_robot::Pose2D;
use roomtour_robot::grid::OccupancyGrid;

use super::bits::BitSet;
use super::rays::ViewRays;

/// The cells the camera saw so far (image order, a bit per map cell).
#[derive(Debug, Clone)]
pub struct SeenGrid {
    grid: Arc<OccupancyGrid>,
    rays: Arc<ViewRays>,
    seen: BitSet,
    /// How many cells are marked seen.
    marked: usize,
    /// [`ViewRays::offsets_for`] the grid's width.
    offsets: Vec<isize>,
    /// [`ViewRays::fov_key`] of the last pose: a pose with the same key sees the same cells.
    last: Option<(usize, usize, i64, i64)>,
}

impl SeenGrid {
    /// Nothing seen yet on `grid`, with a camera cast by `rays`.
    pub fn new(grid: Arc<OccupancyGrid>, rays: Arc<ViewRays>) -> Self {
        let seen = BitSet::new(grid.cells().len());
        let offsets = rays.offsets_for(grid.width());
        Self {
            grid,
            rays,
            seen,
            marked: 0,
            offsets,
            last: None,
        }
    }

    /// Marks what the camera sees with the robot at `robot` (a pose with the camera in the
    /// same cell looking along the same rays as the last one is free).
    pub fn observe(&mut self, robot: Pose2D) {
        let Some(key) = self.rays.fov_key(&self.grid, robot) else {
            return;
        };
        if self.last == Some(key) {
            return;
        }
        self.last = Some(key);
        let (seen, marked) = (&mut self.seen, &mut self.marked);
        self.rays
            .cast_fov(&self.grid, Some(&self.offsets), robot, |_, _, i| {
                if seen.insert(i) {
                    *marked += 1;
                }
            });
    }

    /// How many cells were seen so far: a count of some cells can change by at most as much
    /// as this did.
    pub fn marked(&self) -> usize {
        self.marked
    }

    /// Whether map cell index `i` (image order) was seen.
    pub fn is_seen(&self, i: usize) -> bool {
        self.seen.contains(i)
    }

    /// The rays (and camera) it casts with.
    pub fn rays(&self) -> &Arc<ViewRays> {
        &self.rays
    }
}
