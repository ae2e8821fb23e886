//! Union-find and connected components on flat cell arrays.

/// Disjoint sets over cell indices with path halving and union by size.
pub(crate) struct DisjointSets {
    parent: Vec<u32>,
    size: Vec<u32>,
}

impl DisjointSets {
    /// `n` singleton sets.
    pub(crate) fn new(n: usize) -> Self {
        Self {
            parent: (0..n as u32).collect(),
            size: vec![1; n],
        }
    }

    /// The representative of `i`'s set.
    #[inline]
    pub(crate) fn find(&mut self, mut i: u32) -> u32 {
        while self.parent[i as usize] != i {
            let p = self.parent[i as usize];
            self.parent[i as usize] = self.parent[p as usize];
            i = self.parent[i as usize];
        }
        i
    }

    /// Joins the sets of `a` and `b`; returns the new representative.
    #[inline]
    pub(crate) fn union(&mut self, a: u32, b: u32) -> u32 {
        let (a, b) = (self.find(a), self.find(b));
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

/// Labels the 8-connected components of the cells where `mask` is true with 1, 2, … in scan
/// order of their first cell; returns the labels (0 outside the mask) and the size of each
/// component (index = label, entry 0 unused). Works on runs of mask cells: one scan plus a
/// union-find over the runs.
pub(crate) fn label_components(width: usize, height: usize, mask: &[bool]) -> (Vec<u32>, Vec<u32>) {
    let n = width * height;
    let mut labels = vec![0u32; n];
    let mut sizes = vec![0u32];
    if n == 0 || mask.len() != n {
        return (labels, sizes);
    }
    let (runs, row_start, mut sets) = connected_runs(width, height, |_| (0, width), |i| mask[i]);
    // Ids in scan order of each component's first run, which holds its first cell.
    let mut id_of_root = vec![0u32; runs.len()];
    for r in 0..height {
        for (k, &(s, e)) in runs
            .iter()
            .enumerate()
            .take(row_start[r + 1])
            .skip(row_start[r])
        {
            let root = sets.find(k as u32) as usize;
            if id_of_root[root] == 0 {
                id_of_root[root] = sizes.len() as u32;
                sizes.push(0);
            }
            let id = id_of_root[root];
            let (s, e) = (s as usize, e as usize);
            sizes[id as usize] += (e - s + 1) as u32;
            labels[r * width + s..=r * width + e].fill(id);
        }
    }
    (labels, sizes)
}

/// Runs of cells of one row: (start column, end column inclusive).
pub(crate) type Run = (u32, u32);

/// The runs of cells where `inside` is true, row by row ((start column, end column
/// inclusive)), the index of each row's first run (and one past the last row's), and the
/// union-find over runs that joins 8-connected runs of neighbouring rows. Only columns
/// `cols(row)` (start, end exclusive) of each row are looked at.
pub(crate) fn connected_runs(
    w: usize,
    h: usize,
    cols: impl Fn(usize) -> (usize, usize),
    inside: impl Fn(usize) -> bool,
) -> (Vec<Run>, Vec<usize>, DisjointSets) {
    let mut runs: Vec<Run> = Vec::new();
    let mut row_start = Vec::with_capacity(h + 1);
    for r in 0..h {
        row_start.push(runs.len());
        let base = r * w;
        let (mut c, w) = cols(r);
        while c < w {
            if inside(base + c) {
                let s = c;
                while c < w && inside(base + c) {
                    c += 1;
                }
                runs.push((s as u32, (c - 1) as u32));
            } else {
                c += 1;
            }
        }
    }
    row_start.push(runs.len());
    let mut sets = DisjointSets::new(runs.len());
    for r in 1..h {
        let (prev, cur) = (
            row_start[r - 1]..row_start[r],
            row_start[r]..row_start[r + 1],
        );
        let mut a = prev.start;
        for b in cur {
            let (bs, be) = runs[b];
            // Skip previous-row runs that end left of b (8-connected: one column of slack).
            while a < prev.end && runs[a].1 + 1 < bs {
                a += 1;
            }
            let mut k = a;
            while k < prev.end && runs[k].0 <= be + 1 {
                sets.union(k as u32, b as u32);
                k += 1;
            }
        }
    }
    (runs, row_start, sets)
}

/// The blocked islands of a padded frame: 8-connected components of blocked cells that do not
/// touch the frame's outer ring (which is blocked and so joins everything outside).
pub(crate) struct Islands {
    /// Island id per cell (1..=count), 0 for free cells and the outer blocked component.
    pub id: Vec<u32>,
    /// Bounding box per island id as [min_col, min_row, max_col, max_row] (index 0 unused).
    pub bbox: Vec<[usize; 4]>,
}

/// Finds the islands of the cells where `free` is false (a `w × h` frame whose outer ring is
/// not free) from runs of blocked cells, so the cost is one scan plus the number of runs.
pub(crate) fn islands(w: usize, h: usize, free: &[bool]) -> Islands {
    let (runs, row_start, mut sets) = connected_runs(w, h, |_| (0, w), |i| !free[i]);
    // The first run of row 0 is the outer ring.
    let outer = if runs.is_empty() {
        u32::MAX
    } else {
        sets.find(0)
    };
    let mut id_of_root = vec![0u32; runs.len()];
    let mut bbox = vec![[0usize; 4]];
    let mut id = vec![0u32; w * h];
    for r in 0..h {
        for (k, &(s, e)) in runs
            .iter()
            .enumerate()
            .take(row_start[r + 1])
            .skip(row_start[r])
        {
            let root = sets.find(k as u32);
            if root == outer {
                continue;
            }
            if id_of_root[root as usize] == 0 {
                id_of_root[root as usize] = bbox.len() as u32;
                bbox.push([usize::MAX, usize::MAX, 0, 0]);
            }
            let l = id_of_root[root as usize];
            let (s, e) = (s as usize, e as usize);
            let b = &mut bbox[l as usize];
            b[0] = b[0].min(s);
            b[1] = b[1].min(r);
            b[2] = b[2].max(e);
            b[3] = b[3].max(r);
            id[r * w + s..=r * w + e].fill(l);
        }
    }
    Islands { id, bbox }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;

    /// Flood fill from each unlabelled mask cell in scan order.
    fn flood(w: usize, h: usize, mask: &[bool]) -> (Vec<u32>, Vec<u32>) {
        let mut labels = vec![0u32; w * h];
        let mut sizes = vec![0u32];
        for start in 0..w * h {
            if !mask[start] || labels[start] != 0 {
                continue;
            }
            let id = sizes.len() as u32;
            sizes.push(0);
            let mut stack = vec![start];
            labels[start] = id;
            while let Some(i) = stack.pop() {
                sizes[id as usize] += 1;
                let (r, c) = ((i / w) as i64, (i % w) as i64);
                for (dr, dc) in [
                    (-1, -1),
                    (-1, 0),
                    (-1, 1),
                    (0, -1),
                    (0, 1),
                    (1, -1),
                    (1, 0),
                    (1, 1),
                ] {
                    let (rr, cc) = (r + dr, c + dc);
                    if rr >= 0 && cc >= 0 && rr < h as i64 && cc < w as i64 {
                        let j = rr as usize * w + cc as usize;
                        if mask[j] && labels[j] == 0 {
                            labels[j] = id;
                            stack.push(j);
                        }
                    }
                }
            }
        }
        (labels, sizes)
    }

    #[test]
    fn components_match_a_flood_fill() {
        let mut state = 99u64;
        for (w, h) in [(1, 1), (5, 1), (1, 5), (17, 13), (40, 31)] {
            for density in [2, 5, 9] {
                let mask: Vec<bool> = (0..w * h)
                    .map(|_| {
                        state = state.wrapping_mul(6364136223846793005).wrapping_add(3);
                        (state >> 33) % 10 < density
                    })
                    .collect();
                assert_eq!(label_components(w, h, &mask), flood(w, h, &mask));
            }
        }
    }
}
