//! The least-makespan split by dynamic programming over room subsets.
//!
//! For each robot, Held-Karp over subsets gives the shortest closed tour through every subset
//! of rooms (O(2ⁿ·n²) per robot); then robots are added one by one, each taking the subset of
//! the remaining rooms that minimises the larger of its time and the best makespan of the
//! others on the rest (O(3ⁿ) per robot). Equal makespans are broken by the smaller total time
//! (best effort: the makespan is exact, the total among equal makespans is not guaranteed
//! least).

use super::{EPS_S, FleetProblem};
use crate::tour::held_karp;

/// The largest number of rooms solved exactly: 3¹² subset pairs per robot, 2¹²·12 tour states.
pub const MAX_ROOMS: usize = 12;

/// Room orders per robot covering every room of `rooms` (room indices of `p`, each reachable
/// by some robot), with the least makespan; `None` above [`MAX_ROOMS`] rooms.
pub fn solve(p: &FleetProblem, rooms: &[usize]) -> Option<Vec<Vec<usize>>> {
    let n = rooms.len();
    if n > MAX_ROOMS {
        return None;
    }
    let full = (1usize << n) - 1;
    let times: Vec<Vec<f64>> = (0..p.robots()).map(|r| subset_times(p, r, rooms)).collect();
    // best[mask] = (makespan, total time) of the robots so far doing `mask`; share[r][mask] =
    // the rooms robot r takes when robots 0..=r do `mask`.
    let mut best: Vec<(f64, f64)> = times[0].iter().map(|&t| (t, t)).collect();
    let mut share = vec![vec![0usize; full + 1]; p.robots()];
    share[0] = (0..=full).collect();
    for r in 1..p.robots() {
        let mut next = vec![(f64::INFINITY, f64::INFINITY); full + 1];
        for mask in 0..=full {
            let mut mine = mask;
            loop {
                let (rest_span, rest_total) = best[mask ^ mine];
                let t = times[r][mine];
                let cand = (t.max(rest_span), t + rest_total);
                if better(cand, next[mask]) {
                    next[mask] = cand;
                    share[r][mask] = mine;
                }
                if mine == 0 {
                    break;
                }
                mine = (mine - 1) & mask;
            }
        }
        best = next;
    }
    let mut mask = full;
    let mut shares = vec![0usize; p.robots()];
    for r in (0..p.robots()).rev() {
        shares[r] = share[r][mask];
        mask ^= shares[r];
    }
    let orders = shares
        .iter()
        .enumerate()
        .map(|(r, &s)| {
            let mine: Vec<usize> = (0..n)
                .filter(|b| s & (1 << b) != 0)
                .map(|b| rooms[b])
                .collect();
            order(p, r, &mine)
        })
        .collect();
    Some(orders)
}

/// Lexicographically smaller (makespan, then total), beyond [`EPS_S`].
fn better(a: (f64, f64), b: (f64, f64)) -> bool {
    a.0 < b.0 - EPS_S || (a.0 <= b.0 + EPS_S && a.1 < b.1 - EPS_S)
}

/// The time robot `r` needs for every subset of `rooms` (by bit mask): the shortest closed tour
/// through it, plus its work; infinite where a room is out of reach.
fn subset_times(p: &FleetProblem, r: usize, rooms: &[usize]) -> Vec<f64> {
    let n = rooms.len();
    let full = (1usize << n) - 1;
    let node = |b: usize| p.node(rooms[b]);
    // path[mask * n + j]: shortest path from the start through `mask`, ending at room bit j.
    let mut path = vec![f64::INFINITY; (full + 1) * n];
    for j in 0..n {
        path[(1 << j) * n + j] = p.dist(r, node(j));
    }
    let mut times = vec![f64::INFINITY; full + 1];
    times[0] = 0.0;
    let mut work = vec![0.0; full + 1];
    for mask in 1..=full {
        let low = mask.trailing_zeros() as usize;
        work[mask] = work[mask & (mask - 1)] + p.work_s[rooms[low]];
        let mut closed = f64::INFINITY;
        for j in (0..n).filter(|j| mask & (1 << j) != 0) {
            let here = path[mask * n + j];
            if here.is_infinite() {
                continue;
            }
            closed = closed.min(here + p.dist(node(j), r));
            for next in (0..n).filter(|k| mask & (1 << k) == 0) {
                let to = (mask | (1 << next)) * n + next;
                path[to] = path[to].min(here + p.dist(node(j), node(next)));
            }
        }
        times[mask] = closed / p.speed_mps + work[mask];
    }
    times
}

/// The shortest visiting order of `rooms` for robot `r` (Held-Karp on their nodes).
fn order(p: &FleetProblem, r: usize, rooms: &[usize]) -> Vec<usize> {
    if rooms.len() < 2 {
        return rooms.to_vec();
    }
    let mut keep = Vec::with_capacity(rooms.len() + 1);
    keep.push(r);
    keep.extend(rooms.iter().map(|&room| p.node(room)));
    match held_karp::solve(&p.matrix.select(&keep)) {
        Ok(t) => t.order.iter().map(|&k| rooms[k - 1]).collect(),
        // Cannot happen (MAX_ROOMS < held_karp::MAX_ROOMS); the given order is still valid.
        Err(_) => rooms.to_vec(),
    }
}
