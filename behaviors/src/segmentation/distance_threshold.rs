//! A local version of ipa_room_segmentation's distance segmentation, with roomtour's furniture
//! handling and merging. ipa thresholds the Euclidean distance map at every level and keeps
//! the one level that yields the most regions whose area lies within (`lower`, `upper`). Here
//! every part of the map chooses its own level: among all regions of all levels, the disjoint
//! set with the most regions in range is chosen (dynamic programming over the tree of
//! regions); those regions are the seeds and grow over the free space.
//!
//! Other differences from ipa: no erosion before the distance transform (it only shifts every
//! level by one cell), the levels are whole cells of distance, and areas are cell counts.

use super::frame::Frame;
use super::level_tree::{LevelTree, NONE};

/// Parameters of the distance-threshold method.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DistanceThresholdParams {
    /// Smallest seed area (m², exclusive), measured above the threshold.
    pub lower_m2: f64,
    /// Largest seed area (m², exclusive), measured above the threshold.
    pub upper_m2: f64,
}

impl Default for DistanceThresholdParams {
    fn default() -> Self {
        Self {
            lower_m2: 0.35,
            upper_m2: 163.0,
        }
    }
}

/// Seeds 1.. (0 elsewhere) of the cells where `open` is true, given the squared distance map
/// `d2` of `open`.
pub(crate) fn seeds(
    frame: &Frame,
    open: &[bool],
    d2: &[u32],
    resolution: f64,
    params: &DistanceThresholdParams,
) -> Vec<u32> {
    let levels: Vec<u32> = d2
        .iter()
        .zip(open)
        .map(|(&d, &o)| if o { f64::from(d).sqrt() as u32 } else { 0 })
        .collect();
    let top = levels.iter().copied().max().unwrap_or(0);
    if top == 0 {
        return vec![0; levels.len()];
    }
    let mut count = vec![0usize; top as usize + 1];
    for &l in &levels {
        count[l as usize] += 1;
    }
    let tree = LevelTree::new(&frame.nb, levels, &count, &frame.spans);
    let cell_area = resolution * resolution;
    let in_range = |area: u32| {
        let a = f64::from(area) * cell_area;
        params.lower_m2 < a && a < params.upper_m2
    };
    // ipa keeps the one level with the most regions in range. Here each part of the map gets
    // its own level: the disjoint set of regions with the most regions in range, by dynamic
    // programming over the tree (children come before parents in `tree.nodes`).
    let k = tree.nodes.len();
    let mut below = vec![0u32; k]; // best count using only strict descendants
    let mut best = vec![0u32; k];
    for id in 0..k {
        let own = u32::from(in_range(tree.nodes[id].area));
        best[id] = own.max(below[id]);
        let parent = tree.nodes[id].parent;
        if parent != NONE {
            below[parent as usize] += best[id];
        }
    }
    // Top-down: take a region when it alone is as good as the best split below it.
    let mut owner = vec![0u32; k];
    let mut next = 0;
    for id in (0..k).rev() {
        let parent = tree.nodes[id].parent;
        let inherited = if parent == NONE {
            0
        } else {
            owner[parent as usize]
        };
        owner[id] = if inherited != 0 {
            inherited
        } else if in_range(tree.nodes[id].area) && 1 >= below[id] {
            next += 1;
            next
        } else {
            0
        };
    }
    tree.paint(&owner, &frame.spans).0
}
