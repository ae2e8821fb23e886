//! The tree of the connected regions of every level of a level map: region k of level l is a
//! component of the cells whose level is at least l. Built in one union-find pass over the
//! cells in decreasing level, so all levels cost about as much as one connected-components
//! labelling.

use super::components::DisjointSets;

/// No node.
pub(crate) const NONE: u32 = u32::MAX;

/// One region of one level.
pub(crate) struct Node {
    /// Cells with a level of at least `level` in the region.
    pub area: u32,
    /// The region of level `level - 1` containing this one (`NONE` at level 1).
    pub parent: u32,
}

/// The regions of levels `1..=max_level`; nodes are stored highest level first, so a parent
/// always comes after its children.
pub(crate) struct LevelTree {
    /// All regions.
    pub nodes: Vec<Node>,
    /// Per cell, the region of the cell's own level (`NONE` for level 0).
    pub entry: Vec<u32>,
}

impl LevelTree {
    /// Builds the tree of `levels` (a padded frame: cells with level > 0 are never on the outer
    /// ring) with 8-neighbour offsets `nb`.
    pub(crate) fn new(nb: &[isize; 8], levels: &[u32], max_level: u32) -> LevelTree {
        let n = levels.len();
        let top = max_level as usize;
        let mut count = vec![0usize; top + 2];
        for &l in levels {
            count[(l as usize).min(top)] += 1;
        }
        let mut start = vec![0usize; top + 2];
        let mut acc = 0;
        for k in (1..=top).rev() {
            start[k] = acc;
            acc += count[k];
        }
        let mut order = vec![0u32; acc];
        let mut fill = start.clone();
        for (i, &l) in levels.iter().enumerate() {
            let k = (l as usize).min(top);
            if k >= 1 {
                order[fill[k]] = i as u32;
                fill[k] += 1;
            }
        }
        let mut sets = DisjointSets::new(n);
        let mut added = vec![false; n];
        let mut roots: Vec<u32> = Vec::new();
        let mut node_of_root = vec![NONE; n];
        let mut entry = vec![NONE; n];
        let mut nodes: Vec<Node> = Vec::new();
        let mut prev_level: Vec<(u32, u32)> = Vec::new(); // (node, representative cell)
        let mut this_level: Vec<(u32, u32)> = Vec::new();
        for k in (1..=top).rev() {
            let cells = &order[start[k]..start[k] + count[k]];
            for &p in cells {
                let pu = p as usize;
                added[pu] = true;
                roots.push(p);
                for &o in nb {
                    let j = pu.wrapping_add_signed(o);
                    if added[j] {
                        sets.union(p, j as u32);
                    }
                }
            }
            if cells.is_empty() && prev_level.is_empty() {
                continue;
            }
            roots.retain(|&r| sets.find(r) == r);
            this_level.clear();
            for &r in &roots {
                let id = nodes.len() as u32;
                nodes.push(Node {
                    area: sets.size_of_root(r),
                    parent: NONE,
                });
                node_of_root[r as usize] = id;
                this_level.push((id, r));
            }
            for &(child, rep) in &prev_level {
                let root = sets.find(rep);
                nodes[child as usize].parent = node_of_root[root as usize];
            }
            for &p in cells {
                let root = sets.find(p);
                entry[p as usize] = node_of_root[root as usize];
            }
            std::mem::swap(&mut prev_level, &mut this_level);
        }
        LevelTree { nodes, entry }
    }

    /// Labels every cell with `owner` of its entry region (0 where it has none).
    pub(crate) fn paint(&self, owner: &[u32]) -> Vec<u32> {
        self.entry
            .iter()
            .map(|&e| if e == NONE { 0 } else { owner[e as usize] })
            .collect()
    }
}
