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

    /// Number of elements in the set whose representative is `root`.
    #[inline]
    pub(crate) fn size_of_root(&self, root: u32) -> u32 {
        self.size[root as usize]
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
            super::wavefront::for_neighbours(width, height, r, c, |j| {
                if mask[j] && labels[j] == 0 {
                    labels[j] = id;
                    stack.push(j);
                }
            });
        }
        sizes.push(count);
    }
    (labels, sizes)
}
