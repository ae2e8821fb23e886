//! The exact shortest closed tour by Held-Karp dynamic programming: O(2ⁿ·n²) time and
//! O(2ⁿ·n) memory for n rooms, so it is used up to [`MAX_ROOMS`] (13 rooms: 0.1 M states).

use super::matrix::DistanceMatrix;
use super::{Tour, TourError};

/// The largest number of rooms (nodes besides the start) this solver accepts; 2¹⁶·16 states
/// of 9 bytes is 9 MB.
pub const MAX_ROOMS: usize = 16;

/// The shortest closed tour from node 0 through every other node of `m` and back. Works for
/// asymmetric matrices too; with infinite entries the result may be infinite.
pub fn solve(m: &DistanceMatrix) -> Result<Tour, TourError> {
    let k = m.size().saturating_sub(1);
    if k > MAX_ROOMS {
        return Err(TourError::TooManyForExact {
            rooms: k,
            max: MAX_ROOMS,
        });
    }
    if k == 0 {
        return Ok(Tour {
            order: Vec::new(),
            length: 0.0,
        });
    }
    let full = (1usize << k) - 1;
    // best[mask * k + j]: shortest path from the start through the rooms of `mask`, ending at
    // room j (node j + 1), j in mask.
    let mut best = vec![f64::INFINITY; (full + 1) * k];
    let mut parent = vec![u8::MAX; (full + 1) * k];
    for j in 0..k {
        best[(1 << j) * k + j] = m.get(0, j + 1);
    }
    for mask in 1..=full {
        for j in 0..k {
            if mask & (1 << j) == 0 {
                continue;
            }
            let here = best[mask * k + j];
            if here.is_infinite() && mask != (1 << j) {
                continue;
            }
            for next in 0..k {
                if mask & (1 << next) != 0 {
                    continue;
                }
                let to = mask | (1 << next);
                let cand = here + m.get(j + 1, next + 1);
                if cand < best[to * k + next] {
                    best[to * k + next] = cand;
                    parent[to * k + next] = j as u8;
                }
            }
        }
    }
    let (mut last, mut length) = (0, f64::INFINITY);
    for j in 0..k {
        let total = best[full * k + j] + m.get(j + 1, 0);
        if total < length {
            (last, length) = (j, total);
        }
    }
    // Walk the parents back from the last room.
    let mut order = Vec::with_capacity(k);
    let mut mask = full;
    let mut j = last;
    loop {
        order.push(j + 1);
        let p = parent[mask * k + j];
        mask &= !(1 << j);
        if p == u8::MAX || mask == 0 {
            break;
        }
        j = p as usize;
    }
    order.reverse();
    if order.len() != k {
        // Only when every tour is infinite: any order is as good.
        order = (1..=k).collect();
    }
    let length = m.tour_length(&order);
    Ok(Tour { order, length })
}
