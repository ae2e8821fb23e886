//! The occupancy grid: cells in image order (row 0 is the top row of the map image, rows run
//! downwards), a resolution in metres per cell and the map-frame pose of the lower-left cell's
//! corner (ROS map_server convention).
//!
//! Spatial primitives on grids, shared by map analysis and the simulator:
//! * [`distance`]: exact Euclidean distance transform (linear time) to obstacles or any cells;
//! * [`path`]: 8-connected shortest paths (A*, Dijkstra to all cells, a downsampled grid);
//! * [`BitSet`]: one bit per cell for map-sized yes/no layers.

mod bits;
mod cell;
pub mod distance;
pub mod path;
mod transform;

pub use bits::BitSet;
pub use cell::Cell;
pub use transform::GridTransform;

use std::sync::Arc;

use serde::{Deserialize, Deserializer, Serialize, Serializer};
use thiserror::Error;

use crate::Pose2D;

/// Errors building a grid.
#[derive(Debug, Clone, Error, PartialEq)]
pub enum GridError {
    /// The cell vector does not hold `width × height` cells.
    #[error("grid of {width}x{height} needs {expected} cells, got {got}")]
    SizeMismatch {
        /// Grid width in cells.
        width: usize,
        /// Grid height in cells.
        height: usize,
        /// `width × height`.
        expected: usize,
        /// Cells supplied.
        got: usize,
    },
    /// The resolution is not a positive finite number.
    #[error("resolution must be a positive number of metres per cell, got {0}")]
    BadResolution(f64),
}

/// A 2D occupancy grid map.
///
/// Clones share the cells (one byte per cell, held once however many parts of a mission keep
/// the map: the session, the simulator, the mission's context); [`OccupancyGrid::set`] on a
/// shared grid copies them first (copy on write), so a clone never sees another's changes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OccupancyGrid {
    width: usize,
    height: usize,
    #[serde(serialize_with = "cells_out", deserialize_with = "cells_in")]
    cells: Arc<[Cell]>,
    transform: GridTransform,
}

/// Serializes the shared cells as a plain sequence.
fn cells_out<S: Serializer>(cells: &Arc<[Cell]>, s: S) -> Result<S::Ok, S::Error> {
    cells.as_ref().serialize(s)
}

/// Reads a plain sequence of cells.
fn cells_in<'de, D: Deserializer<'de>>(d: D) -> Result<Arc<[Cell]>, D::Error> {
    Vec::<Cell>::deserialize(d).map(Arc::from)
}

impl OccupancyGrid {
    /// A grid of `width × height` cells, all `fill`.
    pub fn filled(
        width: usize,
        height: usize,
        fill: Cell,
        resolution: f64,
        origin: Pose2D,
    ) -> Result<Self, GridError> {
        Self::from_cells(
            width,
            height,
            vec![fill; width * height],
            resolution,
            origin,
        )
    }

    /// A grid from cells in image order (row-major, row 0 at the top).
    pub fn from_cells(
        width: usize,
        height: usize,
        cells: Vec<Cell>,
        resolution: f64,
        origin: Pose2D,
    ) -> Result<Self, GridError> {
        if !(resolution.is_finite() && resolution > 0.0) {
            return Err(GridError::BadResolution(resolution));
        }
        if cells.len() != width * height {
            return Err(GridError::SizeMismatch {
                width,
                height,
                expected: width * height,
                got: cells.len(),
            });
        }
        Ok(Self {
            width,
            height,
            cells: cells.into(),
            transform: GridTransform::new(height, resolution, origin),
        })
    }

    /// Width in cells (image columns).
    pub fn width(&self) -> usize {
        self.width
    }

    /// Height in cells (image rows).
    pub fn height(&self) -> usize {
        self.height
    }

    /// Metres per cell.
    pub fn resolution(&self) -> f64 {
        self.transform.resolution()
    }

    /// Map-frame pose of the lower-left corner of the grid.
    pub fn origin(&self) -> Pose2D {
        self.transform.origin()
    }

    /// The cell ↔ map-frame transform of this grid.
    pub fn transform(&self) -> &GridTransform {
        &self.transform
    }

    /// All cells in image order.
    pub fn cells(&self) -> &[Cell] {
        &self.cells
    }

    /// Index of cell (`col`, `row`) into [`Self::cells`].
    pub fn index(&self, col: usize, row: usize) -> usize {
        row * self.width + col
    }

    /// The cell at (`col`, `row`), or `None` outside the grid.
    pub fn get(&self, col: usize, row: usize) -> Option<Cell> {
        (col < self.width && row < self.height).then(|| self.cells[self.index(col, row)])
    }

    /// Sets the cell at (`col`, `row`); outside the grid nothing happens.
    pub fn set(&mut self, col: usize, row: usize, cell: Cell) {
        if col < self.width && row < self.height {
            let i = self.index(col, row);
            // Shared cells are copied before the change (see the type's documentation).
            Arc::make_mut(&mut self.cells)[i] = cell;
        }
    }

    /// Whether (`col`, `row`) is inside the grid and free.
    pub fn is_free(&self, col: usize, row: usize) -> bool {
        self.get(col, row) == Some(Cell::Free)
    }

    /// Number of free cells.
    pub fn free_count(&self) -> usize {
        self.cells.iter().filter(|c| **c == Cell::Free).count()
    }

    /// The cell containing the map-frame point (`x`, `y`), or `None` outside the grid.
    pub fn cell_at(&self, x: f64, y: f64) -> Option<(usize, usize)> {
        let (col, row) = self.transform.world_to_cell(x, y);
        (col >= 0 && row >= 0 && (col as usize) < self.width && (row as usize) < self.height)
            .then_some((col as usize, row as usize))
    }

    /// Map-frame coordinates of the centre of cell (`col`, `row`).
    pub fn cell_center(&self, col: usize, row: usize) -> (f64, f64) {
        self.transform
            .cell_to_world(col as f64 + 0.5, row as f64 + 0.5)
    }
}
