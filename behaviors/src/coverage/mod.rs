//! Coverage-driven inspection: which floor of a room the camera must see, from where it sees
//! it, and what it really saw.
//!
//! * [`ViewRays`]: the camera's rays on the grid (walls and furniture occlude), the same model
//!   as the simulator's camera.
//! * [`RoomArea`]: a room's window, the cells the robot can reach in it and its floor cells.
//! * [`RoomViews`]: candidate viewpoints and what each sees over a turn on the spot; plans a
//!   lazy-greedy set cover in the cheapest order ([`RoomViews::plan`]) and finds where to look
//!   at floor left unseen ([`RoomViews::view_of`]).
//! * [`SeenGrid`]: the cells the camera saw, from the robot's observed poses.

mod area;
mod bits;
mod live;
mod planner;
mod rays;

pub use area::RoomArea;
pub use bits::{BitSet, SparseBits};
pub use live::SeenGrid;
pub use planner::{CoverageOptions, CoveragePlan, RoomViews, Viewpoint, window_margin_m};
pub use rays::ViewRays;

use thiserror::Error;

/// Why coverage planning could not run.
#[derive(Debug, Clone, Error, PartialEq)]
pub enum CoverageError {
    /// The label grid or the inflated map is not the map's size.
    #[error(
        "the map is {width}x{height} but the label grid has {labels} cells or the inflated map another size"
    )]
    Size {
        /// Map width.
        width: usize,
        /// Map height.
        height: usize,
        /// Labels supplied.
        labels: usize,
    },
    /// An option is out of range.
    #[error("coverage option `{field}`: {message}")]
    Option {
        /// The option.
        field: &'static str,
        /// What was expected.
        message: String,
    },
    /// A grid computation failed.
    #[error("coverage grid: {0}")]
    Grid(String),
}
