//! Sets of a room's floor cells (by target index) as bitsets: whole-room sets, and the sparse
//! views of one viewpoint that cover only the words its cells fall in.

/// A set of indices below a fixed length.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct BitSet {
    words: Vec<u64>,
}

impl BitSet {
    /// The empty set of indices below `len`.
    pub fn new(len: usize) -> Self {
        Self {
            words: vec![0; len.div_ceil(64)],
        }
    }

    /// Adds `i` (ignored when out of range); whether it was new.
    pub fn insert(&mut self, i: usize) -> bool {
        let Some(w) = self.words.get_mut(i / 64) else {
            return false;
        };
        let bit = 1u64 << (i % 64);
        let new = *w & bit == 0;
        *w |= bit;
        new
    }

    /// Whether `i` is in the set.
    pub fn contains(&self, i: usize) -> bool {
        self.words
            .get(i / 64)
            .is_some_and(|w| w & (1u64 << (i % 64)) != 0)
    }

    /// How many indices are in the set.
    pub fn count(&self) -> usize {
        self.words.iter().map(|w| w.count_ones() as usize).sum()
    }

    /// Adds `i`, which must be below the length (a hot path: no test of the word's old bit).
    #[inline]
    pub fn set(&mut self, i: usize) {
        self.words[i / 64] |= 1u64 << (i % 64);
    }

    /// How many indices lie in the words before each word: a rank table, with
    /// [`BitSet::count_below`].
    pub fn prefix_counts(&self) -> Vec<u32> {
        let mut total = 0u32;
        self.words
            .iter()
            .map(|w| {
                let before = total;
                total += w.count_ones();
                before
            })
            .collect()
    }

    /// How many indices of word `word` lie below its bit `bit` (below 64).
    pub fn count_below(&self, word: usize, bit: usize) -> usize {
        let mask = (1u64 << bit) - 1;
        (self.words[word] & mask).count_ones() as usize
    }

    /// How many indices in `lo..hi` are not in the set (indices past its end count as absent).
    pub fn count_absent(&self, lo: usize, hi: usize) -> usize {
        let mut n = 0;
        let mut i = lo;
        while i < hi {
            // The bits of word i / 64 from bit i % 64 up to (not including) hi.
            let (word, bit) = (i / 64, i % 64);
            let end = (hi - word * 64).min(64);
            let mask = if end == 64 { !0u64 } else { (1u64 << end) - 1 } & (!0u64 << bit);
            let w = self.words.get(word).copied().unwrap_or(0);
            n += (!w & mask).count_ones() as usize;
            i = (word + 1) * 64;
        }
        n
    }

    /// Takes the indices out of the set into a sparse set (this one is left empty); `lo` and
    /// `hi` bound them (inclusive; when `lo > hi` the set must be empty). Costs the words
    /// between them only; the sparse set keeps the words from its first index to its last.
    pub fn take_between(&mut self, lo: u32, hi: u32) -> SparseBits {
        if lo > hi {
            return SparseBits::default();
        }
        let (mut first, mut last) = (lo as usize / 64, hi as usize / 64);
        // Only the words that hold some index are kept.
        while first < last && self.words[first] == 0 {
            first += 1;
        }
        while last > first && self.words[last] == 0 {
            last -= 1;
        }
        if self.words[first] == 0 {
            return SparseBits::default();
        }
        let words = self.words[first..=last].to_vec();
        self.words[first..=last].fill(0);
        SparseBits { first, words }
    }

    /// Adds every index of `view`.
    pub fn union_with(&mut self, view: &SparseBits) {
        for (w, v) in self.words[view.first..].iter_mut().zip(&view.words) {
            *w |= v;
        }
    }
}

/// A set of indices stored only over the words from `first` on that hold any of them.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct SparseBits {
    first: usize,
    words: Vec<u64>,
}

impl SparseBits {
    /// The set of `indices` (any order, repeats allowed).
    pub fn from_indices(indices: &[u32]) -> Self {
        let (Some(&lo), Some(&hi)) = (indices.iter().min(), indices.iter().max()) else {
            return Self::default();
        };
        let first = lo as usize / 64;
        let mut words = vec![0u64; hi as usize / 64 + 1 - first];
        for &i in indices {
            words[i as usize / 64 - first] |= 1u64 << (i % 64);
        }
        Self { first, words }
    }

    /// Its indices, ascending.
    pub fn indices(&self) -> Vec<u32> {
        let mut out = Vec::new();
        for (k, &word) in self.words.iter().enumerate() {
            let mut w = word;
            while w != 0 {
                out.push(((self.first + k) * 64) as u32 + w.trailing_zeros());
                w &= w - 1;
            }
        }
        out
    }

    /// How many of its indices are not in `covered`.
    pub fn count_new(&self, covered: &BitSet) -> usize {
        self.words
            .iter()
            .zip(&covered.words[self.first..])
            .map(|(v, c)| (v & !c).count_ones() as usize)
            .sum()
    }

    /// How many of its indices are in `other`.
    pub fn count_common(&self, other: &BitSet) -> usize {
        self.words
            .iter()
            .zip(&other.words[self.first..])
            .map(|(v, c)| (v & c).count_ones() as usize)
            .sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sparse_views_count_against_a_set() {
        let mut covered = BitSet::new(300);
        assert!(covered.insert(130) && !covered.insert(130));
        let view = SparseBits::from_indices(&[129, 130, 131, 250, 129]);
        assert_eq!(view.count_new(&covered), 3);
        assert_eq!(view.count_common(&covered), 1);
        covered.union_with(&view);
        assert_eq!(covered.count(), 4);
        assert!(covered.contains(250) && !covered.contains(251));
        assert_eq!(SparseBits::from_indices(&[]).count_new(&covered), 0);
        assert_eq!(view.indices(), [129, 130, 131, 250]);
        let mut scratch = BitSet::new(300);
        for i in [70, 299, 64, 70] {
            scratch.insert(i);
        }
        let taken = scratch.take_between(64, 299);
        assert_eq!(taken.indices(), [64, 70, 299]);
        assert_eq!(scratch.count(), 0);
        assert_eq!(scratch.take_between(1, 0), SparseBits::default());
        // Ranks: indices below each position.
        let before = covered.prefix_counts();
        for i in [0, 1, 64, 129, 130, 131, 200, 251, 299] {
            let rank = before[i / 64] as usize + covered.count_below(i / 64, i % 64);
            assert_eq!(
                rank,
                (0..i).filter(|&j| covered.contains(j)).count(),
                "rank {i}"
            );
        }
        // Absent counts over ranges that start, end and span words anywhere.
        for (lo, hi) in [
            (0, 300),
            (129, 131),
            (60, 140),
            (128, 192),
            (250, 251),
            (5, 5),
            (290, 320),
        ] {
            let want = (lo..hi).filter(|&i| !covered.contains(i)).count();
            assert_eq!(covered.count_absent(lo, hi), want, "{lo}..{hi}");
        }
    }
}
