//! The simulated camera: which cells it sees from a pose (ray casting on the grid with rays
//! precomputed once as cell offsets), which of those are floor the robot can reach (coverage),
//! and noisy detections of the dirt and markers in view, expressed in the camera frame.
//!
//! The camera frame follows REP 103 body axes: x forward along the optical axis, y left, z up.

use std::collections::HashMap;
use std::f64::consts::{PI, TAU};

use nalgebra::{Isometry3, Translation3, UnitQuaternion};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use roomtour_robot::grid::{BitSet, OccupancyGrid};
use roomtour_robot::{Detection, Pose2D};

use super::report::DirtTruth;
use super::world::{CameraConfig, Marker};

/// The label of dirt detections.
pub const DIRT_LABEL: &str = "dirt";
/// The frame id of detections.
pub const CAMERA_FRAME: &str = "camera";

/// The precomputed rays, evenly around the full circle: the cell offsets (dcol, drow) each
/// passes, nearest first.
struct Rays {
    /// The cells of every ray, one after the other.
    cells: Vec<(i32, i32)>,
    /// Where each ray starts in `cells` (one more entry than rays: the end).
    starts: Vec<usize>,
    /// How many first cells each ray has in common with the ray before it (the last ray for
    /// the first).
    shared: Vec<usize>,
    /// The offset of each of `cells` in the map's cells (row order), and the largest |dcol|
    /// or |drow|: from a camera cell at least that far from the edges no ray leaves the map.
    offsets: Vec<isize>,
    extent: usize,
}

impl Rays {
    /// `n` rays out to `range_cells` on a map `width` cells wide.
    fn new(n: usize, range_cells: f64, width: usize) -> Self {
        let mut cells = Vec::new();
        let mut starts = vec![0];
        for i in 0..n {
            cells.extend(ray(TAU * i as f64 / n as f64, range_cells));
            starts.push(cells.len());
        }
        let of = |k: usize| &cells[starts[k]..starts[k + 1]];
        let shared = (0..n)
            .map(|k| {
                let (a, b) = (of(k), of((k + n - 1) % n));
                a.iter().zip(b).take_while(|(x, y)| x == y).count()
            })
            .collect();
        let offsets = cells
            .iter()
            .map(|&(dc, dr)| dr as isize * width as isize + dc as isize)
            .collect();
        let extent = cells
            .iter()
            .map(|&(dc, dr)| dc.unsigned_abs().max(dr.unsigned_abs()) as usize)
            .max()
            .unwrap_or(0);
        Self {
            cells,
            starts,
            shared,
            offsets,
            extent,
        }
    }

    fn len(&self) -> usize {
        self.starts.len() - 1
    }
}

/// What a cast depends on besides the map: the camera's cell and its rays (first, count).
type CastKey = (usize, usize, usize, usize);

/// The last cast: its key, and whether it marked the cells it reached.
type LastCast = (CastKey, bool);

/// What can be seen, indexed by square buckets one camera range wide.
enum Thing {
    Dirt(usize),
    Marker(usize),
}

pub(crate) struct Camera {
    config: CameraConfig,
    fov: f64,
    /// Map-frame angle of the grid's +col axis (the map origin's yaw).
    grid_yaw: f64,
    rays: Rays,
    /// The last cast, while the map has not changed since: a frame with the same key reaches
    /// the same cells (the robot standing still, or moving within one cell).
    last_cast: Option<LastCast>,
    /// Cells the current frame reached, to test objects against, and their indices (to clear
    /// them at the next frame without touching the rest of the map).
    reached: BitSet,
    reached_cells: Vec<usize>,
    seen: BitSet,
    floor: BitSet,
    floor_total: usize,
    floor_seen: usize,
    buckets: HashMap<(i64, i64), Vec<Thing>>,
    bucket_m: f64,
}

impl Camera {
    /// A camera for `grid`; `floor` marks the cells coverage counts.
    pub(crate) fn new(
        config: CameraConfig,
        grid: &OccupancyGrid,
        floor: BitSet,
        dirt: &[DirtTruth],
        markers: &[Marker],
    ) -> Self {
        let res = grid.resolution();
        let range_cells = config.model.range_m / res;
        // About one ray per cell on the outer rim, so every cell in range is crossed by a ray.
        let n_rays = ((TAU * range_cells * 1.25).ceil() as usize).clamp(8, 1 << 16);
        let rays = Rays::new(n_rays, range_cells, grid.width());
        let bucket_m = config.model.range_m.max(res);
        let mut buckets: HashMap<(i64, i64), Vec<Thing>> = HashMap::new();
        let key = |x: f64, y: f64| ((x / bucket_m).floor() as i64, (y / bucket_m).floor() as i64);
        for (i, d) in dirt.iter().enumerate() {
            buckets
                .entry(key(d.x, d.y))
                .or_default()
                .push(Thing::Dirt(i));
        }
        for (i, m) in markers.iter().enumerate() {
            buckets
                .entry(key(m.x, m.y))
                .or_default()
                .push(Thing::Marker(i));
        }
        let floor_total = floor.count_ones();
        Self {
            fov: config.model.fov_rad(),
            config,
            grid_yaw: grid.origin().yaw,
            rays,
            last_cast: None,
            reached: BitSet::new(grid.cells().len()),
            reached_cells: Vec::new(),
            seen: BitSet::new(grid.cells().len()),
            floor,
            floor_total,
            floor_seen: 0,
            buckets,
            bucket_m,
        }
    }

    /// Forgets the last cast: the map changed (a blocked area appeared or cleared).
    pub(crate) fn map_changed(&mut self) {
        self.last_cast = None;
    }

    /// The camera's pose in the map frame for robot pose `robot`.
    pub(crate) fn pose_in_map(&self, robot: Pose2D) -> Pose2D {
        self.config.model.pose_in_map(robot)
    }

    /// base_link ← camera.
    fn mount_iso(&self) -> Isometry3<f64> {
        let m = self.config.model.mount;
        Isometry3::from_parts(
            Translation3::new(m.x, m.y, self.config.model.height_m),
            UnitQuaternion::from_euler_angles(0.0, 0.0, m.yaw),
        )
    }

    /// Takes one frame from robot pose `robot` at time `stamp`: marks what it sees and returns
    /// the detections (each object in view, unless missed with probability `miss`).
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn frame(
        &mut self,
        grid: &OccupancyGrid,
        robot: Pose2D,
        stamp: f64,
        dirt: &mut [DirtTruth],
        markers: &[Marker],
        miss: f64,
        rng: &mut ChaCha8Rng,
    ) -> Vec<Detection> {
        let cam = self.pose_in_map(robot);
        let Some((cc, cr)) = grid.cell_at(cam.x, cam.y) else {
            return Vec::new();
        };
        // Which cells the rays reached matters only for an object within range and field of
        // view: most frames have none.
        let (bx, by) = (
            (cam.x / self.bucket_m).floor() as i64,
            (cam.y / self.bucket_m).floor() as i64,
        );
        let mut near = false;
        for dy in -1..=1 {
            for dx in -1..=1 {
                for thing in self.buckets.get(&(bx + dx, by + dy)).into_iter().flatten() {
                    let (x, y) = match *thing {
                        Thing::Dirt(i) if dirt[i].cleaned_at_s.is_none() => (dirt[i].x, dirt[i].y),
                        Thing::Dirt(_) => continue,
                        Thing::Marker(i) => (markers[i].x, markers[i].y),
                    };
                    near |= self.in_range_and_view(cam, x, y);
                }
            }
        }
        self.cast(grid, cam, cc, cr, near);
        if !near {
            return Vec::new();
        }

        let to_map = vec![robot.to_isometry3(), self.mount_iso()];
        let camera_from_map = (to_map[0] * to_map[1]).inverse();
        let mut out = Vec::new();
        for dy in -1..=1 {
            for dx in -1..=1 {
                let Some(things) = self.buckets.get(&(bx + dx, by + dy)) else {
                    continue;
                };
                for thing in things {
                    let (label, x, y, z, yaw, own_cell_only) = match *thing {
                        Thing::Dirt(i) if dirt[i].cleaned_at_s.is_none() => {
                            let d = &dirt[i];
                            (DIRT_LABEL.to_string(), d.x, d.y, 0.0, 0.0, true)
                        }
                        Thing::Dirt(_) => continue,
                        Thing::Marker(i) => {
                            let m = &markers[i];
                            (m.label.clone(), m.x, m.y, m.z, m.yaw, false)
                        }
                    };
                    if !self.in_view(grid, cam, x, y, own_cell_only) {
                        continue;
                    }
                    if miss > 0.0 && rng.gen_bool(miss) {
                        continue;
                    }
                    let (nx, ny) = (gaussian(rng), gaussian(rng));
                    let sigma = self.config.noise_m;
                    let in_map = Isometry3::from_parts(
                        Translation3::new(x + sigma * nx, y + sigma * ny, z),
                        UnitQuaternion::from_euler_angles(0.0, 0.0, yaw),
                    );
                    if let Thing::Dirt(i) = *thing {
                        dirt[i].detections += 1;
                    }
                    out.push(Detection {
                        label,
                        pose: camera_from_map * in_map,
                        frame_id: CAMERA_FRAME.to_string(),
                        stamp,
                        to_map: to_map.clone(),
                    });
                }
            }
        }
        out
    }

    /// Casts the rays of the field of view from cell (`cc`, `cr`), counting newly seen floor
    /// and, with `mark`, stamping every cell they reach (up to and including the first
    /// obstacle). A cell a ray shares with the ray before it is not walked again: where that
    /// one went on past the shared cells they were all passed, and where it stopped among them
    /// this one stops there too. A cast like the last one (same cell and rays, map unchanged,
    /// marked if `mark`) is not repeated.
    fn cast(&mut self, grid: &OccupancyGrid, cam: Pose2D, cc: usize, cr: usize, mark: bool) {
        let n = self.rays.len();
        let heading = (cam.yaw - self.grid_yaw).rem_euclid(TAU);
        let half = (self.fov / 2.0).min(PI);
        let first = ((heading - half) / TAU * n as f64).floor() as i64;
        let last = ((heading + half) / TAU * n as f64).ceil() as i64;
        let count = ((last - first) as usize).min(n);
        let key = (cc, cr, first.rem_euclid(n as i64) as usize, count);
        if let Some((k, marked)) = self.last_cast
            && k == key
            && (marked || !mark)
        {
            return;
        }
        self.last_cast = Some((key, mark));
        let (w, h) = (grid.width(), grid.height());
        let cells = grid.cells();
        if mark {
            for &i in &self.reached_cells {
                self.reached.set(i, false);
            }
            self.reached_cells.clear();
        }
        let e = self.rays.extent;
        // Far enough from the edges, a ray cell's index is the camera cell's plus its offset.
        let inside = cc >= e && cr >= e && cc + e < w && cr + e < h;
        let base = (cr * w + cc) as isize;
        let rays = &self.rays;
        let mut previous_stop: Option<usize> = None;
        for k in 0..count {
            let k = (key.2 + k) % n;
            let (start, end) = (rays.starts[k], rays.starts[k + 1]);
            let mut i = start;
            if let Some(stop) = previous_stop {
                if stop < rays.shared[k] {
                    continue;
                }
                i += rays.shared[k];
            }
            let mut stop = end - start;
            while i < end {
                let idx = if inside {
                    (base + rays.offsets[i]) as usize
                } else {
                    let (dc, dr) = rays.cells[i];
                    let (c, r) = (cc as i64 + i64::from(dc), cr as i64 + i64::from(dr));
                    if c < 0 || r < 0 || c >= w as i64 || r >= h as i64 {
                        stop = i - start;
                        break;
                    }
                    r as usize * w + c as usize
                };
                if mark && self.reached.insert(idx) {
                    self.reached_cells.push(idx);
                }
                if !cells[idx].is_free() {
                    stop = i - start;
                    break;
                }
                if self.seen.insert(idx) && self.floor.get(idx) {
                    self.floor_seen += 1;
                }
                i += 1;
            }
            previous_stop = Some(stop);
        }
    }

    /// Whether map point (`x`, `y`) is within the camera's range and field of view from
    /// camera pose `cam` (whether a ray reaches it aside).
    fn in_range_and_view(&self, cam: Pose2D, x: f64, y: f64) -> bool {
        let (dx, dy) = (x - cam.x, y - cam.y);
        if dx.hypot(dy) > self.config.model.range_m {
            return false;
        }
        let bearing = (dy.atan2(dx) - cam.yaw + PI).rem_euclid(TAU) - PI;
        bearing.abs() <= self.fov / 2.0
    }

    /// Whether map point (`x`, `y`) is in range, in the field of view and on a cell this frame
    /// reached (or, for markers, which may sit on a wall, next to one).
    fn in_view(
        &self,
        grid: &OccupancyGrid,
        cam: Pose2D,
        x: f64,
        y: f64,
        own_cell_only: bool,
    ) -> bool {
        if !self.in_range_and_view(cam, x, y) {
            return false;
        }
        let Some((c, r)) = grid.cell_at(x, y) else {
            return false;
        };
        let reached = |c: usize, r: usize| {
            c < grid.width() && r < grid.height() && self.reached.get(grid.index(c, r))
        };
        if own_cell_only {
            return reached(c, r);
        }
        (-1i64..=1).any(|dr| {
            (-1i64..=1).any(|dc| {
                let (nc, nr) = (c as i64 + dc, r as i64 + dr);
                nc >= 0 && nr >= 0 && reached(nc as usize, nr as usize)
            })
        })
    }

    /// Fraction of the reachable floor seen so far (1 when there is no floor).
    pub(crate) fn coverage(&self) -> f64 {
        if self.floor_total == 0 {
            1.0
        } else {
            self.floor_seen as f64 / self.floor_total as f64
        }
    }

    /// Reachable floor cells seen, and their total.
    pub(crate) fn floor_counts(&self) -> (usize, usize) {
        (self.floor_seen, self.floor_total)
    }

    /// Every cell seen so far (image order).
    pub(crate) fn seen(&self) -> Vec<bool> {
        self.seen.to_bools()
    }

    /// The floor cells coverage counts (image order).
    pub(crate) fn floor(&self) -> Vec<bool> {
        self.floor.to_bools()
    }
}

/// The cells a ray at grid angle `angle` (radians from +col, counter-clockwise as seen on the
/// map, i.e. with rows growing downwards) crosses out to `range` cells, from the centre of the
/// camera's cell, without repeats; the camera's own cell comes first.
fn ray(angle: f64, range: f64) -> Vec<(i32, i32)> {
    let (s, c) = angle.sin_cos();
    let mut cells: Vec<(i32, i32)> = vec![(0, 0)];
    let step = 0.25;
    let mut t = step;
    while t <= range {
        let cell = ((0.5 + c * t).floor() as i32, (0.5 - s * t).floor() as i32);
        if cells.last() != Some(&cell) {
            cells.push(cell);
        }
        t += step;
    }
    cells
}

/// A standard normal draw (Box–Muller).
fn gaussian(rng: &mut ChaCha8Rng) -> f64 {
    let u: f64 = rng.gen_range(f64::EPSILON..1.0);
    let v: f64 = rng.gen_range(0.0..1.0);
    (-2.0 * u.ln()).sqrt() * (TAU * v).cos()
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]

    use super::*;
    use rand::SeedableRng;
    use roomtour_robot::grid::Cell;

    /// Random cluttered grids, random poses: the cast (shared ray starts walked once, repeats
    /// not cast again) reaches and sees exactly what walking every ray of the field of view
    /// on its own does, frame after frame.
    #[test]
    fn the_cast_reaches_what_each_ray_reaches() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        for (w, h, clutter) in [(80usize, 70usize, 0.03), (120, 90, 0.1), (60, 60, 0.25)] {
            let mut grid =
                OccupancyGrid::filled(w, h, Cell::Free, 0.05, Pose2D::default()).unwrap();
            for r in 0..h {
                for c in 0..w {
                    if rng.gen_bool(clutter) {
                        grid.set(c, r, Cell::Occupied);
                    }
                }
            }
            let floor = BitSet::new(w * h);
            let mut camera = Camera::new(CameraConfig::default(), &grid, floor, &[], &[]);
            let mut seen = vec![false; w * h];
            let mut last = Pose2D::default();
            for frame in 0..80 {
                // Every fourth frame from the same pose again: nothing new is cast.
                if frame % 4 != 3 {
                    last = Pose2D::new(
                        rng.gen_range(0.0..w as f64 * 0.05),
                        rng.gen_range(0.0..h as f64 * 0.05),
                        rng.gen_range(-PI..PI),
                    );
                }
                let robot = last;
                let cam = camera.pose_in_map(robot);
                let Some((cc, cr)) = grid.cell_at(cam.x, cam.y) else {
                    continue;
                };
                // An unmarked cast first (as for a frame with nothing in view) must not keep the
                // marked one from happening.
                if frame % 2 == 0 {
                    camera.cast(&grid, cam, cc, cr, false);
                }
                camera.cast(&grid, cam, cc, cr, true);
                // Every ray of the field of view on its own.
                let n = camera.rays.len();
                let heading = (cam.yaw - grid.origin().yaw).rem_euclid(TAU);
                let half = camera.fov / 2.0;
                let first = ((heading - half) / TAU * n as f64).floor() as i64;
                let last = ((heading + half) / TAU * n as f64).ceil() as i64;
                let mut reached = vec![false; w * h];
                for k in first..last {
                    let k = k.rem_euclid(n as i64) as usize;
                    let rays = &camera.rays;
                    for &(dc, dr) in &rays.cells[rays.starts[k]..rays.starts[k + 1]] {
                        let (c, r) = (cc as i64 + i64::from(dc), cr as i64 + i64::from(dr));
                        if c < 0 || r < 0 || c >= w as i64 || r >= h as i64 {
                            break;
                        }
                        let i = r as usize * w + c as usize;
                        reached[i] = true;
                        if !grid.cells()[i].is_free() {
                            break;
                        }
                        seen[i] = true;
                    }
                }
                assert_eq!(camera.reached.to_bools(), reached, "{w}x{h} frame {frame}");
                assert_eq!(camera.seen(), seen, "{w}x{h} frame {frame}");
            }
        }
    }
}
