//! What a camera sees from one pose: rays precomputed once as cell offsets, cast over the grid
//! until the first cell that is not free (walls, furniture and unknown space occlude). The same
//! model as the simulator's camera, so that a plan predicts what the simulator will see.

use std::f64::consts::{PI, TAU};

use roomtour_robot::grid::OccupancyGrid;
use roomtour_robot::{CameraModel, Pose2D};

/// Ray steps along a ray, in cells (fine enough not to skip a cell a ray crosses).
const RAY_STEP_CELLS: f64 = 0.25;
/// Rays per cell of the outer rim (above 1, so that every cell in range is crossed by a ray).
const RAYS_PER_RIM_CELL: f64 = 1.25;

/// In a window of sight codes ([`ViewRays::cast_wedge_codes`]): a cell that stops a ray.
pub(crate) const WALL: u32 = u32::MAX;

/// The rays of a camera on a grid of one resolution: `n` rays evenly around the full circle,
/// each the list of cell offsets (dcol, drow) it crosses out to the range, nearest first.
#[derive(Debug, Clone)]
pub struct ViewRays {
    /// The cells of every ray, one after the other.
    cells: Vec<(i32, i32)>,
    /// Where each ray starts in `cells` (one more entry than rays: the end).
    starts: Vec<usize>,
    /// How many first cells each ray has in common with the ray before it (the last ray for
    /// the first).
    shared: Vec<usize>,
    /// The largest |dcol| or |drow| of any ray cell.
    extent: i64,
    /// The largest distance of a ray cell from the camera cell (centre to centre), cells.
    reach: f64,
    camera: CameraModel,
}

impl ViewRays {
    /// The rays of `camera` on cells `resolution` metres wide.
    pub fn new(camera: CameraModel, resolution: f64) -> Self {
        let range_cells = camera.range_m / resolution;
        let n = ((TAU * range_cells * RAYS_PER_RIM_CELL).ceil() as usize).clamp(8, 1 << 16);
        let mut cells = Vec::new();
        let mut starts = vec![0];
        for i in 0..n {
            cells.extend(ray(TAU * i as f64 / n as f64, range_cells));
            starts.push(cells.len());
        }
        let extent = cells
            .iter()
            .map(|&(dc, dr)| i64::from(dc.abs().max(dr.abs())))
            .max()
            .unwrap_or(0);
        let reach = cells
            .iter()
            .map(|&(dc, dr)| f64::from(dc).hypot(f64::from(dr)))
            .fold(0.0, f64::max);
        let of = |k: usize| &cells[starts[k]..starts[k + 1]];
        let shared = (0..n)
            .map(|k| {
                let (a, b) = (of(k), of((k + n - 1) % n));
                a.iter().zip(b).take_while(|(x, y)| x == y).count()
            })
            .collect();
        Self {
            cells,
            starts,
            shared,
            extent,
            reach,
            camera,
        }
    }

    fn rays(&self) -> usize {
        self.starts.len() - 1
    }

    /// Walks the `count` rays from ray `first` on: calls `pass` with the index (into the ray
    /// cells, see [`ViewRays::offsets_for`]) of each cell until it returns `false` (the cell
    /// stops the ray). A cell a ray shares with the ray before it is not walked again: where
    /// that one went on past the shared cells they were all passed, and where it stopped among
    /// them this one stops there too.
    #[inline]
    fn walk(&self, first: i64, count: i64, mut pass: impl FnMut(usize) -> bool) {
        let n = self.rays() as i64;
        let mut previous_stop: Option<usize> = None;
        for k in first..first + count {
            let k = k.rem_euclid(n) as usize;
            let (start, end) = (self.starts[k], self.starts[k + 1]);
            let mut i = start;
            if let Some(stop) = previous_stop {
                if stop < self.shared[k] {
                    continue;
                }
                i += self.shared[k];
            }
            let mut stop = end - start;
            while i < end {
                if !pass(i) {
                    stop = i - start;
                    break;
                }
                i += 1;
            }
            previous_stop = Some(stop);
        }
    }

    /// The offset of every ray cell (in the order [`ViewRays::walk`] indexes them) in a row-order
    /// array `width` cells wide: made once per window, so that casting there reads one offset
    /// per cell instead of computing it.
    pub(crate) fn offsets_for(&self, width: usize) -> Vec<isize> {
        let w = width as isize;
        self.cells
            .iter()
            .map(|&(dc, dr)| dr as isize * w + dc as isize)
            .collect()
    }

    /// The farthest any ray cell's centre lies from the camera cell's centre, in cells.
    pub(crate) fn reach_cells(&self) -> f64 {
        self.reach
    }

    /// The rays within `half` radians either side of grid angle `heading`: the first (may be
    /// negative: modulo the number of rays) and how many.
    fn span(&self, heading: f64, half: f64) -> (i64, i64) {
        let n = self.rays();
        let first = ((heading - half) / TAU * n as f64).floor() as i64;
        let last = ((heading + half) / TAU * n as f64).ceil() as i64;
        (first, (last - first).clamp(0, n as i64))
    }

    /// The camera model the rays were made for.
    pub fn camera(&self) -> &CameraModel {
        &self.camera
    }

    /// What [`ViewRays::cast_fov`] from `robot` on `grid` depends on besides the grid: the
    /// camera's cell and the rays of its field of view (first, count). `None` when the camera
    /// is off the grid (it sees nothing).
    pub fn fov_key(&self, grid: &OccupancyGrid, robot: Pose2D) -> Option<(usize, usize, i64, i64)> {
        let cam = self.camera.pose_in_map(robot);
        let (cc, cr) = grid.cell_at(cam.x, cam.y)?;
        let heading = (cam.yaw - grid.origin().yaw).rem_euclid(TAU);
        let half = (self.camera.fov_rad() / 2.0).min(PI);
        let (first, count) = self.span(heading, half);
        Some((cc, cr, first.rem_euclid(self.rays() as i64), count))
    }

    /// Casts the camera's field of view for the robot at `robot` on `grid`: calls `visit` with
    /// the column, row and image index of every free cell a ray reaches (a cell may come more
    /// than once). `offsets`, if given, is [`ViewRays::offsets_for`] the grid's width.
    pub fn cast_fov(
        &self,
        grid: &OccupancyGrid,
        offsets: Option<&[isize]>,
        robot: Pose2D,
        visit: impl FnMut(usize, usize, usize),
    ) {
        let cam = self.camera.pose_in_map(robot);
        let half = (self.camera.fov_rad() / 2.0).min(PI);
        self.cast_wedge(grid, offsets, cam, half, visit);
    }

    /// Casts the rays within `half` radians either side of the heading of camera pose `cam`
    /// (map frame); see [`ViewRays::cast_fov`].
    pub fn cast_wedge(
        &self,
        grid: &OccupancyGrid,
        offsets: Option<&[isize]>,
        cam: Pose2D,
        half: f64,
        mut visit: impl FnMut(usize, usize, usize),
    ) {
        let Some((cc, cr)) = grid.cell_at(cam.x, cam.y) else {
            return;
        };
        // Grid angles count from +col, counter-clockwise as drawn (rows grow downwards).
        let heading = (cam.yaw - grid.origin().yaw).rem_euclid(TAU);
        let (first, count) = self.span(heading, half);
        let (w, h) = (grid.width() as i64, grid.height() as i64);
        let cells = grid.cells();
        let (c0, r0, e) = (cc as i64, cr as i64, self.extent);
        if let Some(offsets) = offsets
            && c0 >= e
            && r0 >= e
            && c0 + e < w
            && r0 + e < h
        {
            // Every ray stays on the grid: one offset read per cell.
            debug_assert_eq!(offsets.len(), self.cells.len());
            let base = (r0 * w + c0) as isize;
            let wu = w as usize;
            self.walk(first, count, |j| {
                let i = (base + offsets[j]) as usize;
                cells[i].is_free() && {
                    visit(i % wu, i / wu, i);
                    true
                }
            });
            return;
        }
        self.walk(first, count, |j| {
            let (dc, dr) = self.cells[j];
            let (c, r) = (c0 + i64::from(dc), r0 + i64::from(dr));
            if c < 0 || r < 0 || c >= w || r >= h {
                return false;
            }
            let i = (r * w + c) as usize;
            if !cells[i].is_free() {
                return false;
            }
            visit(c as usize, r as usize, i);
            true
        });
    }

    /// [`ViewRays::cast_wedge`] over a window `w` cells wide of sight codes (row order) instead
    /// of a grid: the rays within `half` radians of grid angle `heading` from window cell
    /// `(col, row)`, each stopped by the first [`WALL`] or the window's edge (a straight ray
    /// that leaves a rectangle does not come back). Calls `visit` with the code of every other
    /// cell reached (a cell may come more than once). `offsets` is
    /// [`ViewRays::offsets_for`]`(w)`.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn cast_wedge_codes(
        &self,
        codes: &[u32],
        w: usize,
        offsets: &[isize],
        (col, row): (usize, usize),
        heading: f64,
        half: f64,
        mut visit: impl FnMut(u32),
    ) {
        debug_assert_eq!(offsets.len(), self.cells.len());
        let h = codes.len() / w.max(1);
        let (first, count) = self.span(heading.rem_euclid(TAU), half);
        let (c0, r0, wi, hi) = (col as i64, row as i64, w as i64, h as i64);
        let e = self.extent;
        if c0 >= e && r0 >= e && c0 + e < wi && r0 + e < hi {
            // Every ray stays inside: no edge to test, one offset read per cell.
            let base = (r0 * wi + c0) as isize;
            self.walk(first, count, |j| {
                let code = codes[(base + offsets[j]) as usize];
                code != WALL && {
                    visit(code);
                    true
                }
            });
            return;
        }
        self.walk(first, count, |j| {
            let (dc, dr) = self.cells[j];
            let (c, r) = (c0 + i64::from(dc), r0 + i64::from(dr));
            if c < 0 || r < 0 || c >= wi || r >= hi {
                return false;
            }
            let code = codes[(r * wi + c) as usize];
            code != WALL && {
                visit(code);
                true
            }
        });
    }
}

/// The cells a ray at grid angle `angle` crosses out to `range` cells from the centre of the
/// camera's cell, without repeats; the camera's own cell first.
fn ray(angle: f64, range: f64) -> Vec<(i32, i32)> {
    let (s, c) = angle.sin_cos();
    let mut cells: Vec<(i32, i32)> = vec![(0, 0)];
    let mut t = RAY_STEP_CELLS;
    while t <= range {
        let cell = ((0.5 + c * t).floor() as i32, (0.5 - s * t).floor() as i32);
        if cells.last() != Some(&cell) {
            cells.push(cell);
        }
        t += RAY_STEP_CELLS;
    }
    cells
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use roomtour_robot::grid::Cell;

    #[test]
    fn a_wall_occludes_and_the_fov_limits() {
        // 0.1 m cells, a wall across column 30.
        let mut g = OccupancyGrid::filled(60, 60, Cell::Free, 0.1, Pose2D::default()).unwrap();
        for r in 0..60 {
            g.set(30, r, Cell::Occupied);
        }
        let cam = CameraModel {
            range_m: 2.5,
            fov_deg: 90.0,
            mount: Pose2D::default(),
            height_m: 0.4,
        };
        let rays = ViewRays::new(cam, 0.1);
        let (x, y) = g.cell_center(20, 30);
        let mut seen = vec![false; 3600];
        rays.cast_fov(&g, None, Pose2D::new(x, y, 0.0), |_, _, i| seen[i] = true);
        // Ahead up to the wall, nothing behind it, nothing behind the camera.
        assert!(seen[30 * 60 + 29]);
        assert!(!seen[30 * 60 + 31]);
        assert!(!seen[30 * 60 + 10]);
        // Within the 45° half angle: (29, 22) is seen, (22, 20) (63° off axis) is not.
        assert!(seen[22 * 60 + 29]);
        assert!(!seen[20 * 60 + 22]);
    }

    /// Random grids (walls and clutter), random camera cells and headings: the cast over the
    /// window's codes with the offset table reaches exactly the cells that walking every ray
    /// of the wedge on its own, cell by cell to its first wall or the edge, reaches.
    #[test]
    fn the_offset_table_casts_what_each_ray_reaches() {
        let mut x: u64 = 0x9e37_79b9_7f4a_7c15;
        let mut next = move || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x
        };
        let cam = CameraModel {
            range_m: 1.2,
            fov_deg: 90.0,
            mount: Pose2D::default(),
            height_m: 0.4,
        };
        let rays = ViewRays::new(cam, 0.05);
        for (w, h, clutter) in [(70usize, 60usize, 3u64), (90, 90, 8), (40, 75, 15)] {
            let codes: Vec<u32> = (0..w * h)
                .map(|i| {
                    if next() % 100 < clutter {
                        WALL
                    } else {
                        i as u32
                    }
                })
                .collect();
            let offsets = rays.offsets_for(w);
            for _ in 0..60 {
                let (col, row) = ((next() % w as u64) as usize, (next() % h as u64) as usize);
                let heading = (next() % 10_000) as f64 / 10_000.0 * TAU;
                let half = [0.3, 0.79, PI][(next() % 3) as usize];
                let mut got = vec![false; w * h];
                rays.cast_wedge_codes(&codes, w, &offsets, (col, row), heading, half, |c| {
                    got[c as usize] = true;
                });
                let mut want = vec![false; w * h];
                let (first, count) = rays.span(heading, half);
                for k in first..first + count {
                    let k = k.rem_euclid(rays.rays() as i64) as usize;
                    for &(dc, dr) in &rays.cells[rays.starts[k]..rays.starts[k + 1]] {
                        let (c, r) = (col as i64 + i64::from(dc), row as i64 + i64::from(dr));
                        if c < 0 || r < 0 || c >= w as i64 || r >= h as i64 {
                            break;
                        }
                        let code = codes[r as usize * w + c as usize];
                        if code == WALL {
                            break;
                        }
                        want[code as usize] = true;
                    }
                }
                assert_eq!(
                    got, want,
                    "{w}x{h} at ({col}, {row}) heading {heading} half {half}"
                );
            }
        }
    }

    /// On a grid, the cast with the offset table reaches what the bounds-checked one does.
    #[test]
    fn the_grid_cast_with_offsets_matches_the_checked_one() {
        let mut x: u64 = 0x1234_5678;
        let mut next = move || {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            x
        };
        let (w, h) = (150, 130);
        let mut g = OccupancyGrid::filled(w, h, Cell::Free, 0.05, Pose2D::default()).unwrap();
        for r in 0..h {
            for c in 0..w {
                if next() % 100 < 4 {
                    g.set(c, r, Cell::Occupied);
                }
            }
        }
        let rays = ViewRays::new(CameraModel::default(), 0.05);
        let offsets = rays.offsets_for(w);
        for _ in 0..200 {
            let robot = Pose2D::new(
                (next() % 7500) as f64 / 1000.0,
                (next() % 6500) as f64 / 1000.0,
                (next() % 6283) as f64 / 1000.0,
            );
            let (mut a, mut b) = (vec![false; w * h], vec![false; w * h]);
            rays.cast_fov(&g, Some(&offsets), robot, |_, _, i| a[i] = true);
            rays.cast_fov(&g, None, robot, |_, _, i| b[i] = true);
            assert_eq!(a, b, "robot at {robot:?}");
        }
    }
}
