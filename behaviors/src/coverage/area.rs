//! The part of the map one room's inspection works on: a window around the room, the cells in
//! it where the robot's centre can be and that connect to where it entered, and the room's floor
//! to be seen (its free cells the robot's footprint can reach, as the simulator counts coverage).

use roomtour_robot::grid::OccupancyGrid;

use super::CoverageError;
use super::bits::BitSet;
use crate::inflation::InflatedMap;
use crate::inspection::room_bbox;

use super::rays::WALL;
/// In [`RoomArea`]'s per-cell sight codes: a free cell that is not a target.
pub(crate) const OPEN: u32 = u32::MAX - 1;
/// How far (m) from where the robot stands the entry cell may be looked for.
const ENTRY_SEARCH_M: f64 = 0.5;

/// One room's working window and its floor cells ("targets", numbered 0..n in row order).
#[derive(Debug, Clone)]
pub struct RoomArea {
    /// Left column of the window in the map.
    pub col0: usize,
    /// Top row of the window in the map.
    pub row0: usize,
    /// Window width, cells.
    pub width: usize,
    /// Window height, cells.
    pub height: usize,
    map_width: usize,
    /// Window cells where the robot's centre can be, connected to the entry (a bit per
    /// cell: the corridor of a large floor has a window of millions of cells).
    reach: BitSet,
    /// What each window cell is to the camera: its target number, [`OPEN`] (free, not a
    /// target) or [`WALL`] (not free: it stops a ray).
    sight: Vec<u32>,
    /// Window cell of each target.
    targets: Vec<u32>,
    /// Window cells of the room where the robot's centre can be, in row order.
    room_reach: Vec<u32>,
    /// Which window cells are targets (a bit per cell), and how many targets come before
    /// each 64-cell word of them: targets are numbered in row order, so the number of a
    /// window cell's first target at or after it is its rank here (a fifth of a byte per
    /// cell instead of four).
    target_bits: BitSet,
    targets_before: Vec<u32>,
}

impl RoomArea {
    /// The area of room `room` (`labels` is the map's label grid) for a robot at (`x`, `y`):
    /// the room's bounding box plus `margin_m`. `map` is the map inflated by the robot radius
    /// (static obstacles); `grid` the map it was made from. `None` when no cell has the label.
    pub fn new(
        grid: &OccupancyGrid,
        map: &InflatedMap,
        labels: &[u16],
        room: u32,
        (x, y): (f64, f64),
        margin_m: f64,
    ) -> Result<Option<Self>, CoverageError> {
        let (mw, mh) = (grid.width(), grid.height());
        if labels.len() != mw * mh || map.width() != mw || map.height() != mh {
            return Err(CoverageError::Size {
                width: mw,
                height: mh,
                labels: labels.len(),
            });
        }
        // A room id the label grid cannot hold has no cell.
        let Ok(room) = u16::try_from(room) else {
            return Ok(None);
        };
        let Some(bbox) = room_bbox(labels, mw, room) else {
            return Ok(None);
        };
        let entry_cell = map.nearest_free_cell(x, y, ENTRY_SEARCH_M);
        let margin = (margin_m.max(0.0) / grid.resolution()).ceil() as usize;
        let (mut c0, mut r0, mut c1, mut r1) =
            (bbox.min_col, bbox.min_row, bbox.max_col, bbox.max_row);
        if let Some((c, r)) = entry_cell {
            (c0, r0, c1, r1) = (c0.min(c), r0.min(r), c1.max(c), r1.max(r));
        }
        let (c0, r0) = (c0.saturating_sub(margin), r0.saturating_sub(margin));
        let (c1, r1) = ((c1 + margin).min(mw - 1), (r1 + margin).min(mh - 1));
        let (w, h) = (c1 + 1 - c0, r1 + 1 - r0);
        // The window's rows of the map's cells, labels and blocked layer.
        let rows = |r: usize| (r0 + r) * mw + c0..=(r0 + r) * mw + c1;
        let blocked = map.blocked();
        // Read from the map's blocked layer, not copied: the window can be most of the map.
        let passable = |c: usize, r: usize| !blocked.get((r0 + r) * mw + c0 + c);
        let entry = entry_cell.map(|(c, r)| (r - r0) * w + (c - c0));
        // Reachable: connected to the entry; without one, every passable cell of the room
        // seeds the search (the robot stands somewhere the map does not show free).
        let seeds: Vec<usize> = match entry {
            Some(e) => vec![e],
            None => (0..h)
                .flat_map(|r| rows(r).enumerate().map(move |(c, m)| (r * w + c, m)))
                .filter(|&(i, m)| passable(i % w, i / w) && labels[m] == room)
                .map(|(i, _)| i)
                .collect(),
        };
        let reach = flood(w, h, passable, &seeds);
        let radius_cells = (map.options().robot_radius / grid.resolution()) as f32 + 0.5;
        let cells = grid.cells();
        let mut sight = vec![WALL; w * h];
        let mut room_free = Vec::new();
        let mut room_reach = Vec::new();
        for r in 0..h {
            for (c, m) in rows(r).enumerate() {
                if !cells[m].is_free() {
                    continue;
                }
                let i = r * w + c;
                sight[i] = OPEN;
                if labels[m] == room {
                    room_free.push(i as u32);
                    if reach.contains(i) {
                        room_reach.push(i as u32);
                    }
                }
            }
        }
        // Floor: free room cells within the robot radius of a reachable cell.
        let near = NearReach::new(w, h, &reach, radius_cells);
        let mut targets = Vec::new();
        let mut target_bits = BitSet::new(w * h);
        for i in room_free {
            if reach.contains(i as usize) || near.within(i as usize) {
                sight[i as usize] = targets.len() as u32;
                target_bits.set(i as usize);
                let (c, r) = (c0 + i as usize % w, r0 + i as usize / w);
                targets.push((r * mw + c) as u32);
            }
        }
        let targets_before = target_bits.prefix_counts();
        Ok(Some(Self {
            col0: c0,
            row0: r0,
            width: w,
            height: h,
            map_width: mw,
            reach,
            sight,
            targets,
            room_reach,
            target_bits,
            targets_before,
        }))
    }

    /// The targets in window row `row` whose window column lies in `first..=last`: a range of
    /// target numbers (targets are numbered in row order).
    pub(crate) fn targets_in_row(&self, row: usize, first: usize, last: usize) -> (usize, usize) {
        let start = row * self.width;
        (self.rank(start + first), self.rank(start + last + 1))
    }

    /// How many targets lie at window cells before `i`.
    fn rank(&self, i: usize) -> usize {
        let (word, bit) = (i / 64, i % 64);
        let Some(&before) = self.targets_before.get(word) else {
            return self.targets.len();
        };
        before as usize + self.target_bits.count_below(word, bit)
    }

    /// Number of floor cells to be seen.
    pub fn len(&self) -> usize {
        self.targets.len()
    }

    /// Whether the room has no floor to be seen.
    pub fn is_empty(&self) -> bool {
        self.targets.is_empty()
    }

    /// The target at map cell index `i` (image order), if it is one.
    pub fn target_at(&self, i: usize) -> Option<u32> {
        self.target_at_cell(i % self.map_width, i / self.map_width)
    }

    /// The map cell (col, row) of target `t`.
    pub fn target_cell(&self, t: u32) -> (usize, usize) {
        let i = self.targets[t as usize] as usize;
        (i % self.map_width, i / self.map_width)
    }

    /// The map cell index (image order) of target `t`.
    pub fn target_index(&self, t: u32) -> usize {
        self.targets[t as usize] as usize
    }

    /// The window cells of the room where the robot's centre can be (connected to the entry),
    /// in row order.
    pub(crate) fn room_reachable(&self) -> &[u32] {
        &self.room_reach
    }

    /// The window's sight codes (row order): a target number, [`OPEN`] or [`WALL`].
    pub(crate) fn sight(&self) -> &[u32] {
        &self.sight
    }

    /// Whether window cell `i` is reachable.
    pub(crate) fn is_reachable(&self, i: usize) -> bool {
        self.reach.contains(i)
    }

    /// The targets within `radius` cells of map cell (`col`, `row`).
    pub fn targets_near(&self, col: usize, row: usize, radius: usize) -> Vec<u32> {
        let mut out = Vec::new();
        let (c0, r0) = (col.saturating_sub(radius), row.saturating_sub(radius));
        let r2 = (radius * radius) as i64;
        for r in r0..=row + radius {
            for c in c0..=col + radius {
                let (dc, dr) = (c as i64 - col as i64, r as i64 - row as i64);
                if dc * dc + dr * dr > r2 {
                    continue;
                }
                if let Some(t) = self.target_at_cell(c, r) {
                    out.push(t);
                }
            }
        }
        out
    }

    /// The target at map cell (`c`, `r`), if it is one.
    pub fn target_at_cell(&self, c: usize, r: usize) -> Option<u32> {
        let (c, r) = (c.checked_sub(self.col0)?, r.checked_sub(self.row0)?);
        if c >= self.width || r >= self.height {
            return None;
        }
        let t = self.sight[r * self.width + c];
        (t < OPEN).then_some(t)
    }

    /// The targets `seen` (by map cell index) says were seen.
    pub fn count_seen(&self, seen: impl Fn(usize) -> bool) -> usize {
        (0..self.targets.len() as u32)
            .filter(|&t| seen(self.target_index(t)))
            .count()
    }

    /// The unseen targets in 8-connected patches of at least `min_cells` cells, largest first.
    pub fn unseen_patches(&self, seen: impl Fn(usize) -> bool, min_cells: usize) -> Vec<Vec<u32>> {
        let unseen: Vec<bool> = (0..self.width * self.height)
            .map(|i| {
                let t = self.sight[i];
                t < OPEN && !seen(self.target_index(t))
            })
            .collect();
        let mut done = vec![false; unseen.len()];
        let mut patches = Vec::new();
        let (w, h) = (self.width, self.height);
        for start in 0..unseen.len() {
            if !unseen[start] || done[start] {
                continue;
            }
            let cells = flood_from(w, h, &unseen, &mut done, start);
            if cells.len() >= min_cells.max(1) {
                patches.push(cells.iter().map(|&i| self.sight[i]).collect::<Vec<u32>>());
            }
        }
        patches.sort_by_key(|p| std::cmp::Reverse(p.len()));
        patches
    }

    /// The unseen targets in blocks of `scale` × `scale` map cells, as runs along rows of
    /// blocks: `[block row, first block column, length]`, the smallest scale (1, 2, 4, …)
    /// with at most `max_runs` runs; the scale and the runs. A block is unseen when any of its
    /// floor cells is.
    pub fn unseen_blocks(
        &self,
        seen: impl Fn(usize) -> bool,
        max_runs: usize,
    ) -> (u32, Vec<[u32; 3]>) {
        // Unseen targets in row order (targets are numbered so).
        let unseen: Vec<(u32, u32)> = (0..self.targets.len() as u32)
            .filter(|&t| !seen(self.target_index(t)))
            .map(|t| {
                let (c, r) = self.target_cell(t);
                (r as u32, c as u32)
            })
            .collect();
        let mut scale = 1u32;
        let mut columns: Vec<u32> = Vec::new();
        loop {
            let mut runs: Vec<[u32; 3]> = Vec::new();
            // One block row at a time: its unseen block columns, in order.
            let mut k = 0;
            while k < unseen.len() {
                let row = unseen[k].0 / scale;
                columns.clear();
                while k < unseen.len() && unseen[k].0 / scale == row {
                    columns.push(unseen[k].1 / scale);
                    k += 1;
                }
                if scale > 1 {
                    columns.sort_unstable();
                    columns.dedup();
                }
                for &c in &columns {
                    match runs.last_mut() {
                        Some(run) if run[0] == row && run[1] + run[2] == c => run[2] += 1,
                        _ => runs.push([row, c, 1]),
                    }
                }
            }
            // A block as large as the window is one run a row: the loop ends.
            if runs.len() <= max_runs.max(1) || scale as usize >= self.width.max(self.height) {
                return (scale, runs);
            }
            scale *= 2;
        }
    }

    /// The unseen targets as runs along rows: `[row, first column, length]` in map cells.
    pub fn unseen_runs(&self, seen: impl Fn(usize) -> bool) -> Vec<[u32; 3]> {
        let mut runs: Vec<[u32; 3]> = Vec::new();
        for t in 0..self.targets.len() as u32 {
            if seen(self.target_index(t)) {
                continue;
            }
            let (c, r) = self.target_cell(t);
            let (c, r) = (c as u32, r as u32);
            match runs.last_mut() {
                Some(run) if run[0] == r && run[1] + run[2] == c => run[2] += 1,
                _ => runs.push([r, c, 1]),
            }
        }
        runs
    }
}

/// The 8-neighbours of window cell `i` inside a `w` × `h` window.
pub(crate) fn neighbours(w: usize, h: usize, i: usize) -> impl Iterator<Item = usize> {
    let (c, r) = ((i % w) as i64, (i / w) as i64);
    (-1i64..=1).flat_map(move |dr| {
        (-1i64..=1).filter_map(move |dc| {
            let (nc, nr) = (c + dc, r + dr);
            ((dc, dr) != (0, 0) && nc >= 0 && nr >= 0 && nc < w as i64 && nr < h as i64)
                .then(|| (nr as usize) * w + nc as usize)
        })
    })
}

/// Cells of a `w` × `h` window open at (col, row) 8-connected to any of `seeds` (seeds that
/// are not open are left out). Searches over runs of open cells along rows rather than cell
/// by cell: two runs in neighbouring rows connect when they overlap or touch diagonally.
fn flood(w: usize, h: usize, open: impl Fn(usize, usize) -> bool, seeds: &[usize]) -> BitSet {
    // runs[row_start[r]..row_start[r + 1]]: the runs [first, end) of row r, left to right.
    let mut runs: Vec<(usize, usize)> = Vec::new();
    let mut row_start = Vec::with_capacity(h + 1);
    for r in 0..h {
        row_start.push(runs.len());
        let mut c = 0;
        while c < w {
            if !open(c, r) {
                c += 1;
                continue;
            }
            let first = c;
            while c < w && open(c, r) {
                c += 1;
            }
            runs.push((first, c));
        }
    }
    row_start.push(runs.len());
    let row_of = |k: usize| row_start.partition_point(|&s| s <= k) - 1;
    let mut reached = vec![false; runs.len()];
    let mut stack: Vec<usize> = Vec::new();
    for &s in seeds {
        let r = s / w;
        let in_row = &runs[row_start[r]..row_start[r + 1]];
        let j = in_row.partition_point(|&(_, end)| end <= s % w);
        if j < in_row.len() && in_row[j].0 <= s % w && !reached[row_start[r] + j] {
            reached[row_start[r] + j] = true;
            stack.push(row_start[r] + j);
        }
    }
    while let Some(k) = stack.pop() {
        let (first, end) = runs[k];
        let r = row_of(k);
        for nr in [r.wrapping_sub(1), r + 1] {
            if nr >= h {
                continue;
            }
            // Runs of row nr that share a column with [first - 1, end + 1).
            let (lo, hi) = (row_start[nr], row_start[nr + 1]);
            let from = lo + runs[lo..hi].partition_point(|&(_, e)| e < first);
            for j in from..hi {
                if runs[j].0 > end {
                    break;
                }
                if !reached[j] {
                    reached[j] = true;
                    stack.push(j);
                }
            }
        }
    }
    let mut out = BitSet::new(w * h);
    for (k, &(first, end)) in runs.iter().enumerate() {
        if reached[k] {
            let r = row_of(k);
            for i in r * w + first..r * w + end {
                out.insert(i);
            }
        }
    }
    out
}

/// Which cells of a window lie within a radius of a marked cell (centre to centre): the
/// distance along the row to the nearest marked cell, capped just beyond the radius, then the
/// rows within the radius, so only the cells asked about pay for the second step.
struct NearReach {
    w: usize,
    h: usize,
    /// Cells to the nearest marked cell in the same row, at most `cap`.
    along: Vec<u8>,
    cap: u8,
    radius: f32,
}

impl NearReach {
    fn new(w: usize, h: usize, marked: &BitSet, radius: f32) -> Self {
        let cap = (radius.max(0.0).floor() as usize + 1).min(u8::MAX as usize) as u8;
        let mut along = vec![cap; w * h];
        for r in 0..h {
            let row = &mut along[r * w..(r + 1) * w];
            let mark = |c: usize| marked.contains(r * w + c);
            let mut d = cap;
            for (c, cell) in row.iter_mut().enumerate() {
                d = if mark(c) {
                    0
                } else {
                    d.saturating_add(1).min(cap)
                };
                *cell = d;
            }
            d = cap;
            for c in (0..w).rev() {
                d = if mark(c) {
                    0
                } else {
                    d.saturating_add(1).min(cap)
                };
                row[c] = row[c].min(d);
            }
        }
        Self {
            w,
            h,
            along,
            cap,
            radius,
        }
    }

    /// Whether window cell `i` is within the radius of a marked cell.
    fn within(&self, i: usize) -> bool {
        let (c, r) = (i % self.w, i / self.w);
        let reach = usize::from(self.cap) - 1;
        let best = (r.saturating_sub(reach)..=(r + reach).min(self.h - 1))
            .filter_map(|nr| {
                let d = self.along[nr * self.w + c];
                (d < self.cap).then(|| {
                    let dr = nr.abs_diff(r);
                    dr * dr + usize::from(d) * usize::from(d)
                })
            })
            .min();
        best.is_some_and(|d2| (d2 as f32).sqrt() <= self.radius)
    }
}

/// The cells of `open` 8-connected to `start`, marking them in `done`.
fn flood_from(w: usize, h: usize, open: &[bool], done: &mut [bool], start: usize) -> Vec<usize> {
    let mut cells = vec![start];
    done[start] = true;
    let mut k = 0;
    while k < cells.len() {
        let i = cells[k];
        k += 1;
        for j in neighbours(w, h, i) {
            if open[j] && !done[j] {
                done[j] = true;
                cells.push(j);
            }
        }
    }
    cells
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    /// Cell-by-cell 8-connected search, to check the run-based one against.
    fn flood_cells(w: usize, h: usize, open: &[bool], seed: usize) -> Vec<bool> {
        let mut out = vec![false; open.len()];
        if !open[seed] {
            return out;
        }
        out[seed] = true;
        let mut queue = vec![seed];
        while let Some(i) = queue.pop() {
            for j in neighbours(w, h, i) {
                if open[j] && !out[j] {
                    out[j] = true;
                    queue.push(j);
                }
            }
        }
        out
    }

    #[test]
    fn run_flood_matches_a_cell_by_cell_search() {
        // Pseudo-random grids of varying density (a fixed linear congruential sequence).
        let mut x: u64 = 12345;
        for (w, h, density) in [(37, 23, 55u64), (64, 64, 62), (9, 40, 70), (50, 1, 80)] {
            let open: Vec<bool> = (0..w * h)
                .map(|_| {
                    x = x
                        .wrapping_mul(6364136223846793005)
                        .wrapping_add(1442695040888963407);
                    (x >> 33) % 100 < density
                })
                .collect();
            for seed in [0, w * h / 2, w * h - 1] {
                let runs = flood(w, h, |c, r| open[r * w + c], &[seed]);
                let runs: Vec<bool> = (0..w * h).map(|i| runs.contains(i)).collect();
                assert_eq!(runs, flood_cells(w, h, &open, seed), "{w}x{h} seed {seed}");
            }
        }
    }

    #[test]
    fn unseen_blocks_grow_until_the_runs_fit() {
        use crate::inflation::{InflatedMap, InflationOptions};
        use roomtour_robot::Pose2D;
        use roomtour_robot::grid::{Cell, OccupancyGrid};
        // A free 40 × 40 room, walled; every other floor column seen.
        let mut g = OccupancyGrid::filled(40, 40, Cell::Free, 0.05, Pose2D::default()).unwrap();
        for k in 0..40 {
            for (c, r) in [(k, 0), (k, 39), (0, k), (39, k)] {
                g.set(c, r, Cell::Occupied);
            }
        }
        let labels = vec![1u16; 1600];
        let map = InflatedMap::new(
            &g,
            InflationOptions {
                robot_radius: 0.1,
                unknown_is_obstacle: true,
            },
        )
        .unwrap();
        let area = RoomArea::new(&g, &map, &labels, 1, (1.0, 1.0), 0.0)
            .unwrap()
            .unwrap();
        let seen = |i: usize| (i % 40).is_multiple_of(2);
        let (scale, runs) = area.unseen_blocks(seen, usize::MAX);
        assert_eq!(scale, 1);
        assert_eq!(runs, area.unseen_runs(seen));
        let cells: u32 = runs.iter().map(|r| r[2]).sum();
        assert_eq!(cells as usize, area.len() - area.count_seen(seen));
        // At most 40 runs: 2 × 2 blocks join the columns into one run per block row.
        let (scale, runs) = area.unseen_blocks(seen, 40);
        assert_eq!(scale, 2);
        assert!(
            runs.len() <= 40 && runs.iter().all(|r| r[2] > 1),
            "{runs:?}"
        );
        // Nothing unseen: no runs.
        assert!(area.unseen_blocks(|_| true, 1).1.is_empty());
    }

    #[test]
    fn near_reach_is_the_euclidean_radius() {
        let (w, h) = (21, 21);
        let mut marked = BitSet::new(w * h);
        marked.insert(10 * w + 10);
        let near = NearReach::new(w, h, &marked, 5.5);
        for i in 0..w * h {
            let (dc, dr) = ((i % w) as f32 - 10.0, (i / w) as f32 - 10.0);
            assert_eq!(near.within(i), dc.hypot(dr) <= 5.5, "cell {i}");
        }
    }
}
