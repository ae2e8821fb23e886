//! The live inflated map as the robot's adapters see it: a place where sources of live
//! obstacles (Nav2's costmaps) put what they report, and which answers "may the robot's centre
//! be here?" for services offered to the rest of the robot.
//!
//! The mission's inflated map (roomtour-behaviors' `SharedInflatedMap`) implements
//! [`LiveMap`]; adapters hold it as `Arc<dyn LiveMap>` and need not know how it inflates.

use thiserror::Error;

use crate::Pose2D;
use crate::grid::BitSet;

/// What one live source (e.g. one costmap) currently reports, in the map frame. Each new
/// report of a source replaces its previous one as a whole.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ObstacleLayer {
    /// Half the side of the source's cells, metres: an obstacle fills its cell, so the robot's
    /// centre keeps the robot radius plus this much away from an obstacle's centre.
    pub cell_radius_m: f64,
    /// Map-frame centres of cells holding an obstacle (Nav2's lethal cells): inflated by the
    /// robot radius like the static map's obstacles.
    pub obstacles: Vec<(f64, f64)>,
    /// Map-frame centres of cells the robot's centre may not enter, already inflated by the
    /// source (Nav2's inscribed cells): blocked as they are.
    pub blocked: Vec<(f64, f64)>,
}

/// Why a layer was refused.
#[derive(Debug, Clone, Error, PartialEq)]
pub enum LiveMapError {
    /// The layer's cell radius is negative or not finite.
    #[error(
        "layer {source_name}: cell radius must be a finite number of metres >= 0, got {radius}"
    )]
    BadCellRadius {
        /// The source of the layer.
        source_name: String,
        /// The radius given.
        radius: f64,
    },
}

/// Every cell of the inflated map, blocked or not, with its placement: what
/// `nav_msgs/srv/GetMap` hands out.
#[derive(Debug, Clone, PartialEq)]
pub struct BlockedGrid {
    /// Cells per row.
    pub width: usize,
    /// Rows.
    pub height: usize,
    /// Metres per cell.
    pub resolution: f64,
    /// Map-frame pose of the grid's lower-left corner (as a ROS map's origin).
    pub origin: Pose2D,
    /// One bit per cell in image order (row 0 at the top), set = blocked.
    pub blocked: BitSet,
}

/// The live inflated map, shared between the mission and the robot's adapters.
pub trait LiveMap: Send + Sync {
    /// Replaces everything `source` reported before with `layer`.
    fn set_layer(&self, source: &str, layer: &ObstacleLayer) -> Result<(), LiveMapError>;
    /// Whether the robot's centre may be at each map-frame point, in order (outside the map
    /// is not free).
    fn check_points(&self, points: &[(f64, f64)]) -> Vec<bool>;
    /// The whole map as it is now (static inflation and every live obstacle).
    fn blocked_grid(&self) -> BlockedGrid;
    /// A number that changes whenever the blocked cells may have changed (to publish only on
    /// change).
    fn revision(&self) -> u64;
}
