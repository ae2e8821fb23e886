//! The inflated map: where the centre of a round robot may be.
//!
//! A cell is blocked when it is not free on the static map (occupied, and unknown unless
//! [`InflationOptions::unknown_is_obstacle`] is off) or when the nearest such cell is closer than
//! the robot radius — measured with the exact Euclidean distance transform, not by repeated
//! erosion. Live obstacles (things the robot saw at run time) are discs added and cleared by id;
//! each is stamped into a per-cell cover count over its own window only, so adding or clearing
//! one costs O(disc area) instead of a new distance transform of the whole map. Sources that
//! report many cells at once (Nav2's costmaps) each own a layer of blocked cells instead, which
//! every report replaces as a whole ([`InflatedMap::set_layer`]).
//!
//! [`SharedInflatedMap`] shares one map between the mission behaviours that read it and the
//! tasks that add obstacles: readers take a cheap [`Arc`] snapshot, writers copy on write.

use std::collections::{BTreeMap, HashMap};
use std::sync::{Arc, OnceLock, RwLock};

use roomtour_robot::grid::distance::{
    SQUARED_EXACT_CELLS, SQUARED_INFINITE, SQUARED_SATURATED, distance_to_cells, squared_distances,
};
use roomtour_robot::grid::path::{Passable, SearchGrid};
use roomtour_robot::grid::{BitSet, Cell, GridTransform, OccupancyGrid};
use roomtour_robot::live_map::{BlockedGrid, LiveMap, LiveMapError, ObstacleLayer};
use thiserror::Error;

/// Errors building an inflated map or adding an obstacle.
#[derive(Debug, Clone, Error, PartialEq)]
pub enum InflationError {
    /// The robot radius is negative or not finite.
    #[error("robot radius must be a finite number of metres >= 0, got {0}")]
    BadRadius(f64),
    /// A live obstacle's radius is negative or not finite, or its centre is not finite.
    #[error("obstacle at ({x}, {y}) with radius {radius} m is not a finite disc")]
    BadObstacle {
        /// Centre x (m).
        x: f64,
        /// Centre y (m).
        y: f64,
        /// Radius (m).
        radius: f64,
    },
}

/// How to inflate.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InflationOptions {
    /// Robot radius in metres: cells closer than this to an obstacle are blocked.
    pub robot_radius: f64,
    /// Whether unknown cells count as obstacles (default: yes; a robot should not plan into
    /// the unknown).
    pub unknown_is_obstacle: bool,
}

impl Default for InflationOptions {
    fn default() -> Self {
        Self {
            robot_radius: roomtour_robot::DEFAULT_ROBOT_RADIUS_M,
            unknown_is_obstacle: true,
        }
    }
}

/// Identifies a live obstacle.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct ObstacleId(u64);

/// A live obstacle: a disc in the map frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LiveObstacle {
    /// Centre x (m, map frame).
    pub x: f64,
    /// Centre y (m, map frame).
    pub y: f64,
    /// Radius of the thing itself (m); the robot radius is added when it is stamped.
    pub radius: f64,
}

/// The map inflated by the robot radius, plus live obstacles.
#[derive(Debug, Clone)]
pub struct InflatedMap {
    width: usize,
    height: usize,
    transform: GridTransform,
    options: InflationOptions,
    /// Squared distance (cells²) of every cell to the nearest static obstacle (see
    /// `Clearance`).
    clearance: Vec<u16>,
    /// Static inflation: blocked by the map alone.
    static_blocked: BitSet,
    /// How many live obstacles cover each covered cell (by cell index).
    live_cover: HashMap<usize, u16>,
    /// The combined answer: static or live.
    blocked: BitSet,
    obstacles: BTreeMap<ObstacleId, LiveObstacle>,
    next_id: u64,
    /// The cells each layer source blocks, by source name.
    layers: BTreeMap<String, Layer>,
    /// Counts changes of the blocked cells (see [`LiveMap::revision`]).
    revision: u64,
    /// The passable cells prepared for path search, made on first use and dropped when the
    /// live obstacles change (preparing costs more than a typical search).
    search: OnceLock<Arc<SearchGrid>>,
}

impl InflatedMap {
    /// Inflates `grid` by `options.robot_radius`.
    pub fn new(grid: &OccupancyGrid, options: InflationOptions) -> Result<Self, InflationError> {
        let r = options.robot_radius;
        if !(r.is_finite() && r >= 0.0) {
            return Err(InflationError::BadRadius(r));
        }
        let is_obstacle = |c: Cell| match c {
            Cell::Free => false,
            Cell::Occupied => true,
            Cell::Unknown => options.unknown_is_obstacle,
        };
        // A clearance equal to the radius is enough; the epsilon keeps 0.3 / 0.1 = 2.999… from
        // blocking cells exactly 3 cells away.
        let radius_cells = r / grid.resolution() - 1e-9;
        let blocks = |d: f32| d == 0.0 || f64::from(d) < radius_cells;
        let (clearance, static_blocked): (Vec<u16>, BitSet) = if radius_cells < SQUARED_EXACT_CELLS
        {
            // Two bytes per cell, exact where it matters (closer than the radius).
            let cells = grid.cells();
            let sq = squared_distances(grid.width(), grid.height(), |i| is_obstacle(cells[i]));
            let blocked = sq
                .iter()
                .map(|&q| blocks(Clearance::cells(q) as f32))
                .collect();
            (sq, blocked)
        } else {
            let field = distance_to_cells(grid, is_obstacle);
            let blocked = field.values().iter().map(|&d| blocks(d)).collect();
            (
                field.values().iter().map(|&d| Clearance::pack(d)).collect(),
                blocked,
            )
        };
        Ok(Self {
            width: grid.width(),
            height: grid.height(),
            transform: *grid.transform(),
            options,
            clearance,
            blocked: static_blocked.clone(),
            static_blocked,
            live_cover: HashMap::new(),
            obstacles: BTreeMap::new(),
            next_id: 0,
            layers: BTreeMap::new(),
            revision: 0,
            search: OnceLock::new(),
        })
    }

    /// Width in cells.
    pub fn width(&self) -> usize {
        self.width
    }

    /// Height in cells.
    pub fn height(&self) -> usize {
        self.height
    }

    /// Metres per cell.
    pub fn resolution(&self) -> f64 {
        self.transform.resolution()
    }

    /// The cell ↔ map-frame transform.
    pub fn transform(&self) -> &GridTransform {
        &self.transform
    }

    /// The options it was inflated with.
    pub fn options(&self) -> InflationOptions {
        self.options
    }

    /// Every cell in image order, set = blocked (static inflation or a live obstacle).
    pub fn blocked(&self) -> &BitSet {
        &self.blocked
    }

    /// Whether (`col`, `row`) is inside the map and not blocked.
    pub fn is_free_cell(&self, col: usize, row: usize) -> bool {
        col < self.width && row < self.height && !self.blocked.get(row * self.width + col)
    }

    /// Distance in metres from (`col`, `row`) to the nearest static obstacle (live obstacles
    /// not included); `None` outside the map, infinite on a map without obstacles. Exact up to
    /// [`Self::MAX_EXACT_CLEARANCE_CELLS`] cells (12.75 m at 0.05 m per cell); larger
    /// clearances read as that much.
    pub fn clearance_m(&self, col: usize, row: usize) -> Option<f64> {
        (col < self.width && row < self.height)
            .then(|| Clearance::cells(self.clearance[row * self.width + col]) * self.resolution())
    }

    /// Bytes this map holds per cell without live obstacles: the clearance, the two blocked
    /// layers and the prepared search grid.
    pub const BYTES_PER_CELL: f64 = 2.0 + 0.125 + 0.125 + SearchGrid::BYTES_PER_CELL;

    /// Clearances up to this many cells are kept exactly (two bytes per cell).
    pub const MAX_EXACT_CLEARANCE_CELLS: f64 = SQUARED_EXACT_CELLS;

    /// The cell holding map-frame point (`x`, `y`), or `None` outside the map (or for a
    /// non-finite point).
    pub fn cell_at(&self, x: f64, y: f64) -> Option<(usize, usize)> {
        if !(x.is_finite() && y.is_finite()) {
            return None;
        }
        let (c, r) = self.transform.world_to_cell(x, y);
        (c >= 0 && r >= 0 && (c as usize) < self.width && (r as usize) < self.height)
            .then_some((c as usize, r as usize))
    }

    /// Map-frame centre of cell (`col`, `row`).
    pub fn cell_center(&self, col: usize, row: usize) -> (f64, f64) {
        self.transform
            .cell_to_world(col as f64 + 0.5, row as f64 + 0.5)
    }

    /// Whether the robot's centre may be at map-frame point (`x`, `y`); outside the map is
    /// not free.
    pub fn is_free(&self, x: f64, y: f64) -> bool {
        self.cell_at(x, y)
            .is_some_and(|(c, r)| !self.blocked.get(r * self.width + c))
    }

    /// [`Self::is_free`] for each of `points` (map frame), in order.
    pub fn check_points(&self, points: &[(f64, f64)]) -> Vec<bool> {
        points.iter().map(|&(x, y)| self.is_free(x, y)).collect()
    }

    /// The free cell nearest (Euclidean, between cell centres) to map-frame point (`x`, `y`)
    /// within `max_m` metres, e.g. to move a start pose that sits in the inflation zone.
    pub fn nearest_free_cell(&self, x: f64, y: f64, max_m: f64) -> Option<(usize, usize)> {
        if !(x.is_finite() && y.is_finite()) {
            return None;
        }
        let (c0, r0) = self.transform.world_to_cell(x, y);
        // No farther than the map is large (NaN becomes 0).
        let limit = self.width.max(self.height) as f64;
        let reach = (max_m / self.resolution()).ceil().clamp(0.0, limit) as i64;
        let mut best: Option<((usize, usize), i64)> = None;
        for dr in -reach..=reach {
            for dc in -reach..=reach {
                let d2 = dc * dc + dr * dr;
                if d2 > reach * reach || best.is_some_and(|(_, b)| d2 >= b) {
                    continue;
                }
                let (c, r) = (c0 + dc, r0 + dr);
                if c >= 0 && r >= 0 && self.is_free_cell(c as usize, r as usize) {
                    best = Some(((c as usize, r as usize), d2));
                }
            }
        }
        best.map(|(cell, _)| cell)
    }

    /// The live obstacles, by id.
    pub fn obstacles(&self) -> impl Iterator<Item = (ObstacleId, &LiveObstacle)> {
        self.obstacles.iter().map(|(id, o)| (*id, o))
    }

    /// Adds a live obstacle; the robot radius is added to its radius.
    pub fn add_obstacle(&mut self, obstacle: LiveObstacle) -> Result<ObstacleId, InflationError> {
        let LiveObstacle { x, y, radius } = obstacle;
        if !(x.is_finite() && y.is_finite() && radius.is_finite() && radius >= 0.0) {
            return Err(InflationError::BadObstacle { x, y, radius });
        }
        let id = ObstacleId(self.next_id);
        self.next_id += 1;
        self.obstacles.insert(id, obstacle);
        self.stamp(&obstacle, true);
        Ok(id)
    }

    /// Clears a live obstacle; returns it, or `None` if there is no such id.
    pub fn clear_obstacle(&mut self, id: ObstacleId) -> Option<LiveObstacle> {
        let o = self.obstacles.remove(&id)?;
        self.stamp(&o, false);
        Some(o)
    }

    /// Clears every live obstacle: the discs and every layer.
    pub fn clear_all_obstacles(&mut self) {
        self.obstacles.clear();
        self.layers.clear();
        self.live_cover.clear();
        self.blocked.clone_from(&self.static_blocked);
        self.search = OnceLock::new();
        self.revision += 1;
    }

    /// Whether any live obstacle (a disc or a layer cell) is there.
    pub fn has_live_obstacles(&self) -> bool {
        !self.obstacles.is_empty() || self.layers.values().any(|l| l.window.is_some())
    }

    /// The names of the layer sources, in order.
    pub fn layer_names(&self) -> impl Iterator<Item = &str> {
        self.layers.keys().map(String::as_str)
    }

    /// Replaces the cells layer `source` blocks with those of `layer`: each obstacle blocks the
    /// cells whose centre lies within the robot radius plus `layer.cell_radius_m` of it, each
    /// blocked point the cells within `layer.cell_radius_m`; both block at least the cell they
    /// lie in. Points outside the map are left out. An obstacle on a cell the static map
    /// already has as an obstacle adds nothing (its inflation is there already). Costs the
    /// stamped area plus the window of the old and the new layer.
    pub fn set_layer(&mut self, source: &str, layer: &ObstacleLayer) -> Result<(), LiveMapError> {
        let cell_r = layer.cell_radius_m;
        if !(cell_r.is_finite() && cell_r >= 0.0) {
            return Err(LiveMapError::BadCellRadius {
                source_name: source.to_owned(),
                radius: cell_r,
            });
        }
        let mut new = Layer {
            cells: BitSet::new(self.width * self.height),
            window: None,
        };
        let inflated = cell_r + self.options.robot_radius;
        for &(x, y) in &layer.obstacles {
            let on_static_obstacle = self
                .cell_at(x, y)
                .is_some_and(|(c, r)| self.clearance[r * self.width + c] == 0);
            if !on_static_obstacle {
                self.stamp_layer(&mut new, x, y, inflated);
            }
        }
        for &(x, y) in &layer.blocked {
            self.stamp_layer(&mut new, x, y, cell_r);
        }
        let old = self.layers.remove(source);
        let window = union(old.as_ref().and_then(|l| l.window), new.window);
        if new.window.is_some() {
            self.layers.insert(source.to_owned(), new);
        }
        if let Some(w) = window {
            self.refresh_window(w);
        }
        Ok(())
    }

    /// Clears layer `source`; whether there was one.
    pub fn clear_layer(&mut self, source: &str) -> bool {
        match self.layers.remove(source) {
            Some(old) => {
                if let Some(w) = old.window {
                    self.refresh_window(w);
                }
                true
            }
            None => false,
        }
    }

    /// Sets the cells of `layer` whose centre lies within `reach_m` of map-frame (`x`, `y`),
    /// and the cell holding it.
    fn stamp_layer(&self, layer: &mut Layer, x: f64, y: f64, reach_m: f64) {
        if !(x.is_finite() && y.is_finite()) {
            return;
        }
        let (ci, ri) = self.transform.world_to_image(x, y);
        let reach = reach_m / self.resolution();
        let c0 = (ci - reach).floor().max(0.0) as usize;
        let r0 = (ri - reach).floor().max(0.0) as usize;
        let c1 = ((ci + reach).ceil().max(0.0) as usize).min(self.width);
        let r1 = ((ri + reach).ceil().max(0.0) as usize).min(self.height);
        let mut mark = |c: usize, r: usize| {
            layer.cells.set(r * self.width + c, true);
            layer.window = union(layer.window, Some((c, r, c + 1, r + 1)));
        };
        if let Some((c, r)) = self.cell_at(x, y) {
            mark(c, r);
        }
        for r in r0..r1 {
            for c in c0..c1 {
                let dx = c as f64 + 0.5 - ci;
                let dy = r as f64 + 0.5 - ri;
                if dx * dx + dy * dy <= reach * reach {
                    mark(c, r);
                }
            }
        }
    }

    /// Whether a layer blocks cell `i`.
    fn layer_blocks(&self, i: usize) -> bool {
        self.layers.values().any(|l| l.cells.get(i))
    }

    /// Recomputes `blocked` (and the search grid, if made) in `window` (columns `c0..c1`, rows
    /// `r0..r1`) from the static inflation, the discs and the layers.
    fn refresh_window(&mut self, (c0, r0, c1, r1): Window) {
        let no_discs = self.live_cover.is_empty();
        for r in r0..r1 {
            for c in c0..c1 {
                let i = r * self.width + c;
                let blocked = self.static_blocked.get(i)
                    || (!no_discs && self.live_cover.contains_key(&i))
                    || self.layer_blocks(i);
                self.blocked.set(i, blocked);
            }
        }
        self.refresh_search((c0, r0, c1, r1));
    }

    /// Brings the prepared search grid, if made, up to date in `window`.
    fn refresh_search(&mut self, (c0, r0, c1, r1): Window) {
        self.revision += 1;
        if c0 < c1 && r0 < r1 {
            let mut search = std::mem::take(&mut self.search);
            if let Some(grid) = search.get_mut() {
                Arc::make_mut(grid).refresh(&*self, (c0, r0), (c1 - 1, r1 - 1));
            }
            self.search = search;
        }
    }

    /// Changes so far of the blocked cells (any number that differs means they may differ).
    pub fn revision(&self) -> u64 {
        self.revision
    }

    /// The blocked cells with the map's placement.
    pub fn blocked_grid(&self) -> BlockedGrid {
        BlockedGrid {
            width: self.width,
            height: self.height,
            resolution: self.resolution(),
            origin: self.transform.origin(),
            blocked: self.blocked.clone(),
        }
    }

    /// The map's passable cells prepared for path search ([`SearchGrid`]): the same answers
    /// as searching the map itself, without preparing the grid again for every search. Made on
    /// first use; a live obstacle updates it around the obstacle only.
    pub fn search_grid(&self) -> Arc<SearchGrid> {
        Arc::clone(self.search.get_or_init(|| Arc::new(SearchGrid::new(self))))
    }

    /// Adds (or removes) one cover of every cell whose centre lies within the obstacle's
    /// radius plus the robot radius, and updates `blocked` (and the search grid, if made) there.
    fn stamp(&mut self, o: &LiveObstacle, add: bool) {
        let res = self.resolution();
        let (ci, ri) = self.transform.world_to_image(o.x, o.y);
        let reach = (o.radius + self.options.robot_radius) / res;
        let c0 = (ci - reach).floor().max(0.0) as usize;
        let r0 = (ri - reach).floor().max(0.0) as usize;
        let c1 = ((ci + reach).ceil().max(0.0) as usize).min(self.width);
        let r1 = ((ri + reach).ceil().max(0.0) as usize).min(self.height);
        for r in r0..r1 {
            for c in c0..c1 {
                let dx = c as f64 + 0.5 - ci;
                let dy = r as f64 + 0.5 - ri;
                if dx * dx + dy * dy > reach * reach {
                    continue;
                }
                let i = r * self.width + c;
                let n = self.live_cover.entry(i).or_insert(0);
                *n = if add {
                    n.saturating_add(1)
                } else {
                    n.saturating_sub(1)
                };
                let covered = *n > 0;
                if !covered {
                    self.live_cover.remove(&i);
                }
                let blocked = self.static_blocked.get(i) || covered || self.layer_blocks(i);
                self.blocked.set(i, blocked);
            }
        }
        self.refresh_search((c0, r0, c1, r1));
    }

    /// Recomputes the blocked cells from scratch (static inflation plus every live obstacle);
    /// the result equals the incrementally maintained one. Used to check and to measure the
    /// local update.
    pub fn rebuilt(&self) -> BitSet {
        let mut m = self.clone();
        m.live_cover.clear();
        m.blocked.clone_from(&self.static_blocked);
        for i in 0..m.width * m.height {
            if m.layer_blocks(i) {
                m.blocked.set(i, true);
            }
        }
        m.search = OnceLock::new();
        let obstacles: Vec<LiveObstacle> = m.obstacles.values().copied().collect();
        for o in &obstacles {
            m.stamp(o, true);
        }
        m.blocked
    }
}

/// A window of cells: columns `c0..c1`, rows `r0..r1`.
type Window = (usize, usize, usize, usize);

/// The smallest window holding both (`None` is empty).
fn union(a: Option<Window>, b: Option<Window>) -> Option<Window> {
    match (a, b) {
        (Some(a), Some(b)) => Some((a.0.min(b.0), a.1.min(b.1), a.2.max(b.2), a.3.max(b.3))),
        (a, None) => a,
        (None, b) => b,
    }
}

/// The cells one layer source blocks.
#[derive(Debug, Clone)]
struct Layer {
    /// One bit per map cell, set = blocked by this source.
    cells: BitSet,
    /// The window holding every set cell; `None` when there is none.
    window: Option<Window>,
}

impl Passable for InflatedMap {
    fn width(&self) -> usize {
        self.width
    }
    fn height(&self) -> usize {
        self.height
    }
    fn is_passable(&self, col: usize, row: usize) -> bool {
        !self.blocked.get(row * self.width + col)
    }
}

/// The clearance of a cell packed in two bytes: the squared distance in cells (the distance
/// transform's distances are square roots of integers, so this is exact), as
/// [`squared_distances`] makes it: [`SQUARED_SATURATED`] beyond
/// [`InflatedMap::MAX_EXACT_CLEARANCE_CELLS`], [`SQUARED_INFINITE`] without obstacles.
struct Clearance;

impl Clearance {
    /// Packs a distance of the `f32` transform.
    fn pack(d: f32) -> u16 {
        if !d.is_finite() {
            return SQUARED_INFINITE;
        }
        let squared = (f64::from(d) * f64::from(d)).round();
        if squared >= f64::from(SQUARED_SATURATED) {
            SQUARED_SATURATED
        } else {
            squared as u16
        }
    }

    /// The clearance in cells, rounded to `f32` as the `f32` distance transform gives it (so
    /// that planners comparing clearances decide exactly as with that transform).
    fn cells(v: u16) -> f64 {
        if v == SQUARED_INFINITE {
            f64::INFINITY
        } else {
            f64::from(f64::from(v).sqrt() as f32)
        }
    }
}

/// One inflated map shared between readers (mission behaviours, planners) and writers
/// (obstacle updates). Readers hold an immutable snapshot for as long as they like; a writer
/// copies the map only while an older snapshot is still held (copy on write).
#[derive(Debug, Clone)]
pub struct SharedInflatedMap {
    inner: Arc<RwLock<Arc<InflatedMap>>>,
}

impl SharedInflatedMap {
    /// The static part of the live map (live obstacles cleared): planning on it means that what
    /// live obstacles cover now is planned and reported as skipped rather than silently left
    /// out.
    pub fn static_snapshot(&self) -> Arc<InflatedMap> {
        let snapshot = self.snapshot();
        if !snapshot.has_live_obstacles() {
            snapshot
        } else {
            let mut copy = InflatedMap::clone(&snapshot);
            copy.clear_all_obstacles();
            Arc::new(copy)
        }
    }

    /// Shares `map`.
    pub fn new(map: InflatedMap) -> Self {
        Self {
            inner: Arc::new(RwLock::new(Arc::new(map))),
        }
    }

    /// The current map; later updates do not change the snapshot.
    pub fn snapshot(&self) -> Arc<InflatedMap> {
        // A poisoned lock only means a writer panicked mid-update; the Arc inside is still a
        // whole map (updates replace it in one step), so reading it is sound.
        match self.inner.read() {
            Ok(g) => Arc::clone(&g),
            Err(p) => Arc::clone(&p.into_inner()),
        }
    }

    /// Changes the map with `f` and returns what `f` returns.
    pub fn update<T>(&self, f: impl FnOnce(&mut InflatedMap) -> T) -> T {
        let mut g = match self.inner.write() {
            Ok(g) => g,
            Err(p) => p.into_inner(),
        };
        f(Arc::make_mut(&mut g))
    }

    /// [`InflatedMap::check_points`] on the current map.
    pub fn check_points(&self, points: &[(f64, f64)]) -> Vec<bool> {
        self.snapshot().check_points(points)
    }

    /// Adds a live obstacle.
    pub fn add_obstacle(&self, obstacle: LiveObstacle) -> Result<ObstacleId, InflationError> {
        self.update(|m| m.add_obstacle(obstacle))
    }

    /// Clears a live obstacle.
    pub fn clear_obstacle(&self, id: ObstacleId) -> Option<LiveObstacle> {
        self.update(|m| m.clear_obstacle(id))
    }
}

impl LiveMap for SharedInflatedMap {
    fn set_layer(&self, source: &str, layer: &ObstacleLayer) -> Result<(), LiveMapError> {
        self.update(|m| m.set_layer(source, layer))
    }

    fn check_points(&self, points: &[(f64, f64)]) -> Vec<bool> {
        SharedInflatedMap::check_points(self, points)
    }

    fn blocked_grid(&self) -> BlockedGrid {
        self.snapshot().blocked_grid()
    }

    fn revision(&self) -> u64 {
        self.snapshot().revision()
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]

    use super::*;
    use proptest::prelude::*;
    use roomtour_robot::Pose2D;

    /// A 40 × 30 room (0.1 m cells) with a one-cell occupied frame and a pillar at (20, 15).
    fn room() -> OccupancyGrid {
        let mut g = OccupancyGrid::filled(40, 30, Cell::Free, 0.1, Pose2D::default()).unwrap();
        for c in 0..40 {
            g.set(c, 0, Cell::Occupied);
            g.set(c, 29, Cell::Occupied);
        }
        for r in 0..30 {
            g.set(0, r, Cell::Occupied);
            g.set(39, r, Cell::Unknown);
        }
        g.set(20, 15, Cell::Occupied);
        g
    }

    #[test]
    fn inflation_is_euclidean() {
        let opts = InflationOptions {
            robot_radius: 0.3,
            unknown_is_obstacle: true,
        };
        let m = InflatedMap::new(&room(), opts).unwrap();
        // Around the pillar: cells at distance < 3 cells are blocked, at 3 free.
        assert!(!m.is_free_cell(22, 17)); // √8 ≈ 2.83 < 3
        assert!(m.is_free_cell(23, 15)); // 3
        assert!(!m.is_free_cell(22, 15));
        // Walls: column 0 occupied, columns 1-2 inflated, 3 free; the unknown column too.
        assert!(!m.is_free_cell(2, 10) && m.is_free_cell(3, 10));
        assert!(!m.is_free_cell(37, 10) && m.is_free_cell(36, 10));
        assert_eq!(m.clearance_m(3, 10).map(|d| (d * 10.0).round()), Some(3.0));
        let lenient = InflatedMap::new(
            &room(),
            InflationOptions {
                unknown_is_obstacle: false,
                ..opts
            },
        )
        .unwrap();
        assert!(lenient.is_free_cell(38, 10), "unknown is free when asked");
    }

    #[test]
    fn zero_radius_blocks_only_obstacles_and_bad_radius_is_an_error() {
        let m = InflatedMap::new(
            &room(),
            InflationOptions {
                robot_radius: 0.0,
                unknown_is_obstacle: true,
            },
        )
        .unwrap();
        assert!(!m.is_free_cell(20, 15) && m.is_free_cell(21, 15) && m.is_free_cell(1, 1));
        for r in [-0.1, f64::NAN, f64::INFINITY] {
            assert!(matches!(
                InflatedMap::new(
                    &room(),
                    InflationOptions {
                        robot_radius: r,
                        unknown_is_obstacle: true
                    }
                ),
                Err(InflationError::BadRadius(_))
            ));
        }
    }

    #[test]
    fn check_points_in_map_frame() {
        let m = InflatedMap::new(&room(), InflationOptions::default()).unwrap();
        // Cell (10, 10) has its centre at x = 1.05, y = (30 - 10.5) * 0.1 = 1.95.
        let pts = [(1.05, 1.95), (0.05, 1.95), (-5.0, 1.0), (2.05, 1.45)];
        assert_eq!(m.check_points(&pts), vec![true, false, false, false]);
        assert!(!m.is_free(f64::NAN, 1.0) && m.cell_at(1.0, f64::INFINITY).is_none());
        assert_eq!(m.nearest_free_cell(f64::NAN, 1.0, 1.0), None);
        // A huge snap distance is bounded by the map.
        assert_eq!(m.nearest_free_cell(0.05, 1.95, 1e12), Some((3, 10)));
        assert_eq!(m.cell_at(1.05, 1.95), Some((10, 10)));
        let (x, y) = m.cell_center(10, 10);
        assert!((x - 1.05).abs() < 1e-9 && (y - 1.95).abs() < 1e-9);
    }

    #[test]
    fn live_obstacles_add_and_clear() {
        let mut m = InflatedMap::new(&room(), InflationOptions::default()).unwrap();
        let before = m.blocked().clone();
        let (x, y) = m.cell_center(10, 10);
        let a = m.add_obstacle(LiveObstacle { x, y, radius: 0.1 }).unwrap();
        let b = m
            .add_obstacle(LiveObstacle {
                x: x + 0.2,
                y,
                radius: 0.1,
            })
            .unwrap();
        assert!(!m.is_free(x, y));
        assert!(!m.is_free(x - 0.3, y), "0.3 < 0.1 + 0.3");
        assert!(m.is_free(x - 0.5, y));
        assert_eq!(m.blocked(), &m.rebuilt());
        assert!(m.clear_obstacle(a).is_some());
        assert!(m.clear_obstacle(a).is_none());
        assert!(!m.is_free(x + 0.2, y), "b still there");
        assert!(m.is_free(x - 0.3, y), "a's side is free again");
        assert_eq!(m.blocked(), &m.rebuilt());
        m.clear_obstacle(b);
        assert_eq!(m.blocked(), &before);
        assert!(
            m.add_obstacle(LiveObstacle {
                x: f64::NAN,
                y,
                radius: 0.1
            })
            .is_err()
        );
    }

    #[test]
    fn shared_snapshots_do_not_change_under_updates() {
        let shared =
            SharedInflatedMap::new(InflatedMap::new(&room(), InflationOptions::default()).unwrap());
        let old = shared.snapshot();
        let (x, y) = old.cell_center(10, 10);
        let id = shared
            .add_obstacle(LiveObstacle { x, y, radius: 0.1 })
            .unwrap();
        assert!(old.is_free(x, y), "the old snapshot is unchanged");
        assert_eq!(shared.check_points(&[(x, y)]), vec![false]);
        let reader = {
            let s = shared.clone();
            std::thread::spawn(move || s.snapshot().is_free(x, y))
        };
        assert!(!reader.join().unwrap());
        shared.clear_obstacle(id);
        assert!(shared.snapshot().is_free(x, y));
    }

    #[test]
    fn layers_block_inflated_obstacles_and_are_replaced_per_source() {
        let opts = InflationOptions {
            robot_radius: 0.3,
            unknown_is_obstacle: true,
        };
        let mut m = InflatedMap::new(&room(), opts).unwrap();
        let before = m.blocked().clone();
        let rev = m.revision();
        let (x, y) = m.cell_center(10, 10);
        let layer = ObstacleLayer {
            cell_radius_m: 0.05,
            obstacles: vec![(x, y)],
            blocked: vec![],
        };
        m.set_layer("global", &layer).unwrap();
        assert!(m.revision() > rev && m.has_live_obstacles());
        // Robot radius 0.3 + half a cell: blocked at 0.3 m, free at 0.4 m.
        assert!(!m.is_free(x, y) && !m.is_free(x + 0.3, y) && m.is_free(x + 0.4, y));
        assert_eq!(m.blocked(), &m.rebuilt());
        // A blocked (already inflated) point blocks only its own cell here.
        let (bx, by) = m.cell_center(30, 20);
        let other = ObstacleLayer {
            cell_radius_m: 0.0,
            obstacles: vec![],
            blocked: vec![(bx, by)],
        };
        m.set_layer("local", &other).unwrap();
        assert!(!m.is_free(bx, by) && m.is_free(bx + 0.1, by));
        // A disc and a layer over the same cells: clearing one keeps the other.
        let id = m.add_obstacle(LiveObstacle { x, y, radius: 0.0 }).unwrap();
        m.set_layer("global", &ObstacleLayer::default()).unwrap();
        assert!(!m.is_free(x, y), "the disc is still there");
        assert!(!m.is_free(x + 0.2, y), "the disc covers 0.3 m");
        assert!(
            m.is_free(x + 0.3, y + 0.1),
            "the layer's wider cover (0.35 m) is gone"
        );
        assert_eq!(m.blocked(), &m.rebuilt());
        m.clear_obstacle(id);
        assert!(m.clear_layer("local") && !m.clear_layer("local"));
        assert_eq!(m.blocked(), &before);
        assert!(!m.has_live_obstacles());
        assert_eq!(m.layer_names().count(), 0);
        let bad = ObstacleLayer {
            cell_radius_m: f64::NAN,
            ..ObstacleLayer::default()
        };
        let e = m.set_layer("global", &bad).unwrap_err();
        assert!(e.to_string().contains("global"), "{e}");
    }

    #[test]
    fn a_moved_layer_clears_where_it_was_and_the_search_grid_follows() {
        let mut m = InflatedMap::new(&room(), InflationOptions::default()).unwrap();
        let grid_before = m.search_grid();
        let (x, y) = m.cell_center(10, 10);
        let at = |x: f64| ObstacleLayer {
            cell_radius_m: 0.05,
            obstacles: vec![(x, y), (f64::NAN, 0.0), (-50.0, -50.0)],
            blocked: vec![],
        };
        m.set_layer("global", &at(x)).unwrap();
        m.set_layer("global", &at(x + 1.5)).unwrap();
        assert!(m.is_free(x, y) && !m.is_free(x + 1.5, y));
        assert_eq!(m.blocked(), &m.rebuilt());
        let fresh = roomtour_robot::grid::path::SearchGrid::new(&m);
        assert_eq!(*m.search_grid(), fresh);
        assert_ne!(*grid_before, fresh);
        // The static part leaves layers out.
        let shared = SharedInflatedMap::new(m);
        assert!(shared.static_snapshot().is_free(x + 1.5, y));
        assert_eq!(LiveMap::check_points(&shared, &[(x + 1.5, y)]), vec![false]);
        let g = shared.blocked_grid();
        assert_eq!((g.width, g.height), (40, 30));
        assert_eq!(
            g.blocked.count_ones(),
            shared.snapshot().blocked().count_ones()
        );
    }

    #[test]
    fn an_obstacle_on_a_static_obstacle_adds_nothing() {
        let mut m = InflatedMap::new(&room(), InflationOptions::default()).unwrap();
        let before = m.blocked().clone();
        let (x, y) = m.cell_center(20, 15);
        let layer = ObstacleLayer {
            cell_radius_m: 0.05,
            obstacles: vec![(x, y)],
            blocked: vec![],
        };
        m.set_layer("global", &layer).unwrap();
        assert_eq!(m.blocked(), &before);
    }

    proptest! {
        #[test]
        fn inflation_equals_brute_force(
            cells in proptest::collection::vec(0u8..10, 12 * 9),
            radius in 0.0f64..0.5,
        ) {
            // 12 × 9 cells of 0.1 m; about 1 in 10 occupied, 1 in 10 unknown.
            let cells: Vec<Cell> = cells
                .iter()
                .map(|v| match v {
                    0 => Cell::Occupied,
                    1 => Cell::Unknown,
                    _ => Cell::Free,
                })
                .collect();
            let g = OccupancyGrid::from_cells(12, 9, cells.clone(), 0.1, Pose2D::default()).unwrap();
            let m = InflatedMap::new(&g, InflationOptions { robot_radius: radius, unknown_is_obstacle: true }).unwrap();
            for r in 0..9usize {
                for c in 0..12usize {
                    let near = (0..9usize).any(|r2| {
                        (0..12usize).any(|c2| {
                            let d = ((c as f64 - c2 as f64).powi(2) + (r as f64 - r2 as f64).powi(2)).sqrt() * 0.1;
                            !cells[r2 * 12 + c2].is_free() && (d < radius - 1e-6 || d == 0.0)
                        })
                    });
                    // Exactly at the radius (within float noise) either answer is right.
                    let borderline = (0..9usize).any(|r2| {
                        (0..12usize).any(|c2| {
                            let d = ((c as f64 - c2 as f64).powi(2) + (r as f64 - r2 as f64).powi(2)).sqrt() * 0.1;
                            !cells[r2 * 12 + c2].is_free() && (d - radius).abs() <= 1e-6
                        })
                    });
                    if !borderline {
                        prop_assert_eq!(!m.is_free_cell(c, r), near, "cell ({}, {})", c, r);
                    }
                }
            }
        }

        #[test]
        fn incremental_obstacles_equal_a_rebuild(
            ops in proptest::collection::vec((0.0f64..4.0, 0.0f64..3.0, 0.0f64..0.5, any::<bool>()), 1..20)
        ) {
            let mut m = InflatedMap::new(&room(), InflationOptions::default()).unwrap();
            let mut ids = Vec::new();
            for (x, y, radius, clear) in ops {
                if clear && !ids.is_empty() {
                    let id = ids.remove(0);
                    m.clear_obstacle(id);
                } else {
                    ids.push(m.add_obstacle(LiveObstacle { x, y, radius }).unwrap());
                }
                let rebuilt = m.rebuilt();
                prop_assert_eq!(m.blocked(), &rebuilt);
            }
        }
    }
}
