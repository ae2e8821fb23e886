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
/// order; returns the labels (0 outside the mask) and the size of each component (index =
/// label, entry 0 unused).
pub(crate) fn label_components(width: usize, height: usize, mask: &[bool]) -> (Vec<u32>, Vec<u32>) {
    let n = width * height;
    let mut labels = vec![0u32; n];
    let mut sizes = vec![0u32];
    let mut stack = Vec::new();
    for start in 0..n {
        if !mask[start] || labels[start] != 0 {
            continue;
        }
        let id = sizes.len() as u32;
        let mut count = 0u32;
        labels[start] = id;
        stack.push(start);
        while let Some(i) = stack.pop() {
            count += 1;
            let (r, c) = (i / width, i % width);
            for rr in r.saturating_sub(1)..=(r + 1).min(height - 1) {
                for cc in c.saturating_sub(1)..=(c + 1).min(width - 1) {
                    let j = rr * width + cc;
                    if mask[j] && labels[j] == 0 {
                        labels[j] = id;
                        stack.push(j);
                    }
                }
            }
        }
        sizes.push(count);
    }
    (labels, sizes)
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
    // Runs of blocked cells per row: (start col, end col inclusive).
    let mut runs: Vec<(u32, u32)> = Vec::new();
    let mut row_start = Vec::with_capacity(h + 1);
    for r in 0..h {
        row_start.push(runs.len());
        let row = &free[r * w..(r + 1) * w];
        let mut c = 0;
        while c < w {
            if !row[c] {
                let s = c;
                while c < w && !row[c] {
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
