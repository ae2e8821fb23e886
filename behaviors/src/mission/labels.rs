//! The room label grid carried in the room plan: which room each map cell belongs to.
//!
//! Shared behind an `Arc` (cloning a plan is cheap) and serialised run-length encoded row by
//! row (`[[label, run], ...]` per row), so a plan in the event stream, a trace or a journal stays
//! small while viewers and resumed missions get the exact rooms.

use std::sync::Arc;

use roomtour_core::limits::MAX_ROOMS;
use roomtour_robot::grid::GridTransform;
use serde::de::Error as _;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// Largest grid accepted when reading labels back (the map loader's default cell limit).
pub const MAX_LABEL_CELLS: usize = 100_000_000;

/// Why a label grid cannot be made.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum LabelsError {
    /// The labels do not cover the grid one per cell.
    #[error("room labels: {labels} labels for a {width}x{height} grid")]
    Size {
        /// Grid width, cells.
        width: usize,
        /// Grid height, cells.
        height: usize,
        /// Labels given.
        labels: usize,
    },
    /// A room id beyond what the grid stores.
    #[error("room labels: room {label} is beyond the limit of {MAX_ROOMS} rooms per map")]
    TooManyRooms {
        /// The largest label found.
        label: u32,
    },
}

/// A label per map cell (0: no room, 1..N: room id, at most [`MAX_ROOMS`]), in image order
/// like the map; stored as `u16`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct RoomLabels {
    width: usize,
    height: usize,
    transform: Option<GridTransform>,
    labels: Arc<Vec<u16>>,
}

impl RoomLabels {
    /// Labels of a `width × height` grid with `transform`; an error when `labels` has the
    /// wrong length or a label above [`MAX_ROOMS`].
    pub fn new(
        width: usize,
        height: usize,
        transform: GridTransform,
        labels: Vec<u32>,
    ) -> Result<Self, LabelsError> {
        if labels.len() != width * height {
            return Err(LabelsError::Size {
                width,
                height,
                labels: labels.len(),
            });
        }
        Ok(Self {
            width,
            height,
            transform: Some(transform),
            labels: Arc::new(narrow(&labels)?),
        })
    }

    /// Width in cells.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Height in cells.
    pub fn height(&self) -> usize {
        self.height
    }

    /// All labels in image order.
    pub fn as_slice(&self) -> &[u16] {
        &self.labels
    }

    /// The cell ↔ map-frame transform (`None` for empty labels).
    pub fn transform(&self) -> Option<&GridTransform> {
        self.transform.as_ref()
    }

    /// The label of cell (`col`, `row`); 0 outside.
    pub fn at_cell(&self, col: usize, row: usize) -> u32 {
        if col < self.width && row < self.height {
            u32::from(self.labels[row * self.width + col])
        } else {
            0
        }
    }

    /// The label at map-frame point (`x`, `y`); 0 outside the grid or without a room.
    pub fn at(&self, x: f64, y: f64) -> u32 {
        let Some(t) = &self.transform else { return 0 };
        let (col, row) = t.world_to_cell(x, y);
        if col < 0 || row < 0 {
            return 0;
        }
        self.at_cell(col as usize, row as usize)
    }
}

/// `labels` as stored: each at most [`MAX_ROOMS`].
fn narrow(labels: &[u32]) -> Result<Vec<u16>, LabelsError> {
    labels
        .iter()
        .map(|&l| u16::try_from(l).map_err(|_| LabelsError::TooManyRooms { label: l }))
        .collect()
}

#[derive(Serialize, Deserialize)]
struct Encoded {
    width: usize,
    height: usize,
    transform: Option<GridTransform>,
    /// Per row: (label, run length) pairs covering the row.
    rows: Vec<Vec<(u32, u32)>>,
}

impl Serialize for RoomLabels {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let rows = self
            .labels
            .chunks(self.width.max(1))
            .take(self.height)
            .map(|row| {
                let mut runs: Vec<(u32, u32)> = Vec::new();
                for l in row.iter().map(|&l| u32::from(l)) {
                    match runs.last_mut() {
                        Some((last, n)) if *last == l => *n += 1,
                        _ => runs.push((l, 1)),
                    }
                }
                runs
            })
            .collect();
        Encoded {
            width: self.width,
            height: self.height,
            transform: self.transform,
            rows,
        }
        .serialize(serializer)
    }
}

impl<'de> Deserialize<'de> for RoomLabels {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let e = Encoded::deserialize(deserializer)?;
        e.width
            .checked_mul(e.height)
            .filter(|n| *n <= MAX_LABEL_CELLS)
            .ok_or_else(|| {
                D::Error::custom(format!(
                    "label grid of {}x{} is larger than {MAX_LABEL_CELLS} cells",
                    e.width, e.height
                ))
            })?;
        if e.rows.len() != e.height {
            return Err(D::Error::custom(format!(
                "label grid has {} rows, expected {}",
                e.rows.len(),
                e.height
            )));
        }
        // Grown row by row as rows check out, not reserved up front from the header.
        let mut labels = Vec::new();
        for (r, runs) in e.rows.iter().enumerate() {
            let total: u64 = runs.iter().map(|(_, n)| u64::from(*n)).sum();
            if total != e.width as u64 {
                return Err(D::Error::custom(format!(
                    "label row {r} covers {total} cells, expected {}",
                    e.width
                )));
            }
            for &(l, n) in runs {
                let l = u16::try_from(l).map_err(|_| {
                    D::Error::custom(format!(
                        "label row {r}: room {l} is beyond the limit of {MAX_ROOMS} rooms per map"
                    ))
                })?;
                labels.extend(std::iter::repeat_n(l, n as usize));
            }
        }
        Ok(Self {
            width: e.width,
            height: e.height,
            transform: e.transform,
            labels: Arc::new(labels),
        })
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;
    use roomtour_robot::Pose2D;

    #[test]
    fn round_trips_through_run_length_json() {
        let t = GridTransform::new(2, 0.5, Pose2D::new(1.0, 2.0, 0.0));
        let l = RoomLabels::new(4, 2, t, vec![0, 1, 1, 2, 3, 3, 3, 3]).unwrap();
        let json = serde_json::to_value(&l).unwrap();
        assert_eq!(
            json["rows"],
            serde_json::json!([[[0, 1], [1, 2], [2, 1]], [[3, 4]]])
        );
        let back: RoomLabels = serde_json::from_value(json).unwrap();
        assert_eq!(back, l);
        // Top row is y in [2.5, 3.0); column 1 is x in [1.5, 2.0).
        assert_eq!(l.at(1.7, 2.7), 1);
        assert_eq!(l.at(1.2, 2.2), 3);
        assert_eq!(l.at(-5.0, 2.2), 0);
    }

    #[test]
    fn refuses_rows_that_do_not_cover_the_width_and_huge_grids() {
        let bad =
            serde_json::json!({"width": 3, "height": 1, "transform": null, "rows": [[[1, 2]]]});
        assert!(serde_json::from_value::<RoomLabels>(bad).is_err());
        let huge = serde_json::json!({"width": 1_000_000, "height": 1_000_000, "transform": null, "rows": []});
        let err = serde_json::from_value::<RoomLabels>(huge).unwrap_err();
        assert!(err.to_string().contains("larger than"));
        let many =
            serde_json::json!({"width": 1, "height": 1, "transform": null, "rows": [[[70000, 1]]]});
        let err = serde_json::from_value::<RoomLabels>(many).unwrap_err();
        assert!(err.to_string().contains("room 70000"), "{err}");
    }

    #[test]
    fn refuses_more_rooms_than_the_limit_and_wrong_sizes() {
        let t = GridTransform::new(2, 0.5, Pose2D::new(0.0, 0.0, 0.0));
        let top = RoomLabels::new(2, 1, t, vec![0, MAX_ROOMS]).unwrap();
        assert_eq!(top.at_cell(1, 0), MAX_ROOMS);
        assert_eq!(
            RoomLabels::new(2, 1, t, vec![1, MAX_ROOMS + 1]),
            Err(LabelsError::TooManyRooms {
                label: MAX_ROOMS + 1
            })
        );
        assert!(matches!(
            RoomLabels::new(2, 2, t, vec![1, 1]),
            Err(LabelsError::Size { labels: 2, .. })
        ));
    }
}
