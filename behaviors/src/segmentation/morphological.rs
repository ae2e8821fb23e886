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

use super::components::DisjointSets;
use super::wavefront;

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

/// Chessboard distance from each cell to the nearest non-free cell of the image, capped at
/// `cap`; the outside of the image counts as free (an erosion does not eat the image edge).
pub(crate) fn chessboard_distance(
    width: usize,
    height: usize,
    free: &[bool],
    cap: u32,
) -> Vec<u32> {
    let mut d: Vec<u32> = free.iter().map(|&f| if f { cap } else { 0 }).collect();
    for r in 0..height {
        for c in 0..width {
            let i = r * width + c;
            if d[i] == 0 {
                continue;
            }
            let mut m = d[i];
            if c > 0 {
                m = m.min(d[i - 1] + 1);
            }
            if r > 0 {
                let up = i - width;
                m = m.min(d[up] + 1);
                if c > 0 {
                    m = m.min(d[up - 1] + 1);
                }
                if c + 1 < width {
                    m = m.min(d[up + 1] + 1);
                }
            }
            d[i] = m;
        }
    }
    for r in (0..height).rev() {
        for c in (0..width).rev() {
            let i = r * width + c;
            if d[i] == 0 {
                continue;
            }
            let mut m = d[i];
            if c + 1 < width {
                m = m.min(d[i + 1] + 1);
            }
            if r + 1 < height {
                let down = i + width;
                m = m.min(d[down] + 1);
                if c > 0 {
                    m = m.min(d[down - 1] + 1);
                }
                if c + 1 < width {
                    m = m.min(d[down + 1] + 1);
                }
            }
            d[i] = m;
        }
    }
    d
}

/// One region of one pass.
struct Node {
    area: u32,
    parent: u32,
}

const NONE: u32 = u32::MAX;

/// Seeds of the morphological method: the saved regions labelled 1, 2, …, 0 elsewhere.
pub(crate) fn seeds(
    width: usize,
    height: usize,
    free: &[bool],
    resolution: f64,
    params: &MorphologicalParams,
) -> Vec<u32> {
    let n = width * height;
    let passes = params.passes.max(1);
    let cell_area = resolution * resolution;
    let cd = chessboard_distance(width, height, free, passes + 1);
    // Level of a cell: the last pass it survives (0: eroded by the first pass).
    let level = |i: usize| cd[i].saturating_sub(1).min(passes);

    // Counting sort of the cells by level, highest first.
    let mut count = vec![0usize; passes as usize + 2];
    for i in 0..n {
        count[level(i) as usize] += 1;
    }
    let mut start = vec![0usize; passes as usize + 2];
    let mut acc = 0;
    for k in (1..=passes as usize).rev() {
        start[k] = acc;
        acc += count[k];
    }
    let mut order = vec![0u32; acc];
    let mut fill = start.clone();
    for i in 0..n {
        let k = level(i) as usize;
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
    let mut prev_level_nodes: Vec<(u32, u32)> = Vec::new(); // (node, representative cell)
    let mut this_level_nodes: Vec<(u32, u32)> = Vec::new();
    for k in (1..=passes as usize).rev() {
        let cells = &order[start[k]..start[k] + count[k]];
        for &p in cells {
            let p_us = p as usize;
            added[p_us] = true;
            roots.push(p);
            let (r, c) = (p_us / width, p_us % width);
            wavefront::for_neighbours(width, height, r, c, |j| {
                if added[j] {
                    sets.union(p, j as u32);
                }
            });
        }
        // The regions of pass k are the current sets.
        roots.retain(|&r| sets.find(r) == r);
        this_level_nodes.clear();
        for &r in &roots {
            let id = nodes.len() as u32;
            nodes.push(Node {
                area: sets.size_of_root(r),
                parent: NONE,
            });
            node_of_root[r as usize] = id;
            this_level_nodes.push((id, r));
        }
        for &(child, rep) in &prev_level_nodes {
            let root = sets.find(rep);
            nodes[child as usize].parent = node_of_root[root as usize];
        }
        for &p in cells {
            let root = sets.find(p);
            entry[p as usize] = node_of_root[root as usize];
        }
        std::mem::swap(&mut prev_level_nodes, &mut this_level_nodes);
    }

    // Top-down (pass 1 first): a region is saved if in range and no ancestor was saved.
    // Parents are created after their children, so walking the nodes backwards visits every
    // parent first. `owner` holds the seed id of the region or of its saved ancestor.
    let mut owner = vec![0u32; nodes.len()];
    let mut next_id = 0u32;
    for id in (0..nodes.len()).rev() {
        let node = &nodes[id];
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
    let mut labels = vec![0u32; n];
    for i in 0..n {
        if entry[i] != NONE {
            labels[i] = owner[entry[i] as usize];
        }
    }
    labels
}
