//! Grids as the page draws them: run-length encoded rows of small integers (room labels, or
//! occupancy codes), with the grid's cell ↔ map-frame transform.
//!
//! The room label grid arrives in the room plan's JSON form (`{width, height, transform,
//! rows: [[[label, run], ...], ...]}`); the occupancy grid is encoded the same way so the page
//! decodes one format.

use roomtour_robot::grid::{Cell, GridTransform, OccupancyGrid};
use serde::de::Error as _;
use serde::{Deserialize, Deserializer, Serialize};

/// Largest grid the viewer accepts (cells).
pub const MAX_CELLS: usize = 64_000_000;

/// A run-length encoded grid, validated: every row's runs add up to `width`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct LabelRows {
    /// Width in cells.
    pub width: usize,
    /// Height in cells.
    pub height: usize,
    /// Cell ↔ map-frame transform, when known.
    pub transform: Option<GridTransform>,
    /// Per row (top row first): (value, run length) pairs.
    pub rows: Vec<Vec<(u32, u32)>>,
}

#[derive(Deserialize)]
struct Unchecked {
    width: usize,
    height: usize,
    transform: Option<GridTransform>,
    rows: Vec<Vec<(u32, u32)>>,
}

impl<'de> Deserialize<'de> for LabelRows {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let u = Unchecked::deserialize(deserializer)?;
        if u.width.saturating_mul(u.height) > MAX_CELLS {
            return Err(D::Error::custom(format!(
                "label grid of {}x{} is larger than {MAX_CELLS} cells",
                u.width, u.height
            )));
        }
        if u.rows.len() != u.height {
            return Err(D::Error::custom(format!(
                "label grid has {} rows, expected height {}",
                u.rows.len(),
                u.height
            )));
        }
        for (i, row) in u.rows.iter().enumerate() {
            let sum: u64 = row.iter().map(|&(_, n)| u64::from(n)).sum();
            if sum != u.width as u64 {
                return Err(D::Error::custom(format!(
                    "label grid row {i} covers {sum} cells, expected width {}",
                    u.width
                )));
            }
        }
        Ok(LabelRows {
            width: u.width,
            height: u.height,
            transform: u.transform,
            rows: u.rows,
        })
    }
}

impl LabelRows {
    /// The occupancy grid encoded as rows of cell codes (0 free, 1 occupied, 2 unknown).
    pub fn from_grid(grid: &OccupancyGrid) -> Self {
        let width = grid.width();
        let rows = grid
            .cells()
            .chunks(width.max(1))
            .take(grid.height())
            .map(|row| {
                let mut runs: Vec<(u32, u32)> = Vec::new();
                for &cell in row {
                    let code = match cell {
                        Cell::Free => 0,
                        Cell::Occupied => 1,
                        Cell::Unknown => 2,
                    };
                    match runs.last_mut() {
                        Some((last, n)) if *last == code => *n += 1,
                        _ => runs.push((code, 1)),
                    }
                }
                runs
            })
            .collect();
        LabelRows {
            width,
            height: grid.height(),
            transform: Some(*grid.transform()),
            rows,
        }
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;
    use roomtour_robot::Pose2D;
    use serde_json::json;

    #[test]
    fn grid_round_trips_through_runs() {
        let cells = vec![
            Cell::Free,
            Cell::Free,
            Cell::Occupied,
            Cell::Unknown,
            Cell::Unknown,
            Cell::Unknown,
        ];
        let grid = OccupancyGrid::from_cells(3, 2, cells, 0.05, Pose2D::default()).unwrap();
        let rows = LabelRows::from_grid(&grid);
        assert_eq!(rows.rows, vec![vec![(0, 2), (1, 1)], vec![(2, 3)]]);
        let back: LabelRows = serde_json::from_value(serde_json::to_value(&rows).unwrap()).unwrap();
        assert_eq!(back, rows);
    }

    #[test]
    fn inconsistent_or_huge_grids_are_refused() {
        let short_row = json!({"width": 3, "height": 1, "transform": null, "rows": [[[1, 2]]]});
        let err = serde_json::from_value::<LabelRows>(short_row).unwrap_err();
        assert!(err.to_string().contains("row 0 covers 2 cells"), "{err}");
        let missing_row = json!({"width": 1, "height": 2, "transform": null, "rows": [[[1, 1]]]});
        assert!(serde_json::from_value::<LabelRows>(missing_row).is_err());
        let huge = json!({"width": 100_000, "height": 100_000, "transform": null, "rows": []});
        let err = serde_json::from_value::<LabelRows>(huge).unwrap_err();
        assert!(err.to_string().contains("larger than"), "{err}");
    }
}
