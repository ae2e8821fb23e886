//! roomtour's distance-tree segmentation: a watershed of the Euclidean distance map in which
//! two basins stay apart only where they meet through a door.
//!
//! Free cells are flooded in decreasing distance to the nearest obstacle (bucket queue, a
//! quarter cell per bucket; union-find keeps each basin's depth and area). Each cell joins the
//! basins around it. When two basins meet at depth `t` (half the width of the opening between
//! them), the opening is a door if it is at most `max_door_width` wide and both basins are
//! clearly wider than it (`depth ≥ ratio × t` and `depth − t ≥ min_gain`) and not tiny; then
//! the basins stay separate, otherwise they merge. Door decisions are stable: later (lower)
//! meetings of the same basins only make the opening look narrower.
//!
//! Compared with the morphological method there is no upper room size (a hall of any size stays
//! one room), the boundary between two rooms runs through the narrowest part of the door, and
//! small obstacles (furniture) are ignored when looking for doors.

/// Parameters of the distance-tree method.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DistanceTreeParams {
    /// Widest opening that can be a door between two rooms (m).
    pub max_door_width_m: f64,
    /// How many times deeper than the door's half width both rooms must be.
    pub depth_ratio: f64,
    /// How much deeper than the door's half width both rooms must be (m).
    pub min_depth_gain_m: f64,
    /// Smallest basin (m², counted at the meeting) that can be a room behind a door.
    pub min_basin_m2: f64,
}

impl Default for DistanceTreeParams {
    fn default() -> Self {
        Self {
            max_door_width_m: 1.5,
            depth_ratio: 1.5,
            min_depth_gain_m: 0.25,
            min_basin_m2: 0.5,
        }
    }
}

const BUCKETS_PER_CELL: f64 = 4.0;

/// Basin labels 1.. for every cell where `free` is true (0 elsewhere) in a padded frame with
/// neighbour offsets `nb`, given the squared distance map `d2` of `free`.
pub(crate) fn basins(
    nb: &[isize; 8],
    free: &[bool],
    d2: &[u32],
    resolution: f64,
    params: &DistanceTreeParams,
) -> Vec<u32> {
    let n = free.len();
    // Bucket of a free cell; counting sort of the free cells, deepest first (stable: scan order
    // in a bucket). Keys are recomputed rather than stored: a square root is cheaper than
    // another array of the map's size.
    let key = |i: usize| (f64::from(d2[i]).sqrt() * BUCKETS_PER_CELL) as usize;
    let max_key = (0..n).filter(|&i| free[i]).map(key).max().unwrap_or(0);
    let mut count = vec![0usize; max_key + 2];
    let mut m = 0;
    for i in (0..n).filter(|&i| free[i]) {
        count[max_key - key(i)] += 1;
        m += 1;
    }
    let mut start = 0;
    for c in count.iter_mut() {
        let k = *c;
        *c = start;
        start += k;
    }
    let mut order = vec![0u32; m];
    for i in (0..n).filter(|&i| free[i]) {
        let b = max_key - key(i);
        order[count[b]] = i as u32;
        count[b] += 1;
    }
    drop(count);

    let max_half_door = params.max_door_width_m / resolution / 2.0;
    let min_gain = params.min_depth_gain_m / resolution;
    let min_cells = (params.min_basin_m2 / (resolution * resolution)) as u32;
    // Per cell its basin + 1 (0: not flooded yet); the basins (a few per room) have their own
    // small union-find, so the per-cell state is this one array.
    let mut labels = vec![0u32; n];
    let mut basins = Basins::default();
    let mut roots = [0u32; 8];
    for &p in &order {
        let pu = p as usize;
        // The flooded neighbours; the flood comes from the deepest one (the first of them in
        // neighbour order on ties).
        let mut nr = 0;
        let (mut from, mut from_d) = (0u32, 0u32);
        let mut mixed = false;
        // Free cells are never on the padding, so every neighbour is inside the frame.
        for &o in nb {
            let j = pu.wrapping_add_signed(o);
            let l = labels[j];
            if l != 0 {
                if from == 0 || d2[j] > from_d {
                    (from, from_d) = (l, d2[j]);
                }
                mixed |= nr > 0 && roots[0] != l - 1;
                roots[nr] = l - 1;
                nr += 1;
            }
        }
        if from == 0 {
            let t = f64::from(d2[pu]).sqrt();
            labels[pu] = basins.add(p, t as f32) + 1;
            continue;
        }
        // Usually every flooded neighbour carries the same basin label: nothing meets here.
        if mixed {
            let roots = &mut roots[..nr];
            let first = basins.find(roots[0]);
            let mut several = false;
            for x in roots.iter_mut() {
                *x = basins.find(*x);
                several |= *x != first;
            }
            if several {
                let t = f64::from(d2[pu]).sqrt();
                basins.meet(
                    roots,
                    t,
                    max_half_door,
                    params.depth_ratio,
                    min_gain,
                    min_cells,
                );
            }
        }
        let basin = basins.find(from - 1);
        basins.size[basin as usize] += 1;
        labels[pu] = basin + 1;
    }
    // Every flooded cell belongs to the basin of its set; ids 1.. in scan order.
    let mut id_of_root = vec![0u32; basins.parent.len()];
    let mut next = 0;
    for l in labels.iter_mut().filter(|l| **l != 0) {
        let root = basins.find(*l - 1) as usize;
        if id_of_root[root] == 0 {
            next += 1;
            id_of_root[root] = next;
        }
        *l = id_of_root[root];
    }
    labels
}

/// The basins of the flood: a union-find over basins with, at each root, the basin's cell
/// count, depth, and the representative cell (frame index) that a union-find over cells
/// with union by size would have, which orders basins of equal depth as the cell-level
/// union-find of earlier versions did (so results do not depend on this bookkeeping).
#[derive(Default)]
struct Basins {
    parent: Vec<u32>,
    size: Vec<u32>,
    peak: Vec<f32>,
    rep: Vec<u32>,
    /// Scratch: the distinct meeting basins and whether each is significant.
    meeting: Vec<(u32, bool)>,
}

impl Basins {
    /// A new basin of one cell (frame index `cell`) at depth `peak`; returns its index.
    fn add(&mut self, cell: u32, peak: f32) -> u32 {
        let b = self.parent.len() as u32;
        self.parent.push(b);
        self.size.push(1);
        self.peak.push(peak);
        self.rep.push(cell);
        b
    }

    fn find(&mut self, mut b: u32) -> u32 {
        while self.parent[b as usize] != b {
            let p = self.parent[b as usize];
            self.parent[b as usize] = self.parent[p as usize];
            b = self.parent[b as usize];
        }
        b
    }

    /// Joins root `other` into root `root` (the merged basin keeps `root`'s depth).
    fn join(&mut self, root: u32, other: u32) {
        let (r, o) = (root as usize, other as usize);
        if self.size[o] > self.size[r] {
            self.rep[r] = self.rep[o];
        }
        self.size[r] += self.size[o];
        self.parent[o] = root;
    }

    /// Basins `roots` (several distinct roots) meet at depth `t`. Deep-enough basins meeting
    /// through a door-wide opening stay apart; every other basin merges into the deepest of
    /// them.
    fn meet(
        &mut self,
        roots: &mut [u32],
        t: f64,
        max_half_door: f64,
        ratio: f64,
        min_gain: f64,
        min_cells: u32,
    ) {
        roots.sort_unstable_by_key(|&r| self.rep[r as usize]);
        let mut meeting = std::mem::take(&mut self.meeting);
        meeting.clear();
        let door = t <= max_half_door;
        for (k, &r) in roots.iter().enumerate() {
            if k > 0 && roots[k - 1] == r {
                continue;
            }
            let depth = f64::from(self.peak[r as usize]);
            let significant = door
                && depth >= ratio * t
                && depth - t >= min_gain
                && self.size[r as usize] >= min_cells;
            meeting.push((r, significant));
        }
        // Deepest first; equal depths by representative (a stable sort of the sorted list).
        meeting.sort_by(|a, b| self.peak[b.0 as usize].total_cmp(&self.peak[a.0 as usize]));
        let target = meeting.iter().position(|m| m.1).unwrap_or(0);
        let root = meeting[target].0;
        for (k, &(other, significant)) in meeting.iter().enumerate() {
            if k != target && !significant {
                self.join(root, other);
            }
        }
        self.meeting = meeting;
    }
}
