//! Shortest paths on a grid: 8-connected moves with octile costs (1 straight, √2 diagonal) and no
//! corner cutting (a diagonal step needs both cells it squeezes between to be passable).
//!
//! * [`astar`]: one start, one goal.
//! * [`dijkstra`] / [`dijkstra_to`]: distances from one source to every cell (or until some
//!   targets are settled), with path reconstruction — one search per room centre gives a whole
//!   row of a distance matrix instead of one A* per pair.
//! * [`nearest_target`]: the target nearest by path length (greedy "cheapest next").
//! * [`SearchGrid`]: a grid prepared once for many searches (the functions above search the
//!   [`Passable`] directly, working out moves only where they reach);
//! * [`CoarseGrid`]: a downsampled passability grid (a block is passable iff all its cells are),
//!   to search big maps quickly where cell-exact lengths are not needed.
//!
//! What is passable comes from a [`Passable`]: an [`OccupancyGrid`] (free cells), a
//! [`PassMask`] over a `&[bool]`, a [`PassFn`] wrapping any predicate, or a [`CoarseGrid`].
//! Lengths are in cells; [`GridPath::length_m`] and [`SearchTree::distance_m`] convert them.
//!
//! Every search keeps its state (distance, parent move, flags: 10 bytes per cell) only in the
//! 16 × 16 tiles it reaches, so its time and memory follow the area it explores, not the
//! map's size: a nearest-target search in one room of a large building touches that room.

use std::cmp::Ordering;
use std::collections::BinaryHeap;
use std::sync::{Mutex, PoisonError};

use thiserror::Error;

use super::OccupancyGrid;

mod field;

use field::{DONE, Field, NO_PARENT, TARGET};

/// Something with a size and a passability per cell.
pub trait Passable {
    /// Width in cells.
    fn width(&self) -> usize;
    /// Height in cells.
    fn height(&self) -> usize;
    /// Whether cell (`col`, `row`) may be entered; only asked for cells inside the grid.
    fn is_passable(&self, col: usize, row: usize) -> bool;
}

impl Passable for OccupancyGrid {
    fn width(&self) -> usize {
        OccupancyGrid::width(self)
    }
    fn height(&self) -> usize {
        OccupancyGrid::height(self)
    }
    fn is_passable(&self, col: usize, row: usize) -> bool {
        self.is_free(col, row)
    }
}

/// A borrowed passability mask in image order (`true` = passable).
#[derive(Debug, Clone, Copy)]
pub struct PassMask<'a> {
    width: usize,
    height: usize,
    cells: &'a [bool],
}

impl<'a> PassMask<'a> {
    /// A mask of `width × height` cells.
    pub fn new(width: usize, height: usize, cells: &'a [bool]) -> Result<Self, PathError> {
        if width.checked_mul(height) != Some(cells.len()) {
            return Err(PathError::SizeMismatch {
                width,
                height,
                got: cells.len(),
            });
        }
        Ok(Self {
            width,
            height,
            cells,
        })
    }
}

impl Passable for PassMask<'_> {
    fn width(&self) -> usize {
        self.width
    }
    fn height(&self) -> usize {
        self.height
    }
    fn is_passable(&self, col: usize, row: usize) -> bool {
        self.cells[row * self.width + col]
    }
}

/// Passability given by a predicate on (`col`, `row`).
#[derive(Debug, Clone, Copy)]
pub struct PassFn<F> {
    width: usize,
    height: usize,
    f: F,
}

impl<F: Fn(usize, usize) -> bool> PassFn<F> {
    /// A `width × height` grid where `f(col, row)` says whether a cell is passable.
    pub fn new(width: usize, height: usize, f: F) -> Self {
        Self { width, height, f }
    }
}

impl<F: Fn(usize, usize) -> bool> Passable for PassFn<F> {
    fn width(&self) -> usize {
        self.width
    }
    fn height(&self) -> usize {
        self.height
    }
    fn is_passable(&self, col: usize, row: usize) -> bool {
        (self.f)(col, row)
    }
}

/// Errors of the path search.
#[derive(Debug, Clone, Error, PartialEq)]
pub enum PathError {
    /// The mask does not hold `width × height` cells.
    #[error("passability mask of {width}x{height} needs width*height cells, got {got}")]
    SizeMismatch {
        /// Width in cells.
        width: usize,
        /// Height in cells.
        height: usize,
        /// Cells supplied.
        got: usize,
    },
    /// A start or goal cell lies outside the grid.
    #[error("{what} cell ({col}, {row}) is outside the {width}x{height} grid")]
    OutOfGrid {
        /// `"start"` or `"goal"`.
        what: &'static str,
        /// Column.
        col: usize,
        /// Row.
        row: usize,
        /// Grid width.
        width: usize,
        /// Grid height.
        height: usize,
    },
    /// A start or goal cell is not passable.
    #[error("{what} cell ({col}, {row}) is not passable")]
    Blocked {
        /// `"start"` or `"goal"`.
        what: &'static str,
        /// Column.
        col: usize,
        /// Row.
        row: usize,
    },
    /// Start and goal are not connected.
    #[error("no path from ({0}, {1}) to ({2}, {3})")]
    NoPath(usize, usize, usize, usize),
    /// The coarsening factor is zero.
    #[error("coarsening factor must be at least 1")]
    ZeroFactor,
}

/// A path of 8-adjacent cells from start to goal (both included).
#[derive(Debug, Clone, PartialEq)]
pub struct GridPath {
    /// The cells (`col`, `row`), start first.
    pub cells: Vec<(usize, usize)>,
    /// Length in cells (1 per straight step, √2 per diagonal step).
    pub length: f64,
}

impl GridPath {
    /// Length in metres for a grid of `resolution` metres per cell.
    pub fn length_m(&self, resolution: f64) -> f64 {
        self.length * resolution
    }
}

/// The 8 moves: (dcol, drow, cost).
const MOVES: [(isize, isize, f64); 8] = [
    (1, 0, 1.0),
    (-1, 0, 1.0),
    (0, 1, 1.0),
    (0, -1, 1.0),
    (1, 1, std::f64::consts::SQRT_2),
    (1, -1, std::f64::consts::SQRT_2),
    (-1, 1, std::f64::consts::SQRT_2),
    (-1, -1, std::f64::consts::SQRT_2),
];

/// Octile distance: the exact length of the shortest obstacle-free 8-connected path.
fn octile(a: (usize, usize), b: (usize, usize)) -> f64 {
    let dx = a.0.abs_diff(b.0) as f64;
    let dy = a.1.abs_diff(b.1) as f64;
    let (lo, hi) = if dx < dy { (dx, dy) } else { (dy, dx) };
    hi + (std::f64::consts::SQRT_2 - 1.0) * lo
}

/// A heap entry ordered by smallest key first.
#[derive(Debug, Clone, Copy)]
struct Entry {
    key: f64,
    cell: usize,
}

impl PartialEq for Entry {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}
impl Eq for Entry {}
impl PartialOrd for Entry {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Entry {
    fn cmp(&self, other: &Self) -> Ordering {
        other
            .key
            .total_cmp(&self.key)
            .then_with(|| other.cell.cmp(&self.cell))
    }
}

/// Follows the parent moves back from `goal` to the root.
fn walk_back(field: &Field, width: usize, goal: usize) -> Vec<(usize, usize)> {
    let mut cells = Vec::new();
    let mut i = goal;
    loop {
        cells.push((i % width, i / width));
        let m = field.parent(i);
        if m == NO_PARENT {
            break;
        }
        let (dc, dr, _) = MOVES[m as usize];
        // The parent is the cell the move came from; it is inside the grid by construction.
        let c = (i % width).wrapping_add_signed(-dc);
        let r = (i / width).wrapping_add_signed(-dr);
        i = r * width + c;
    }
    cells.reverse();
    cells
}

/// The legal moves out of (`c`, `r`) as bits (bit `m`: `MOVES[m]`): onto a passable cell inside
/// the grid, and a diagonal only when both cells it squeezes between are passable.
fn legal_moves(
    c: usize,
    r: usize,
    (w, h): (usize, usize),
    passable: impl Fn(usize, usize) -> bool,
) -> u8 {
    let ok = |dc: isize, dr: isize| match (c.checked_add_signed(dc), r.checked_add_signed(dr)) {
        (Some(nc), Some(nr)) => nc < w && nr < h && passable(nc, nr),
        _ => false,
    };
    let mut bits = 0u8;
    let mut orth = [false; 4];
    for (m, &(dc, dr, _)) in MOVES.iter().enumerate().take(4) {
        orth[m] = ok(dc, dr);
        bits |= u8::from(orth[m]) << m;
    }
    // MOVES[4..8] are (±1, ±1); each needs its two orthogonal moves (no corner cutting).
    for (m, &(dc, dr, _)) in MOVES.iter().enumerate().skip(4) {
        let horizontal = if dc > 0 { orth[0] } else { orth[1] };
        let vertical = if dr > 0 { orth[2] } else { orth[3] };
        bits |= u8::from(horizontal && vertical && ok(dc, dr)) << m;
    }
    bits
}

/// What a search needs from a grid: its size, passability and the legal moves of a cell.
trait Moves {
    fn size(&self) -> (usize, usize);
    fn passable(&self, col: usize, row: usize) -> bool;
    /// The legal moves out of cell (`col`, `row`), index `i` (as [`legal_moves`]).
    fn moves(&self, i: usize, col: usize, row: usize) -> u8;
}

/// A [`Passable`] searched as it is: the legal moves of a cell are worked out when the search
/// reaches it, so a search costs what it explores (no preparation of the whole grid).
struct Lazy<'a, P>(&'a P);

impl<P: Passable> Moves for Lazy<'_, P> {
    fn size(&self) -> (usize, usize) {
        (self.0.width(), self.0.height())
    }
    fn passable(&self, col: usize, row: usize) -> bool {
        self.0.is_passable(col, row)
    }
    #[inline]
    fn moves(&self, _i: usize, col: usize, row: usize) -> u8 {
        legal_moves(col, row, self.size(), |c, r| self.0.is_passable(c, r))
    }
}

/// Index offsets of the moves on a grid `width` cells wide.
fn offsets(width: usize) -> [isize; 8] {
    let wi = width as isize;
    MOVES.map(|(dc, dr, _)| dr * wi + dc)
}

fn check_cell<M: Moves>(
    grid: &M,
    what: &'static str,
    (col, row): (usize, usize),
) -> Result<usize, PathError> {
    let (width, height) = grid.size();
    if col >= width || row >= height {
        return Err(PathError::OutOfGrid {
            what,
            col,
            row,
            width,
            height,
        });
    }
    if !grid.passable(col, row) {
        return Err(PathError::Blocked { what, col, row });
    }
    Ok(row * width + col)
}

/// A* with the octile heuristic (consistent, so the result is optimal), in `field` (empty,
/// of the grid's size).
fn astar_in<M: Moves>(
    grid: &M,
    field: &mut Field,
    start: (usize, usize),
    goal: (usize, usize),
) -> Result<GridPath, PathError> {
    let s = check_cell(grid, "start", start)?;
    let g = check_cell(grid, "goal", goal)?;
    let (w, _) = grid.size();
    let offsets = offsets(w);
    let root = field.slot_mut(s);
    field.reach(root, 0.0, NO_PARENT);
    let mut heap = BinaryHeap::new();
    heap.push(Entry {
        key: octile(start, goal),
        cell: s,
    });
    while let Some(Entry { cell, .. }) = heap.pop() {
        let (c, r) = (cell % w, cell / w);
        let at = field.slot_mut_at(c, r);
        if field.flags_at(at) & DONE != 0 {
            continue;
        }
        field.mark(at, DONE);
        let d = field.dist_at(at);
        if cell == g {
            return Ok(GridPath {
                cells: walk_back(field, w, g),
                length: d,
            });
        }
        let mut bits = grid.moves(cell, c, r);
        while bits != 0 {
            let m = bits.trailing_zeros() as usize;
            bits &= bits - 1;
            // Legal moves stay inside the grid, so the offsets land on valid cells.
            let (dc, dr, cost) = MOVES[m];
            let (nc, nr) = (c.wrapping_add_signed(dc), r.wrapping_add_signed(dr));
            let nd = d + cost;
            let ns = field.slot_mut_at(nc, nr);
            if nd < field.dist_at(ns) && field.flags_at(ns) & DONE == 0 {
                field.reach(ns, nd, m as u8);
                heap.push(Entry {
                    key: nd + octile((nc, nr), goal),
                    cell: cell.wrapping_add_signed(offsets[m]),
                });
            }
        }
    }
    Err(PathError::NoPath(start.0, start.1, goal.0, goal.1))
}

/// Dijkstra with a bucket queue: every move costs 1 or √2 ≥ 1, so all cells whose distance
/// lies in [k, k + 1) are final once bucket k is reached (none of them can improve another by
/// a move), and can be settled in any order. Three buckets suffice (moves reach at most 2
/// buckets ahead), and each queue operation is O(1).
///
/// Fills `field` (empty, of the grid's size) and returns, for [`Stop::FirstTarget`], the
/// nearest target cell.
fn search_core<M: Moves>(
    grid: &M,
    field: &mut Field,
    source: (usize, usize),
    targets: &[(usize, usize)],
    stop: Stop,
) -> Result<Option<usize>, PathError> {
    let s = check_cell(grid, "source", source)?;
    let (w, h) = grid.size();
    let offsets = offsets(w);
    let mut open_targets = 0usize;
    for &(c, r) in targets {
        if c < w && r < h && grid.passable(c, r) {
            let t = field.slot_mut(r * w + c);
            if field.flags_at(t) & TARGET == 0 {
                field.mark(t, TARGET);
                open_targets += 1;
            }
        }
    }
    // Without targets, a nearest-target search has nothing to find (it must not explore).
    let stop_early = !targets.is_empty() || stop == Stop::FirstTarget;
    let root = field.slot_mut(s);
    field.reach(root, 0.0, NO_PARENT);
    let mut first: Option<(usize, f64)> = None;
    if !(stop_early && open_targets == 0) {
        let mut buckets: [Vec<usize>; 3] = [vec![s], Vec::new(), Vec::new()];
        let mut k = 0usize;
        let mut current = Vec::new();
        'outer: while buckets.iter().any(|b| !b.is_empty()) {
            std::mem::swap(&mut current, &mut buckets[k % 3]);
            for &cell in &current {
                let (c, r) = (cell % w, cell / w);
                let at = field.slot_mut_at(c, r);
                let flags = field.flags_at(at);
                if flags & DONE != 0 {
                    continue;
                }
                field.mark(at, DONE);
                let d = field.dist_at(at);
                if stop_early && flags & TARGET != 0 {
                    open_targets -= 1;
                    if first.is_none_or(|(_, fd)| d < fd) {
                        first = Some((cell, d));
                    }
                    if open_targets == 0 {
                        break 'outer;
                    }
                }
                let mut bits = grid.moves(cell, c, r);
                while bits != 0 {
                    let m = bits.trailing_zeros() as usize;
                    bits &= bits - 1;
                    let (dc, dr, cost) = MOVES[m];
                    let nd = d + cost;
                    let ns =
                        field.slot_mut_at(c.wrapping_add_signed(dc), r.wrapping_add_signed(dr));
                    if nd < field.dist_at(ns) {
                        field.reach(ns, nd, m as u8);
                        buckets[(nd as usize) % 3].push(cell.wrapping_add_signed(offsets[m]));
                    }
                }
            }
            current.clear();
            // The nearest target is known once its whole bucket is settled.
            if stop == Stop::FirstTarget && first.is_some() {
                break;
            }
            k += 1;
        }
    }
    // The source is at distance 0 even when the search had nothing to do.
    field.mark(root, DONE);
    Ok(first.map(|(cell, _)| cell))
}

/// [`search_core`] in a new field, kept in the returned tree.
fn search_in<M: Moves>(
    grid: &M,
    source: (usize, usize),
    targets: &[(usize, usize)],
    stop: Stop,
) -> Result<SearchTree, PathError> {
    let (w, h) = grid.size();
    let mut field = Field::new(w, h);
    search_core(grid, &mut field, source, targets, stop)?;
    Ok(SearchTree {
        width: w,
        height: h,
        source,
        field,
    })
}

/// The nearest target and the path to it, searched in `field` (empty, of the grid's size).
fn nearest_in<M: Moves>(
    grid: &M,
    field: &mut Field,
    source: (usize, usize),
    targets: &[(usize, usize)],
) -> Result<Option<(usize, GridPath)>, PathError> {
    let (w, _) = grid.size();
    let first = search_core(grid, field, source, targets, Stop::FirstTarget)?;
    Ok(first.and_then(|cell| {
        let k = targets.iter().position(|&t| t == (cell % w, cell / w))?;
        Some((
            k,
            GridPath {
                cells: walk_back(field, w, cell),
                length: field.dist(cell),
            },
        ))
    }))
}

/// Cells of search state a pooled field keeps between searches (about 2.5 MB: a room or two).
const POOL_KEEP_CELLS: usize = 1 << 18;
/// Fields a pool keeps (searches on one grid rarely overlap).
const POOL_FIELDS: usize = 1;

/// Search state kept between the searches on one [`SearchGrid`], so that repeated searches
/// neither allocate nor fault in fresh memory (and the allocator is not left fragmented).
#[derive(Default)]
struct Pool(Mutex<Vec<Field>>);

impl Pool {
    fn take(&self, width: usize, height: usize) -> Field {
        let mut fields = self.0.lock().unwrap_or_else(PoisonError::into_inner);
        match fields.pop() {
            Some(f) if f.fits(width, height) => f,
            _ => Field::new(width, height),
        }
    }

    fn put(&self, mut field: Field) {
        field.reset(POOL_KEEP_CELLS);
        let mut fields = self.0.lock().unwrap_or_else(PoisonError::into_inner);
        if fields.len() < POOL_FIELDS {
            fields.push(field);
        }
    }
}

impl Clone for Pool {
    /// A clone starts with an empty pool.
    fn clone(&self) -> Self {
        Self::default()
    }
}

impl PartialEq for Pool {
    /// Pools hold no result: any two are equal.
    fn eq(&self, _: &Self) -> bool {
        true
    }
}

impl std::fmt::Debug for Pool {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Pool")
    }
}

/// The legal moves (as [`legal_moves`]) of a cell for each pattern of passable cells around it:
/// bit `3 · (dr + 1) + (dc + 1)` of the index is the cell at offset (`dc`, `dr`).
const MOVE_TABLE: [u8; 512] = move_table();

/// Whether the cell at offset (`dc`, `dr`) is passable in neighbourhood pattern `n`.
const fn pattern_at(n: usize, dc: isize, dr: isize) -> bool {
    n >> (3 * (dr + 1) + (dc + 1)) & 1 == 1
}

const fn move_table() -> [u8; 512] {
    let mut table = [0u8; 512];
    let mut n = 0;
    while n < 512 {
        let mut bits = 0u8;
        let mut m = 0;
        while m < 8 {
            let (dc, dr) = (MOVES[m].0, MOVES[m].1);
            // A diagonal also needs both straight cells it squeezes between (no corner cutting).
            if pattern_at(n, dc, dr)
                && (dc == 0 || dr == 0 || (pattern_at(n, dc, 0) && pattern_at(n, 0, dr)))
            {
                bits |= 1 << m;
            }
            m += 1;
        }
        table[n] = bits;
        n += 1;
    }
    table
}

/// A passability grid prepared for repeated searches: one bit per cell (0.125 bytes), so a
/// search never asks the [`Passable`] again; a cell's legal moves (inside the grid, onto a
/// passable cell, no corner cutting) come from the bits of its 3 × 3 neighbourhood through a
/// table. Build it once and run many searches on it (e.g. one per row of a distance matrix);
/// the free functions ([`astar`], [`dijkstra`], …) search the [`Passable`] directly instead,
/// working out moves only for the cells they reach.
///
/// A search allocates its state (about 10 bytes per cell) only in the 16 × 16 tiles it
/// reaches, so a short search on a large map stays cheap in time and memory.
#[derive(Debug, Clone, PartialEq)]
pub struct SearchGrid {
    width: usize,
    height: usize,
    /// Bit `i % 64` of word `i / 64`: cell `i` is passable.
    passable: Vec<u64>,
    pool: Pool,
}

impl SearchGrid {
    /// Prepares `p` for searching.
    pub fn new<P: Passable>(p: &P) -> Self {
        let (w, h) = (p.width(), p.height());
        let mut passable = vec![0u64; (w * h).div_ceil(64)];
        for r in 0..h {
            for c in 0..w {
                if p.is_passable(c, r) {
                    let i = r * w + c;
                    passable[i / 64] |= 1 << (i % 64);
                }
            }
        }
        Self {
            width: w,
            height: h,
            passable,
            pool: Pool::default(),
        }
    }

    /// Runs `f` on a pooled search field and puts the field back.
    fn with_field<T>(&self, f: impl FnOnce(&mut Field) -> T) -> T {
        let mut field = self.pool.take(self.width, self.height);
        let out = f(&mut field);
        self.pool.put(field);
        out
    }

    /// Bytes this grid holds per cell.
    pub const BYTES_PER_CELL: f64 = 0.125;

    /// Whether cell index `i` is passable, as 0 or 1.
    #[inline]
    fn bit(&self, i: usize) -> u32 {
        (self.passable[i / 64] >> (i % 64) & 1) as u32
    }

    /// The passable bits of cells (`col - 1`, `col`, `col + 1`) of `row` (bits 0, 1, 2;
    /// cells outside the grid are not passable).
    #[inline]
    fn row_bits(&self, row: usize, col: usize) -> u32 {
        let i = row * self.width + col;
        let mut bits = self.bit(i) << 1;
        if col > 0 {
            bits |= self.bit(i - 1);
        }
        if col + 1 < self.width {
            bits |= self.bit(i + 1) << 2;
        }
        bits
    }

    /// Takes the passability of the cells in the box `min..=max` (`(col, row)`, clamped to the
    /// grid) from `p` again, e.g. after an obstacle appeared there: the same grid
    /// [`SearchGrid::new`] would make, at the cost of the box. `p` must have this grid's size
    /// (otherwise nothing changes).
    pub fn refresh<P: Passable>(&mut self, p: &P, min: (usize, usize), max: (usize, usize)) {
        let (w, h) = (self.width, self.height);
        if p.width() != w || p.height() != h || w == 0 || h == 0 {
            return;
        }
        let (c1, r1) = (max.0.min(w - 1), max.1.min(h - 1));
        if min.0 > c1 || min.1 > r1 {
            return;
        }
        for r in min.1..=r1 {
            for c in min.0..=c1 {
                let i = r * w + c;
                let mask = 1u64 << (i % 64);
                if p.is_passable(c, r) {
                    self.passable[i / 64] |= mask;
                } else {
                    self.passable[i / 64] &= !mask;
                }
            }
        }
    }

    /// The shortest path from `start` to `goal` (cells as (`col`, `row`)), by A* with the
    /// octile heuristic (consistent, so the result is optimal).
    pub fn astar(
        &self,
        start: (usize, usize),
        goal: (usize, usize),
    ) -> Result<GridPath, PathError> {
        self.with_field(|field| astar_in(self, field, start, goal))
    }

    /// Distances from `source` to every reachable cell.
    pub fn dijkstra(&self, source: (usize, usize)) -> Result<SearchTree, PathError> {
        search_in(self, source, &[], Stop::AllTargets)
    }

    /// See [`dijkstra_to`].
    pub fn dijkstra_to(
        &self,
        source: (usize, usize),
        targets: &[(usize, usize)],
    ) -> Result<SearchTree, PathError> {
        search_in(self, source, targets, Stop::AllTargets)
    }

    /// See [`nearest_target`].
    pub fn nearest_target(
        &self,
        source: (usize, usize),
        targets: &[(usize, usize)],
    ) -> Result<Option<(usize, GridPath)>, PathError> {
        self.with_field(|field| nearest_in(self, field, source, targets))
    }
}

impl Moves for SearchGrid {
    fn size(&self) -> (usize, usize) {
        (self.width, self.height)
    }
    #[inline]
    fn passable(&self, col: usize, row: usize) -> bool {
        let i = row * self.width + col;
        self.passable[i / 64] >> (i % 64) & 1 == 1
    }
    #[inline]
    fn moves(&self, _i: usize, col: usize, row: usize) -> u8 {
        let mut n = self.row_bits(row, col) << 3;
        if row > 0 {
            n |= self.row_bits(row - 1, col);
        }
        if row + 1 < self.height {
            n |= self.row_bits(row + 1, col) << 6;
        }
        MOVE_TABLE[n as usize]
    }
}

impl Passable for SearchGrid {
    fn width(&self) -> usize {
        self.width
    }
    fn height(&self) -> usize {
        self.height
    }
    fn is_passable(&self, col: usize, row: usize) -> bool {
        Moves::passable(self, col, row)
    }
}

/// The shortest path from `start` to `goal` (cells as (`col`, `row`)), by A* with the octile
/// heuristic (consistent, so the result is optimal).
pub fn astar<P: Passable>(
    p: &P,
    start: (usize, usize),
    goal: (usize, usize),
) -> Result<GridPath, PathError> {
    astar_in(
        &Lazy(p),
        &mut Field::new(p.width(), p.height()),
        start,
        goal,
    )
}

/// Shortest-path distances from one source to cells of a grid, with the tree to rebuild paths.
/// It holds state only for the tiles of cells the search reached.
#[derive(Debug, Clone)]
pub struct SearchTree {
    width: usize,
    height: usize,
    source: (usize, usize),
    field: Field,
}

impl SearchTree {
    /// The source cell.
    pub fn source(&self) -> (usize, usize) {
        self.source
    }

    /// Width in cells.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Height in cells.
    pub fn height(&self) -> usize {
        self.height
    }

    /// Path length (cells) from the source to (`col`, `row`); `None` when unreachable, outside
    /// the grid, or not settled because the search stopped early.
    pub fn distance(&self, col: usize, row: usize) -> Option<f64> {
        if col >= self.width || row >= self.height {
            return None;
        }
        let i = row * self.width + col;
        (self.field.flags(i) & DONE != 0).then(|| self.field.dist(i))
    }

    /// Path length in metres for a grid of `resolution` metres per cell.
    pub fn distance_m(&self, col: usize, row: usize, resolution: f64) -> Option<f64> {
        self.distance(col, row).map(|d| d * resolution)
    }

    /// All distances (cells) in image order; unreachable or unsettled cells are `f64::INFINITY`.
    /// Made on request (a map-sized vector).
    pub fn distances(&self) -> Vec<f64> {
        (0..self.width * self.height)
            .map(|i| {
                if self.field.flags(i) & DONE != 0 {
                    self.field.dist(i)
                } else {
                    f64::INFINITY
                }
            })
            .collect()
    }

    /// How many cells' state the search allocated (its memory is about 10 bytes per cell):
    /// the tiles of the cells it reached, not the whole grid.
    pub fn allocated_cells(&self) -> usize {
        self.field.touched_cells()
    }

    /// The shortest path from the source to (`col`, `row`), or `None` when [`Self::distance`]
    /// is `None`.
    pub fn path_to(&self, col: usize, row: usize) -> Option<GridPath> {
        let length = self.distance(col, row)?;
        Some(GridPath {
            cells: walk_back(&self.field, self.width, row * self.width + col),
            length,
        })
    }
}

/// Distances from `source` to every reachable cell (Dijkstra).
pub fn dijkstra<P: Passable>(p: &P, source: (usize, usize)) -> Result<SearchTree, PathError> {
    search_in(&Lazy(p), source, &[], Stop::AllTargets)
}

/// Dijkstra from `source` that stops as soon as every cell of `targets` is settled (or found
/// unreachable); with no targets it settles the whole connected component. Distances of cells
/// that were not settled when it stopped are left infinite. Targets outside the grid or not
/// passable are ignored (they stay unreachable).
pub fn dijkstra_to<P: Passable>(
    p: &P,
    source: (usize, usize),
    targets: &[(usize, usize)],
) -> Result<SearchTree, PathError> {
    search_in(&Lazy(p), source, targets, Stop::AllTargets)
}

/// The target nearest to `source` by path length, and the path to it: Dijkstra that stops
/// once the nearest target is settled, so it only explores a disc about as large as that
/// distance (and allocates state only there). `None` when no target is reachable. The index
/// is into `targets`.
pub fn nearest_target<P: Passable>(
    p: &P,
    source: (usize, usize),
    targets: &[(usize, usize)],
) -> Result<Option<(usize, GridPath)>, PathError> {
    nearest_in(
        &Lazy(p),
        &mut Field::new(p.width(), p.height()),
        source,
        targets,
    )
}

/// When a Dijkstra search may stop.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Stop {
    /// When every target is settled (never, without targets).
    AllTargets,
    /// Once the nearest target is settled.
    FirstTarget,
}

/// A downsampled passability grid: block (`bc`, `br`) covers the `factor × factor` cells from
/// (`bc·factor`, `br·factor`) and is passable iff all of them (inside the grid) are, so every
/// coarse path runs through passable fine cells only. Coarse lengths × `factor` approximate
/// fine lengths (within about `factor` cells per end, plus the coarse grid's detours).
#[derive(Debug, Clone)]
pub struct CoarseGrid {
    factor: usize,
    width: usize,
    height: usize,
    cells: Vec<bool>,
}

impl CoarseGrid {
    /// Downsamples `fine` by `factor` (1 = a copy).
    pub fn new<P: Passable>(fine: &P, factor: usize) -> Result<Self, PathError> {
        if factor == 0 {
            return Err(PathError::ZeroFactor);
        }
        let width = fine.width().div_ceil(factor);
        let height = fine.height().div_ceil(factor);
        let mut cells = vec![true; width * height];
        for row in 0..fine.height() {
            let br = row / factor;
            for col in 0..fine.width() {
                if !fine.is_passable(col, row) {
                    cells[br * width + col / factor] = false;
                }
            }
        }
        Ok(Self {
            factor,
            width,
            height,
            cells,
        })
    }

    /// The downsampling factor.
    pub fn factor(&self) -> usize {
        self.factor
    }

    /// The block holding fine cell (`col`, `row`).
    pub fn to_coarse(&self, col: usize, row: usize) -> (usize, usize) {
        (col / self.factor, row / self.factor)
    }

    /// The fine cell at the centre of block (`bc`, `br`) (it may lie outside a fine grid whose
    /// size is not a multiple of the factor).
    pub fn to_fine(&self, bc: usize, br: usize) -> (usize, usize) {
        (
            bc * self.factor + self.factor / 2,
            br * self.factor + self.factor / 2,
        )
    }

    /// The passable block nearest (Chebyshev rings, then Euclidean) to the block of fine cell
    /// (`col`, `row`), at most `max_rings` blocks away; snaps points that sit in a block with
    /// an obstacle, e.g. a room centre near a wall.
    pub fn nearest_passable(
        &self,
        col: usize,
        row: usize,
        max_rings: usize,
    ) -> Option<(usize, usize)> {
        let (bc, br) = self.to_coarse(col, row);
        for ring in 0..=max_rings {
            let mut best: Option<((usize, usize), usize)> = None;
            let r0 = br.saturating_sub(ring);
            let r1 = (br + ring).min(self.height.saturating_sub(1));
            let c0 = bc.saturating_sub(ring);
            let c1 = (bc + ring).min(self.width.saturating_sub(1));
            for r in r0..=r1 {
                for c in c0..=c1 {
                    if c.abs_diff(bc).max(r.abs_diff(br)) != ring || !self.is_passable(c, r) {
                        continue;
                    }
                    let d2 = c.abs_diff(bc).pow(2) + r.abs_diff(br).pow(2);
                    if best.is_none_or(|(_, b)| d2 < b) {
                        best = Some(((c, r), d2));
                    }
                }
            }
            if let Some((b, _)) = best {
                return Some(b);
            }
        }
        None
    }
}

impl Passable for CoarseGrid {
    fn width(&self) -> usize {
        self.width
    }
    fn height(&self) -> usize {
        self.height
    }
    fn is_passable(&self, col: usize, row: usize) -> bool {
        self.cells[row * self.width + col]
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]

    use super::*;
    use proptest::prelude::*;

    fn mask_from(rows: &[&str]) -> (usize, usize, Vec<bool>) {
        let h = rows.len();
        let w = rows[0].len();
        let cells = rows
            .iter()
            .flat_map(|r| r.chars().map(|c| c == '.'))
            .collect();
        (w, h, cells)
    }

    fn assert_valid(p: &impl Passable, path: &GridPath) {
        let mut len = 0.0;
        for pair in path.cells.windows(2) {
            let (a, b) = (pair[0], pair[1]);
            let dc = a.0.abs_diff(b.0);
            let dr = a.1.abs_diff(b.1);
            assert!(
                dc <= 1 && dr <= 1 && dc + dr > 0,
                "{a:?} -> {b:?} not adjacent"
            );
            if dc == 1 && dr == 1 {
                assert!(
                    p.is_passable(b.0, a.1) && p.is_passable(a.0, b.1),
                    "corner cut"
                );
                len += std::f64::consts::SQRT_2;
            } else {
                len += 1.0;
            }
        }
        for &(c, r) in &path.cells {
            assert!(p.is_passable(c, r));
        }
        assert!((len - path.length).abs() < 1e-9);
    }

    #[test]
    fn open_grid_path_is_octile() {
        let cells = vec![true; 10 * 6];
        let m = PassMask::new(10, 6, &cells).unwrap();
        let p = astar(&m, (0, 0), (9, 5)).unwrap();
        assert!((p.length - (4.0 + 5.0 * std::f64::consts::SQRT_2)).abs() < 1e-9);
        assert_eq!(p.cells.first(), Some(&(0, 0)));
        assert_eq!(p.cells.last(), Some(&(9, 5)));
        assert_valid(&m, &p);
        assert!((p.length_m(0.05) - p.length * 0.05).abs() < 1e-12);
    }

    #[test]
    fn no_corner_cutting() {
        // The only way from top-left to bottom-right squeezes diagonally between two walls:
        // forbidden, so there is no path.
        let (w, h, cells) = mask_from(&[".#", "#."]);
        let m = PassMask::new(w, h, &cells).unwrap();
        assert_eq!(
            astar(&m, (0, 0), (1, 1)),
            Err(PathError::NoPath(0, 0, 1, 1))
        );
        // With one of the two walls open the diagonal is still forbidden (one wall is enough
        // to block it), the path goes round through the opening.
        let (w, h, cells) = mask_from(&["..", "#."]);
        let m = PassMask::new(w, h, &cells).unwrap();
        let p = astar(&m, (0, 0), (1, 1)).unwrap();
        assert_eq!(p.cells, vec![(0, 0), (1, 0), (1, 1)]);
        assert!((p.length - 2.0).abs() < 1e-12);
    }

    #[test]
    fn wall_with_a_door() {
        let (w, h, cells) = mask_from(&[
            ".....#.....",
            ".....#.....",
            "...........",
            ".....#.....",
            ".....#.....",
        ]);
        let m = PassMask::new(w, h, &cells).unwrap();
        let a = astar(&m, (0, 0), (10, 0)).unwrap();
        assert_valid(&m, &a);
        assert!(a.cells.contains(&(5, 2)));
        let t = dijkstra(&m, (0, 0)).unwrap();
        assert!((t.distance(10, 0).unwrap() - a.length).abs() < 1e-9);
        assert_valid(&m, &t.path_to(10, 0).unwrap());
        assert_eq!(t.distance(5, 0), None);
        assert_eq!(t.path_to(5, 0), None);
    }

    #[test]
    fn bad_endpoints_are_errors() {
        let (w, h, cells) = mask_from(&["..#"]);
        let m = PassMask::new(w, h, &cells).unwrap();
        assert!(matches!(
            astar(&m, (0, 0), (2, 0)),
            Err(PathError::Blocked { what: "goal", .. })
        ));
        assert!(matches!(
            astar(&m, (3, 0), (0, 0)),
            Err(PathError::OutOfGrid { what: "start", .. })
        ));
        assert!(matches!(
            PassMask::new(2, 2, &cells),
            Err(PathError::SizeMismatch { got: 3, .. })
        ));
    }

    #[test]
    fn dijkstra_to_stops_early_but_is_exact_for_targets() {
        let cells = vec![true; 50 * 50];
        let m = PassMask::new(50, 50, &cells).unwrap();
        let t = dijkstra_to(&m, (0, 0), &[(3, 4)]).unwrap();
        assert!((t.distance(3, 4).unwrap() - (1.0 + 3.0 * std::f64::consts::SQRT_2)).abs() < 1e-9);
        assert_eq!(t.distance(49, 49), None, "far cells are not settled");
    }

    #[test]
    fn nearest_target_by_path_not_by_air() {
        // (4, 0) is nearer by air, but behind a wall; (0, 4) is nearer by path.
        let (w, h, cells) = mask_from(&["..#..", "..#..", "..#..", "..#..", "....."]);
        let m = PassMask::new(w, h, &cells).unwrap();
        let (k, p) = nearest_target(&m, (1, 0), &[(4, 0), (0, 4)])
            .unwrap()
            .unwrap();
        assert_eq!(k, 1);
        assert_valid(&m, &p);
        assert_eq!(nearest_target(&m, (1, 0), &[]).unwrap(), None);
        assert_eq!(
            nearest_target(&m, (1, 0), &[(2, 0)]).unwrap(),
            None,
            "blocked target"
        );
    }

    #[test]
    fn predicate_and_occupancy_grid_are_passable() {
        let f = PassFn::new(5, 5, |c, _r| c != 2);
        assert!(astar(&f, (0, 0), (4, 0)).is_err());
        let g = crate::grid::OccupancyGrid::filled(
            4,
            4,
            crate::grid::Cell::Free,
            0.1,
            crate::Pose2D::default(),
        )
        .unwrap();
        assert!((astar(&g, (0, 0), (3, 0)).unwrap().length - 3.0).abs() < 1e-12);
    }

    #[test]
    fn coarse_grid_blocks_and_snaps() {
        let (w, h, cells) = mask_from(&["....##", "......", "......", "......"]);
        let m = PassMask::new(w, h, &cells).unwrap();
        let c = CoarseGrid::new(&m, 2).unwrap();
        assert_eq!((c.width(), c.height()), (3, 2));
        assert!(c.is_passable(0, 0) && c.is_passable(1, 0) && !c.is_passable(2, 0));
        assert_eq!(c.to_coarse(5, 0), (2, 0));
        assert_eq!(
            c.nearest_passable(5, 0, 1),
            Some((1, 0)),
            "ties: first in row order"
        );
        assert_eq!(c.nearest_passable(1, 1, 0), Some((0, 0)));
        assert_eq!(c.to_fine(2, 1), (5, 3));
        assert!(matches!(CoarseGrid::new(&m, 0), Err(PathError::ZeroFactor)));
    }

    #[test]
    fn searches_allocate_only_around_what_they_explore() {
        // A 3000 × 3000 open grid (9 M cells): a search to a target 10 cells away allocates a
        // few tiles, not the grid.
        let open = PassFn::new(3000, 3000, |_, _| true);
        let t = dijkstra_to(&open, (1500, 1500), &[(1510, 1500)]).unwrap();
        assert_eq!(t.distance(1510, 1500), Some(10.0));
        assert!(t.allocated_cells() < 5_000, "{}", t.allocated_cells());
        let (k, p) = nearest_target(&open, (10, 10), &[(2900, 2900), (13, 14)])
            .unwrap()
            .unwrap();
        assert_eq!((k, p.cells.len()), (1, 5));
        let p = astar(&open, (0, 0), (2999, 0)).unwrap();
        assert!((p.length - 2999.0).abs() < 1e-9);
    }

    #[test]
    fn refresh_equals_a_new_grid() {
        let (w, h) = (30, 20);
        let mut cells = random_mask(w, h, 0.2, 7);
        let mut grid = SearchGrid::new(&PassMask::new(w, h, &cells).unwrap());
        for (k, (c0, r0, c1, r1)) in [(3, 4, 9, 8), (0, 0, 2, 2), (25, 15, 40, 40)]
            .into_iter()
            .enumerate()
        {
            for r in r0..=r1.min(h - 1) {
                for c in c0..=c1.min(w - 1) {
                    cells[r * w + c] = (c + r + k) % 3 != 0;
                }
            }
            let m = PassMask::new(w, h, &cells).unwrap();
            grid.refresh(&m, (c0, r0), (c1, r1));
            assert_eq!(grid, SearchGrid::new(&m), "box {k}");
        }
    }

    #[test]
    fn prepared_moves_equal_the_direct_ones() {
        for (k, (w, h)) in [(1, 1), (1, 7), (9, 1), (13, 11), (70, 5)]
            .into_iter()
            .enumerate()
        {
            let cells = random_mask(w, h, 0.3, 11 + k as u64);
            let m = PassMask::new(w, h, &cells).unwrap();
            let grid = SearchGrid::new(&m);
            for r in 0..h {
                for c in 0..w {
                    let direct = legal_moves(c, r, (w, h), |c, r| m.is_passable(c, r));
                    assert_eq!(
                        grid.moves(r * w + c, c, r),
                        direct,
                        "{w}x{h} cell ({c}, {r})"
                    );
                }
            }
        }
    }

    fn random_mask(w: usize, h: usize, density: f64, seed: u64) -> Vec<bool> {
        let mut s = seed | 1;
        (0..w * h)
            .map(|_| {
                s ^= s << 13;
                s ^= s >> 7;
                s ^= s << 17;
                (s % 1000) as f64 / 1000.0 >= density
            })
            .collect()
    }

    proptest! {
        #[test]
        fn astar_equals_dijkstra_and_paths_are_valid(
            w in 1usize..16,
            h in 1usize..16,
            density in 0.0f64..0.45,
            seed in any::<u64>(),
            a in (0usize..16, 0usize..16),
            b in (0usize..16, 0usize..16),
        ) {
            let mut cells = random_mask(w, h, density, seed);
            let start = (a.0 % w, a.1 % h);
            let goal = (b.0 % w, b.1 % h);
            cells[start.1 * w + start.0] = true;
            cells[goal.1 * w + goal.0] = true;
            let m = PassMask::new(w, h, &cells).unwrap();
            let t = dijkstra(&m, start).unwrap();
            let early = dijkstra_to(&m, start, &[goal]).unwrap();
            // The prepared grid and the direct search agree exactly.
            let prepared = SearchGrid::new(&m);
            prop_assert_eq!(prepared.astar(start, goal), astar(&m, start, goal));
            prop_assert_eq!(prepared.dijkstra(start).unwrap().distances(), t.distances());
            prop_assert_eq!(t.distance(goal.0, goal.1), early.distance(goal.0, goal.1));
            match astar(&m, start, goal) {
                Ok(p) => {
                    let d = t.distance(goal.0, goal.1).unwrap();
                    prop_assert!((p.length - d).abs() < 1e-9);
                    prop_assert!(p.length + 1e-9 >= octile(start, goal));
                    assert_valid(&m, &p);
                    assert_valid(&m, &t.path_to(goal.0, goal.1).unwrap());
                }
                Err(PathError::NoPath(..)) => prop_assert_eq!(t.distance(goal.0, goal.1), None),
                Err(e) => prop_assert!(false, "unexpected {e}"),
            }
        }

        #[test]
        fn nearest_target_is_the_minimum_over_targets(
            w in 1usize..16,
            h in 1usize..16,
            density in 0.0f64..0.4,
            seed in any::<u64>(),
            src in (0usize..16, 0usize..16),
            targets in proptest::collection::vec((0usize..16, 0usize..16), 0..6),
        ) {
            let mut cells = random_mask(w, h, density, seed);
            let start = (src.0 % w, src.1 % h);
            cells[start.1 * w + start.0] = true;
            let targets: Vec<(usize, usize)> = targets.iter().map(|t| (t.0 % w, t.1 % h)).collect();
            let m = PassMask::new(w, h, &cells).unwrap();
            let t = dijkstra(&m, start).unwrap();
            let best = targets
                .iter()
                .filter_map(|&(c, r)| t.distance(c, r))
                .fold(f64::INFINITY, f64::min);
            match nearest_target(&m, start, &targets).unwrap() {
                Some((k, p)) => {
                    prop_assert!((p.length - best).abs() < 1e-9);
                    prop_assert_eq!(p.cells.last(), Some(&targets[k]));
                    assert_valid(&m, &p);
                }
                None => prop_assert!(best.is_infinite()),
            }
        }

        #[test]
        fn coarse_paths_run_through_passable_fine_cells(
            w in 2usize..24,
            h in 2usize..24,
            density in 0.0f64..0.2,
            seed in any::<u64>(),
            factor in 1usize..4,
        ) {
            let cells = random_mask(w, h, density, seed);
            let m = PassMask::new(w, h, &cells).unwrap();
            let c = CoarseGrid::new(&m, factor).unwrap();
            for br in 0..c.height() {
                for bc in 0..c.width() {
                    if !c.is_passable(bc, br) {
                        continue;
                    }
                    for r in br * factor..((br + 1) * factor).min(h) {
                        for col in bc * factor..((bc + 1) * factor).min(w) {
                            prop_assert!(m.is_passable(col, r));
                        }
                    }
                }
            }
        }
    }
}
