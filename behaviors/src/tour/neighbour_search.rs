//! 2-opt and Or-opt for tours of many rooms, tried only towards each node's
//! [`NEIGHBOURS`] nearest nodes and only around nodes whose tour edges changed ("don't-look
//! bits"): after a double-bridge kick, the search looks at the few nodes the kick touched
//! instead of sweeping all pairs again, so a kick costs about O(n) (the copy and the length of
//! the tour), not O(n²) per sweep. Used by [`super::heuristic`] from
//! [`super::heuristic::NEIGHBOUR_SEARCH_MIN_NODES`] nodes on; assumes a symmetric matrix.

use std::collections::VecDeque;

use super::matrix::DistanceMatrix;

/// Candidate partners per node: its nearest nodes by path length.
pub const NEIGHBOURS: usize = 12;

/// Improvements smaller than this (m) are not taken, so the local search always ends.
const EPS: f64 = 1e-9;

/// The longest run of rooms Or-opt moves.
const MAX_SEGMENT: usize = 3;

/// Each node's [`NEIGHBOURS`] nearest other nodes, nearest first (reachable ones only).
pub struct Neighbours {
    k: usize,
    list: Vec<u32>,
    count: Vec<u8>,
}

impl Neighbours {
    /// The neighbour lists of `m`.
    pub fn new(m: &DistanceMatrix) -> Self {
        let n = m.size();
        let k = NEIGHBOURS.min(n.saturating_sub(1));
        let mut list = vec![0u32; n * k];
        let mut count = vec![0u8; n];
        let mut others: Vec<usize> = Vec::with_capacity(n);
        for a in 0..n {
            others.clear();
            others.extend((0..n).filter(|&b| b != a && m.get(a, b).is_finite()));
            let by_length = |x: &usize, y: &usize| m.get(a, *x).total_cmp(&m.get(a, *y));
            if others.len() > k && k > 0 {
                others.select_nth_unstable_by(k - 1, by_length);
                others.truncate(k);
            }
            others.sort_by(by_length);
            for (slot, &b) in list[a * k..].iter_mut().zip(&others) {
                *slot = b as u32;
            }
            // `others` holds at most k ≤ NEIGHBOURS (< 256) nodes here.
            count[a] = others.len().min(k) as u8;
        }
        Self { k, list, count }
    }

    /// The neighbours of `a`, nearest first.
    fn of(&self, a: usize) -> impl Iterator<Item = usize> + '_ {
        self.list[a * self.k..a * self.k + usize::from(self.count[a])]
            .iter()
            .map(|&b| b as usize)
    }
}

/// A tour `[0, …]` (node 0 stays first) with the position of every node.
struct Positions<'t> {
    tour: &'t mut [usize],
    pos: Vec<usize>,
}

impl Positions<'_> {
    fn succ(&self, a: usize) -> usize {
        self.tour[(self.pos[a] + 1) % self.tour.len()]
    }

    fn pred(&self, a: usize) -> usize {
        let n = self.tour.len();
        self.tour[(self.pos[a] + n - 1) % n]
    }

    /// Records the positions of `tour[range]` after it was rearranged.
    fn renumber(&mut self, from: usize, to: usize) {
        for p in from..=to {
            self.pos[self.tour[p]] = p;
        }
    }

    /// The 2-opt move on edges `i` and `j` (edge `k` joins `tour[k]` and the node after it):
    /// reverses `tour[i+1..=j]` (`i < j`).
    fn reverse(&mut self, i: usize, j: usize) {
        self.tour[i + 1..=j].reverse();
        self.renumber(i + 1, j);
    }
}

/// 2-opt and Or-opt from the nodes in `active` (and the nodes their moves touch) until no
/// move towards a neighbour improves; `tour[0]` (the start) stays in place.
pub fn improve(m: &DistanceMatrix, near: &Neighbours, tour: &mut [usize], active: &[usize]) {
    let n = tour.len();
    if n < 4 {
        return;
    }
    let mut pos = vec![0; m.size()];
    for (p, &a) in tour.iter().enumerate() {
        pos[a] = p;
    }
    let mut t = Positions { tour, pos };
    let mut queued = vec![false; m.size()];
    let mut queue: VecDeque<usize> = VecDeque::new();
    for &a in active {
        if !queued[a] {
            queued[a] = true;
            queue.push_back(a);
        }
    }
    let mut touched = Vec::with_capacity(8);
    while let Some(a) = queue.pop_front() {
        queued[a] = false;
        touched.clear();
        if two_opt(m, near, &mut t, a, &mut touched) || or_opt(m, near, &mut t, a, &mut touched) {
            touched.push(a);
            for &b in &touched {
                if !queued[b] {
                    queued[b] = true;
                    queue.push_back(b);
                }
            }
        }
    }
}

/// The first improving 2-opt move that joins `a` to one of its neighbours, applied; the nodes
/// whose edges changed go to `touched`.
fn two_opt(
    m: &DistanceMatrix,
    near: &Neighbours,
    t: &mut Positions,
    a: usize,
    touched: &mut Vec<usize>,
) -> bool {
    for forward in [true, false] {
        let b = if forward { t.succ(a) } else { t.pred(a) };
        let ab = m.get(a, b);
        for c in near.of(a) {
            let ac = m.get(a, c);
            // A move that shortens the tour makes one of its new edges shorter than the old
            // edge beside it; nearest first, the rest cannot do that at `a`.
            if ac >= ab - EPS {
                break;
            }
            let d = if forward { t.succ(c) } else { t.pred(c) };
            if c == b || d == a {
                continue;
            }
            let delta = ac + m.get(b, d) - ab - m.get(c, d);
            if delta < -EPS {
                // The edges (a, b) and (c, d) by their index: edge k starts at tour[k].
                let edge = |x: usize, y: usize| if forward { t.pos[x] } else { t.pos[y] };
                let (ea, ec) = (edge(a, b), edge(c, d));
                let (i, j) = (ea.min(ec), ea.max(ec));
                t.reverse(i, j);
                touched.extend([b, c, d]);
                return true;
            }
        }
    }
    false
}

/// The first improving Or-opt move of a run of 1–[`MAX_SEGMENT`] rooms that starts or ends
/// at `a`, to a place beside a neighbour of either end (either way round), applied; the nodes
/// whose edges changed go to `touched`.
fn or_opt(
    m: &DistanceMatrix,
    near: &Neighbours,
    t: &mut Positions,
    a: usize,
    touched: &mut Vec<usize>,
) -> bool {
    let n = t.tour.len();
    let pa = t.pos[a];
    for len in 1..=MAX_SEGMENT.min(n - 3) {
        for start in [Some(pa), pa.checked_sub(len - 1)] {
            // The run tour[i..i+len]; node 0 (position 0) never moves.
            let Some(i) = start.filter(|&i| i >= 1 && i + len <= n) else {
                continue;
            };
            if let Some(mv) = best_insertion(m, near, t, i, len) {
                let (p, nx) = (t.tour[i - 1], t.tour[(i + len) % n]);
                touched.extend([p, nx, t.tour[i], t.tour[i + len - 1]]);
                touched.extend([t.tour[mv.edge], t.tour[(mv.edge + 1) % n]]);
                move_run(t, i, len, mv);
                return true;
            }
            if len == 1 {
                break;
            }
        }
    }
    false
}

/// Where to put a run: after `tour[edge]` (before the node after it), reversed or not.
#[derive(Clone, Copy)]
struct Insertion {
    edge: usize,
    reversed: bool,
}

/// The best place beside a neighbour of either end of the run `tour[i..i+len]` that makes
/// the tour shorter, if any.
fn best_insertion(
    m: &DistanceMatrix,
    near: &Neighbours,
    t: &Positions,
    i: usize,
    len: usize,
) -> Option<Insertion> {
    let n = t.tour.len();
    let (s0, s1) = (t.tour[i], t.tour[i + len - 1]);
    let (p, nx) = (t.tour[i - 1], t.tour[(i + len) % n]);
    let gain = m.get(p, s0) + m.get(s1, nx) - m.get(p, nx);
    if gain <= EPS {
        return None;
    }
    // Edges i-1 ..= i+len-1 touch the run.
    let touches_run = |e: usize| e + 1 >= i && e < i + len;
    let mut best: Option<(f64, Insertion)> = None;
    for end in [s0, s1] {
        for c in near.of(end) {
            let pc = t.pos[c];
            if pc >= i && pc < i + len {
                continue;
            }
            for edge in [pc, (pc + n - 1) % n] {
                if touches_run(edge) {
                    continue;
                }
                let (u, v) = (t.tour[edge], t.tour[(edge + 1) % n]);
                let base = m.get(u, v);
                for reversed in [false, true] {
                    let (first, last) = if reversed { (s1, s0) } else { (s0, s1) };
                    let cost = m.get(u, first) + m.get(last, v) - base;
                    if cost < gain - EPS && best.is_none_or(|(c, _)| cost < c) {
                        best = Some((cost, Insertion { edge, reversed }));
                    }
                }
            }
        }
    }
    best.map(|(_, mv)| mv)
}

/// Moves the run `tour[i..i+len]` to `mv` by rotating the stretch between.
fn move_run(t: &mut Positions, i: usize, len: usize, mv: Insertion) {
    let k = mv.edge;
    let (from, to) = if k >= i + len {
        // Later in the tour: the stretch i..=k rotates the run to its end.
        t.tour[i..=k].rotate_left(len);
        (k + 1 - len, k)
    } else {
        // Earlier (k + 1 < i): the stretch k+1 .. i+len rotates the run to its front.
        t.tour[k + 1..i + len].rotate_right(len);
        (k + 1, k + len)
    };
    if mv.reversed {
        t.tour[from..=to].reverse();
    }
    let (lo, hi) = if k >= i + len {
        (i, k)
    } else {
        (k + 1, i + len - 1)
    };
    t.renumber(lo, hi);
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]

    use super::*;
    use crate::test_rng::Rng;

    fn random_matrix(n: usize, seed: u64) -> DistanceMatrix {
        let mut rng = Rng(seed);
        let pts: Vec<(f64, f64)> = (0..n)
            .map(|_| (rng.next() * 100.0, rng.next() * 100.0))
            .collect();
        DistanceMatrix::from_fn(n, |i, j| (pts[i].0 - pts[j].0).hypot(pts[i].1 - pts[j].1)).unwrap()
    }

    #[test]
    fn improving_keeps_a_permutation_with_the_start_first_and_never_lengthens() {
        for (n, seed) in [(5, 1), (8, 2), (40, 3), (200, 4)] {
            let m = random_matrix(n, seed);
            let near = Neighbours::new(&m);
            let mut tour: Vec<usize> = (0..n).collect();
            let before = m.tour_length(&tour[1..]);
            improve(&m, &near, &mut tour, &(0..n).collect::<Vec<_>>());
            let after = m.tour_length(&tour[1..]);
            assert_eq!(tour[0], 0);
            let mut sorted = tour.clone();
            sorted.sort_unstable();
            assert_eq!(sorted, (0..n).collect::<Vec<_>>());
            assert!(after <= before + 1e-9, "n {n}: {after} > {before}");
            if n >= 40 {
                // The identity order of random points is far from a good tour.
                assert!(after < 0.5 * before, "n {n}: {after} vs {before}");
            }
        }
    }

    #[test]
    fn neighbours_are_the_nearest_reachable_nodes_in_order() {
        let mut m = random_matrix(30, 9);
        // Node 29 unreachable from everyone.
        m = DistanceMatrix::from_fn(30, |i, j| {
            if (i == 29) != (j == 29) {
                f64::INFINITY
            } else {
                m.get(i, j)
            }
        })
        .unwrap();
        let near = Neighbours::new(&m);
        for a in 0..29 {
            let got: Vec<usize> = near.of(a).collect();
            let mut want: Vec<usize> = (0..29).filter(|&b| b != a).collect();
            want.sort_by(|&x, &y| m.get(a, x).total_cmp(&m.get(a, y)));
            want.truncate(NEIGHBOURS);
            assert_eq!(got, want);
        }
        assert_eq!(near.of(29).count(), 0);
    }
}
