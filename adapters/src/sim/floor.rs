//! Where the robot can be: the inflated map (cells whose centre keeps the robot's footprint off
//! every obstacle), the part of it connected to the start, and the floor that part lets the
//! robot's footprint cover (what coverage is measured against).

use roomtour_robot::Pose2D;
use roomtour_robot::grid::distance::{
    SQUARED_EXACT_CELLS, SQUARED_SATURATED, distance_to_predicate, squared_distances,
};
use roomtour_robot::grid::{BitSet, OccupancyGrid};

/// Cells where the robot's centre may be: free and at least `radius_m` from anything that is
/// not free (the map inflated by the robot radius).
pub(crate) fn passable_mask(grid: &OccupancyGrid, radius_m: f64) -> BitSet {
    let radius_cells = (radius_m / grid.resolution()) as f32;
    let cells = grid.cells();
    let near = within(
        grid.width(),
        grid.height(),
        |i| !cells[i].is_free(),
        radius_cells,
        true,
    );
    cells
        .iter()
        .enumerate()
        .map(|(i, c)| c.is_free() && !near.get(i))
        .collect()
}

/// Bit `i`: cell `i` is at most `limit` cells (with `strict`, less than `limit`) from the
/// nearest target cell. Uses the two-byte squared transform when `limit` lies in its exact
/// range (a quarter of the `f32` transform's memory), else the `f32` one; same answers.
pub(crate) fn within(
    width: usize,
    height: usize,
    is_target: impl Fn(usize) -> bool,
    limit: f32,
    strict: bool,
) -> BitSet {
    let inside = |d: f32| if strict { d < limit } else { d <= limit };
    if f64::from(limit) < SQUARED_EXACT_CELLS {
        squared_distances(width, height, is_target)
            .into_iter()
            .map(|q| q < SQUARED_SATURATED && inside((f64::from(q)).sqrt() as f32))
            .collect()
    } else {
        distance_to_predicate(width, height, |c, r| is_target(r * width + c))
            .values()
            .iter()
            .map(|&d| inside(d))
            .collect()
    }
}

/// Cells for which `passable` (by cell index) holds connected to `start` (none if `start` is
/// not passable), by the planner's moves. A flood fill over the 4 straight moves finds exactly these: a diagonal move
/// is legal only when both straight cells beside it are passable, so it can always be replaced
/// by two straight ones.
pub(crate) fn reachable_from(
    width: usize,
    height: usize,
    passable: impl Fn(usize) -> bool,
    start: (usize, usize),
) -> BitSet {
    let mut reached = BitSet::new(width * height);
    if start.0 >= width || start.1 >= height {
        return reached;
    }
    let first = start.1 * width + start.0;
    if !passable(first) {
        return reached;
    }
    reached.insert(first);
    let mut stack = vec![first];
    while let Some(i) = stack.pop() {
        let (c, r) = (i % width, i / width);
        let neighbours = [
            (c > 0).then(|| i - 1),
            (c + 1 < width).then(|| i + 1),
            (r > 0).then(|| i - width),
            (r + 1 < height).then(|| i + width),
        ];
        for j in neighbours.into_iter().flatten() {
            if passable(j) && reached.insert(j) {
                stack.push(j);
            }
        }
    }
    reached
}

/// Free cells the footprint of a robot whose centre visits `reachable` cells can cover: free
/// cells within `radius_m` (plus half a cell) of a reachable cell.
pub(crate) fn reachable_floor(grid: &OccupancyGrid, reachable: &BitSet, radius_m: f64) -> BitSet {
    let limit = (radius_m / grid.resolution()) as f32 + 0.5;
    let near = within(
        grid.width(),
        grid.height(),
        |i| reachable.get(i),
        limit,
        false,
    );
    grid.cells()
        .iter()
        .enumerate()
        .map(|(i, c)| c.is_free() && near.get(i))
        .collect()
}

/// The passable cell of the largest 4-connected passable region nearest to the grid centre
/// (the first such region in image order when several are as large). Holds two bitsets (an
/// eighth of a byte per cell each) rather than a label per cell.
pub(crate) fn default_start(grid: &OccupancyGrid, passable: &BitSet) -> Option<(usize, usize)> {
    let (w, h) = (grid.width(), grid.height());
    let mut seen = BitSet::new(passable.len());
    let mut best: Option<(usize, usize)> = None;
    let mut stack = Vec::new();
    for seed in 0..passable.len() {
        if !passable.get(seed) || !seen.insert(seed) {
            continue;
        }
        let mut size = 0usize;
        stack.push(seed);
        while let Some(i) = stack.pop() {
            size += 1;
            let (c, r) = (i % w, i / w);
            let neighbours = [
                (c > 0).then(|| i - 1),
                (c + 1 < w).then(|| i + 1),
                (r > 0).then(|| i - w),
                (r + 1 < h).then(|| i + w),
            ];
            for j in neighbours.into_iter().flatten() {
                if passable.get(j) && seen.insert(j) {
                    stack.push(j);
                }
            }
        }
        if best.is_none_or(|(_, s)| size > s) {
            best = Some((seed, size));
        }
    }
    let (seed, _) = best?;
    drop(seen);
    let region = reachable_from(w, h, |i| passable.get(i), (seed % w, seed / w));
    let (cc, cr) = (w as f64 / 2.0, h as f64 / 2.0);
    (0..passable.len())
        .filter(|&i| region.get(i))
        .map(|i| (i % w, i / w))
        .min_by(|a, b| {
            let da = (a.0 as f64 + 0.5 - cc).powi(2) + (a.1 as f64 + 0.5 - cr).powi(2);
            let db = (b.0 as f64 + 0.5 - cc).powi(2) + (b.1 as f64 + 0.5 - cr).powi(2);
            da.total_cmp(&db)
        })
}

/// The passable cell nearest to `from` by a breadth-first walk over free cells, at most
/// `max_steps` cells away: how a robot standing in the inflated zone (or on a cell that just
/// became blocked) gets back to where it may plan from. Returns the walk, `from` first.
/// `passable(i)` says whether cell index `i` is passable.
pub(crate) fn escape_route(
    grid: &OccupancyGrid,
    passable: impl Fn(usize) -> bool,
    from: (usize, usize),
    max_steps: usize,
) -> Option<Vec<(usize, usize)>> {
    let (w, h) = (grid.width(), grid.height());
    let start = from.1 * w + from.0;
    if passable(start) {
        return Some(vec![from]);
    }
    let mut parent = std::collections::HashMap::new();
    let mut frontier = vec![start];
    parent.insert(start, usize::MAX);
    for _ in 0..max_steps {
        let mut next = Vec::new();
        for &i in &frontier {
            let (c, r) = (i % w, i / w);
            let neighbours = [
                (c > 0).then(|| i - 1),
                (c + 1 < w).then(|| i + 1),
                (r > 0).then(|| i - w),
                (r + 1 < h).then(|| i + w),
            ];
            for j in neighbours.into_iter().flatten() {
                if parent.contains_key(&j) || !grid.cells()[j].is_free() {
                    continue;
                }
                parent.insert(j, i);
                if passable(j) {
                    let mut route = vec![(j % w, j / w)];
                    let mut k = i;
                    while k != usize::MAX {
                        route.push((k % w, k / w));
                        k = parent.get(&k).copied().unwrap_or(usize::MAX);
                    }
                    route.reverse();
                    return Some(route);
                }
                next.push(j);
            }
        }
        if next.is_empty() {
            return None;
        }
        frontier = next;
    }
    None
}

/// Where the robot starts and what floor it can reach from there.
pub(crate) struct Floor {
    /// The start pose.
    pub(crate) start: Pose2D,
    /// Free cells the robot's footprint can cover (image order).
    pub(crate) floor: BitSet,
    /// Where the robot's centre may be on the static map ([`passable_mask`]).
    pub(crate) passable: BitSet,
}

impl Floor {
    /// The floor reachable from `start` (or, without one, from the free spot nearest the map
    /// centre); `None` when no start is given and the map has no passable cell.
    pub(crate) fn compute(
        map: &OccupancyGrid,
        start: Option<Pose2D>,
        radius_m: f64,
    ) -> Option<Self> {
        let passable = passable_mask(map, radius_m);
        let (start, start_cell) = match start {
            Some(p) => (p, map.cell_at(p.x, p.y)),
            None => {
                let cell = default_start(map, &passable)?;
                let (x, y) = map.cell_center(cell.0, cell.1);
                (Pose2D::new(x, y, 0.0), Some(cell))
            }
        };
        let max_steps = (4.0 * radius_m / map.resolution()).ceil() as usize + 4;
        let entry = start_cell
            .and_then(|cell| escape_route(map, |i| passable.get(i), cell, max_steps))
            .and_then(|route| route.last().copied());
        let reachable = match entry {
            Some(cell) => reachable_from(map.width(), map.height(), |i| passable.get(i), cell),
            None => BitSet::new(passable.len()),
        };
        let floor = reachable_floor(map, &reachable, radius_m);
        Some(Self {
            start,
            floor,
            passable,
        })
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]

    use super::*;
    use roomtour_robot::grid::path::{PassFn, dijkstra};

    #[test]
    fn flood_fill_reaches_what_the_planner_reaches() {
        // Random masks, with diagonal-only contacts (which the planner may not cross).
        for seed in 1..40u64 {
            let (w, h) = (23, 17);
            let mut s = seed;
            let cells: Vec<bool> = (0..w * h)
                .map(|_| {
                    s ^= s << 13;
                    s ^= s >> 7;
                    s ^= s << 17;
                    s % 100 >= 35
                })
                .collect();
            let passable = BitSet::from_bools(&cells);
            let start = (0..w * h).find(|&i| cells[i]).unwrap();
            let start = (start % w, start / w);
            let flood = reachable_from(w, h, |i| passable.get(i), start);
            let tree = dijkstra(&PassFn::new(w, h, |c, r| cells[r * w + c]), start).unwrap();
            for i in 0..w * h {
                assert_eq!(
                    flood.get(i),
                    tree.distance(i % w, i / w).is_some(),
                    "seed {seed} cell {i}"
                );
            }
        }
    }
}
