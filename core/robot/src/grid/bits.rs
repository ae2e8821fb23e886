//! [`BitSet`]: one bit per cell, for the map-sized yes/no layers (blocked, seen, floor) that
//! would otherwise take a byte per cell.

/// A fixed number of bits (e.g. one per cell of a grid, in image order), packed 64 to a word:
/// an eighth of a byte per cell.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct BitSet {
    len: usize,
    words: Vec<u64>,
}

impl BitSet {
    /// `len` bits, all clear.
    pub fn new(len: usize) -> Self {
        Self {
            len,
            words: vec![0; len.div_ceil(64)],
        }
    }

    /// The bits of `flags`, in order.
    pub fn from_bools(flags: &[bool]) -> Self {
        flags.iter().copied().collect()
    }

    /// Number of bits.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether there are no bits at all.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Bit `i`; `false` beyond the end.
    #[inline]
    pub fn get(&self, i: usize) -> bool {
        i < self.len && self.words[i / 64] >> (i % 64) & 1 == 1
    }

    /// Sets bit `i` to `value`; beyond the end nothing happens.
    #[inline]
    pub fn set(&mut self, i: usize, value: bool) {
        if i < self.len {
            let mask = 1u64 << (i % 64);
            if value {
                self.words[i / 64] |= mask;
            } else {
                self.words[i / 64] &= !mask;
            }
        }
    }

    /// Sets bit `i`; returns whether it was clear before (`false` beyond the end).
    #[inline]
    pub fn insert(&mut self, i: usize) -> bool {
        if i >= self.len {
            return false;
        }
        let (w, mask) = (i / 64, 1u64 << (i % 64));
        let was_clear = self.words[w] & mask == 0;
        self.words[w] |= mask;
        was_clear
    }

    /// Clears every bit.
    pub fn clear_all(&mut self) {
        self.words.fill(0);
    }

    /// Number of set bits.
    pub fn count_ones(&self) -> usize {
        self.words.iter().map(|w| w.count_ones() as usize).sum()
    }

    /// The bits as one `bool` each (e.g. to draw them).
    pub fn to_bools(&self) -> Vec<bool> {
        (0..self.len).map(|i| self.get(i)).collect()
    }

    /// Bytes held (the words).
    pub fn heap_bytes(&self) -> usize {
        self.words.len() * 8
    }
}

impl FromIterator<bool> for BitSet {
    fn from_iter<I: IntoIterator<Item = bool>>(iter: I) -> Self {
        let mut words = Vec::new();
        let mut len = 0usize;
        let mut word = 0u64;
        for b in iter {
            word |= u64::from(b) << (len % 64);
            len += 1;
            if len.is_multiple_of(64) {
                words.push(word);
                word = 0;
            }
        }
        if !len.is_multiple_of(64) {
            words.push(word);
        }
        Self { len, words }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bits_round_trip_and_count() {
        let flags: Vec<bool> = (0..130).map(|i| i % 3 == 0 || i == 129).collect();
        let mut b = BitSet::from_bools(&flags);
        assert_eq!(b.len(), 130);
        assert_eq!(b.to_bools(), flags);
        assert_eq!(b.count_ones(), flags.iter().filter(|f| **f).count());
        assert!(!b.get(130), "beyond the end is clear");
        assert!(b.insert(1) && !b.insert(1));
        b.set(0, false);
        b.set(500, true);
        assert!(!b.get(0) && b.get(1));
        b.clear_all();
        assert_eq!(b.count_ones(), 0);
        assert!(BitSet::new(0).is_empty());
        assert_eq!(BitSet::new(65).heap_bytes(), 16);
    }
}
