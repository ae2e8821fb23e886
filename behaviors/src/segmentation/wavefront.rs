//! Wavefront region growing: every unlabelled free cell takes the label of the seed it reaches
//! first in 8-connected steps, in linear time (a layered breadth-first search).
//!
//! Ties follow ipa_room_segmentation's sweep exactly: a cell reached in the same step from
//! several labels takes the first labelled neighbour in the order (-1,-1), (-1,0), (-1,1),
//! (0,-1), (0,1), (1,-1), (1,0), (1,1) (row, column). Unlike ipa's sweep, the one-cell image
//! border is grown as well.

/// Grows `labels` (0 = unlabelled) over the cells where `free` is true. Cells that no label
/// reaches keep 0.
pub(crate) fn grow(width: usize, height: usize, free: &[bool], labels: &mut [u32]) {
    let n = width * height;
    let mut queued = vec![false; n];
    let mut frontier: Vec<usize> = Vec::new();
    for i in 0..n {
        if labels[i] != 0 {
            queued[i] = true;
            frontier.push(i);
        }
    }
    let mut next: Vec<usize> = Vec::new();
    let mut picks: Vec<u32> = Vec::new();
    while !frontier.is_empty() {
        next.clear();
        for &i in &frontier {
            let (r, c) = (i / width, i % width);
            for_neighbours(width, height, r, c, |j| {
                if free[j] && !queued[j] {
                    queued[j] = true;
                    next.push(j);
                }
            });
        }
        // Pick first, assign after: no cell of this layer may read another of the same layer.
        picks.clear();
        for &j in &next {
            let (r, c) = (j / width, j % width);
            let mut pick = 0;
            for_neighbours(width, height, r, c, |k| {
                if pick == 0 {
                    pick = labels[k];
                }
            });
            picks.push(pick);
        }
        for (&j, &pick) in next.iter().zip(&picks) {
            labels[j] = pick;
        }
        std::mem::swap(&mut frontier, &mut next);
    }
}

/// Calls `f` with the index of each in-image 8-neighbour of (`r`, `c`), in ipa's order.
#[inline]
pub(crate) fn for_neighbours(
    width: usize,
    height: usize,
    r: usize,
    c: usize,
    mut f: impl FnMut(usize),
) {
    let r0 = r.saturating_sub(1);
    let r1 = (r + 1).min(height - 1);
    let c0 = c.saturating_sub(1);
    let c1 = (c + 1).min(width - 1);
    for rr in r0..=r1 {
        for cc in c0..=c1 {
            if rr != r || cc != c {
                f(rr * width + cc);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;

    /// ipa's Jacobi sweep, including its tie rule (but also over the border).
    fn sweep(width: usize, height: usize, free: &[bool], labels: &mut [u32]) {
        loop {
            let prev = labels.to_vec();
            let mut changed = false;
            for r in 0..height {
                for c in 0..width {
                    let i = r * width + c;
                    if free[i] && prev[i] == 0 {
                        let mut pick = 0;
                        for_neighbours(width, height, r, c, |k| {
                            if pick == 0 {
                                pick = prev[k];
                            }
                        });
                        if pick != 0 {
                            labels[i] = pick;
                            changed = true;
                        }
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
        let mut state = 12345u64;
        let mut rnd = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (state >> 33) as u32
        };
        for _ in 0..20 {
            let free: Vec<bool> = (0..w * h).map(|_| rnd() % 5 != 0).collect();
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
            grow(w, h, &free, &mut a);
            sweep(w, h, &free, &mut b);
            assert_eq!(a, b);
        }
    }
}
