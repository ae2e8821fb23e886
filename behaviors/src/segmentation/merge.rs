//! Merging regions of a label grid: too-small regions join the neighbour they share most
//! border with, regions joined by a long common border (a wide opening, or several
//! openings around furniture) become one room, and (optionally) regions sharing a large part
//! of their outline with one neighbour join it.

use std::collections::HashMap;

/// Merge rules, in cells.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct MergeRules {
    /// Regions with fewer cells join a neighbour.
    pub min_cells: u64,
    /// Regions with fewer cells and no neighbour are no rooms.
    pub min_isolated_cells: u64,
    /// Two regions sharing more border cells than this become one.
    pub max_shared_border: u64,
    /// A region whose longest border with one neighbour is more than this fraction of its
    /// outline (edges to other regions, obstacles and unlabelled cells) joins that neighbour;
    /// `f64::INFINITY` turns the rule off.
    pub max_border_share: f64,
}

/// Applies `rules` to `labels` (1..=count, 0 = none); returns the new labels' count (labels are
/// renumbered 1.. in order of first appearance). Regions under `min_isolated_cells` without
/// any neighbour are cleared to 0.
pub(crate) fn merge_regions(
    width: usize,
    height: usize,
    labels: &mut [u32],
    count: u32,
    rules: MergeRules,
) -> u32 {
    let k = count as usize + 1;
    let mut area = vec![0u64; k];
    let mut outline = vec![0u64; k];
    let mut border: Vec<HashMap<u32, u64>> = vec![HashMap::new(); k];
    // Row by row in runs of one label: a run's two ends are outline edges (the grid's edge or
    // another label), and each of its cells adds the edges to unlike cells above and below.
    let row_of = |r: usize| &labels[r * width..(r + 1) * width];
    for r in 0..height {
        let row = row_of(r);
        let up = (r > 0).then(|| row_of(r - 1));
        let down = (r + 1 < height).then(|| row_of(r + 1));
        let mut c = 0;
        while c < width {
            let a = row[c];
            let s = c;
            while c < width && row[c] == a {
                c += 1;
            }
            if a == 0 {
                continue;
            }
            let ai = a as usize;
            area[ai] += (c - s) as u64;
            let unlike = |other: Option<&[u32]>| {
                other.map_or((c - s) as u64, |o| {
                    o[s..c].iter().filter(|&&b| b != a).count() as u64
                })
            };
            outline[ai] += 2 + unlike(up) + unlike(down);
            // Shared edges with other regions, each counted once: to the right and below.
            let mut pair = |b: u32| {
                if b != 0 && b != a {
                    *border[ai].entry(b).or_insert(0) += 1;
                    *border[b as usize].entry(a).or_insert(0) += 1;
                }
            };
            if c < width {
                pair(row[c]);
            }
            if let Some(down) = down
                && down[s..c].iter().any(|&b| b != a && b != 0)
            {
                for &b in &down[s..c] {
                    pair(b);
                }
            }
        }
    }
    // Each pair was counted from both cells' sides once; border lengths are in cell edges.
    let mut into: Vec<u32> = (0..k as u32).collect();
    let find = |into: &mut Vec<u32>, mut x: u32| {
        while into[x as usize] != x {
            let p = into[into[x as usize] as usize];
            into[x as usize] = p;
            x = p;
        }
        x
    };
    let absorb = |into: &mut Vec<u32>,
                  area: &mut Vec<u64>,
                  outline: &mut Vec<u64>,
                  border: &mut Vec<HashMap<u32, u64>>,
                  keep: u32,
                  gone: u32| {
        into[gone as usize] = keep;
        area[keep as usize] += area[gone as usize];
        let shared = border[keep as usize].get(&gone).copied().unwrap_or(0);
        outline[keep as usize] =
            (outline[keep as usize] + outline[gone as usize]).saturating_sub(2 * shared);
        let moved = std::mem::take(&mut border[gone as usize]);
        border[keep as usize].remove(&gone);
        for (nb, len) in moved {
            if nb == keep {
                continue;
            }
            *border[keep as usize].entry(nb).or_insert(0) += len;
            let back = &mut border[nb as usize];
            if let Some(l) = back.remove(&gone) {
                *back.entry(keep).or_insert(0) += l;
            }
        }
    };
    loop {
        let mut changed = false;
        // Smallest first, so that slivers join before their neighbours are judged.
        let mut alive: Vec<u32> = (1..k as u32).filter(|&x| find(&mut into, x) == x).collect();
        alive.sort_unstable_by_key(|&x| (area[x as usize], x));
        for x in alive {
            if find(&mut into, x) != x {
                continue;
            }
            let best = border[x as usize]
                .iter()
                .max_by_key(|(nb, len)| (**len, std::cmp::Reverse(**nb)))
                .map(|(nb, len)| (*nb, *len));
            let Some((nb, len)) = best else { continue };
            let ill_shaped = len as f64 > rules.max_border_share * outline[x as usize] as f64;
            if area[x as usize] < rules.min_cells || len > rules.max_shared_border || ill_shaped {
                let (keep, gone) = if area[nb as usize] >= area[x as usize] {
                    (nb, x)
                } else {
                    (x, nb)
                };
                absorb(&mut into, &mut area, &mut outline, &mut border, keep, gone);
                changed = true;
            }
        }
        if !changed {
            break;
        }
    }
    let mut renumber = vec![0u32; k];
    let mut next = 0;
    for l in labels.iter_mut() {
        if *l == 0 {
            continue;
        }
        let root = find(&mut into, *l) as usize;
        // A tiny region that touches no other region (a free speck inside a wall) is no room.
        if area[root] < rules.min_isolated_cells && border[root].is_empty() {
            *l = 0;
            continue;
        }
        if renumber[root] == 0 {
            next += 1;
            renumber[root] = next;
        }
        *l = renumber[root];
    }
    next
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;

    const OFF: MergeRules = MergeRules {
        min_cells: 0,
        min_isolated_cells: 0,
        max_shared_border: u64::MAX,
        max_border_share: f64::INFINITY,
    };

    /// A 10 × 4 grid: region 1 in columns 0..=7, region 2 (8 cells, outline 12 edges of which
    /// 4 are shared with region 1) in columns 8..=9.
    fn two_regions() -> Vec<u32> {
        (0..40).map(|i| if i % 10 < 8 { 1 } else { 2 }).collect()
    }

    #[test]
    fn ill_shaped_regions_join_the_neighbour_they_share_their_outline_with() {
        let mut labels = two_regions();
        assert_eq!(merge_regions(10, 4, &mut labels, 2, OFF), 2);
        let mut labels = two_regions();
        let rules = MergeRules {
            max_border_share: 0.3,
            ..OFF
        };
        assert_eq!(merge_regions(10, 4, &mut labels, 2, rules), 1);
        assert!(labels.iter().all(|&l| l == 1));
        // 4 of 12 edges is a third: not more than 0.34.
        let mut labels = two_regions();
        let rules = MergeRules {
            max_border_share: 0.34,
            ..OFF
        };
        assert_eq!(merge_regions(10, 4, &mut labels, 2, rules), 2);
    }

    #[test]
    fn tiny_regions_without_neighbours_are_cleared() {
        // Region 1: 6 cells; region 2: one isolated cell.
        let mut labels = vec![1, 1, 1, 0, 0, 1, 1, 1, 0, 2];
        let rules = MergeRules {
            min_isolated_cells: 2,
            ..OFF
        };
        assert_eq!(merge_regions(5, 2, &mut labels, 2, rules), 1);
        assert_eq!(labels, vec![1, 1, 1, 0, 0, 1, 1, 1, 0, 0]);
    }
}
