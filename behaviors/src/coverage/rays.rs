//! What a camera sees from one pose: rays precomputed once as cell offsets, cast over the grid
//! until the first cell that is not free (walls, furniture and unknown space occlude). The same
//! model as the simulator's camera, so that a plan predicts what the simulator will see.

use std::f64::consts::{PI, TAU};

use roomtour_core::grid::OccupancyGrid;
use roomtour_core::robot::{CameraModel, Pose2D};

/// Ray steps along a ray, in cells (fine enough not to skip a cell a ray crosses).
const RAY_STEP_CELLS: f64 = 0.25;
/// Rays per cell of the outer rim (above 1, so that every cell in range is crossed by a ray).
const RAYS_PER_RIM_CELL: f64 = 1.25;

/// The rays of a camera on a grid of one resolution: `n` rays evenly around the full circle,
/// each the list of cell offsets (dcol, drow) it crosses out to the range, nearest first.
#[derive(Debug, Clone)]
pub struct ViewRays {
    rays: Vec<Vec<(i32, i32)>>,
    camera: CameraModel,
}

impl ViewRays {
    /// The rays of `camera` on cells `resolution` metres wide.
    pub fn new(camera: CameraModel, resolution: f64) -> Self {
        let range_cells = camera.range_m / resolution;
        let n = ((TAU * range_cells * RAYS_PER_RIM_CELL).ceil() as usize).clamp(8, 1 << 16);
        let rays = (0..n)
            .map(|i| ray(TAU * i as f64 / n as f64, range_cells))
            .collect();
        Self { rays, camera }
    }

    /// The camera model the rays were made for.
    pub fn camera(&self) -> &CameraModel {
        &self.camera
    }

    /// Casts the camera's field of view for the robot at `robot` on `grid`: calls `visit` with
    /// the column, row and image index of every free cell a ray reaches (a cell may come more
    /// than once).
    pub fn cast_fov(
        &self,
        grid: &OccupancyGrid,
        robot: Pose2D,
        visit: impl FnMut(usize, usize, usize),
    ) {
        let cam = self.camera.pose_in_map(robot);
        let half = (self.camera.fov_rad() / 2.0).min(PI);
        self.cast_wedge(grid, cam, half, visit);
    }

    /// Casts the rays within `half` radians either side of the heading of camera pose `cam`
    /// (map frame); see [`ViewRays::cast_fov`].
    pub fn cast_wedge(
        &self,
        grid: &OccupancyGrid,
        cam: Pose2D,
        half: f64,
        mut visit: impl FnMut(usize, usize, usize),
    ) {
        let Some((cc, cr)) = grid.cell_at(cam.x, cam.y) else {
            return;
        };
        let n = self.rays.len();
        // Grid angles count from +col, counter-clockwise as drawn (rows grow downwards).
        let heading = (cam.yaw - grid.origin().yaw).rem_euclid(TAU);
        let first = ((heading - half) / TAU * n as f64).floor() as i64;
        let last = ((heading + half) / TAU * n as f64).ceil() as i64;
        let count = ((last - first).max(0) as usize).min(n);
        let (w, h) = (grid.width() as i64, grid.height() as i64);
        let cells = grid.cells();
        for k in 0..count as i64 {
            let ray = &self.rays[(first + k).rem_euclid(n as i64) as usize];
            for &(dc, dr) in ray {
                let (c, r) = (cc as i64 + i64::from(dc), cr as i64 + i64::from(dr));
                if c < 0 || r < 0 || c >= w || r >= h {
                    break;
                }
                let i = (r * w + c) as usize;
                if !cells[i].is_free() {
                    break;
                }
                visit(c as usize, r as usize, i);
            }
        }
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
    use roomtour_core::grid::Cell;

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
        rays.cast_fov(&g, Pose2D::new(x, y, 0.0), |_, _, i| seen[i] = true);
        // Ahead up to the wall, nothing behind it, nothing behind the camera.
        assert!(seen[30 * 60 + 29]);
        assert!(!seen[30 * 60 + 31]);
        assert!(!seen[30 * 60 + 10]);
        // Within the 45° half angle: (29, 22) is seen, (22, 20) (63° off axis) is not.
        assert!(seen[22 * 60 + 29]);
        assert!(!seen[20 * 60 + 22]);
    }
}
