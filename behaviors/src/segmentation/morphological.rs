//! The morphological segmentation of ipa_room_segmentation (the seed's method), in linear time.
//!
//! The original erodes the free space with a 3×3 square once per pass (up to 73 passes), and
//! after each pass saves every 8-connected region whose area lies strictly within
//! (`lower`, `upper`), blanking it so that later passes do not see it again; the saved regions
//! then grow over the remaining free space (wavefront, 8-neighbourhood).
//!
//! Here the k-th erosion is the set of cells whose chessboard distance to a non-free cell is
//! more than k (computed once, two passes), and the regions of all passes come from one
//! union-find over the cells in decreasing distance, which builds the tree of regions of all
//! passes at once. A region is saved when its area is in range and no region containing it was
//! saved at an earlier pass — exactly the regions the pass-by-pass original saves.
//!
//! Deliberate differences from the original (documented in the README):
//! * area = number of cells × resolution², not the polygon area through the boundary cell
//!   centres (which is smaller by about half the perimeter);
//! * a saved region is filled without its holes. The original fills the outer contour, so a
//!   ring-shaped corridor saved late paints over the rooms saved inside it; those are lost.
//! * the image border is grown too (the original's sweep skips the 1-cell border);
//! * free pockets that no seed reaches become rooms of their own when they are larger than
//!   `lower`; smaller ones stay unlabelled (the original leaves them as one value outside the
//!   room list).

use super::frame::Frame;
use super::level_tree::{LevelTree, NONE};

/// Parameters of the morphological method.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MorphologicalParams {
    /// Smallest room area (m², exclusive) measured on the eroded region.
    pub lower_m2: f64,
    /// Largest room area (m², exclusive) measured on the eroded region.
    pub upper_m2: f64,
    /// Number of erosion passes.
    pub passes: u32,
}

impl Default for MorphologicalParams {
    fn default() -> Self {
        Self {
            lower_m2: 0.8,
            upper_m2: 47.0,
            passes: 73,
        }
    }
}

/// Chessboard distance from each cell of a padded frame to the nearest obstacle (a non-free
/// cell that is not padding), capped at `cap`: the padding counts as free, as the outside of
/// the image does for OpenCV's erosion (the image edge does not erode).
///
/// Two chamfer sweeps with unit steps, which are exact for the chessboard metric on a
/// rectangle. The padding ring itself keeps `cap`: a shortest chessboard path between two cells
/// inside the ring never needs to leave the rectangle they span.
pub(crate) fn chessboard_distance(frame: &Frame, cap: u32) -> Vec<u32> {
    let (w, h) = (frame.w, frame.h);
    // Free cells and the padding ring start at `cap`, obstacles at 0.
    // Room for the image's labels: this memory ends up holding them (see `Frame::unpad`).
    let mut d: Vec<u32> = Vec::with_capacity((w * h).max(frame.image_cells));
    d.extend(frame.free.iter().map(|&f| if f { cap } else { 0 }));
    if w < 3 || h < 3 {
        d.fill(cap);
        return d;
    }
    d[..w].fill(cap);
    d[(h - 1) * w..].fill(cap);
    for row in d.chunks_exact_mut(w) {
        row[0] = cap;
        row[w - 1] = cap;
    }
    // Per row: the smallest of the three cells above (or below) plus one, then the sweep along
    // the row. Obstacles stay 0 because every step only lowers values.
    let mut near = vec![0u32; w];
    for r in 1..h - 1 {
        let (above, rest) = d[(r - 1) * w..(r + 1) * w].split_at_mut(w);
        for c in 1..w - 1 {
            near[c] = above[c - 1]
                .min(above[c])
                .min(above[c + 1])
                .saturating_add(1);
        }
        sweep_right(&mut rest[..w - 1], &near[..w - 1]);
    }
    for r in (1..h - 1).rev() {
        let (row, below) = d[r * w..(r + 2) * w].split_at_mut(w);
        for c in 1..w - 1 {
            near[c] = below[c - 1]
                .min(below[c])
                .min(below[c + 1])
                .saturating_add(1);
        }
        sweep_left(&mut row[1..], &near[1..]);
    }
    d
}

/// `row[c] = min(row[c], near[c], row[c - 1] + 1)` for c = 1.. in order: as `c + min over
/// c' ≤ c of (min(row[c'], near[c']) - c')`, a running minimum, whose one-operation chain
/// runs about three times faster than the three-operation one.
fn sweep_right(row: &mut [u32], near: &[u32]) {
    let Some(&first) = row.first() else {
        return;
    };
    let mut best = i64::from(first);
    for (c, (x, &n)) in row.iter_mut().zip(near).enumerate().skip(1) {
        let c = c as i64;
        best = best.min(i64::from((*x).min(n)) - c);
        *x = (best + c) as u32;
    }
}

/// `row[c] = min(row[c], near[c], row[c + 1] + 1)` for c from the second-to-last down to 0.
fn sweep_left(row: &mut [u32], near: &[u32]) {
    let Some(&last) = row.last() else {
        return;
    };
    let mut best = i64::from(last);
    for (k, (x, &n)) in row.iter_mut().zip(near).rev().enumerate().skip(1) {
        let k = k as i64;
        best = best.min(i64::from((*x).min(n)) - k);
        *x = (best + k) as u32;
    }
}

/// Seeds of the morphological method in a padded frame: the saved regions labelled 1, 2, …,
/// 0 elsewhere; and a buffer with room for a `u32` per cell that is no longer needed.
pub(crate) fn seeds(
    frame: &Frame,
    resolution: f64,
    params: &MorphologicalParams,
) -> (Vec<u32>, Vec<u32>) {
    let passes = params.passes.max(1);
    let cell_area = resolution * resolution;
    let mut levels = chessboard_distance(frame, passes.saturating_add(1));
    // Level of a free cell: the last pass it survives (0: eroded by the first pass).
    for (l, &f) in levels.iter_mut().zip(&frame.free) {
        *l = if f {
            l.saturating_sub(1).min(passes)
        } else {
            0
        };
    }
    let tree = LevelTree::new(&frame.nb, levels, passes);
    // Top-down (pass 1 first): a region is saved if in range and no ancestor was saved.
    // Parents are created after their children, so walking the nodes backwards visits every
    // parent first. `owner` holds the seed id of the region or of its saved ancestor.
    let mut owner = vec![0u32; tree.nodes.len()];
    let mut next_id = 0u32;
    for id in (0..tree.nodes.len()).rev() {
        let node = &tree.nodes[id];
        let inherited = if node.parent == NONE {
            0
        } else {
            owner[node.parent as usize]
        };
        if inherited != 0 {
            owner[id] = inherited;
            continue;
        }
        let area = f64::from(node.area) * cell_area;
        if params.lower_m2 < area && area < params.upper_m2 {
            next_id += 1;
            owner[id] = next_id;
        }
    }
    tree.paint(&owner)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;
    use proptest::prelude::*;

    proptest! {
        #[test]
        fn sweeps_match_their_recurrences(
            row in proptest::collection::vec(0u32..80, 1..40),
            near in proptest::collection::vec(0u32..80, 40),
        ) {
            let near = &near[..row.len()];
            let mut want = row.clone();
            for c in 1..want.len() {
                want[c] = want[c].min(near[c]).min(want[c - 1] + 1);
            }
            let mut got = row.clone();
            sweep_right(&mut got, near);
            prop_assert_eq!(&got, &want);
            let mut want = row.clone();
            for c in (0..want.len().saturating_sub(1)).rev() {
                want[c] = want[c].min(near[c]).min(want[c + 1] + 1);
            }
            let mut got = row.clone();
            sweep_left(&mut got, near);
            prop_assert_eq!(got, want);
        }
    }

    #[test]
    fn chessboard_distance_matches_brute_force() {
        let g = {
            let (w, h) = (23, 17);
            let cells = (0..w * h)
                .map(|i| {
                    let (c, r) = (i % w, i / w);
                    if (c * 7 + r * 3) % 11 == 0 || (c, r) == (5, 5) {
                        roomtour_core::grid::Cell::Occupied
                    } else {
                        roomtour_core::grid::Cell::Free
                    }
                })
                .collect();
            roomtour_core::grid::OccupancyGrid::from_cells(w, h, cells, 0.05, Default::default())
                .unwrap()
        };
        let frame = Frame::new(&g, 1).unwrap();
        let cap = 9;
        let d = chessboard_distance(&frame, cap);
        let (w, h) = (frame.w, frame.h);
        for r in 1..h - 1 {
            for c in 1..w - 1 {
                // Obstacles are the non-free cells inside the ring.
                let mut best = cap;
                for rr in 1..h - 1 {
                    for cc in 1..w - 1 {
                        if !frame.free[rr * w + cc] {
                            let k = r.abs_diff(rr).max(c.abs_diff(cc)) as u32;
                            best = best.min(k);
                        }
                    }
                }
                assert_eq!(d[r * w + c], best, "({c}, {r})");
            }
        }
    }
}
