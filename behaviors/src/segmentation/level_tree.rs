//! The tree of the connected regions of every level of a level map: region k of level l is a
//! component of the cells whose level is at least l. Built in one union-find pass over the
//! cells in decreasing level, so all levels cost about as much as one connected-components
//! labelling.

/// No node.
pub(crate) const NONE: u32 = u32::MAX;

/// Slots at or above this hold a node (`BASE + node`); below it, a cell's own level (not
/// flooded yet, or level 0). Nodes and levels stay below `BASE` because a frame has fewer
/// than 2^30 cells (the limit the segmentation module documents).
const BASE: u32 = 1 << 30;

/// Marks a slot that holds a component (its cell's level is being flooded), not a node.
const FLOODING: u32 = 1 << 31;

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
    /// Per cell, `BASE +` the region of the cell's own level, or 0 for level 0 (read it
    /// through [`LevelTree::paint`]).
    entry: Vec<u32>,
    /// A buffer with room for a `u32` per cell that the tree no longer needs.
    pub spare: Vec<u32>,
}

impl LevelTree {
    /// Builds the tree of `levels` (a padded frame: cells with level > 0 are never on the outer
    /// ring, and lie inside their row's span of `spans`, columns `lo..hi` per row) with
    /// 8-neighbour offsets `nb`; `count[l]` is the number of cells of level `l` ≥ 1, and the
    /// highest level is `count.len() - 1`. The levels' memory becomes the tree's entries: a
    /// new process pays for every fresh page, so buffers are reused where they can be.
    ///
    /// The union-find runs over components, not cells: a component is born at the first cell
    /// that has no flooded neighbour, and every cell keeps one slot: its level until it is
    /// flooded, its component while its own level is being flooded, its region (node)
    /// afterwards. Levels are below [`BASE`], so no pass has to clear the slots first.
    pub(crate) fn new(
        nb: &[isize; 8],
        levels: Vec<u32>,
        count: &[usize],
        spans: &[(usize, usize)],
    ) -> LevelTree {
        let n = levels.len();
        let top = count.len().saturating_sub(1);
        let w = n / spans.len().max(1);
        let mut start = vec![0usize; top + 2];
        let mut acc = 0;
        for k in (1..=top).rev() {
            start[k] = acc;
            acc += count[k];
        }
        // Room for a `u32` per cell, so that it can be handed on as `spare`; only the first
        // `acc` entries are touched here.
        let mut order = Vec::with_capacity(n);
        order.resize(acc, 0u32);
        let mut fill = start.clone();
        for (r, &(lo, hi)) in spans.iter().enumerate() {
            let row = r * w + lo..r * w + hi;
            for (i, &l) in row.clone().zip(&levels[row]) {
                let k = l as usize;
                if k != 0 {
                    order[fill[k]] = i as u32;
                    fill[k] += 1;
                }
            }
        }
        drop(fill);
        // From here on a level is only read as "not flooded yet": the levels' memory holds
        // the slots.
        let mut slot = levels;
        let mut comps = Components::default();
        // Per node, a component it belongs to (to find its region one level lower).
        let mut node_comp: Vec<u32> = Vec::new();
        let mut node_of_root: Vec<u32> = Vec::new();
        let mut live: Vec<u32> = Vec::new();
        let mut nodes: Vec<Node> = Vec::new();
        let mut prev_level: Vec<u32> = Vec::new(); // nodes of the level above
        // The component root each cell of the level joined, in the level's order.
        let mut roots: Vec<u32> =
            Vec::with_capacity(count.iter().skip(1).copied().max().unwrap_or(0));
        // The neighbours a cell has that its left neighbour does not: (-1,1), (0,1), (1,1).
        debug_assert_eq!(nb[4], 1, "neighbours in ipa's order");
        let fresh = [nb[2], nb[4], nb[7]];
        for k in (1..=top).rev() {
            let cells = &order[start[k]..start[k] + count[k]];
            // The previous cell of this level and its component's root.
            let mut prev = (usize::MAX, NONE);
            roots.clear();
            for &p in cells {
                let pu = p as usize;
                // A cell right after the previous one (a run along a row) is in its component,
                // which already holds every neighbour they share: only the fresh ones remain.
                let (mut root, offsets) = if prev.0.wrapping_add(1) == pu {
                    (prev.1, &fresh[..])
                } else {
                    (NONE, &nb[..])
                };
                let mut seen = NONE;
                for &o in offsets {
                    let j = pu.wrapping_add_signed(o);
                    let s = slot[j];
                    // Neighbours usually share one slot value: one find for all of them.
                    if s < BASE || s == seen {
                        continue;
                    }
                    seen = s;
                    let comp = if s & FLOODING != 0 {
                        s & !FLOODING
                    } else {
                        node_comp[(s - BASE) as usize]
                    };
                    let r = comps.find(comp);
                    root = if root == NONE {
                        r
                    } else {
                        comps.union(root, r)
                    };
                }
                if root == NONE {
                    root = comps.add();
                    node_of_root.push(NONE);
                    live.push(root);
                } else {
                    comps.size[root as usize] += 1;
                }
                slot[pu] = root | FLOODING;
                roots.push(root);
                prev = (pu, root);
            }
            if cells.is_empty() && prev_level.is_empty() {
                continue;
            }
            live.retain(|&r| comps.parent[r as usize] == r);
            let first = nodes.len() as u32;
            for &r in &live {
                node_of_root[r as usize] = nodes.len() as u32;
                nodes.push(Node {
                    area: comps.size[r as usize],
                    parent: NONE,
                });
                node_comp.push(r);
            }
            for &child in &prev_level {
                let root = comps.find(node_comp[child as usize]);
                nodes[child as usize].parent = node_of_root[root as usize];
            }
            // From the cells' roots in order rather than from their slots: no scattered reads.
            for (&p, &r) in cells.iter().zip(&roots) {
                let root = comps.find(r);
                slot[p as usize] = BASE + node_of_root[root as usize];
            }
            prev_level.clear();
            prev_level.extend(first..nodes.len() as u32);
        }
        LevelTree {
            nodes,
            entry: slot,
            spare: order,
        }
    }

    /// Labels every cell with `owner` of its entry region (0 where it has none); also returns
    /// the spare buffer. `spans` are those the tree was built with.
    pub(crate) fn paint(self, owner: &[u32], spans: &[(usize, usize)]) -> (Vec<u32>, Vec<u32>) {
        let mut labels = self.entry;
        // Outside the spans every slot holds level 0, which is already the label 0.
        let w = labels.len() / spans.len().max(1);
        for (r, &(lo, hi)) in spans.iter().enumerate() {
            for e in &mut labels[r * w + lo..r * w + hi] {
                *e = if *e < BASE {
                    0
                } else {
                    owner[(*e - BASE) as usize]
                };
            }
        }
        (labels, self.spare)
    }
}

/// Union-find over components with union by size; `size` is the cell count at a root.
#[derive(Default)]
struct Components {
    parent: Vec<u32>,
    size: Vec<u32>,
}

impl Components {
    /// A new component of one cell.
    fn add(&mut self) -> u32 {
        let c = self.parent.len() as u32;
        self.parent.push(c);
        self.size.push(1);
        c
    }

    fn find(&mut self, mut c: u32) -> u32 {
        while self.parent[c as usize] != c {
            let p = self.parent[c as usize];
            self.parent[c as usize] = self.parent[p as usize];
            c = self.parent[c as usize];
        }
        c
    }

    /// Joins two roots; returns the new root.
    fn union(&mut self, a: u32, b: u32) -> u32 {
        if a == b {
            return a;
        }
        let (big, small) = if self.size[a as usize] >= self.size[b as usize] {
            (a, b)
        } else {
            (b, a)
        };
        self.parent[small as usize] = big;
        self.size[big as usize] += self.size[small as usize];
        big
    }
}
