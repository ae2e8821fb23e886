//! One cell of an occupancy grid.

use serde::{Deserialize, Serialize};

/// What a cell of the map holds.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[repr(u8)]
pub enum Cell {
    /// Known to be free.
    Free = 0,
    /// Known to be occupied.
    Occupied = 1,
    /// Not known; robots treat it as an obstacle.
    #[default]
    Unknown = 2,
}

impl Cell {
    /// Whether a robot may drive through it.
    pub fn is_free(self) -> bool {
        self == Cell::Free
    }
}
