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

use super::components::DisjointSets;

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
    // Compact numbering of the free cells (in scan order): the union-find and the per-cell
    // state only cover free cells, which are a fraction of the frame.
    const NOT_FREE: u32 = u32::MAX;
    let mut compact = vec![NOT_FREE; n];
    let mut cell_of: Vec<u32> = Vec::new();
    for i in 0..n {
        if free[i] {
            compact[i] = cell_of.len() as u32;
            cell_of.push(i as u32);
        }
    }
    let m = cell_of.len();
    // Bucket of each free cell; counting sort, deepest first (stable: scan order in a bucket).
    let keys: Vec<u32> = cell_of
        .iter()
        .map(|&i| (f64::from(d2[i as usize]).sqrt() * BUCKETS_PER_CELL) as u32)
        .collect();
    let max_key = keys.iter().copied().max().unwrap_or(0) as usize;
    let mut count = vec![0usize; max_key + 2];
    for &k in &keys {
        count[max_key - k as usize] += 1;
    }
    let mut start = 0;
    for c in count.iter_mut() {
        let k = *c;
        *c = start;
        start += k;
    }
    let mut order = vec![0u32; m];
    for (ci, &k) in keys.iter().enumerate() {
        let b = max_key - k as usize;
        order[count[b]] = ci as u32;
        count[b] += 1;
    }
    drop(keys);

    let max_half_door = params.max_door_width_m / resolution / 2.0;
    let min_gain = params.min_depth_gain_m / resolution;
    let min_cells = (params.min_basin_m2 / (resolution * resolution)) as u32;
    let mut sets = DisjointSets::new(m);
    let mut peak = vec![0f32; m];
    let mut added = vec![false; m];
    let mut roots: Vec<u32> = Vec::with_capacity(8);
    let mut sig: Vec<bool> = Vec::with_capacity(8);
    for &p in &order {
        let pu = cell_of[p as usize] as usize;
        let dp = d2[pu];
        let t = f64::from(dp).sqrt();
        roots.clear();
        // The neighbour the flood comes from: the deepest one already flooded.
        let mut steepest: Option<(u32, u32)> = None;
        // Free cells are never on the padding, so every neighbour is inside the frame.
        for &o in nb {
            let j = pu.wrapping_add_signed(o);
            let cj = compact[j];
            if cj != NOT_FREE && added[cj as usize] {
                roots.push(cj);
                if steepest.is_none_or(|(d, _)| d2[j] > d) {
                    steepest = Some((d2[j], cj));
                }
            }
        }
        added[p as usize] = true;
        let Some((_, from)) = steepest else {
            peak[p as usize] = t as f32;
            continue;
        };
        for x in roots.iter_mut() {
            *x = sets.find(*x);
        }
        roots.sort_unstable();
        roots.dedup();
        if roots.len() > 1 {
            // Basins meet here. Deep-enough basins meeting through a door-wide opening stay
            // apart; every other basin merges into the deepest of them.
            roots.sort_unstable_by(|a, b| peak[*b as usize].total_cmp(&peak[*a as usize]));
            let door = t <= max_half_door;
            let significant = |root: u32| {
                let depth = f64::from(peak[root as usize]);
                door && depth >= params.depth_ratio * t
                    && depth - t >= min_gain
                    && sets.size_of_root(root) >= min_cells
            };
            sig.clear();
            sig.extend(roots.iter().map(|&x| significant(x)));
            let target = sig.iter().position(|&s| s).unwrap_or(0);
            let keep = peak[roots[target] as usize];
            let mut root = roots[target];
            for (k, &other) in roots.iter().enumerate() {
                if k != target && !sig[k] {
                    root = sets.union(root, other);
                    peak[root as usize] = keep;
                }
            }
        }
        let basin = sets.find(from);
        let keep = peak[basin as usize];
        let root = sets.union(basin, p);
        peak[root as usize] = keep;
    }
    // Every flooded cell belongs to the basin of its set.
    let mut labels = vec![0u32; n];
    let mut id_of_root = vec![0u32; m];
    let mut next = 0;
    for (ci, &cell) in cell_of.iter().enumerate() {
        let root = sets.find(ci as u32) as usize;
        if id_of_root[root] == 0 {
            next += 1;
            id_of_root[root] = next;
        }
        labels[cell as usize] = id_of_root[root];
    }
    labels
}
