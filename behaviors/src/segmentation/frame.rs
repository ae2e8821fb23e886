//! The working frame of a segmentation: the grid cropped to the bounding box of its free cells,
//! optionally pooled into coarser work cells, and padded with a one-cell frame of non-free
//! cells, so that every free cell has all eight neighbours inside the frame (no bounds checks
//! in the inner loops) and maps with large unknown margins cost only their building's extent.
//!
//! Pooling (`factor` > 1) makes each work cell a `factor × factor` block of map cells that is
//! free only if every map cell of the block is: walls never get thinner and doors never wider,
//! so a pooled frame has the same rooms and doors as the map, with a quarter (at factor 2) of
//! the cells to visit. [`Frame::to_image`] carries the labels back to the map's cells.

use roomtour_robot::grid::{Cell, OccupancyGrid};

use super::bands;

/// A cropped, padded (and possibly pooled) copy of a grid's free space.
pub(crate) struct Frame {
    /// Padded width in work cells.
    pub w: usize,
    /// Padded height in work cells.
    pub h: usize,
    /// Cells of the whole map image.
    pub image_cells: usize,
    /// Map cells per work cell along each axis (1: work cells are map cells).
    pub factor: usize,
    /// Image column of the first map cell of frame column 1 (frame column 0 is padding).
    pub col0: usize,
    /// Image row of the first map cell of frame row 1.
    pub row0: usize,
    /// Free cells; the padding is never free.
    pub free: Vec<bool>,
    /// Non-free work cells with free map cells (pooling closed them); never set without
    /// pooling.
    pub partial: Vec<bool>,
    /// Per frame row, the columns `lo..hi` that hold all its free cells (`lo == hi` for rows
    /// without any). Most of a large frame can be walls and unknown outside: passes that only
    /// concern free cells and their neighbours skip what lies outside the spans.
    pub spans: Vec<(usize, usize)>,
    /// Index offsets of the 8 neighbours in ipa's order (-1,-1) (-1,0) (-1,1) (0,-1) (0,1)
    /// (1,-1) (1,0) (1,1) (row, column).
    pub nb: [isize; 8],
}

impl Frame {
    /// The frame of `grid` with work cells of `factor × factor` map cells (`factor` ≥ 1);
    /// `None` if the grid has no free cell.
    pub(crate) fn new(grid: &OccupancyGrid, factor: usize) -> Option<Frame> {
        let factor = factor.max(1);
        let (gw, gh) = (grid.width(), grid.height());
        let cells = grid.cells();
        let (mut c0, mut r0, mut c1, mut r1) = (usize::MAX, usize::MAX, 0, 0);
        for r in 0..gh {
            let row = &cells[r * gw..(r + 1) * gw];
            let Some(first) = first_free(row) else {
                continue;
            };
            // A row with a first free cell also has a last one.
            let last = last_free(row).unwrap_or(first);
            c0 = c0.min(first);
            c1 = c1.max(last);
            r0 = r0.min(r);
            r1 = r1.max(r);
        }
        if c0 == usize::MAX {
            return None;
        }
        // One non-free margin cell of the image where there is one, then the padding.
        let (c0, r0) = (c0.saturating_sub(1), r0.saturating_sub(1));
        let (c1, r1) = ((c1 + 1).min(gw - 1), (r1 + 1).min(gh - 1));
        // Work cells covering the crop; blocks reaching past the image are not free.
        let (cw, ch) = ((c1 - c0) / factor + 1, (r1 - r0) / factor + 1);
        let (w, h) = (cw + 2, ch + 2);
        let mut free = vec![false; w * h];
        let mut partial = vec![false; w * h];
        // Frame rows 1..=ch in bands; the padding rows stay closed.
        let inner = w..(ch + 1) * w;
        let threads = bands::threads(cw * ch * factor * factor);
        let (free_rows, partial_rows) = (&mut free[inner.clone()], &mut partial[inner]);
        bands::rows2(
            free_rows,
            partial_rows,
            w,
            threads,
            |first, free, partial| {
                // Per image column of the crop: whether the block's rows so far are all free
                // there, and whether any is.
                let span = cw * factor;
                let inside = span.min(gw - c0);
                let mut all_free = vec![false; span];
                let mut any_free = vec![false; span];
                let band_rows = free.len() / w;
                if factor == 1 {
                    // Work cells are map cells: a copy (`partial` stays all false).
                    for j in 0..band_rows {
                        let r = r0 + first + j;
                        let row = &cells[r * gw + c0..r * gw + c0 + cw];
                        let out = &mut free[j * w + 1..j * w + 1 + cw];
                        for (f, c) in out.iter_mut().zip(row) {
                            *f = c.is_free();
                        }
                    }
                    return;
                }
                for j in 0..band_rows {
                    let top = r0 + (first + j) * factor;
                    all_free[..inside].fill(top + factor <= gh);
                    all_free[inside..].fill(false);
                    any_free.fill(false);
                    for r in top..(top + factor).min(gh) {
                        let row = &cells[r * gw + c0..r * gw + c0 + inside];
                        for ((a, o), c) in all_free.iter_mut().zip(any_free.iter_mut()).zip(row) {
                            let f = c.is_free();
                            *a &= f;
                            *o |= f;
                        }
                    }
                    let (free, partial) = (&mut free[j * w + 1..], &mut partial[j * w + 1..]);
                    let blocks = all_free
                        .chunks_exact(factor)
                        .zip(any_free.chunks_exact(factor));
                    for (k, (all, any)) in blocks.enumerate() {
                        let f = all.iter().all(|&f| f);
                        free[k] = f;
                        partial[k] = !f && any.iter().any(|&f| f);
                    }
                }
            },
        );
        let spans = free
            .chunks_exact(w)
            .map(|row| match first_where(row, |&f| f) {
                // A row with a first free cell also has a last one.
                Some(lo) => (lo, last_where(row, |&f| f).unwrap_or(lo) + 1),
                None => (0, 0),
            })
            .collect();
        let wi = w as isize;
        Some(Frame {
            w,
            h,
            image_cells: gw * gh,
            factor,
            col0: c0,
            row0: r0,
            free,
            partial,
            spans,
            nb: [-wi - 1, -wi, -wi + 1, -1, 1, wi - 1, wi, wi + 1],
        })
    }

    /// The cell index ranges of the rows' spans, in order: every free cell lies in one.
    pub(crate) fn span_ranges(&self) -> impl Iterator<Item = std::ops::Range<usize>> + Clone + '_ {
        let w = self.w;
        self.spans
            .iter()
            .enumerate()
            .map(move |(r, &(lo, hi))| r * w + lo..r * w + hi)
    }

    /// A map cell (column, row) of frame cell `i` (which must not be padding): the middle of
    /// its block, which lies inside the image when the work cell is free.
    pub(crate) fn image_cell(&self, i: usize) -> (usize, usize) {
        let half = self.factor / 2;
        (
            (i % self.w - 1) * self.factor + half + self.col0,
            (i / self.w - 1) * self.factor + half + self.row0,
        )
    }

    /// The label of every map cell of `grid` (whose frame this is) from the frame's `labels`:
    /// each map cell takes its work cell's label. With pooling, free map cells under a
    /// non-free or unlabelled work cell (the map's free rim along walls that pooling closed) take
    /// the label of a labelled 8-neighbour, layer by layer, as the rooms' wavefront would
    /// have reached them. Rim cells that no label reaches (free slivers that pooling closed
    /// entirely) are rooms of their own where an 8-connected sliver has at least `min_cells`
    /// cells, as an isolated free area of that size is on the map's cells; smaller ones stay 0.
    /// `count` is the number of labels in `labels`.
    pub(crate) fn to_image(
        &self,
        grid: &OccupancyGrid,
        labels: &[u32],
        count: u32,
        min_cells: u64,
    ) -> Image {
        let (gw, gh) = (grid.width(), grid.height());
        let f = self.factor;
        let mut out = vec![0u32; gw * gh];
        let cells = grid.cells();
        // Free map cells still to label (pooling only), gathered band by band.
        // Frame columns 1..=cols have map cells (every block starts inside the image).
        let cols = (self.w - 2).min((gw - self.col0).div_ceil(f));
        // Bands of whole block rows (f map rows, the last one possibly cut by the image).
        let blocks = &mut out[self.row0 * gw..];
        let threads = bands::threads(blocks.len());
        let per_band = bands::rows(blocks, f * gw, threads, |first_block, band| {
            let mut found: Vec<u32> = Vec::new();
            for (j, rows) in band.chunks_mut(f * gw).enumerate() {
                let fr = first_block + j + 1;
                if fr >= self.h - 1 {
                    break;
                }
                let top = (fr - 1) * f + self.row0;
                let work = &labels[fr * self.w + 1..fr * self.w + 1 + cols];
                // The block row's first map row, then copies of it.
                let (first, rest) = rows.split_at_mut(gw);
                for (&l, block) in work.iter().zip(first[self.col0..].chunks_mut(f)) {
                    block.fill(l);
                }
                for copy in rest.chunks_exact_mut(gw) {
                    copy[self.col0..].copy_from_slice(&first[self.col0..]);
                }
                if f == 1 {
                    continue;
                }
                // Unlabelled work cells with free map cells: closed by pooling, or free but
                // given no room (too small at the work cells' size).
                let range = fr * self.w + 1..fr * self.w + 1 + cols;
                let open = self.partial[range.clone()].iter().zip(&self.free[range]);
                for (k, _) in open
                    .enumerate()
                    .filter(|(k, (p, f))| (**p || **f) && work[*k] == 0)
                {
                    let left = k * f + self.col0;
                    let right = (left + f).min(gw);
                    for r in top..(top + f).min(gh) {
                        found.extend(
                            (left..right)
                                .filter(|&c| cells[r * gw + c].is_free())
                                .map(|c| (r * gw + c) as u32),
                        );
                    }
                }
            }
            found
        });
        let mut rim = per_band.concat();
        // Scan order: the rim's order decides which cell a sliver room's centre is.
        rim.sort_unstable();
        let (mut reached, left) = grow_rim(gw, gh, &mut out, rim);
        let count = slivers_to_rooms(gw, gh, &mut out, left, count, min_cells, &mut reached);
        Image {
            labels: out,
            rim: reached,
            count,
        }
    }
}

/// The labels of a segmentation on the map's cells.
pub(crate) struct Image {
    /// Label per map cell, image order.
    pub labels: Vec<u32>,
    /// The labelled map cells (image indices) whose work cell carries no label.
    pub rim: Vec<u32>,
    /// Number of labels (1..=count).
    pub count: u32,
}

impl Frame {
    /// The labels of the map's `gw × gh` cells from the frame's `labels` when work cells are
    /// map cells (`factor` 1), in the same memory: rows move to their image place (a row moves
    /// forwards only onto memory whose contents already moved, backwards likewise), then
    /// everything outside the crop is cleared.
    pub(crate) fn unpad(&self, mut labels: Vec<u32>, gw: usize, gh: usize) -> Vec<u32> {
        debug_assert_eq!(self.factor, 1);
        let (w, cw, ch) = (self.w, self.w - 2, self.h - 2);
        if labels.len() < gw * gh {
            labels.resize(gw * gh, 0);
        }
        let src = |k: usize| (k + 1) * w + 1;
        let dst = |k: usize| (self.row0 + k) * gw + self.col0;
        // Rows moving towards the start first, in order; then the others, in reverse order.
        for k in (0..ch).filter(|&k| dst(k) <= src(k)) {
            labels.copy_within(src(k)..src(k) + cw, dst(k));
        }
        for k in (0..ch).rev().filter(|&k| dst(k) > src(k)) {
            labels.copy_within(src(k)..src(k) + cw, dst(k));
        }
        labels.truncate(gw * gh);
        // Clear around the crop.
        labels[..self.row0 * gw + self.col0].fill(0);
        for k in 0..ch {
            let end = dst(k) + cw;
            let next = if k + 1 < ch { dst(k + 1) } else { gw * gh };
            labels[end..next].fill(0);
        }
        labels
    }
}

/// Cells tested at once when looking for a row's first or last free cell (a test without an
/// early exit vectorises).
const SCAN: usize = 64;

/// The index of the first free cell of `row`.
fn first_free(row: &[Cell]) -> Option<usize> {
    first_where(row, |c| c.is_free())
}

/// The index of the last free cell of `row`.
fn last_free(row: &[Cell]) -> Option<usize> {
    last_where(row, |c| c.is_free())
}

/// The index of the first element of `row` where `is` holds.
fn first_where<T>(row: &[T], is: impl Fn(&T) -> bool + Copy) -> Option<usize> {
    let mut base = 0;
    for chunk in row.chunks(SCAN) {
        if chunk.iter().fold(false, |any, c| any | is(c)) {
            return chunk.iter().position(is).map(|k| base + k);
        }
        base += chunk.len();
    }
    None
}

/// The index of the last element of `row` where `is` holds.
fn last_where<T>(row: &[T], is: impl Fn(&T) -> bool + Copy) -> Option<usize> {
    let mut end = row.len();
    for chunk in row.rchunks(SCAN) {
        end -= chunk.len();
        if chunk.iter().fold(false, |any, c| any | is(c)) {
            return chunk.iter().rposition(is).map(|k| end + k);
        }
    }
    None
}

/// Labels the `rim` cells of an image-sized label grid from their labelled 8-neighbours, in
/// layers (each layer reads only the labels of earlier layers), neighbours in ipa's order.
/// Returns the rim cells that got a label and those that did not.
fn grow_rim(gw: usize, gh: usize, labels: &mut [u32], mut rim: Vec<u32>) -> (Vec<u32>, Vec<u32>) {
    let mut picks: Vec<(u32, u32)> = Vec::new();
    let mut done: Vec<u32> = Vec::new();
    while !rim.is_empty() {
        picks.clear();
        rim.retain(|&i| {
            let (c, r) = (i as usize % gw, i as usize / gw);
            let mut pick = 0;
            'search: for rr in r.saturating_sub(1)..=(r + 1).min(gh - 1) {
                for cc in c.saturating_sub(1)..=(c + 1).min(gw - 1) {
                    let l = labels[rr * gw + cc];
                    if l != 0 {
                        pick = l;
                        break 'search;
                    }
                }
            }
            if pick != 0 {
                picks.push((i, pick));
            }
            pick == 0
        });
        if picks.is_empty() {
            break;
        }
        for &(i, l) in &picks {
            labels[i as usize] = l;
            done.push(i);
        }
    }
    (done, rim)
}

/// Gives each 8-connected group of the unlabelled `cells` (image indices) with at least
/// `min_cells` cells a new label after `count`, adding its cells to `labelled`; returns the
/// new count.
fn slivers_to_rooms(
    gw: usize,
    gh: usize,
    labels: &mut [u32],
    mut cells: Vec<u32>,
    mut count: u32,
    min_cells: u64,
    labelled: &mut Vec<u32>,
) -> u32 {
    cells.sort_unstable();
    // Group id per cell of `cells` (by position), found by a flood over the sorted list.
    let mut group = vec![u32::MAX; cells.len()];
    let mut stack = Vec::new();
    let mut members = Vec::new();
    for start in 0..cells.len() {
        if group[start] != u32::MAX {
            continue;
        }
        group[start] = start as u32;
        stack.push(start);
        members.clear();
        while let Some(k) = stack.pop() {
            members.push(cells[k]);
            let (c, r) = (cells[k] as usize % gw, cells[k] as usize / gw);
            for rr in r.saturating_sub(1)..=(r + 1).min(gh - 1) {
                for cc in c.saturating_sub(1)..=(c + 1).min(gw - 1) {
                    if let Ok(j) = cells.binary_search(&((rr * gw + cc) as u32))
                        && group[j] == u32::MAX
                    {
                        group[j] = start as u32;
                        stack.push(j);
                    }
                }
            }
        }
        if members.len() as u64 >= min_cells.max(1) {
            count += 1;
            for &i in &members {
                labels[i as usize] = count;
            }
            labelled.extend_from_slice(&members);
        }
    }
    count
}

#[cfg(test)]
pub(crate) mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;

    /// A `w × h` grid whose cell (column, row) is free where `free` says so, occupied
    /// elsewhere.
    pub(crate) fn grid(w: usize, h: usize, free: impl Fn(usize, usize) -> bool) -> OccupancyGrid {
        let cells = (0..w * h)
            .map(|i| {
                if free(i % w, i / w) {
                    Cell::Free
                } else {
                    Cell::Occupied
                }
            })
            .collect();
        OccupancyGrid::from_cells(w, h, cells, 0.05, Default::default()).unwrap()
    }

    #[test]
    fn first_and_last_free_cells_of_rows_of_any_length() {
        for len in [0, 1, 63, 64, 65, 200] {
            for at in 0..len {
                let mut row = vec![Cell::Occupied; len];
                row[at] = Cell::Free;
                assert_eq!(first_free(&row), Some(at));
                assert_eq!(last_free(&row), Some(at));
            }
            let row = vec![Cell::Unknown; len];
            assert_eq!((first_free(&row), last_free(&row)), (None, None));
        }
    }

    #[test]
    fn spans_are_the_tight_column_ranges_of_each_rows_free_cells() {
        // Rows with one free cell, with free cells at both ends of a gap, and without any
        // (padding rows, and a wall row across the building).
        let g = grid(90, 40, |c, r| {
            r != 20 && ((c > 3 && c < 9) || (r % 7 == 0 && c > 60 && c < 80) || (c, r) == (70, 3))
        });
        for factor in [1, 2, 3] {
            let frame = Frame::new(&g, factor).unwrap();
            assert_eq!(frame.spans.len(), frame.h);
            for (r, &(lo, hi)) in frame.spans.iter().enumerate() {
                let row = &frame.free[r * frame.w..(r + 1) * frame.w];
                let want = match row.iter().position(|&f| f) {
                    Some(first) => (first, row.iter().rposition(|&f| f).unwrap() + 1),
                    None => (0, 0),
                };
                assert_eq!((lo, hi), want, "row {r} at factor {factor}");
            }
            let ranges: Vec<_> = frame.span_ranges().collect();
            let inside: usize = ranges.iter().map(|r| r.len()).sum();
            let free = frame.free.iter().filter(|&&f| f).count();
            assert!(
                free <= inside
                    && ranges
                        .iter()
                        .flat_map(|r| r.clone())
                        .all(|i| i % frame.w != 0)
            );
        }
    }

    #[test]
    fn a_work_cell_is_free_only_if_all_its_map_cells_are() {
        // Free everywhere inside a one-cell border, but for map cell (5, 4).
        let g = grid(12, 9, |c, r| {
            c > 0 && r > 0 && c < 11 && r < 8 && (c, r) != (5, 4)
        });
        let f = Frame::new(&g, 2).unwrap();
        // The crop is columns 0..=11 and rows 0..=8 (the one-cell margin is kept): 6 × 5
        // work cells and the padding.
        assert_eq!((f.w, f.h, f.col0, f.row0), (8, 7, 0, 0));
        let at = |c: usize, r: usize| (r + 1) * f.w + c + 1;
        // Work cell (1, 1) covers map cells 2..=3 × 2..=3: all free.
        assert!(f.free[at(1, 1)]);
        // Work cell (2, 2) covers (4..=5, 4..=5), with the blocked (5, 4).
        assert!(!f.free[at(2, 2)] && f.partial[at(2, 2)]);
        // Work cell (0, 0) covers the border's corner and one free cell.
        assert!(!f.free[at(0, 0)] && f.partial[at(0, 0)]);
        // Row 8 is the last map row: work row 4 covers rows 8..=9, and row 9 is off the image.
        assert!((0..6).all(|c| !f.free[at(c, 4)]));
        assert_eq!(f.image_cell(at(1, 1)), (3, 3));
    }

    #[test]
    fn labels_reach_every_free_map_cell_next_to_a_room() {
        let g = grid(12, 9, |c, r| {
            c > 0 && r > 0 && c < 11 && r < 8 && (c, r) != (5, 4)
        });
        let f = Frame::new(&g, 2).unwrap();
        let labels: Vec<u32> = f.free.iter().map(|&free| u32::from(free)).collect();
        let image = f.to_image(&g, &labels, 1, 1);
        assert_eq!(image.count, 1);
        // Without pooling, the frame's own memory becomes the image.
        for (margin, (gw, gh)) in [(0, (12, 9)), (3, (20, 15))] {
            let g = grid(gw, gh, |c, r| {
                c > margin && r > margin && c + margin + 1 < gw && r + margin + 1 < gh
            });
            let f = Frame::new(&g, 1).unwrap();
            let labels: Vec<u32> = (0..f.w * f.h)
                .map(|i| if f.free[i] { i as u32 } else { 0 })
                .collect();
            let want = f.to_image(&g, &labels, 0, 1).labels;
            assert_eq!(f.unpad(labels, gw, gh), want, "margin {margin}");
        }
        for r in 0..9 {
            for c in 0..12 {
                let want = u32::from(g.is_free(c, r));
                assert_eq!(image.labels[r * 12 + c], want, "({c}, {r})");
            }
        }
        // The rim: free map cells of the work cells that are not free.
        let mut rim = image.rim.clone();
        rim.sort_unstable();
        assert!(rim.contains(&(12 + 1)) && rim.contains(&(4 * 12 + 4)));
        assert!(!rim.contains(&(2 * 12 + 2)));
    }
}
