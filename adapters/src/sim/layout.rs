//! The map as it is at the current simulated time: the static map plus the blocked areas that
//! are active now, and that map inflated by the robot radius. Recomputed only when a blocked
//! area appears or clears.

use roomtour_robot::grid::path::{PassFn, Passable, SearchGrid};
use roomtour_robot::grid::{BitSet, Cell, OccupancyGrid};

use super::floor::{passable_mask, reachable_from};
use super::world::BlockedArea;

pub(crate) struct Layout {
    static_map: OccupancyGrid,
    areas: Vec<BlockedArea>,
    /// Simulated times at which some area appears or clears, ascending.
    events: Vec<f64>,
    next_event: usize,
    active: Vec<bool>,
    /// The map with the active blocked areas; `None` while none is active (then it is the
    /// static map, not a copy of it).
    grid: Option<OccupancyGrid>,
    /// Where the robot's centre may be, prepared for path search: made once per layout change
    /// rather than per goal (preparing it costs more than most searches).
    search: SearchGrid,
    /// The passable cells connected to where the last plan started (made when a plan starts
    /// outside it, dropped when the layout changes), so that a goal the robot cannot reach is
    /// refused at once instead of by a search that explores everything it can reach.
    region: Option<BitSet>,
    radius_m: f64,
}

impl Layout {
    /// The layout at time zero; `passable` is [`passable_mask`] of `static_map` (made once for
    /// the floor already).
    pub(crate) fn new(
        static_map: OccupancyGrid,
        passable: BitSet,
        areas: Vec<BlockedArea>,
        radius_m: f64,
    ) -> Self {
        let mut events: Vec<f64> = areas
            .iter()
            .flat_map(|a| std::iter::once(a.at_s).chain(a.until_s))
            .collect();
        events.sort_by(f64::total_cmp);
        events.dedup();
        let search = prepared(static_map.width(), static_map.height(), &passable);
        let mut layout = Self {
            grid: None,
            static_map,
            active: vec![false; areas.len()],
            areas,
            events,
            next_event: 0,
            search,
            region: None,
            radius_m,
        };
        layout.update(0.0);
        layout
    }

    /// Brings the layout to time `t`; returns whether the map changed.
    pub(crate) fn update(&mut self, t: f64) -> bool {
        if self.events.get(self.next_event).is_none_or(|&e| e > t) {
            return false;
        }
        while self.events.get(self.next_event).is_some_and(|&e| e <= t) {
            self.next_event += 1;
        }
        let active: Vec<bool> = self.areas.iter().map(|a| a.active_at(t)).collect();
        if active == self.active {
            return false;
        }
        self.active = active;
        self.rebuild();
        true
    }

    fn rebuild(&mut self) {
        self.region = None;
        if !self.active.iter().any(|on| *on) {
            self.grid = None;
            self.search = search_grid(&self.static_map, self.radius_m);
            return;
        }
        let mut grid = self.static_map.clone();
        for (area, _) in self.areas.iter().zip(&self.active).filter(|(_, on)| **on) {
            for (col, row) in cells_in(&grid, area) {
                grid.set(col, row, Cell::Occupied);
            }
        }
        self.search = search_grid(&grid, self.radius_m);
        self.grid = Some(grid);
    }

    /// The robot radius the map is inflated by, m.
    pub(crate) fn radius_m(&self) -> f64 {
        self.radius_m
    }

    /// The static map.
    pub(crate) fn static_map(&self) -> &OccupancyGrid {
        &self.static_map
    }

    /// The map now (static map plus active blocked areas, which are occupied).
    pub(crate) fn grid(&self) -> &OccupancyGrid {
        self.grid.as_ref().unwrap_or(&self.static_map)
    }

    /// Whether cell index `i` (image order) is passable now: the robot's centre may be there
    /// (the current map inflated by the robot radius).
    pub(crate) fn passable_index(&self, i: usize) -> bool {
        let w = self.search.width();
        w > 0 && self.is_passable(i % w, i / w)
    }

    /// Whether passable cell `to` can be reached from passable cell `from` (cells as (`col`,
    /// `row`)) on the map now. The first question from a region floods it (an eighth of a byte
    /// per cell, kept until the layout changes); later ones from the same region cost nothing.
    pub(crate) fn connected(&mut self, from: (usize, usize), to: (usize, usize)) -> bool {
        let (w, h) = (self.search.width(), self.search.height());
        let index = |(c, r): (usize, usize)| (c < w && r < h).then_some(r * w + c);
        let (Some(a), Some(b)) = (index(from), index(to)) else {
            return false;
        };
        if !self.region.as_ref().is_some_and(|r| r.get(a)) {
            let search = &self.search;
            self.region = Some(reachable_from(
                w,
                h,
                |i| search.is_passable(i % w, i / w),
                from,
            ));
        }
        self.region.as_ref().is_some_and(|r| r.get(b))
    }

    /// The passable cells prepared for path search.
    pub(crate) fn search(&self) -> &SearchGrid {
        &self.search
    }

    /// Whether cell (`col`, `row`) is passable now.
    pub(crate) fn is_passable(&self, col: usize, row: usize) -> bool {
        col < self.search.width() && row < self.search.height() && self.search.is_passable(col, row)
    }
}

/// The cells of `grid` whose centre lies in `area`.
fn cells_in(grid: &OccupancyGrid, area: &BlockedArea) -> Vec<(usize, usize)> {
    let t = grid.transform();
    let corners = [
        t.world_to_cell(area.min[0], area.min[1]),
        t.world_to_cell(area.min[0], area.max[1]),
        t.world_to_cell(area.max[0], area.min[1]),
        t.world_to_cell(area.max[0], area.max[1]),
    ];
    let clamp = |v: i64, n: usize| v.clamp(0, n as i64 - 1) as usize;
    let (w, h) = (grid.width(), grid.height());
    if w == 0 || h == 0 {
        return Vec::new();
    }
    let c0 = clamp(corners.iter().map(|c| c.0).min().unwrap_or(0), w);
    let c1 = clamp(corners.iter().map(|c| c.0).max().unwrap_or(0), w);
    let r0 = clamp(corners.iter().map(|c| c.1).min().unwrap_or(0), h);
    let r1 = clamp(corners.iter().map(|c| c.1).max().unwrap_or(0), h);
    let mut cells = Vec::new();
    for row in r0..=r1 {
        for col in c0..=c1 {
            let (x, y) = grid.cell_center(col, row);
            if area.contains(x, y) {
                cells.push((col, row));
            }
        }
    }
    cells
}

/// Where the robot's centre may be on `grid` (see [`passable_mask`]), prepared for path search.
fn search_grid(grid: &OccupancyGrid, radius_m: f64) -> SearchGrid {
    prepared(grid.width(), grid.height(), &passable_mask(grid, radius_m))
}

/// A `width × height` passable mask prepared for path search.
fn prepared(width: usize, height: usize, passable: &BitSet) -> SearchGrid {
    SearchGrid::new(&PassFn::new(width, height, |c, r| {
        passable.get(r * width + c)
    }))
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]

    use roomtour_robot::Pose2D;
    use roomtour_robot::grid::{Cell, OccupancyGrid};

    use super::Layout;

    #[test]
    fn connected_follows_walls() {
        // Two rooms split by a wall at column 20.
        let mut map = OccupancyGrid::filled(40, 10, Cell::Free, 0.05, Pose2D::default()).unwrap();
        for r in 0..10 {
            map.set(20, r, Cell::Occupied);
        }
        let passable = super::passable_mask(&map, 0.05);
        let mut layout = Layout::new(map, passable, Vec::new(), 0.05);
        assert!(layout.connected((5, 5), (15, 5)));
        assert!(!layout.connected((5, 5), (30, 5)));
        // From the other room the region is flooded again.
        assert!(layout.connected((30, 5), (35, 2)));
        assert!(!layout.connected((35, 2), (5, 5)));
        // Outside the grid nothing is connected.
        assert!(!layout.connected((5, 5), (50, 5)));
    }
}
