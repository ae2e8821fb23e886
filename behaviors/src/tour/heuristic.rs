//! A heuristic closed tour for many rooms: nearest neighbour from several first rooms, each
//! improved by 2-opt and Or-opt (moving runs of 1–3 rooms, either way round) until neither
//! finds a shorter tour; then the best is kicked up to [`KICKS`] times (a random double bridge,
//! which 2-opt and Or-opt cannot undo in one move) and improved again, keeping any better
//! tour (iterated local search, deterministic). Assumes a symmetric matrix (path lengths are).
//!
//! Up to [`NEIGHBOUR_SEARCH_MIN_NODES`] nodes the local search tries every pair in sweeps;
//! from there on it is [`super::neighbour_search`] (moves towards each node's nearest nodes,
//! only around the nodes a kick or a move touched), whose cost per kick does not grow with
//! the square of the rooms.

use super::Tour;
use super::matrix::DistanceMatrix;
use super::neighbour_search::{self, Neighbours};

/// From this many nodes (start included) on, the local search is
/// [`neighbour_search::improve`]: below it the full sweeps cost little (the 131-room
/// building's tour well under a second) and keep the tours they always gave.
pub const NEIGHBOUR_SEARCH_MIN_NODES: usize = 200;

/// How many different first rooms the nearest-neighbour construction is started from (all of
/// them when there are fewer rooms).
pub const STARTS: usize = 24;

/// At most this many double-bridge kicks of the best tour…
pub const KICKS: usize = 1000;

/// … stopping after this many in a row that found nothing shorter.
pub const STALL: usize = 300;

/// Improvements smaller than this (m) are not taken, so the local search always ends.
const EPS: f64 = 1e-9;

/// A short closed tour from node 0 through every other node of `m` and back.
pub fn solve(m: &DistanceMatrix) -> Tour {
    solve_with(m, &LocalSearch::for_matrix(m))
}

/// [`solve`] with the local search `search`.
fn solve_with(m: &DistanceMatrix, search: &LocalSearch) -> Tour {
    let n = m.size();
    let mut firsts: Vec<usize> = (1..n).collect();
    firsts.sort_by(|&a, &b| m.get(0, a).total_cmp(&m.get(0, b)));
    firsts.truncate(STARTS);
    let mut best: Option<(Vec<usize>, f64)> = None;
    for first in firsts {
        let mut tour = nearest_neighbour(m, first);
        search.improve(m, &mut tour, None);
        let length = m.tour_length(&tour[1..]);
        if best.as_ref().is_none_or(|b| length < b.1 - EPS) {
            best = Some((tour, length));
        }
    }
    let Some((mut tour, mut length)) = best else {
        // No rooms: the empty tour.
        return Tour {
            order: Vec::new(),
            length: 0.0,
        };
    };
    if tour.len() >= 4 {
        let mut rng = SplitMix(0x5EED ^ tour.len() as u64);
        let mut stall = 0;
        for _ in 0..KICKS {
            let (mut t, ends) = double_bridge(&tour, &mut rng);
            search.improve(m, &mut t, Some(&ends));
            let l = m.tour_length(&t[1..]);
            if l < length - EPS {
                (tour, length) = (t, l);
                stall = 0;
            } else {
                stall += 1;
                if stall >= STALL {
                    break;
                }
            }
        }
    }
    Tour {
        order: tour[1..].to_vec(),
        length,
    }
}

/// The local search of a tour on one matrix.
enum LocalSearch {
    /// Sweeps over all pairs ([`improve`]).
    Full,
    /// Moves towards the nearest nodes ([`neighbour_search::improve`]).
    Neighbours(Neighbours),
}

impl LocalSearch {
    fn for_matrix(m: &DistanceMatrix) -> Self {
        if m.size() >= NEIGHBOUR_SEARCH_MIN_NODES {
            Self::Neighbours(Neighbours::new(m))
        } else {
            Self::Full
        }
    }

    /// Improves `tour`; `touched`: the only nodes whose edges changed since it was last
    /// improved (`None`: a new tour).
    fn improve(&self, m: &DistanceMatrix, tour: &mut Vec<usize>, touched: Option<&[usize]>) {
        match self {
            Self::Full => improve(m, tour),
            Self::Neighbours(near) => {
                let all: Vec<usize>;
                let active = match touched {
                    Some(t) => t,
                    None => {
                        all = tour.clone();
                        &all
                    }
                };
                neighbour_search::improve(m, near, tour, active);
            }
        }
    }
}

/// A small deterministic generator for the kicks (SplitMix64).
struct SplitMix(u64);

impl SplitMix {
    /// A number in `0..n` (`n > 0`).
    fn below(&mut self, n: usize) -> usize {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) % n as u64) as usize
    }
}

/// `tour` cut at three random places with the two middle segments swapped:
/// `[..a] [b..c] [a..b] [c..]`; node 0 stays first. Needs at least 4 nodes. Also the nodes
/// on either side of the cuts (whose edges changed).
fn double_bridge(tour: &[usize], rng: &mut SplitMix) -> (Vec<usize>, [usize; 6]) {
    let n = tour.len();
    let mut cuts = [
        1 + rng.below(n - 1),
        1 + rng.below(n - 1),
        1 + rng.below(n - 1),
    ];
    cuts.sort_unstable();
    let [a, b, c] = cuts;
    let mut out = Vec::with_capacity(n);
    out.extend_from_slice(&tour[..a]);
    out.extend_from_slice(&tour[b..c]);
    out.extend_from_slice(&tour[a..b]);
    out.extend_from_slice(&tour[c..]);
    let ends = [
        tour[a - 1],
        tour[a],
        tour[b - 1],
        tour[b],
        tour[c - 1],
        tour[c],
    ];
    (out, ends)
}

/// The nearest-neighbour tour `[0, first, …]`.
fn nearest_neighbour(m: &DistanceMatrix, first: usize) -> Vec<usize> {
    let n = m.size();
    let mut visited = vec![false; n];
    let mut tour = vec![0, first];
    visited[0] = true;
    visited[first] = true;
    let mut at = first;
    for _ in 2..n {
        let next = (0..n)
            .filter(|&j| !visited[j])
            .min_by(|&a, &b| m.get(at, a).total_cmp(&m.get(at, b)));
        let Some(next) = next else { break };
        visited[next] = true;
        tour.push(next);
        at = next;
    }
    tour
}

/// 2-opt and Or-opt until neither improves; `tour[0]` (the start) stays in place.
fn improve(m: &DistanceMatrix, tour: &mut Vec<usize>) {
    while two_opt(m, tour) | or_opt(m, tour) {}
}

/// One sweep of 2-opt moves (reverse `tour[i+1..=j]`); whether anything improved.
fn two_opt(m: &DistanceMatrix, tour: &mut [usize]) -> bool {
    let n = tour.len();
    let mut improved = false;
    for i in 0..n.saturating_sub(2) {
        for j in i + 2..n {
            let (a, b) = (tour[i], tour[i + 1]);
            let (c, d) = (tour[j], tour[(j + 1) % n]);
            if d == a {
                continue;
            }
            let delta = m.get(a, c) + m.get(b, d) - m.get(a, b) - m.get(c, d);
            if delta < -EPS {
                tour[i + 1..=j].reverse();
                improved = true;
            }
        }
    }
    improved
}

/// One sweep of Or-opt moves; whether anything improved.
fn or_opt(m: &DistanceMatrix, tour: &mut Vec<usize>) -> bool {
    let mut improved = false;
    for len in 1..=3 {
        let mut i = 1;
        while i + len <= tour.len() {
            if let Some(t) = best_move(m, tour, i, len) {
                *tour = t;
                improved = true;
            }
            i += 1;
        }
    }
    improved
}

/// The tour with `tour[i..i+len]` moved to its best other place (possibly reversed), if that
/// is shorter.
fn best_move(m: &DistanceMatrix, tour: &[usize], i: usize, len: usize) -> Option<Vec<usize>> {
    let n = tour.len();
    if len + 1 >= n {
        return None;
    }
    let prev = tour[i - 1];
    let next = tour[(i + len) % n];
    let (s0, s1) = (tour[i], tour[i + len - 1]);
    let gain = m.get(prev, s0) + m.get(s1, next) - m.get(prev, next);
    let rest: Vec<usize> = tour[..i].iter().chain(&tour[i + len..]).copied().collect();
    let mut best: Option<(f64, usize, bool)> = None;
    for k in 0..rest.len() {
        let (a, b) = (rest[k], rest[(k + 1) % rest.len()]);
        if a == prev && b == next {
            continue;
        }
        let base = m.get(a, b);
        for reversed in [false, true] {
            let (first, last) = if reversed { (s1, s0) } else { (s0, s1) };
            let cost = m.get(a, first) + m.get(last, b) - base;
            if cost < gain - EPS && best.is_none_or(|(c, _, _)| cost < c) {
                best = Some((cost, k, reversed));
            }
        }
    }
    let (_, k, reversed) = best?;
    let mut seg: Vec<usize> = tour[i..i + len].to_vec();
    if reversed {
        seg.reverse();
    }
    let mut out = Vec::with_capacity(n);
    out.extend_from_slice(&rest[..=k]);
    out.extend(seg);
    out.extend_from_slice(&rest[k + 1..]);
    Some(out)
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]

    use super::*;
    use crate::test_rng::Rng;

    #[test]
    fn the_neighbour_search_is_about_as_short_as_the_full_sweeps() {
        // Uniform points and points in rows of offices along corridors.
        for layout in 0..2 {
            let mut rng = Rng(40 + layout);
            let pts: Vec<(f64, f64)> = (0..NEIGHBOUR_SEARCH_MIN_NODES)
                .map(|k| match layout {
                    0 => (rng.next() * 100.0, rng.next() * 100.0),
                    _ => ((k % 40) as f64 * 3.0, (k / 40) as f64 * 12.0 + rng.next()),
                })
                .collect();
            let m = DistanceMatrix::from_fn(pts.len(), |i, j| {
                (pts[i].0 - pts[j].0).hypot(pts[i].1 - pts[j].1)
            })
            .unwrap();
            let full = solve_with(&m, &LocalSearch::Full);
            let near = solve(&m);
            let mut order = near.order.clone();
            order.sort_unstable();
            assert_eq!(order, (1..pts.len()).collect::<Vec<_>>());
            assert!((m.tour_length(&near.order) - near.length).abs() < 1e-6);
            assert!(
                near.length <= full.length * 1.02,
                "layout {layout}: neighbour search {} against full sweeps {}",
                near.length,
                full.length
            );
        }
    }
}
