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
use super::phases::Laps;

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

/// The erosion levels of a padded frame: per free cell, the number of 3×3 erosion passes it
/// survives (its chessboard distance to the nearest obstacle minus one), capped at `passes`;
/// 0 on every other cell. Also the number of cells per level (index 0 unused). The padding
/// counts as free, as the outside of the image does for OpenCV's erosion (the image edge does
/// not erode).
///
/// Two chamfer sweeps with unit steps, which are exact for the chessboard metric on a
/// rectangle, each row swept only over its span of free cells: outside it every cell is an
/// obstacle (0) or the padding ring, which keeps the cap during the sweeps — a shortest
/// chessboard path between two cells inside the ring never needs to leave the rectangle they
/// span. A row's levels are taken from its distances as soon as the backward sweep no longer
/// reads them (one row later), while the row is still in cache.
pub(crate) fn erosion_levels(frame: &Frame, passes: u32) -> (Vec<u32>, Vec<usize>) {
    let (w, h) = (frame.w, frame.h);
    let cap = passes.saturating_add(1);
    let mut count = vec![0usize; passes as usize + 1];
    // Zeroed: the obstacles' distance, and pages outside the spans are never touched. Room for
    // the image's labels: this memory ends up holding them (see `Frame::unpad`).
    let mut d = vec![0u32; (w * h).max(frame.image_cells)];
    d.truncate(w * h);
    if w < 3 || h < 3 {
        return (d, count);
    }
    // Free cells and the padding ring start at `cap`.
    d[..w].fill(cap);
    d[(h - 1) * w..].fill(cap);
    for (r, row) in d.chunks_exact_mut(w).enumerate() {
        row[0] = cap;
        row[w - 1] = cap;
        let (lo, hi) = frame.spans[r];
        for (x, &f) in row[lo..hi]
            .iter_mut()
            .zip(&frame.free[r * w + lo..r * w + hi])
        {
            if f {
                *x = cap;
            }
        }
    }
    // Per row: the smallest of the three cells above (or below) plus one, then the sweep along
    // the span, starting from the obstacle or ring cell before it. Obstacles stay 0 because
    // every step only lowers values.
    let mut near = vec![0u32; w];
    for r in 1..h - 1 {
        let (lo, hi) = frame.spans[r];
        if lo == hi {
            continue;
        }
        let (above, rest) = d[(r - 1) * w..(r + 1) * w].split_at_mut(w);
        for c in lo..hi {
            near[c] = above[c - 1]
                .min(above[c])
                .min(above[c + 1])
                .saturating_add(1);
        }
        sweep_right(&mut rest[lo - 1..hi], &near[lo - 1..hi]);
    }
    // The ring's levels are 0; its cap is only read by the sweeps.
    let mut take_levels = |row: &mut [u32], (lo, hi): (usize, usize)| {
        for x in &mut row[lo..hi] {
            *x = x.saturating_sub(1);
            if *x != 0 {
                count[*x as usize] += 1;
            }
        }
    };
    for r in (1..h - 1).rev() {
        let (lo, hi) = frame.spans[r];
        let (row, below) = d[r * w..(r + 2) * w].split_at_mut(w);
        if lo < hi {
            for c in lo..hi {
                near[c] = below[c - 1]
                    .min(below[c])
                    .min(below[c + 1])
                    .saturating_add(1);
            }
            sweep_left(&mut row[lo..=hi], &near[lo..=hi]);
        }
        take_levels(below, frame.spans[r + 1]);
    }
    take_levels(&mut d[w..2 * w], frame.spans[1]);
    d[..w].fill(0);
    d[(h - 1) * w..].fill(0);
    for row in d.chunks_exact_mut(w) {
        row[0] = 0;
        row[w - 1] = 0;
    }
    (d, count)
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
    laps: &mut Laps,
) -> (Vec<u32>, Vec<u32>) {
    let passes = params.passes.max(1);
    let cell_area = resolution * resolution;
    let (levels, count) = erosion_levels(frame, passes);
    laps.lap("chessboard");
    let tree = LevelTree::new(&frame.nb, levels, &count, &frame.spans);
    laps.lap("tree");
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
    tree.paint(&owner, &frame.spans)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;
    use crate::segmentation::frame::tests::grid;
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

    /// The levels by brute force: the chessboard distance of each free cell to the nearest
    /// non-free cell inside the padding ring, capped at `passes + 1`, minus one.
    fn brute_levels(frame: &Frame, passes: u32) -> Vec<u32> {
        let (w, h) = (frame.w, frame.h);
        let mut want = vec![0u32; w * h];
        for r in 1..h - 1 {
            for c in 1..w - 1 {
                if !frame.free[r * w + c] {
                    continue;
                }
                let mut best = passes + 1;
                for rr in 1..h - 1 {
                    for cc in 1..w - 1 {
                        if !frame.free[rr * w + cc] {
                            best = best.min(r.abs_diff(rr).max(c.abs_diff(cc)) as u32);
                        }
                    }
                }
                want[r * w + c] = best - 1;
            }
        }
        want
    }

    #[test]
    fn erosion_levels_match_brute_force() {
        let scattered = grid(23, 17, |c, r| (c * 7 + r * 3) % 11 != 0 && (c, r) != (5, 5));
        // An L-shaped building in a large non-free margin: rows with short spans, rows with
        // none, and free cells on the image edge (the edge does not erode).
        let l_shape = grid(40, 30, |c, r| {
            (c < 12 && r > 3) || (r > 20 && r < 27 && c < 35) || (c == 30 && r == 2)
        });
        for g in [scattered, l_shape] {
            let frame = Frame::new(&g, 1).unwrap();
            for passes in [1, 3, 8, 73] {
                let (levels, count) = erosion_levels(&frame, passes);
                let want = brute_levels(&frame, passes);
                assert_eq!(levels, want, "passes {passes}");
                for (l, &n) in count.iter().enumerate().skip(1) {
                    let k = want.iter().filter(|&&x| x as usize == l).count();
                    assert_eq!(n, k, "level {l} of {passes}");
                }
            }
        }
    }
}
