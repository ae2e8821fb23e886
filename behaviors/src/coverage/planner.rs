//! Viewpoints that see a room's floor: candidate robot positions on the room's reachable cells
//! (one per block of `candidate_step_m`, the one farthest from obstacles), what each sees when
//! the robot turns on the spot (one set of floor cells per candidate, a sparse bitset), a
//! lazy-greedy set cover weighted by travel cost, the turns each chosen viewpoint needs, and the
//! cheapest visiting order (nearest neighbour, then 2-opt, on path lengths over a graph of the
//! candidates).

use std::cmp::Ordering;
use std::collections::BinaryHeap;
use std::f64::consts::{PI, TAU};
use std::sync::{Arc, OnceLock};

use roomtour_robot::grid::OccupancyGrid;
use roomtour_robot::{CameraModel, Pose2D};

use super::CoverageError;
use super::area::{OPEN, RoomArea, neighbours};
use super::bits::{BitSet, SparseBits};
use super::rays::ViewRays;
use crate::inflation::InflatedMap;

/// The largest turn (rad) between two headings of one sweep: below π, so that the robot, which
/// turns the short way, turns the way the sweep goes. Steps are also kept within the field of
/// view, so that a robot observed only at its goals leaves no gap.
const MAX_SWEEP_STEP: f64 = 2.0 * PI / 3.0;
/// The floor within this distance (m) of a viewpoint counts as seen once it is chosen: the
/// camera looks at it while the robot drives up (a camera never sees the floor under itself).
const APPROACH_SEEN_M: f64 = 0.35;
/// Most improving passes of 2-opt over the visiting order.
const MAX_TWO_OPT_PASSES: usize = 50;
/// About the most candidate positions one room gets: a room with more blocks of
/// `candidate_step_m` than this gets larger blocks (what each candidate sees is most of the
/// planning time).
const MAX_CANDIDATES: usize = 300;

/// How viewpoints are chosen.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CoverageOptions {
    /// Side of the blocks of which each holds one candidate position, m (larger in rooms that
    /// would get more than about 300 candidates).
    pub candidate_step_m: f64,
    /// Headings per full turn the visibility of a candidate is computed for.
    pub sectors: usize,
    /// What one viewpoint costs besides driving there (stopping, turning), in metres of travel.
    pub stop_cost_m: f64,
    /// Weight of the path length from where the robot entered in a candidate's cost.
    pub travel_weight: f64,
    /// Least floor area (m²) a viewpoint (and a heading of its sweep) must newly see.
    pub min_gain_m2: f64,
    /// Most viewpoints in one room.
    pub max_viewpoints: usize,
}

impl Default for CoverageOptions {
    fn default() -> Self {
        Self {
            candidate_step_m: 0.4,
            sectors: 8,
            stop_cost_m: 2.0,
            travel_weight: 0.1,
            min_gain_m2: 0.05,
            max_viewpoints: 200,
        }
    }
}

impl CoverageOptions {
    /// Checks the options; the error names the field.
    pub fn check(&self) -> Result<(), CoverageError> {
        let bad =
            |field: &'static str, message: String| Err(CoverageError::Option { field, message });
        if !(self.candidate_step_m.is_finite() && self.candidate_step_m > 0.0) {
            return bad(
                "candidate_step_m",
                format!("{} is not a positive length", self.candidate_step_m),
            );
        }
        if !(1..=64).contains(&self.sectors) {
            return bad(
                "sectors",
                format!("{} is not between 1 and 64", self.sectors),
            );
        }
        for (field, v) in [
            ("stop_cost_m", self.stop_cost_m),
            ("travel_weight", self.travel_weight),
            ("min_gain_m2", self.min_gain_m2),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return bad(field, format!("{v} is not a non-negative number"));
            }
        }
        if self.stop_cost_m <= 0.0 && self.travel_weight <= 0.0 {
            return bad(
                "stop_cost_m",
                "stop_cost_m and travel_weight cannot both be 0".into(),
            );
        }
        Ok(())
    }
}

/// One place to stop and look.
#[derive(Debug, Clone, PartialEq)]
pub struct Viewpoint {
    /// Map-frame position, m.
    pub x: f64,
    /// Map-frame position, m.
    pub y: f64,
    /// Headings (map frame, rad) to turn to there, in order (consecutive ones less than π
    /// apart, so each turn goes the way the sweep goes).
    pub yaws: Vec<f64>,
    /// Floor cells (target numbers of the [`RoomArea`]) it is planned to see first.
    pub cells: Vec<u32>,
    /// Its candidate number.
    pub candidate: usize,
}

/// The planned viewpoints of a room, in visiting order.
#[derive(Debug, Clone, PartialEq)]
pub struct CoveragePlan {
    /// The viewpoints.
    pub viewpoints: Vec<Viewpoint>,
    /// Floor cells of the room.
    pub floor_cells: usize,
    /// Floor cells seen already or planned to be seen.
    pub predicted_cells: usize,
    /// Candidates whose view has been cast so far (views are cast only for candidates that
    /// might be chosen: see [`RoomViews`]).
    pub views_cast: usize,
}

/// A room's candidates and what each sees: plans the viewpoints, and later finds where to look
/// at floor left unseen.
///
/// What a candidate sees is cast the first time it is needed and kept: the set cover first
/// ranks every candidate by an upper bound (the unseen floor within the camera's reach of it,
/// counted row by row), and casts only those whose bound beats the best view found so far, so
/// most candidates of a room are never cast. The plan is the same as with every view cast
/// first (a lazy greedy only needs upper bounds).
pub struct RoomViews {
    grid: Arc<OccupancyGrid>,
    rays: Arc<ViewRays>,
    area: RoomArea,
    options: CoverageOptions,
    /// Map-frame position of each candidate.
    positions: Vec<(f64, f64)>,
    /// Window cell of each candidate.
    spots: Vec<u32>,
    /// Floor cells each candidate sees over a full turn, once cast.
    views: Vec<OnceLock<SparseBits>>,
    /// [`ViewRays::offsets_for`] the window's width.
    offsets: Vec<isize>,
    /// How far (cells, centre to centre) from a candidate any cell it sees can be.
    reach_cells: f64,
    /// The targets within `reach_cells` of each candidate, as ranges of target numbers (one
    /// per window row: targets are numbered in row order); candidate `k`'s are
    /// `disks[disk_starts[k]..disk_starts[k + 1]]`.
    disks: Vec<(u32, u32)>,
    disk_starts: Vec<usize>,
    /// Neighbouring candidates in straight sight of each other, with the distance (m).
    edges: Vec<Vec<(usize, f64)>>,
    /// Path length (m) from the entry to each candidate.
    from_entry: Vec<f64>,
}

impl std::fmt::Debug for RoomViews {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RoomViews")
            .field("floor_cells", &self.area.len())
            .field("candidates", &self.positions.len())
            .finish_non_exhaustive()
    }
}

impl RoomViews {
    /// The candidates of room `room` (`labels`: the map's label grid) for a robot standing at
    /// `from`; `map` is `grid` inflated by the robot radius, static obstacles only. `None`
    /// when the room has no cell.
    pub fn new(
        grid: Arc<OccupancyGrid>,
        map: &InflatedMap,
        labels: &[u16],
        room: u32,
        from: Pose2D,
        rays: Arc<ViewRays>,
        options: CoverageOptions,
    ) -> Result<Option<Self>, CoverageError> {
        options.check()?;
        let margin = window_margin_m(rays.camera());
        let Some(area) = RoomArea::new(&grid, map, labels, room, (from.x, from.y), margin)? else {
            return Ok(None);
        };
        let res = grid.resolution();
        let (w, h) = (area.width, area.height);
        // Large rooms (halls, open-plan floors) get coarser blocks, so that planning one room
        // stays within a bounded number of candidates: with a camera range of metres, blocks of
        // a metre or two still leave every floor cell within view of several candidates.
        let reachable = area.room_reachable().len();
        let step_cells = (options.candidate_step_m / res).round().max(1.0);
        let capped = (reachable as f64 / MAX_CANDIDATES as f64).sqrt().ceil();
        let step = step_cells.max(capped) as usize;
        let (bw, bh) = (w.div_ceil(step), h.div_ceil(step));
        // The reachable room cell farthest from obstacles in each block.
        let mut best: Vec<Option<(f64, usize)>> = vec![None; bw * bh];
        for &i in area.room_reachable() {
            let i = i as usize;
            let (c, r) = (i % w, i / w);
            let clearance = map.clearance_m(area.col0 + c, area.row0 + r).unwrap_or(0.0);
            let b = &mut best[(r / step) * bw + c / step];
            if b.is_none_or(|(d, _)| clearance > d) {
                *b = Some((clearance, i));
            }
        }
        let mut block_node = vec![usize::MAX; bw * bh];
        let mut cells = Vec::new();
        for (b, v) in best.iter().enumerate() {
            if let Some((_, i)) = v {
                block_node[b] = cells.len();
                cells.push(*i);
            }
        }
        let positions: Vec<(f64, f64)> = cells
            .iter()
            .map(|&i| grid.cell_center(area.col0 + i % w, area.row0 + i / w))
            .collect();
        let views = (0..cells.len()).map(|_| OnceLock::new()).collect();
        let offsets = rays.offsets_for(w);
        // The camera cell's centre is within the mount's offset plus half a cell's diagonal
        // of the candidate's centre; a whole cell keeps the bound safe from rounding.
        let mount = rays.camera().mount;
        let reach_cells = rays.reach_cells() + mount.x.hypot(mount.y) / res + 1.0;
        // Candidates of neighbouring blocks with a straight passable line between them.
        let mut edges: Vec<Vec<(usize, f64)>> = vec![Vec::new(); cells.len()];
        for (b, &node) in block_node.iter().enumerate() {
            if node == usize::MAX {
                continue;
            }
            for nb in neighbours(bw, bh, b) {
                let other = block_node[nb];
                if other == usize::MAX || other < node {
                    continue;
                }
                if straight_line(&area, cells[node], cells[other]) {
                    let (a, o) = (positions[node], positions[other]);
                    let d = (a.0 - o.0).hypot(a.1 - o.1);
                    edges[node].push((other, d));
                    edges[other].push((node, d));
                }
            }
        }
        let mut views = Self {
            grid,
            rays,
            area,
            options,
            positions,
            spots: cells.iter().map(|&i| i as u32).collect(),
            views,
            offsets,
            reach_cells,
            disks: Vec::new(),
            disk_starts: vec![0],
            edges,
            from_entry: Vec::new(),
        };
        for k in 0..views.spots.len() {
            let disk = views.disk(k);
            views.disks.extend(disk);
            views.disk_starts.push(views.disks.len());
        }
        views.from_entry = views.distances_from_point(from.x, from.y);
        Ok(Some(views))
    }

    /// The room's area (its floor cells and window).
    pub fn area(&self) -> &RoomArea {
        &self.area
    }

    /// Number of candidate positions.
    pub fn candidates(&self) -> usize {
        self.positions.len()
    }

    /// Plans the viewpoints that see the floor `seen` (by map cell index) does not show seen
    /// yet, in visiting order from `from`.
    pub fn plan(&self, from: Pose2D, seen: impl Fn(usize) -> bool) -> CoveragePlan {
        let n = self.area.len();
        let mut covered = BitSet::new(n);
        for t in 0..n as u32 {
            if seen(self.area.target_index(t)) {
                covered.insert(t as usize);
            }
        }
        let initial = covered.clone();
        let min_gain = self.min_gain_cells();
        let cost = |k: usize| {
            let d = self.from_entry[k];
            self.options.stop_cost_m
                + self.options.travel_weight * if d.is_finite() { d } else { 0.0 }
        };
        let mut scratch = BitSet::new(n);
        // Every candidate enters with an upper bound of its gain; a candidate's view is cast
        // when its bound reaches the top. Stale keys (an earlier round's) are upper bounds too.
        let mut heap: BinaryHeap<Entry> = (0..self.positions.len())
            .filter_map(|k| {
                let bound = self.bound(k, &covered);
                (bound >= min_gain).then(|| Entry {
                    ratio: bound as f64 / cost(k),
                    candidate: k,
                    round: 0,
                    exact: false,
                })
            })
            .collect();
        let mut chosen: Vec<Viewpoint> = Vec::new();
        while chosen.len() < self.options.max_viewpoints {
            let Some(top) = heap.pop() else { break };
            let round = chosen.len();
            let k = top.candidate;
            if !top.exact || top.round != round {
                let cached = self.views[k].get();
                if !top.exact && cached.is_none() && top.round != round {
                    // A stale bound: bound again against what is covered now.
                    let bound = self.bound(k, &covered);
                    if bound >= min_gain {
                        heap.push(Entry {
                            ratio: bound as f64 / cost(k),
                            candidate: k,
                            round,
                            exact: false,
                        });
                    }
                    continue;
                }
                let view = match cached {
                    Some(v) => v,
                    None => self.view(k, &mut scratch),
                };
                // A candidate's first exact key passes the test its key at the start would
                // have had, as when every view was cast up front.
                if !top.exact {
                    let first = view.count_new(&initial) as f64 / cost(k);
                    if first * cost(k) < min_gain as f64 {
                        continue;
                    }
                }
                let gain = view.count_new(&covered);
                if gain >= min_gain {
                    heap.push(Entry {
                        ratio: gain as f64 / cost(k),
                        candidate: k,
                        round,
                        exact: true,
                    });
                }
                continue;
            }
            // Fresh: the best ratio now. Keep the headings that see enough new floor.
            let k = top.candidate;
            let sectors = self.sector_cells(k, &mut scratch);
            let mut order: Vec<usize> = (0..sectors.len()).collect();
            let new_in = |s: &[u32], covered: &BitSet| {
                s.iter().filter(|&&t| !covered.contains(t as usize)).count()
            };
            order.sort_by_cached_key(|&s| std::cmp::Reverse(new_in(&sectors[s], &covered)));
            let mut kept = Vec::new();
            let mut cells = Vec::new();
            for s in order {
                if new_in(&sectors[s], &covered) >= (min_gain / 2).max(1) || kept.is_empty() {
                    kept.push(s);
                    for &t in &sectors[s] {
                        if covered.insert(t as usize) {
                            cells.push(t);
                        }
                    }
                }
            }
            let (x, y) = self.positions[k];
            if let Some((c, r)) = self.grid.cell_at(x, y) {
                let radius = (APPROACH_SEEN_M / self.grid.resolution()).round() as usize;
                for t in self.area.targets_near(c, r, radius) {
                    covered.insert(t as usize);
                }
            }
            chosen.push(Viewpoint {
                x,
                y,
                yaws: kept.iter().map(|&s| self.sector_yaw(s)).collect(),
                cells,
                candidate: k,
            });
        }
        let predicted_cells = covered.count();
        let viewpoints = self.order(from, chosen);
        CoveragePlan {
            viewpoints,
            floor_cells: n,
            predicted_cells,
            views_cast: self.views.iter().filter(|v| v.get().is_some()).count(),
        }
    }

    /// What candidate `k` sees over a full turn, cast on first use. `scratch` is an empty set
    /// of the room's floor cells, left empty.
    fn view(&self, k: usize, scratch: &mut BitSet) -> &SparseBits {
        self.views[k].get_or_init(|| self.full_turn(k, scratch))
    }

    /// An upper bound of how many floor cells not in `covered` candidate `k` sees: those
    /// within [`RoomViews::reach_cells`] of it.
    fn bound(&self, k: usize, covered: &BitSet) -> usize {
        self.disks[self.disk_starts[k]..self.disk_starts[k + 1]]
            .iter()
            .map(|&(lo, hi)| covered.count_absent(lo as usize, hi as usize))
            .sum()
    }

    /// The targets within [`RoomViews::reach_cells`] of candidate `k`: a range of target
    /// numbers per window row (empty ones left out).
    fn disk(&self, k: usize) -> Vec<(u32, u32)> {
        let (w, h) = (self.area.width, self.area.height);
        let spot = self.spots[k] as usize;
        let (c, r) = (spot % w, spot / w);
        let reach = self.reach_cells;
        let rows = reach.floor() as usize;
        (r.saturating_sub(rows)..=(r + rows).min(h - 1))
            .filter_map(|row| {
                let dy = row.abs_diff(r) as f64;
                let half = (reach * reach - dy * dy).max(0.0).sqrt().floor() as usize;
                let (lo, hi) =
                    self.area
                        .targets_in_row(row, c.saturating_sub(half), (c + half).min(w - 1));
                (lo < hi).then_some((lo as u32, hi as u32))
            })
            .collect()
    }

    /// Whether candidate `k` is too far from every cell of window box `(c0, r0, c1, r1)`
    /// (inclusive) to see any of them.
    fn out_of_reach(&self, k: usize, (c0, r0, c1, r1): (usize, usize, usize, usize)) -> bool {
        let w = self.area.width;
        let spot = self.spots[k] as usize;
        let (c, r) = (spot % w, spot / w);
        let gap = |v: usize, lo: usize, hi: usize| lo.saturating_sub(v).max(v.saturating_sub(hi));
        let (dx, dy) = (gap(c, c0, c1) as f64, gap(r, r0, r1) as f64);
        dx.hypot(dy) > self.reach_cells
    }

    /// Where to look at the floor cells `patch` (target numbers) from: the candidate, not in
    /// `excluded`, that sees most of them (the nearer to `from` of equals), turning only
    /// through the headings that see some. `None` when no such candidate sees any.
    pub fn view_of(&self, patch: &[u32], from: Pose2D, excluded: &[usize]) -> Option<Viewpoint> {
        let mut set = BitSet::new(self.area.len());
        // The patch's box in window cells: candidates out of reach of it see none of it.
        let mut bbox = (usize::MAX, usize::MAX, 0, 0);
        for &t in patch {
            set.insert(t as usize);
            let (c, r) = self.area.target_cell(t);
            let (c, r) = (c - self.area.col0, r - self.area.row0);
            bbox = (bbox.0.min(c), bbox.1.min(r), bbox.2.max(c), bbox.3.max(r));
        }
        let dist = |k: usize| {
            let (x, y) = self.positions[k];
            (x - from.x).hypot(y - from.y)
        };
        let mut scratch = BitSet::new(self.area.len());
        let (k, common) = (0..self.views.len())
            .filter(|&k| !patch.is_empty() && !excluded.contains(&k) && !self.out_of_reach(k, bbox))
            .map(|k| (k, self.view(k, &mut scratch).count_common(&set)))
            .filter(|&(_, c)| c > 0)
            .max_by(|a, b| a.1.cmp(&b.1).then(dist(b.0).total_cmp(&dist(a.0))))?;
        let _ = common;
        let sectors = self.sector_cells(k, &mut scratch);
        let mut yaws = Vec::new();
        let mut cells = Vec::new();
        for (s, sector) in sectors.iter().enumerate() {
            let hits: Vec<u32> = sector
                .iter()
                .copied()
                .filter(|&t| set.contains(t as usize))
                .collect();
            if !hits.is_empty() {
                yaws.push(self.sector_yaw(s));
                cells.extend(hits);
            }
        }
        let (x, y) = self.positions[k];
        let arrival = (y - from.y).atan2(x - from.x);
        let yaws = self.sweep(&yaws, arrival);
        Some(Viewpoint {
            x,
            y,
            yaws,
            cells,
            candidate: k,
        })
    }

    fn min_gain_cells(&self) -> usize {
        let res = self.grid.resolution();
        ((self.options.min_gain_m2 / (res * res)).ceil() as usize).max(1)
    }

    /// The robot heading (map frame) of sector `s`.
    fn sector_yaw(&self, s: usize) -> f64 {
        TAU * s as f64 / self.options.sectors as f64
    }

    /// The floor cells candidate `k` sees in each sector (no repeats within one, ascending).
    /// `scratch` is an empty set of the room's floor cells, left empty.
    fn sector_cells(&self, k: usize, scratch: &mut BitSet) -> Vec<Vec<u32>> {
        (0..self.options.sectors)
            .map(|s| {
                let (mut lo, mut hi) = (u32::MAX, 0);
                self.cast_sector(self.positions[k], s, |t| {
                    scratch.insert(t as usize);
                    (lo, hi) = (lo.min(t), hi.max(t));
                });
                scratch.take_between(lo, hi).indices()
            })
            .collect()
    }

    /// The headings to turn through so that the camera sweeps the sectors whose robot headings
    /// are `yaws`: the shortest arc holding them all, trimmed by what the field of view sees
    /// beyond its ends, started from the end nearer to `arrival`.
    fn sweep(&self, yaws: &[f64], arrival: f64) -> Vec<f64> {
        let mut angles: Vec<f64> = yaws.iter().map(|a| a.rem_euclid(TAU)).collect();
        angles.sort_by(f64::total_cmp);
        angles.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
        let Some(&first) = angles.first() else {
            return Vec::new();
        };
        // The arc starts after the widest gap between neighbouring headings.
        let m = angles.len();
        let (mut gap, mut start) = (TAU - (angles[m - 1] - first), 0);
        for i in 1..m {
            if angles[i] - angles[i - 1] > gap {
                gap = angles[i] - angles[i - 1];
                start = i;
            }
        }
        let a = angles[start];
        let length = TAU - gap;
        let half_sector = sector_half(self.rays.camera(), self.options.sectors);
        let trim = (self.rays.camera().fov_rad() / 2.0 - half_sector).max(0.0);
        let (from, length) = if length > 2.0 * trim {
            (a + trim, length - 2.0 * trim)
        } else {
            (a + length / 2.0, 0.0)
        };
        let max_step = MAX_SWEEP_STEP.min(0.95 * self.rays.camera().fov_rad());
        let steps = (length / max_step).ceil() as usize;
        let mut out: Vec<f64> = (0..=steps)
            .map(|j| {
                let t = if steps == 0 {
                    0.0
                } else {
                    j as f64 / steps as f64
                };
                wrap(from + length * t)
            })
            .collect();
        let off = |yaw: f64| wrap(yaw - arrival).abs();
        if let (Some(&f), Some(&l)) = (out.first(), out.last())
            && off(l) < off(f)
        {
            out.reverse();
        }
        out
    }

    /// Orders `chosen` from `from`: nearest neighbour by path length, then 2-opt.
    fn order(&self, from: Pose2D, chosen: Vec<Viewpoint>) -> Vec<Viewpoint> {
        let m = chosen.len();
        if m == 0 {
            return chosen;
        }
        // dist[i][j]: path length between viewpoints; start[i]: from the robot.
        let dist: Vec<Vec<f64>> = chosen
            .iter()
            .map(|v| {
                let d = self.distances_from(v.candidate);
                chosen
                    .iter()
                    .map(|u| self.finite_or_straight(d[u.candidate], v, u))
                    .collect()
            })
            .collect();
        let start: Vec<f64> = chosen
            .iter()
            .map(|v| {
                let d = self.from_entry[v.candidate];
                if d.is_finite() {
                    d
                } else {
                    2.0 * (v.x - from.x).hypot(v.y - from.y)
                }
            })
            .collect();
        let mut left: Vec<usize> = (0..m).collect();
        let mut route: Vec<usize> = Vec::with_capacity(m);
        while !left.is_empty() {
            let cost = |j: usize| match route.last() {
                None => start[j],
                Some(&i) => dist[i][j],
            };
            let (pos, _) = left
                .iter()
                .enumerate()
                .min_by(|a, b| cost(*a.1).total_cmp(&cost(*b.1)))
                .map(|(p, &j)| (p, j))
                .unwrap_or((0, 0));
            route.push(left.swap_remove(pos));
        }
        // 2-opt on the open path start → route[0] → … → route[m-1].
        let before = |route: &[usize], i: usize| if i == 0 { None } else { Some(route[i - 1]) };
        let link = |a: Option<usize>, b: usize| match a {
            None => start[b],
            Some(a) => dist[a][b],
        };
        for _ in 0..MAX_TWO_OPT_PASSES {
            let mut improved = false;
            for i in 0..m {
                for j in i + 1..m {
                    let p = before(&route, i);
                    let old =
                        link(p, route[i]) + route.get(j + 1).map_or(0.0, |&n| dist[route[j]][n]);
                    let new =
                        link(p, route[j]) + route.get(j + 1).map_or(0.0, |&n| dist[route[i]][n]);
                    if new + 1e-9 < old {
                        route[i..=j].reverse();
                        improved = true;
                    }
                }
            }
            if !improved {
                break;
            }
        }
        let mut slots: Vec<Option<Viewpoint>> = chosen.into_iter().map(Some).collect();
        let mut at = (from.x, from.y);
        route
            .into_iter()
            .filter_map(|i| slots[i].take())
            .map(|mut v| {
                let arrival = (v.y - at.1).atan2(v.x - at.0);
                v.yaws = self.sweep(&v.yaws, arrival);
                at = (v.x, v.y);
                v
            })
            .collect()
    }

    fn finite_or_straight(&self, d: f64, a: &Viewpoint, b: &Viewpoint) -> f64 {
        if d.is_finite() {
            d
        } else {
            2.0 * (a.x - b.x).hypot(a.y - b.y)
        }
    }

    /// Path lengths over the candidate graph from candidate `k`.
    fn distances_from(&self, k: usize) -> Vec<f64> {
        let mut dist = vec![f64::INFINITY; self.positions.len()];
        let mut heap = BinaryHeap::new();
        dist[k] = 0.0;
        heap.push(Entry {
            ratio: 0.0,
            candidate: k,
            round: 0,
            exact: true,
        });
        while let Some(Entry {
            ratio, candidate, ..
        }) = heap.pop()
        {
            let d = -ratio;
            if d > dist[candidate] {
                continue;
            }
            for &(o, w) in &self.edges[candidate] {
                if d + w < dist[o] {
                    dist[o] = d + w;
                    heap.push(Entry {
                        ratio: -(d + w),
                        candidate: o,
                        round: 0,
                        exact: true,
                    });
                }
            }
        }
        dist
    }

    /// Path lengths from point (`x`, `y`): through the nearest candidate.
    fn distances_from_point(&self, x: f64, y: f64) -> Vec<f64> {
        let nearest = self
            .positions
            .iter()
            .enumerate()
            .map(|(k, p)| (k, (p.0 - x).hypot(p.1 - y)))
            .min_by(|a, b| a.1.total_cmp(&b.1));
        match nearest {
            Some((k, d0)) => self.distances_from(k).into_iter().map(|d| d + d0).collect(),
            None => Vec::new(),
        }
    }
}

/// How far (m) beyond a room's bounding box its window reaches for a camera: candidates see
/// the room from inside it, and paths round furniture may leave the box.
pub fn window_margin_m(camera: &CameraModel) -> f64 {
    camera.range_m + 1.0
}

/// How much wider than its share of the turn a sector is cast.
const SECTOR_OVERLAP: f64 = 1.25;

/// Half the angle (rad) a sector is cast over: a quarter wider than the sector, so that
/// neighbouring sectors, cast from camera positions a little apart (the mount), overlap and
/// leave no unseen sliver between them; at most half the field of view.
fn sector_half(camera: &CameraModel, sectors: usize) -> f64 {
    (SECTOR_OVERLAP * PI / sectors as f64).min(camera.fov_rad() / 2.0)
}

impl RoomViews {
    /// Casts sector `s` for a robot at `at` turned to that sector's heading: the rays within
    /// [`sector_half`] of the camera's heading. Calls `visit` with the target number of every
    /// floor cell of the room reached (a cell may come more than once).
    fn cast_sector(&self, at: (f64, f64), s: usize, mut visit: impl FnMut(u32)) {
        let (grid, rays, area) = (&self.grid, &self.rays, &self.area);
        let sectors = self.options.sectors;
        let yaw = TAU * s as f64 / sectors as f64;
        let cam = rays.camera().pose_in_map(Pose2D::new(at.0, at.1, yaw));
        let half = sector_half(rays.camera(), sectors);
        let Some((c, r)) = grid.cell_at(cam.x, cam.y) else {
            return;
        };
        let inside = (c.checked_sub(area.col0), r.checked_sub(area.row0));
        if let (Some(wc), Some(wr)) = inside
            && wc < area.width
            && wr < area.height
        {
            // On the window's own sight codes: what stops a ray and which cell is which target
            // in one read per cell.
            let heading = cam.yaw - grid.origin().yaw;
            let (codes, w) = (area.sight(), area.width);
            rays.cast_wedge_codes(codes, w, &self.offsets, (wc, wr), heading, half, |t| {
                if t < OPEN {
                    visit(t);
                }
            });
            return;
        }
        // A camera mounted outside the window looks in from the map.
        rays.cast_wedge(grid, None, cam, half, |c, r, _| {
            if let Some(t) = area.target_at_cell(c, r) {
                visit(t);
            }
        });
    }

    /// The floor cells candidate `k` sees turning on the spot: the union of its sectors.
    /// `scratch` is an empty set of the room's floor cells, left empty.
    fn full_turn(&self, k: usize, scratch: &mut BitSet) -> SparseBits {
        for s in 0..self.options.sectors {
            self.cast_sector(self.positions[k], s, |t| {
                scratch.set(t as usize);
            });
        }
        // Every target it sees lies in its reach disk.
        let disk = &self.disks[self.disk_starts[k]..self.disk_starts[k + 1]];
        match (disk.first(), disk.last()) {
            (Some(&(lo, _)), Some(&(_, hi))) => scratch.take_between(lo, hi - 1),
            _ => SparseBits::default(),
        }
    }
}

/// Whether the straight line between window cells `a` and `b` stays on reachable cells.
fn straight_line(area: &RoomArea, a: usize, b: usize) -> bool {
    let w = area.width;
    let (ax, ay) = ((a % w) as f64 + 0.5, (a / w) as f64 + 0.5);
    let (bx, by) = ((b % w) as f64 + 0.5, (b / w) as f64 + 0.5);
    let steps = ((bx - ax).hypot(by - ay) / 0.5).ceil() as usize;
    (1..steps).all(|k| {
        let t = k as f64 / steps as f64;
        let (x, y) = (ax + t * (bx - ax), ay + t * (by - ay));
        area.is_reachable(y.floor() as usize * w + x.floor() as usize)
    })
}

/// An angle in (-π, π].
fn wrap(a: f64) -> f64 {
    let w = (a + PI).rem_euclid(TAU) - PI;
    if w <= -PI { w + TAU } else { w }
}

/// A heap entry: a candidate with a key (largest first) and the round it was computed in.
#[derive(Debug, Clone, Copy)]
struct Entry {
    ratio: f64,
    candidate: usize,
    round: usize,
    /// Whether `ratio` comes from the candidate's view (else from its bound).
    exact: bool,
}

impl PartialEq for Entry {
    fn eq(&self, other: &Self) -> bool {
        self.cmp(other) == Ordering::Equal
    }
}
impl Eq for Entry {}
impl PartialOrd for Entry {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}
impl Ord for Entry {
    fn cmp(&self, other: &Self) -> Ordering {
        // Ties go to the lower candidate number, so plans do not depend on heap order.
        self.ratio
            .total_cmp(&other.ratio)
            .then(other.candidate.cmp(&self.candidate))
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]

    use super::*;
    use crate::coverage::SeenGrid;
    use crate::inflation::InflationOptions;
    use roomtour_robot::grid::Cell;

    const RES: f64 = 0.05;

    /// A walled box of `w` × `h` cells (one room, label 1) with `blocks` (col0, row0, col1,
    /// row1, exclusive ends) made occupied.
    fn room(
        w: usize,
        h: usize,
        blocks: &[(usize, usize, usize, usize)],
    ) -> (OccupancyGrid, Vec<u16>) {
        let mut g = OccupancyGrid::filled(w, h, Cell::Free, RES, Pose2D::default()).unwrap();
        let mut labels = vec![0u16; w * h];
        for r in 0..h {
            for c in 0..w {
                let wall = c < 2 || r < 2 || c >= w - 2 || r >= h - 2;
                let block = blocks
                    .iter()
                    .any(|&(c0, r0, c1, r1)| (c0..c1).contains(&c) && (r0..r1).contains(&r));
                if wall || block {
                    g.set(c, r, Cell::Occupied);
                } else {
                    labels[r * w + c] = 1;
                }
            }
        }
        (g, labels)
    }

    fn views_of(g: &OccupancyGrid, labels: &[u16], from: Pose2D) -> RoomViews {
        views_with(g, labels, from, CameraModel::default())
    }

    fn views_with(
        g: &OccupancyGrid,
        labels: &[u16],
        from: Pose2D,
        camera: CameraModel,
    ) -> RoomViews {
        let map = InflatedMap::new(
            g,
            InflationOptions {
                robot_radius: 0.25,
                unknown_is_obstacle: true,
            },
        )
        .unwrap();
        let rays = Arc::new(ViewRays::new(camera, RES));
        RoomViews::new(
            Arc::new(g.clone()),
            &map,
            labels,
            1,
            from,
            rays,
            CoverageOptions::default(),
        )
        .unwrap()
        .unwrap()
    }

    /// What the camera sees when the robot drives the plan from `from`: straight to each
    /// viewpoint in steps of 0.25 m, then turning from heading to heading in steps of 0.35 rad
    /// (as the simulator takes frames; the test rooms have no furniture in the way).
    fn drive_plan(
        g: &OccupancyGrid,
        plan: &CoveragePlan,
        camera: CameraModel,
        from: Pose2D,
    ) -> SeenGrid {
        let rays = Arc::new(ViewRays::new(camera, RES));
        let mut seen = SeenGrid::new(Arc::new(g.clone()), rays);
        let mut at = from;
        for v in &plan.viewpoints {
            let (dx, dy) = (v.x - at.x, v.y - at.y);
            let heading = dy.atan2(dx);
            let steps = ((dx.hypot(dy)) / 0.25).ceil() as usize;
            for k in 1..=steps {
                let t = k as f64 / steps as f64;
                seen.observe(Pose2D::new(at.x + t * dx, at.y + t * dy, heading));
            }
            at = Pose2D::new(v.x, v.y, heading);
            let mut yaw = v.yaws[0];
            seen.observe(Pose2D::new(v.x, v.y, yaw));
            for &next in &v.yaws[1..] {
                let turn = wrap(next - yaw);
                let steps = (turn.abs() / 0.35).ceil().max(1.0) as usize;
                for k in 1..=steps {
                    seen.observe(Pose2D::new(v.x, v.y, yaw + turn * k as f64 / steps as f64));
                }
                yaw = next;
            }
        }
        seen
    }

    #[test]
    fn a_pillar_needs_a_viewpoint_behind_it() {
        // 6 m × 4 m, a camera that sees 8 m: one viewpoint sees the empty room. With a
        // 1 m × 2.4 m pillar at x 2.5–3.5 m, the floor in its shadow needs a viewpoint beyond it.
        let camera = CameraModel {
            range_m: 8.0,
            ..CameraModel::default()
        };
        let from = Pose2D::new(0.5, 2.0, 0.0);
        let (g, labels) = room(120, 80, &[]);
        let empty = views_with(&g, &labels, from, camera).plan(from, |_| false);
        assert_eq!(empty.viewpoints.len(), 1);
        let (g, labels) = room(120, 80, &[(50, 16, 70, 64)]);
        let views = views_with(&g, &labels, from, camera);
        let plan = views.plan(from, |_| false);
        assert!(plan.viewpoints.len() > 1);
        assert!(plan.predicted_cells as f64 >= 0.995 * plan.floor_cells as f64);
        assert!(
            plan.viewpoints.iter().any(|v| v.x > 3.5),
            "{:?}",
            plan.viewpoints
                .iter()
                .map(|v| (v.x, v.y))
                .collect::<Vec<_>>()
        );
        let seen = drive_plan(&g, &plan, camera, from);
        let area = views.area();
        let got = area.count_seen(|i| seen.is_seen(i)) as f64 / area.len() as f64;
        assert!(got >= 0.99, "driving the plan sees {got:.4} of the floor");
    }

    #[test]
    fn an_occluded_corner_is_fully_covered() {
        // An L-shaped room: 6 m × 6 m with the north-east 4 m × 4 m blocked, so the
        // far end of the east arm cannot be seen from the west arm.
        let (g, labels) = room(120, 120, &[(40, 0, 120, 80)]);
        let from = Pose2D::new(1.0, 1.0, 0.0);
        let views = views_of(&g, &labels, from);
        let plan = views.plan(from, |_| false);
        assert!(plan.predicted_cells as f64 >= 0.995 * plan.floor_cells as f64);
        let seen = drive_plan(&g, &plan, CameraModel::default(), from);
        let area = views.area();
        let got = area.count_seen(|i| seen.is_seen(i)) as f64 / area.len() as f64;
        assert!(got >= 0.995, "driving the plan sees {got:.4} of the floor");
        // The corner at the end of the east arm, (5.8, 0.2) m … (5.9, 0.3) m, is seen.
        let (c, r) = g.cell_at(5.85, 0.25).unwrap();
        assert!(seen.is_seen(g.index(c, r)));
        // Headings of one viewpoint are less than the field of view apart.
        for v in &plan.viewpoints {
            for pair in v.yaws.windows(2) {
                assert!(wrap(pair[1] - pair[0]).abs() < CameraModel::default().fov_rad());
            }
        }
    }

    #[test]
    fn floor_seen_already_needs_no_viewpoint_and_a_patch_finds_one() {
        let (g, labels) = room(120, 80, &[]);
        let from = Pose2D::new(1.0, 2.0, 0.0);
        let views = views_of(&g, &labels, from);
        assert!(views.plan(from, |_| true).viewpoints.is_empty());
        // A patch in the east end: the viewpoint chosen for it sees it and looks its way.
        let area = views.area();
        let patch: Vec<u32> = (0..area.len() as u32)
            .filter(|&t| {
                let (c, r) = area.target_cell(t);
                (110..118).contains(&c) && (30..40).contains(&r)
            })
            .collect();
        assert!(!patch.is_empty());
        let v = views.view_of(&patch, from, &[]).unwrap();
        assert!(!v.cells.is_empty() && !v.yaws.is_empty());
        let again = views.view_of(&patch, from, &[v.candidate]).unwrap();
        assert_ne!(again.candidate, v.candidate);
    }

    /// The set cover with every candidate's view cast first and exact keys from the start
    /// (the planner before views were cast lazily): the chosen candidates and the cells each
    /// was planned to see, in choice order.
    fn eager_choices(views: &RoomViews, seen: &dyn Fn(usize) -> bool) -> Vec<(usize, Vec<u32>)> {
        let n = views.area.len();
        let mut covered = BitSet::new(n);
        for t in 0..n as u32 {
            if seen(views.area.target_index(t)) {
                covered.insert(t as usize);
            }
        }
        let mut scratch = BitSet::new(n);
        let all: Vec<SparseBits> = (0..views.candidates())
            .map(|k| views.full_turn(k, &mut scratch))
            .collect();
        let min_gain = views.min_gain_cells();
        let cost = |k: usize| {
            let d = views.from_entry[k];
            views.options.stop_cost_m
                + views.options.travel_weight * if d.is_finite() { d } else { 0.0 }
        };
        let mut heap: BinaryHeap<Entry> = (0..all.len())
            .map(|k| Entry {
                ratio: all[k].count_new(&covered) as f64 / cost(k),
                candidate: k,
                round: 0,
                exact: true,
            })
            .filter(|e| e.ratio * cost(e.candidate) >= min_gain as f64)
            .collect();
        let mut out = Vec::new();
        while out.len() < views.options.max_viewpoints {
            let Some(top) = heap.pop() else { break };
            let round = out.len();
            if top.round != round {
                let gain = all[top.candidate].count_new(&covered);
                if gain >= min_gain {
                    heap.push(Entry {
                        ratio: gain as f64 / cost(top.candidate),
                        candidate: top.candidate,
                        round,
                        exact: true,
                    });
                }
                continue;
            }
            let k = top.candidate;
            let sectors = views.sector_cells(k, &mut scratch);
            let mut order: Vec<usize> = (0..sectors.len()).collect();
            let new_in = |s: &[u32], covered: &BitSet| {
                s.iter().filter(|&&t| !covered.contains(t as usize)).count()
            };
            order.sort_by_cached_key(|&s| std::cmp::Reverse(new_in(&sectors[s], &covered)));
            let mut kept = 0;
            let mut cells = Vec::new();
            for s in order {
                if new_in(&sectors[s], &covered) >= (min_gain / 2).max(1) || kept == 0 {
                    kept += 1;
                    for &t in &sectors[s] {
                        if covered.insert(t as usize) {
                            cells.push(t);
                        }
                    }
                }
            }
            let (x, y) = views.positions[k];
            let (c, r) = views.grid.cell_at(x, y).unwrap();
            let radius = (APPROACH_SEEN_M / views.grid.resolution()).round() as usize;
            for t in views.area.targets_near(c, r, radius) {
                covered.insert(t as usize);
            }
            out.push((k, cells));
        }
        out
    }

    #[test]
    fn lazy_views_plan_what_casting_every_view_first_plans() {
        // Rooms with random furniture, from nothing seen and from a seen strip.
        let mut x: u64 = 77;
        let mut next = move |m: usize| {
            x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (x >> 33) as usize % m
        };
        for _ in 0..6 {
            let (w, h) = (100 + next(120), 80 + next(100));
            let blocks: Vec<(usize, usize, usize, usize)> = (0..next(7))
                .map(|_| {
                    let (c, r) = (4 + next(w - 30), 4 + next(h - 30));
                    (c, r, c + 3 + next(20), r + 3 + next(20))
                })
                .collect();
            let (g, labels) = room(w, h, &blocks);
            let Some(from) = (0..w * h)
                .find(|&i| labels[i] == 1 && i % w > 10 && i / w > 10)
                .map(|i| g.cell_center(i % w, i / w))
            else {
                continue;
            };
            let from = Pose2D::new(from.0, from.1, 0.0);
            let strip = w / 3;
            for seen in [&(|_: usize| false) as &dyn Fn(usize) -> bool, &|i| {
                i % w < strip
            }] {
                let views = views_of(&g, &labels, from);
                let plan = views.plan(from, seen);
                let mut lazy: Vec<(usize, Vec<u32>)> = plan
                    .viewpoints
                    .iter()
                    .map(|v| (v.candidate, v.cells.clone()))
                    .collect();
                let mut eager = eager_choices(&views, seen);
                // Each bound is at least what the candidate sees.
                let (none, mut scratch) =
                    (BitSet::new(views.area.len()), BitSet::new(views.area.len()));
                for k in 0..views.candidates() {
                    let sees = views.view(k, &mut scratch).count_new(&none);
                    assert!(views.bound(k, &none) >= sees, "candidate {k}");
                }
                assert!(plan.views_cast <= views.candidates());
                lazy.sort();
                eager.sort();
                assert_eq!(lazy, eager, "{w}x{h} with {blocks:?}");
                // A second plan (views now cast) is the same plan.
                let again = views.plan(from, seen);
                assert_eq!(again.viewpoints, plan.viewpoints);
                assert_eq!(again.predicted_cells, plan.predicted_cells);
            }
        }
    }
}
