//! The split for many rooms: an auction, then moves between robots.
//!
//! 1. **Auction**: while rooms are left, every robot bids for every room the time its tour
//!    would grow by with the room inserted at the cheapest place; the (room, robot) pair with
//!    the earliest resulting finish wins (ties: the smaller growth, then the lower indices).
//! 2. **Moves**: relocate one room to another robot, or exchange two rooms between the latest
//!    robot and another, whichever lowers (makespan, total time) most; repeated until no move
//!    helps.
//! 3. **Orders**: each robot's rooms are re-ordered by [`crate::tour::solve`] (exact up to
//!    [`TOUR_EXACT_LIMIT`] rooms), and 2–3 repeat while that changes anything, at most
//!    [`ROUNDS`] times.
//!
//! Everything is deterministic: the same problem gives the same split.

use super::{EPS_S, FleetProblem};
use crate::tour;

/// Each robot's order is exact (Held-Karp) up to this many rooms, as single-robot tours are.
pub const TOUR_EXACT_LIMIT: usize = 13;

/// At most this many rounds of moves and re-ordering.
pub const ROUNDS: usize = 4;

/// Exchanges are tried only below this many rooms (they cost rooms² insertions per move).
pub const EXCHANGE_LIMIT: usize = 300;

/// Room orders per robot covering every room of `rooms` (each reachable by some robot).
pub fn solve(p: &FleetProblem, rooms: &[usize]) -> Vec<Vec<usize>> {
    let mut tours = auction(p, rooms);
    for _ in 0..ROUNDS {
        improve(p, &mut tours);
        if !reorder(p, &mut tours) {
            break;
        }
    }
    tours
}

/// Where `room` goes cheapest in robot `r`'s `tour`: (added time in s, insertion index);
/// `None` when the robot cannot reach it.
fn best_insertion(p: &FleetProblem, r: usize, tour: &[usize], room: usize) -> Option<(f64, usize)> {
    if !p.reaches(r, room) {
        return None;
    }
    let x = p.node(room);
    let node = |i: usize| {
        if i == 0 || i > tour.len() {
            r
        } else {
            p.node(tour[i - 1])
        }
    };
    let mut best: Option<(f64, usize)> = None;
    for pos in 0..=tour.len() {
        let (a, b) = (node(pos), node(pos + 1));
        let added = p.dist(a, x) + p.dist(x, b) - p.dist(a, b);
        if best.is_none_or(|(d, _)| added < d - 1e-12) {
            best = Some((added, pos));
        }
    }
    best.map(|(d, pos)| (d / p.speed_mps + p.work_s[room], pos))
}

/// The time saved by taking the room at `pos` out of robot `r`'s `tour` (s).
fn removal_saving(p: &FleetProblem, r: usize, tour: &[usize], pos: usize) -> f64 {
    let node = |i: isize| {
        if i < 0 || i as usize >= tour.len() {
            r
        } else {
            p.node(tour[i as usize])
        }
    };
    let i = pos as isize;
    let (a, x, b) = (node(i - 1), node(i), node(i + 1));
    (p.dist(a, x) + p.dist(x, b) - p.dist(a, b)) / p.speed_mps + p.work_s[tour[pos]]
}

/// Step 1: the auction.
fn auction(p: &FleetProblem, rooms: &[usize]) -> Vec<Vec<usize>> {
    let k = p.robots();
    let mut tours: Vec<Vec<usize>> = vec![Vec::new(); k];
    let mut finish = vec![0.0f64; k];
    let mut left: Vec<usize> = rooms.to_vec();
    // bids[i * k + r]: robot r's bid for left[i], kept up to date for the robot that changed.
    let mut bids: Vec<Option<(f64, usize)>> = left
        .iter()
        .flat_map(|&room| (0..k).map(move |r| (room, r)))
        .map(|(room, r)| best_insertion(p, r, &[], room))
        .collect();
    while !left.is_empty() {
        let mut win: Option<(f64, f64, usize, usize)> = None; // (finish, growth, i, r)
        for i in 0..left.len() {
            for r in 0..k {
                let Some((growth, _)) = bids[i * k + r] else {
                    continue;
                };
                let f = finish[r] + growth;
                let better = win.is_none_or(|(wf, wg, _, _)| {
                    f < wf - EPS_S || (f <= wf + EPS_S && growth < wg - EPS_S)
                });
                if better {
                    win = Some((f, growth, i, r));
                }
            }
        }
        // Every left room is reachable by some robot, so there is a winner.
        let Some((f, _, i, r)) = win else { break };
        let (_, pos) = bids[i * k + r].unwrap_or((0.0, tours[r].len()));
        tours[r].insert(pos, left[i]);
        finish[r] = f;
        left.remove(i);
        bids.drain(i * k..(i + 1) * k);
        for (j, &room) in left.iter().enumerate() {
            bids[j * k + r] = best_insertion(p, r, &tours[r], room);
        }
    }
    tours
}

/// (makespan, total) of `finish`.
fn key(finish: &[f64]) -> (f64, f64) {
    (
        finish.iter().copied().fold(0.0, f64::max),
        finish.iter().sum(),
    )
}

/// Lexicographically smaller beyond [`EPS_S`].
fn better(a: (f64, f64), b: (f64, f64)) -> bool {
    a.0 < b.0 - EPS_S || (a.0 <= b.0 + EPS_S && a.1 < b.1 - EPS_S)
}

/// The finish times of `tours`.
fn finishes(p: &FleetProblem, tours: &[Vec<usize>]) -> Vec<f64> {
    tours
        .iter()
        .enumerate()
        .map(|(r, t)| if t.is_empty() { 0.0 } else { p.finish_s(r, t) })
        .collect()
}

/// A move between robots.
enum Move {
    /// Room at `pos` of robot `from` to robot `to` at `at`.
    Relocate {
        from: usize,
        pos: usize,
        to: usize,
        at: usize,
    },
    /// Room at `pa` of robot `a` and room at `pb` of robot `b` change robots.
    Exchange {
        a: usize,
        pa: usize,
        b: usize,
        pb: usize,
    },
}

/// Step 2: the best move while one helps.
fn improve(p: &FleetProblem, tours: &mut [Vec<usize>]) {
    let k = tours.len();
    let rooms: usize = tours.iter().map(Vec::len).sum();
    // Each applied move lowers the key, so this bound is only a guard.
    for _ in 0..rooms.saturating_mul(k).saturating_mul(4).max(16) {
        let finish = finishes(p, tours);
        let now = key(&finish);
        let mut best: Option<((f64, f64), Move)> = None;
        let consider = |cand: (f64, f64), m: Move, best: &mut Option<((f64, f64), Move)>| {
            if better(cand, now) && best.as_ref().is_none_or(|(b, _)| better(cand, *b)) {
                *best = Some((cand, m));
            }
        };
        let mut trial = finish.clone();
        for from in 0..k {
            for pos in 0..tours[from].len() {
                let room = tours[from][pos];
                let saved = removal_saving(p, from, &tours[from], pos);
                for to in (0..k).filter(|&to| to != from) {
                    let Some((added, at)) = best_insertion(p, to, &tours[to], room) else {
                        continue;
                    };
                    trial[from] = finish[from] - saved;
                    trial[to] = finish[to] + added;
                    consider(key(&trial), Move::Relocate { from, pos, to, at }, &mut best);
                    trial[from] = finish[from];
                    trial[to] = finish[to];
                }
            }
        }
        if rooms <= EXCHANGE_LIMIT {
            let late = (0..k).fold(0, |m, r| if finish[r] > finish[m] { r } else { m });
            for pa in 0..tours[late].len() {
                let mut without_a = tours[late].clone();
                let room_a = without_a.remove(pa);
                for b in (0..k).filter(|&b| b != late) {
                    for pb in 0..tours[b].len() {
                        let mut without_b = tours[b].clone();
                        let room_b = without_b.remove(pb);
                        let (Some((add_b, _)), Some((add_a, _))) = (
                            best_insertion(p, late, &without_a, room_b),
                            best_insertion(p, b, &without_b, room_a),
                        ) else {
                            continue;
                        };
                        trial[late] = time_of(p, late, &without_a) + add_b;
                        trial[b] = time_of(p, b, &without_b) + add_a;
                        consider(
                            key(&trial),
                            Move::Exchange { a: late, pa, b, pb },
                            &mut best,
                        );
                        trial[late] = finish[late];
                        trial[b] = finish[b];
                    }
                }
            }
        }
        let Some((_, m)) = best else { return };
        match m {
            Move::Relocate { from, pos, to, at } => {
                let room = tours[from].remove(pos);
                tours[to].insert(at, room);
            }
            Move::Exchange { a, pa, b, pb } => {
                let room_a = tours[a].remove(pa);
                let room_b = tours[b].remove(pb);
                for (r, room) in [(a, room_b), (b, room_a)] {
                    let at =
                        best_insertion(p, r, &tours[r], room).map_or(tours[r].len(), |(_, at)| at);
                    tours[r].insert(at, room);
                }
            }
        }
    }
}

/// The time of robot `r`'s tour (0 when empty).
fn time_of(p: &FleetProblem, r: usize, tour: &[usize]) -> f64 {
    if tour.is_empty() {
        0.0
    } else {
        p.finish_s(r, tour)
    }
}

/// Step 3: re-orders each robot's rooms by the single-robot tour solver; whether any tour got
/// shorter.
fn reorder(p: &FleetProblem, tours: &mut [Vec<usize>]) -> bool {
    let mut changed = false;
    for (r, tour) in tours.iter_mut().enumerate() {
        if tour.len() < 3 {
            continue;
        }
        let mut keep = Vec::with_capacity(tour.len() + 1);
        keep.push(r);
        keep.extend(tour.iter().map(|&room| p.node(room)));
        let (t, _) = tour::solve(&p.matrix.select(&keep), TOUR_EXACT_LIMIT);
        if t.length < p.travel_m(r, tour) - 1e-9 {
            *tour = t.order.iter().map(|&i| tour[i - 1]).collect();
            changed = true;
        }
    }
    changed
}
