//! The per-cell state of one search (distance, the move that reached the cell, flags), stored in
//! square tiles that are allocated when the search first touches them. A search that explores a
//! room of a large building allocates a few tiles instead of arrays the size of the map, and
//! never clears or scans cells it did not reach.

/// Tiles are `TILE × TILE` cells.
const TILE_SHIFT: usize = 4;
const TILE: usize = 1 << TILE_SHIFT;
const TILE_MASK: usize = TILE - 1;
const TILE_CELLS: usize = TILE * TILE;

/// "No parent": the root of a search tree, or a cell not reached.
pub(super) const NO_PARENT: u8 = u8::MAX;

/// Flag: the cell's distance is final (settled by Dijkstra, closed by A*).
pub(super) const DONE: u8 = 1;
/// Flag: the cell is a target of the search.
pub(super) const TARGET: u8 = 2;

/// Appends a tile of `fill` to `v`, a per-cell array of a field with `all` cells in all its
/// tiles. Grows by half its length, not double, and never beyond `all`: a search across a
/// whole building (the room distance matrix) would otherwise hold up to twice what it
/// reached, per thread.
fn grow_by_tile<T: Copy>(v: &mut Vec<T>, fill: T, all: usize) {
    if v.capacity() < v.len() + TILE_CELLS {
        let more = (v.len() / 2)
            .max(16 * TILE_CELLS)
            .min(all.saturating_sub(v.len()))
            .max(TILE_CELLS);
        v.reserve_exact(more);
    }
    v.resize(v.len() + TILE_CELLS, fill);
}

/// Search state of every cell a search touched; untouched cells read as unreached.
#[derive(Debug, Clone)]
pub(super) struct Field {
    width: usize,
    tiles_w: usize,
    /// Per tile of the grid (row-major): 1 + its slot in the arrays below, 0 = not allocated.
    index: Vec<u32>,
    /// The tiles allocated, in slot order (to reset the index without scanning it).
    tiles: Vec<u32>,
    dist: Vec<f64>,
    parent: Vec<u8>,
    flags: Vec<u8>,
}

impl Field {
    /// An empty field over a `width × height` grid (one `u32` per tile, nothing per cell).
    pub(super) fn new(width: usize, height: usize) -> Self {
        let tiles_w = width.div_ceil(TILE);
        let tiles_h = height.div_ceil(TILE);
        Self {
            width,
            tiles_w,
            index: vec![0; tiles_w * tiles_h],
            tiles: Vec::new(),
            dist: Vec::new(),
            parent: Vec::new(),
            flags: Vec::new(),
        }
    }

    /// The tile of cell (`c`, `r`) and the cell's offset in it.
    #[inline]
    fn tile_of(&self, c: usize, r: usize) -> (usize, usize) {
        (
            (r >> TILE_SHIFT) * self.tiles_w + (c >> TILE_SHIFT),
            ((r & TILE_MASK) << TILE_SHIFT) | (c & TILE_MASK),
        )
    }

    /// The slot of cell index `i`, if its tile exists.
    #[inline]
    fn slot(&self, i: usize) -> Option<usize> {
        let (t, off) = self.tile_of(i % self.width, i / self.width);
        let s = self.index[t];
        (s != 0).then(|| (s as usize - 1) * TILE_CELLS + off)
    }

    /// The slot of cell index `i`, allocating its tile (unreached cells) when needed.
    #[inline]
    pub(super) fn slot_mut(&mut self, i: usize) -> usize {
        self.slot_mut_at(i % self.width, i / self.width)
    }

    /// [`Self::slot_mut`] of cell (`c`, `r`), without dividing.
    #[inline]
    pub(super) fn slot_mut_at(&mut self, c: usize, r: usize) -> usize {
        let (t, off) = self.tile_of(c, r);
        let mut s = self.index[t];
        if s == 0 {
            s = (self.dist.len() / TILE_CELLS + 1) as u32;
            self.index[t] = s;
            self.tiles.push(t as u32);
            let all = self.index.len() * TILE_CELLS;
            grow_by_tile(&mut self.dist, f64::INFINITY, all);
            grow_by_tile(&mut self.parent, NO_PARENT, all);
            grow_by_tile(&mut self.flags, 0, all);
        }
        (s as usize - 1) * TILE_CELLS + off
    }

    /// Tentative (or final) distance of cell `i`; infinite when not reached.
    #[inline]
    pub(super) fn dist(&self, i: usize) -> f64 {
        self.slot(i).map_or(f64::INFINITY, |s| self.dist[s])
    }

    /// The flags of cell `i` (0 when untouched).
    #[inline]
    pub(super) fn flags(&self, i: usize) -> u8 {
        self.slot(i).map_or(0, |s| self.flags[s])
    }

    /// The move that reached cell `i` ([`NO_PARENT`] at the root or when not reached).
    #[inline]
    pub(super) fn parent(&self, i: usize) -> u8 {
        self.slot(i).map_or(NO_PARENT, |s| self.parent[s])
    }

    /// Distance of slot `s`.
    #[inline]
    pub(super) fn dist_at(&self, s: usize) -> f64 {
        self.dist[s]
    }

    /// Flags of slot `s`.
    #[inline]
    pub(super) fn flags_at(&self, s: usize) -> u8 {
        self.flags[s]
    }

    /// Sets the distance and parent move of slot `s`.
    #[inline]
    pub(super) fn reach(&mut self, s: usize, dist: f64, parent: u8) {
        self.dist[s] = dist;
        self.parent[s] = parent;
    }

    /// Adds `flag` to slot `s`.
    #[inline]
    pub(super) fn mark(&mut self, s: usize, flag: u8) {
        self.flags[s] |= flag;
    }

    /// Cells whose tiles were allocated (what the search cost in memory).
    pub(super) fn touched_cells(&self) -> usize {
        self.dist.len()
    }

    /// Whether this field covers a `width × height` grid.
    pub(super) fn fits(&self, width: usize, height: usize) -> bool {
        self.width == width && self.index.len() == width.div_ceil(TILE) * height.div_ceil(TILE)
    }

    /// Forgets the last search, at the cost of the tiles it touched, keeping the storage of
    /// at most `keep_cells` cells for the next search (so a pooled field does not hold on to
    /// the memory of one exceptionally large search).
    pub(super) fn reset(&mut self, keep_cells: usize) {
        for &t in &self.tiles {
            self.index[t as usize] = 0;
        }
        self.tiles.clear();
        self.dist.clear();
        self.parent.clear();
        self.flags.clear();
        if self.dist.capacity() > keep_cells {
            self.dist.shrink_to(keep_cells);
            self.parent.shrink_to(keep_cells);
            self.flags.shrink_to(keep_cells);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn untouched_cells_are_unreached_and_tiles_are_shared() {
        let mut f = Field::new(100, 40);
        assert_eq!(f.dist(57), f64::INFINITY);
        assert_eq!((f.flags(57), f.parent(57)), (0, NO_PARENT));
        let s = f.slot_mut(57);
        f.reach(s, 2.5, 3);
        f.mark(s, DONE);
        assert_eq!((f.dist(57), f.parent(57), f.flags(57)), (2.5, 3, DONE));
        // A neighbour in the same tile needs no new tile; one far away does.
        let _ = f.slot_mut(58);
        assert_eq!(f.touched_cells(), TILE_CELLS);
        let _ = f.slot_mut(39 * 100 + 99);
        assert_eq!(f.touched_cells(), 2 * TILE_CELLS);
        assert_eq!(f.dist(58), f64::INFINITY);
        assert_eq!(f.dist(57), 2.5);
        f.reset(TILE_CELLS);
        assert_eq!(
            (f.touched_cells(), f.dist(57), f.flags(57)),
            (0, f64::INFINITY, 0)
        );
        assert!(f.fits(100, 40) && !f.fits(100, 50));
        let s = f.slot_mut(57);
        assert_eq!((f.dist_at(s), f.flags_at(s)), (f64::INFINITY, 0));
    }
}
