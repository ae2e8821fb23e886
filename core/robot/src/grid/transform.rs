//! Map frame ↔ grid cell coordinates.
//!
//! Cell coordinates are continuous image coordinates: `(col, row)` with (0, 0) the top-left
//! corner of the image, rows growing downwards. The map frame has y up, and `origin` is the pose
//! of the image's lower-left corner (ROS map_server), rotated by `origin.yaw`.

use nalgebra::{Isometry2, Point2, Vector2};
use serde::{Deserialize, Serialize};

use crate::Pose2D;

/// The transform between a grid's cells and the map frame.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GridTransform {
    height: usize,
    resolution: f64,
    origin: Pose2D,
}

impl GridTransform {
    /// The transform of a grid `height` rows high.
    pub fn new(height: usize, resolution: f64, origin: Pose2D) -> Self {
        Self {
            height,
            resolution,
            origin,
        }
    }

    /// Metres per cell.
    pub fn resolution(&self) -> f64 {
        self.resolution
    }

    /// Map-frame pose of the lower-left corner.
    pub fn origin(&self) -> Pose2D {
        self.origin
    }

    fn origin_iso(&self) -> Isometry2<f64> {
        Isometry2::new(Vector2::new(self.origin.x, self.origin.y), self.origin.yaw)
    }

    /// Map-frame point of continuous image coordinates (`col`, `row`).
    pub fn cell_to_world(&self, col: f64, row: f64) -> (f64, f64) {
        let local = Point2::new(
            col * self.resolution,
            (self.height as f64 - row) * self.resolution,
        );
        let p = self.origin_iso() * local;
        (p.x, p.y)
    }

    /// The (possibly out-of-grid) integer cell that contains map-frame point (`x`, `y`).
    pub fn world_to_cell(&self, x: f64, y: f64) -> (i64, i64) {
        let local = self.origin_iso().inverse() * Point2::new(x, y);
        let col = (local.x / self.resolution).floor();
        let row = (self.height as f64 - local.y / self.resolution).floor();
        (col as i64, row as i64)
    }

    /// Continuous image coordinates of map-frame point (`x`, `y`).
    pub fn world_to_image(&self, x: f64, y: f64) -> (f64, f64) {
        let local = self.origin_iso().inverse() * Point2::new(x, y);
        (
            local.x / self.resolution,
            self.height as f64 - local.y / self.resolution,
        )
    }
}
