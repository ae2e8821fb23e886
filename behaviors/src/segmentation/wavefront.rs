//! Wavefront region growing: every unlabelled free cell takes the label of the seed it reaches
//! first in 8-connected steps, in linear time (a layered breadth-first search).
//!
//! Ties follow ipa_room_segmentation's sweep exactly: a cell reached in the same step from
//! several labels takes the first labelled neighbour in the order (-1,-1), (-1,0), (-1,1),
//! (0,-1), (0,1), (1,-1), (1,0), (1,1) (row, column). Unlike ipa's sweep, the one-cell image
//! border is grown as well.

use std::ops::Range;

/// A cell that is not free, or already labelled before the current layer.
const CLOSED: u8 = 0;
/// A free cell that no label has reached yet.
const OPEN: u8 = 1;
/// `REACHED + k`: reached in the current layer, its best pick so far being the frontier cell
/// at offset `nb[7 - k]` (the `k` of the offset that led from that cell to it).
const REACHED: u8 = 2;

/// Grows `labels` (0 = unlabelled) over the cells where `free` is true, in a padded frame
/// (no free cell on the outer ring) with neighbour offsets `nb` in ipa's order; every free
/// cell lies in one of the index ranges `spans`, and every labelled cell is free. Cells that
/// no label reaches keep 0.
///
/// A cell reached in a layer has only frontier cells (the previous layer) as labelled
/// neighbours: a labelled neighbour from an earlier layer would have reached it earlier. So its
/// pick, the first labelled neighbour in `nb`'s order, is the frontier cell that reaches it
/// through the largest offset index (`nb[k] = -nb[7 - k]`): the pick is made while the layer
/// is found, with no second look at the neighbours.
pub(crate) fn grow<S>(nb: &[isize; 8], spans: S, free: &[bool], labels: &mut [u32])
where
    S: Iterator<Item = Range<usize>> + Clone,
{
    let mut state = vec![CLOSED; free.len()];
    for cells in spans.clone() {
        let (state, free, labels) = (
            &mut state[cells.clone()],
            &free[cells.clone()],
            &labels[cells],
        );
        for ((s, &f), &l) in state.iter_mut().zip(free).zip(labels) {
            *s = u8::from(f & (l == 0));
        }
    }
    let mut frontier: Vec<u32> = Vec::new();
    for i in spans.flatten() {
        // Only labelled free cells with an open neighbour can spread.
        if labels[i] != 0 && free[i] && nb.iter().any(|&o| state[i.wrapping_add_signed(o)] == OPEN)
        {
            frontier.push(i as u32);
        }
    }
    let mut next: Vec<u32> = Vec::new();
    while !frontier.is_empty() {
        next.clear();
        for &i in &frontier {
            let label = labels[i as usize];
            for (k, &o) in (0u8..).zip(nb) {
                let j = (i as usize).wrapping_add_signed(o);
                let s = state[j];
                if s == CLOSED {
                    continue;
                }
                if s == OPEN {
                    next.push(j as u32);
                } else if s >= REACHED + k {
                    continue;
                }
                state[j] = REACHED + k;
                labels[j] = label;
            }
        }
        for &j in &next {
            state[j as usize] = CLOSED;
        }
        std::mem::swap(&mut frontier, &mut next);
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;

    /// ipa's Jacobi sweep with its tie rule, over every cell inside the padding.
    fn sweep(w: usize, nb: &[isize; 8], free: &[bool], labels: &mut [u32]) {
        loop {
            let prev = labels.to_vec();
            let mut changed = false;
            for i in w + 1..free.len() - w - 1 {
                if free[i] && prev[i] == 0 {
                    let pick = nb
                        .iter()
                        .map(|&o| prev[i.wrapping_add_signed(o)])
                        .find(|&l| l != 0)
                        .unwrap_or(0);
                    if pick != 0 {
                        labels[i] = pick;
                        changed = true;
                    }
                }
            }
            if !changed {
                break;
            }
        }
    }

    #[test]
    fn matches_the_sweep_on_random_maps() {
        let (w, h) = (37, 23);
        let wi = w as isize;
        let nb = [-wi - 1, -wi, -wi + 1, -1, 1, wi - 1, wi, wi + 1];
        let mut state = 12345u64;
        let mut rnd = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 33) as u32
        };
        for _ in 0..20 {
            let free: Vec<bool> = (0..w * h)
                .map(|i| {
                    let (r, c) = (i / w, i % w);
                    r > 0 && c > 0 && r + 1 < h && c + 1 < w && rnd() % 5 != 0
                })
                .collect();
            let mut a: Vec<u32> = (0..w * h)
                .map(|i| {
                    if free[i] && rnd() % 60 == 0 {
                        1 + rnd() % 4
                    } else {
                        0
                    }
                })
                .collect();
            let mut b = a.clone();
            grow(&nb, std::iter::once(0..free.len()), &free, &mut a);
            sweep(w, &nb, &free, &mut b);
            assert_eq!(a, b);
        }
    }
}
