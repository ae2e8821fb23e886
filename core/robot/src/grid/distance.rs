//! Exact Euclidean distance transform in linear time.
//!
//! For every cell, the Euclidean distance (in cells, between cell centres) to the nearest
//! *target* cell: by default the non-free cells of an [`OccupancyGrid`], or any cells given as a
//! mask or a predicate. The algorithm is Felzenszwalb & Huttenlocher's ("Distance Transforms of
//! Sampled Functions", 2012): a column pass that finds the nearest target in each column with
//! two linear scans (done row by row so memory is read in order), then, per row, the lower
//! envelope of parabolas over those squared column distances. Both passes are O(cells).
//!
//! Cells outside the grid are not targets: a free cell on the border of the image is as far from
//! an obstacle as the obstacles inside the grid say. Give the map an occupied or unknown frame
//! if the outside should count as blocked.

use thiserror::Error;

use super::{Cell, OccupancyGrid};

/// Errors of the distance transform.
#[derive(Debug, Clone, Error, PartialEq, Eq)]
pub enum DistanceError {
    /// The mask does not hold `width × height` cells.
    #[error("mask of {width}x{height} needs {expected} cells, got {got}")]
    SizeMismatch {
        /// Width in cells.
        width: usize,
        /// Height in cells.
        height: usize,
        /// `width × height`.
        expected: usize,
        /// Cells supplied.
        got: usize,
    },
}

/// Distances from every cell to its nearest target cell, in cells, in image order.
///
/// A target cell has distance 0; when the grid holds no target at all every distance is
/// `f32::INFINITY`.
#[derive(Debug, Clone, PartialEq)]
pub struct DistanceField {
    width: usize,
    height: usize,
    values: Vec<f32>,
}

impl DistanceField {
    /// Width in cells.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Height in cells.
    pub fn height(&self) -> usize {
        self.height
    }

    /// All distances (cells) in image order (row-major, row 0 at the top).
    pub fn values(&self) -> &[f32] {
        &self.values
    }

    /// The distances, consuming the field.
    pub fn into_values(self) -> Vec<f32> {
        self.values
    }

    /// Distance (cells) of cell (`col`, `row`), or `None` outside the grid.
    pub fn get(&self, col: usize, row: usize) -> Option<f32> {
        (col < self.width && row < self.height).then(|| self.values[row * self.width + col])
    }

    /// Distance in metres of cell (`col`, `row`) for a grid of `resolution` metres per cell.
    pub fn get_m(&self, col: usize, row: usize, resolution: f64) -> Option<f64> {
        self.get(col, row).map(|d| f64::from(d) * resolution)
    }

    /// All distances converted to metres.
    pub fn to_metres(&self, resolution: f64) -> Vec<f64> {
        self.values
            .iter()
            .map(|&d| f64::from(d) * resolution)
            .collect()
    }

    /// The cell with the largest finite distance and that distance, first in image order on
    /// ties; `None` when no distance is finite (no target, or an empty grid).
    pub fn max(&self) -> Option<((usize, usize), f32)> {
        let mut best: Option<(usize, f32)> = None;
        for (i, &d) in self.values.iter().enumerate() {
            if d.is_finite() && best.is_none_or(|(_, b)| d > b) {
                best = Some((i, d));
            }
        }
        best.map(|(i, d)| ((i % self.width, i / self.width), d))
    }
}

/// Distances from every cell of `grid` to the nearest cell that is not [`Cell::Free`]
/// (occupied or unknown).
pub fn distance_to_obstacles(grid: &OccupancyGrid) -> DistanceField {
    distance_to_cells(grid, |c| !c.is_free())
}

/// Distances from every cell of `grid` to the nearest cell for which `is_target` holds.
pub fn distance_to_cells(grid: &OccupancyGrid, is_target: impl Fn(Cell) -> bool) -> DistanceField {
    let cells = grid.cells();
    transform(grid.width(), grid.height(), |i| is_target(cells[i]))
}

/// Distances from every cell to the nearest cell whose entry of `targets` (image order,
/// `width × height` entries) is `true`.
pub fn distance_to_mask(
    width: usize,
    height: usize,
    targets: &[bool],
) -> Result<DistanceField, DistanceError> {
    check_len(width, height, targets.len())?;
    Ok(transform(width, height, |i| targets[i]))
}

/// Distances from every cell to the nearest cell (`col`, `row`) for which `is_target` holds.
pub fn distance_to_predicate(
    width: usize,
    height: usize,
    is_target: impl Fn(usize, usize) -> bool,
) -> DistanceField {
    transform(width, height, |i| is_target(i % width, i / width))
}

/// In [`squared_distances`]: no target cell at all.
pub const SQUARED_INFINITE: u16 = u16::MAX;
/// In [`squared_distances`]: at least this many cells², i.e. more than
/// [`SQUARED_EXACT_CELLS`] cells away (the value is not exact).
pub const SQUARED_SATURATED: u16 = u16::MAX - 1;
/// Distances up to this many cells are exact in [`squared_distances`].
pub const SQUARED_EXACT_CELLS: f64 = 255.0;

/// Squared distances (cells²) from every cell to the nearest cell for which `is_target(i)`
/// holds (`i` in image order), two bytes per cell: exact below [`SQUARED_SATURATED`] (that is,
/// for distances up to [`SQUARED_EXACT_CELLS`] cells, which is all a robot's clearance needs),
/// [`SQUARED_SATURATED`] beyond, [`SQUARED_INFINITE`] when the grid holds no target. The same
/// distances as [`DistanceField`] (`sqrt` of these), computed in place: the whole transform
/// holds 2 bytes per cell plus one row, against 8 for the `f32` field.
pub fn squared_distances(
    width: usize,
    height: usize,
    is_target: impl Fn(usize) -> bool,
) -> Vec<u16> {
    // Column distances above this are stored as it: their squares saturate anyway.
    const COLUMN_CAP: u16 = 256;
    const COLUMN_NONE: u16 = u16::MAX;
    let n = width * height;
    let mut cells = vec![COLUMN_NONE; n];
    if n == 0 {
        return cells;
    }
    for row in 0..height {
        let base = row * width;
        for col in 0..width {
            let i = base + col;
            cells[i] = if is_target(i) {
                0
            } else if row > 0 && cells[i - width] != COLUMN_NONE {
                (cells[i - width] + 1).min(COLUMN_CAP)
            } else {
                COLUMN_NONE
            };
        }
    }
    for row in (0..height.saturating_sub(1)).rev() {
        let base = row * width;
        for col in 0..width {
            let i = base + col;
            let below = cells[i + width];
            if below != COLUMN_NONE && below + 1 < cells[i] {
                cells[i] = (below + 1).min(COLUMN_CAP);
            }
        }
    }
    let mut envelope = Envelope::with_capacity(width);
    let mut g = vec![NONE; width];
    for row in 0..height {
        let line = &mut cells[row * width..(row + 1) * width];
        for (gq, &c) in g.iter_mut().zip(line.iter()) {
            *gq = if c == COLUMN_NONE { NONE } else { u32::from(c) };
        }
        envelope.row_squared(&g, line);
    }
    cells
}

fn check_len(width: usize, height: usize, got: usize) -> Result<(), DistanceError> {
    let expected = width.checked_mul(height);
    if expected != Some(got) {
        return Err(DistanceError::SizeMismatch {
            width,
            height,
            expected: expected.unwrap_or(usize::MAX),
            got,
        });
    }
    Ok(())
}

/// Marks "no target in this column".
const NONE: u32 = u32::MAX;

/// The transform; `is_target(i)` for `i` in `0..width*height` (image order).
fn transform(width: usize, height: usize, is_target: impl Fn(usize) -> bool) -> DistanceField {
    let n = width * height;
    let mut values = vec![f32::INFINITY; n];
    if n == 0 {
        return DistanceField {
            width,
            height,
            values,
        };
    }

    // Column pass: vertical distance (rows) to the nearest target in the same column, scanning
    // whole rows at a time so memory is read in order.
    let mut column = vec![NONE; n];
    for row in 0..height {
        let base = row * width;
        for col in 0..width {
            let i = base + col;
            column[i] = if is_target(i) {
                0
            } else if row > 0 && column[i - width] != NONE {
                column[i - width] + 1
            } else {
                NONE
            };
        }
    }
    for row in (0..height.saturating_sub(1)).rev() {
        let base = row * width;
        for col in 0..width {
            let i = base + col;
            let below = column[i + width];
            if below != NONE && below + 1 < column[i] {
                column[i] = below + 1;
            }
        }
    }

    // Row pass: lower envelope of the parabolas (x - q)² + g(q)² over each row.
    let mut envelope = Envelope::with_capacity(width);
    for row in 0..height {
        let base = row * width;
        envelope.row(&column[base..base + width], &mut values[base..base + width]);
    }
    DistanceField {
        width,
        height,
        values,
    }
}

/// Scratch space of the 1D lower-envelope pass, reused across rows.
struct Envelope {
    /// Positions of the parabolas in the envelope.
    vertex: Vec<f64>,
    /// Their squared heights g(q)².
    height: Vec<f64>,
    /// g(q)² + q², the part of the intersection formula that depends on one parabola only.
    key: Vec<f64>,
    /// Left boundaries of the envelope intervals (`bound[k]` starts parabola `k`).
    bound: Vec<f64>,
}

impl Envelope {
    fn with_capacity(width: usize) -> Self {
        Self {
            vertex: Vec::with_capacity(width),
            height: Vec::with_capacity(width),
            key: Vec::with_capacity(width),
            bound: Vec::with_capacity(width),
        }
    }

    /// Writes `min_q (x - q)² + g(q)²` for every x of the row, saturated at
    /// [`SQUARED_SATURATED`]; [`SQUARED_INFINITE`] when every `g` is `NONE`.
    fn row_squared(&mut self, g: &[u32], out: &mut [u16]) {
        self.envelope(g);
        if self.vertex.is_empty() {
            out.fill(SQUARED_INFINITE);
            return;
        }
        let mut k = 0;
        let last = self.vertex.len() - 1;
        for (x, o) in out.iter_mut().enumerate() {
            let xf = x as f64;
            while k < last && self.bound[k + 1] < xf {
                k += 1;
            }
            let dx = xf - self.vertex[k];
            // Sums of squares of integers: exact in f64.
            let d2 = dx * dx + self.height[k];
            *o = if d2 >= f64::from(SQUARED_SATURATED) {
                SQUARED_SATURATED
            } else {
                d2 as u16
            };
        }
    }

    /// Writes `sqrt(min_q (x - q)² + g(q)²)` for every x of the row; `g == NONE` is +∞.
    fn row(&mut self, g: &[u32], out: &mut [f32]) {
        self.envelope(g);
        if self.vertex.is_empty() {
            out.fill(f32::INFINITY);
            return;
        }
        let mut k = 0;
        let last = self.vertex.len() - 1;
        for (x, o) in out.iter_mut().enumerate() {
            let xf = x as f64;
            while k < last && self.bound[k + 1] < xf {
                k += 1;
            }
            let dx = xf - self.vertex[k];
            *o = ((dx * dx + self.height[k]) as f32).sqrt();
        }
    }

    /// The lower envelope of the parabolas of `g` (`NONE` entries have none).
    fn envelope(&mut self, g: &[u32]) {
        self.vertex.clear();
        self.height.clear();
        self.key.clear();
        self.bound.clear();
        for (q, &gq) in g.iter().enumerate() {
            if gq == NONE {
                continue;
            }
            let qf = q as f64;
            let fq = f64::from(gq) * f64::from(gq);
            let kq = fq + qf * qf;
            // Pop parabolas that the new one hides entirely. The intersection with the top
            // parabola v is num / den with den = 2 (q − v) > 0, so `s <= start` is compared as
            // `num <= start · den` and only the kept intersection costs a division.
            let mut s = f64::NEG_INFINITY;
            while let Some(&v) = self.vertex.last() {
                let top = self.vertex.len() - 1;
                let num = kq - self.key[top];
                let den = 2.0 * (qf - v);
                if num <= self.bound[top] * den {
                    self.vertex.pop();
                    self.height.pop();
                    self.key.pop();
                    self.bound.pop();
                } else {
                    s = num / den;
                    break;
                }
            }
            self.vertex.push(qf);
            self.height.push(fq);
            self.key.push(kq);
            self.bound.push(s);
        }
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]

    use super::*;
    use crate::Pose2D;
    use proptest::prelude::*;

    fn brute(width: usize, height: usize, t: &[bool]) -> Vec<f32> {
        let mut out = vec![f32::INFINITY; width * height];
        for r in 0..height {
            for c in 0..width {
                let mut best = f64::INFINITY;
                for r2 in 0..height {
                    for c2 in 0..width {
                        if t[r2 * width + c2] {
                            let d = ((c as f64 - c2 as f64).powi(2)
                                + (r as f64 - r2 as f64).powi(2))
                            .sqrt();
                            best = best.min(d);
                        }
                    }
                }
                out[r * width + c] = best as f32;
            }
        }
        out
    }

    #[test]
    fn single_obstacle_gives_euclidean_distances() {
        let mut t = vec![false; 5 * 4];
        t[2 * 5 + 1] = true; // (col 1, row 2)
        let f = distance_to_mask(5, 4, &t).unwrap();
        assert_eq!(f.get(1, 2), Some(0.0));
        assert_eq!(f.get(4, 2), Some(3.0));
        assert!((f.get(4, 0).unwrap() - 13f32.sqrt()).abs() < 1e-6);
        assert_eq!(f.get(5, 0), None);
    }

    #[test]
    fn no_target_is_infinite_and_has_no_max() {
        let f = distance_to_mask(3, 2, &[false; 6]).unwrap();
        assert!(f.values().iter().all(|d| d.is_infinite()));
        assert_eq!(f.max(), None);
    }

    #[test]
    fn empty_grid_is_fine() {
        let f = distance_to_mask(0, 7, &[]).unwrap();
        assert!(f.values().is_empty());
    }

    #[test]
    fn wrong_mask_size_is_an_error() {
        assert_eq!(
            distance_to_mask(3, 3, &[false; 8]),
            Err(DistanceError::SizeMismatch {
                width: 3,
                height: 3,
                expected: 9,
                got: 8
            })
        );
    }

    #[test]
    fn obstacles_of_a_grid_and_metres() {
        // A 7x5 free room with an occupied frame: the middle is 2 cells from the frame.
        let mut g = OccupancyGrid::filled(7, 5, Cell::Free, 0.05, Pose2D::default()).unwrap();
        for c in 0..7 {
            g.set(c, 0, Cell::Occupied);
            g.set(c, 4, Cell::Unknown);
        }
        for r in 0..5 {
            g.set(0, r, Cell::Occupied);
            g.set(6, r, Cell::Occupied);
        }
        let f = distance_to_obstacles(&g);
        assert_eq!(f.get(3, 2), Some(2.0));
        assert!((f.get_m(3, 2, 0.05).unwrap() - 0.1).abs() < 1e-9);
        assert_eq!(f.max(), Some(((2, 2), 2.0)), "first maximum in image order");
        let only_occupied = distance_to_cells(&g, |c| c == Cell::Occupied);
        assert_eq!(only_occupied.get(3, 3), Some(3.0));
    }

    #[test]
    fn predicate_matches_mask() {
        let t: Vec<bool> = (0..30).map(|i| i % 7 == 3).collect();
        let a = distance_to_mask(6, 5, &t).unwrap();
        let b = distance_to_predicate(6, 5, |c, r| t[r * 6 + c]);
        assert_eq!(a, b);
    }

    #[test]
    fn squared_distances_saturate_and_mark_no_target() {
        assert!(
            squared_distances(4, 3, |_| false)
                .iter()
                .all(|&d| d == SQUARED_INFINITE)
        );
        // A target in the corner of a 300 × 2 strip: exact up to 255 cells, then saturated.
        let d = squared_distances(300, 2, |i| i == 0);
        assert_eq!((d[0], d[3], d[300 + 4]), (0, 9, 17));
        assert_eq!(d[255], 255 * 255);
        assert_eq!(d[256], SQUARED_SATURATED);
        assert!(squared_distances(0, 5, |_| true).is_empty());
    }

    proptest! {
        #[test]
        fn squared_matches_the_field(
            width in 1usize..40,
            height in 1usize..40,
            density in 0.0f64..0.3,
            seed in any::<u64>(),
        ) {
            let mut s = seed | 1;
            let t: Vec<bool> = (0..width * height)
                .map(|_| {
                    s ^= s << 13;
                    s ^= s >> 7;
                    s ^= s << 17;
                    (s % 1000) as f64 / 1000.0 < density
                })
                .collect();
            let f = distance_to_mask(width, height, &t).unwrap();
            let sq = squared_distances(width, height, |i| t[i]);
            for (d, &q) in f.values().iter().zip(&sq) {
                if d.is_infinite() {
                    prop_assert_eq!(q, SQUARED_INFINITE);
                } else {
                    prop_assert_eq!((f64::from(q)).sqrt() as f32, *d);
                }
            }
        }

        #[test]
        fn matches_brute_force(
            width in 1usize..14,
            height in 1usize..14,
            density in 0.0f64..0.6,
            seed in any::<u64>(),
        ) {
            // A small deterministic generator so the proptest shrinks over (size, density, seed).
            let mut s = seed | 1;
            let t: Vec<bool> = (0..width * height)
                .map(|_| {
                    s ^= s << 13;
                    s ^= s >> 7;
                    s ^= s << 17;
                    (s % 1000) as f64 / 1000.0 < density
                })
                .collect();
            let f = distance_to_mask(width, height, &t).unwrap();
            let b = brute(width, height, &t);
            for (got, want) in f.values().iter().zip(&b) {
                if want.is_infinite() {
                    prop_assert!(got.is_infinite());
                } else {
                    prop_assert!((got - want).abs() < 1e-5, "got {got}, want {want}");
                }
            }
        }
    }
}
