//! Where to look at a room from, and from where to approach a target.
//!
//! * [`inspection_points`]: a grid of points every `step` metres over a room's bounding box,
//!   kept where the label is the room's, the inflated map is free and the clearance to static
//!   obstacles is enough.
//! * [`order_cheapest_next`]: visits them greedily, always driving to the point with the
//!   shortest grid path from where the robot is; unreachable points are reported.
//! * [`perimeter_poses`]: candidate poses on a circle around a target, facing it, free ones
//!   first and the ones on the robot's side before the far side.

use std::f64::consts::TAU;

use roomtour_core::limits;
use roomtour_robot::Pose2D;
use roomtour_robot::grid::path::{PassFn, Passable, nearest_target};
use thiserror::Error;

use crate::inflation::InflatedMap;

/// Errors of inspection planning.
#[derive(Debug, Clone, Error, PartialEq)]
pub enum InspectionError {
    /// The label grid is not the map's size.
    #[error("label grid has {got} cells, the map {width}x{height} needs {expected}")]
    LabelSize {
        /// Map width.
        width: usize,
        /// Map height.
        height: usize,
        /// `width × height`.
        expected: usize,
        /// Labels supplied.
        got: usize,
    },
    /// An option is outside its range.
    #[error(transparent)]
    Option(#[from] BadOption),
    /// The robot's position has no free cell of the inflated map near it.
    #[error("position ({0}, {1}) has no free cell of the inflated map within 0.5 m")]
    StartBlocked(f64, f64),
    /// Radius or count of perimeter poses is unusable.
    #[error("perimeter needs a radius > 0 m and at least one pose, got {radius} m and {count}")]
    BadPerimeter {
        /// The radius (m).
        radius: f64,
        /// The number of poses.
        count: usize,
    },
}

/// A box of cells, bounds included.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CellBox {
    /// Leftmost column.
    pub min_col: usize,
    /// Top row.
    pub min_row: usize,
    /// Rightmost column.
    pub max_col: usize,
    /// Bottom row.
    pub max_row: usize,
}

/// The bounding box of the cells labelled `room` in a `width`-wide label grid.
///
/// Called once or more per room on the whole label grid, so it must be cheap per cell: a row
/// is first tested without branches (the compiler vectorises it), and only the rows holding
/// the room are searched for their first and last cell.
pub fn room_bbox<L: Copy + PartialEq>(labels: &[L], width: usize, room: L) -> Option<CellBox> {
    let mut b: Option<CellBox> = None;
    for (r, row) in labels.chunks(width.max(1)).enumerate() {
        if !row.iter().fold(false, |any, &l| any | (l == room)) {
            continue;
        }
        // The row holds the room, so both searches find a cell.
        let (Some(first), Some(last)) = (
            row.iter().position(|&l| l == room),
            row.iter().rposition(|&l| l == room),
        ) else {
            continue;
        };
        let bb = b.get_or_insert(CellBox {
            min_col: first,
            min_row: r,
            max_col: last,
            max_row: r,
        });
        bb.min_col = bb.min_col.min(first);
        bb.max_col = bb.max_col.max(last);
        bb.max_row = r;
    }
    b
}

/// An [`InspectionOptions`] field outside its range.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("{field}: {source}")]
pub struct BadOption {
    /// The field's name (as `InspectRoom`'s parameter).
    pub field: &'static str,
    /// Its value and range.
    pub source: limits::RangeError,
}

/// How dense and how far from walls inspection points are: the home of `InspectRoom`'s grid
/// parameters (`step_m`, `clearance_m`), their defaults and their one check.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct InspectionOptions {
    /// Spacing of the grid (m), in [`limits::POSE_GRID_STEP_M`].
    pub step_m: f64,
    /// Least distance (m) from a point to the nearest static obstacle, in
    /// [`limits::CLEARANCE_M`].
    pub clearance_m: f64,
}

impl Default for InspectionOptions {
    fn default() -> Self {
        Self {
            step_m: 1.5,
            clearance_m: 0.4,
        }
    }
}

impl InspectionOptions {
    /// Checks every field against its range; the error names the field.
    pub fn check(&self) -> Result<(), BadOption> {
        let field = |field: &'static str, value: f64, range: &limits::Range| {
            range
                .check(value)
                .map(drop)
                .map_err(|source| BadOption { field, source })
        };
        field("step_m", self.step_m, &limits::POSE_GRID_STEP_M)?;
        field("clearance_m", self.clearance_m, &limits::CLEARANCE_M)
    }
}

/// Inspection points (map frame, at cell centres) of the room labelled `room`: a grid centred
/// in `bbox`, every `step_m`, in row-major order.
pub fn inspection_points<L: Copy + PartialEq>(
    map: &InflatedMap,
    labels: &[L],
    room: L,
    bbox: CellBox,
    options: InspectionOptions,
) -> Result<Vec<(f64, f64)>, InspectionError> {
    let (w, h) = (map.width(), map.height());
    if labels.len() != w * h {
        return Err(InspectionError::LabelSize {
            width: w,
            height: h,
            expected: w * h,
            got: labels.len(),
        });
    }
    options.check()?;
    let step = options.step_m;
    // At most one point per cell.
    let s = (step / map.resolution()).max(1.0);
    let max_col = bbox.max_col.min(w.saturating_sub(1));
    let max_row = bbox.max_row.min(h.saturating_sub(1));
    if bbox.min_col > max_col || bbox.min_row > max_row {
        return Ok(Vec::new());
    }
    let axis = |lo: usize, hi: usize| -> Vec<usize> {
        let span = (hi + 1 - lo) as f64;
        let n = ((span / s).floor() as usize).max(1);
        let offset = (span - (n - 1) as f64 * s) / 2.0;
        (0..n)
            .map(|k| ((lo as f64 + offset + k as f64 * s).floor() as usize).min(hi))
            .collect()
    };
    let cols = axis(bbox.min_col, max_col);
    let mut out = Vec::new();
    for row in axis(bbox.min_row, max_row) {
        for &col in &cols {
            let keep = labels[row * w + col] == room
                && map.is_free_cell(col, row)
                && map
                    .clearance_m(col, row)
                    .is_some_and(|d| d + 1e-9 >= options.clearance_m);
            if keep {
                out.push(map.cell_center(col, row));
            }
        }
    }
    Ok(out)
}

/// Inspection poses in visiting order.
#[derive(Debug, Clone, PartialEq)]
pub struct InspectionRoute {
    /// The poses; each faces the way the robot arrives.
    pub poses: Vec<Pose2D>,
    /// Points with no path from the robot (in the order given).
    pub unreachable: Vec<(f64, f64)>,
    /// Total grid path length (m) from the start through all poses.
    pub length_m: f64,
}

/// Orders `points` cheapest-next from `from`: each next point is the one with the shortest
/// grid path (on the inflated map) from the previous one. Searches first in a window around
/// the points (1 m margin) and only then on the whole map.
pub fn order_cheapest_next(
    map: &InflatedMap,
    from: Pose2D,
    points: &[(f64, f64)],
) -> Result<InspectionRoute, InspectionError> {
    let mut at = map
        .nearest_free_cell(from.x, from.y, 0.5)
        .ok_or(InspectionError::StartBlocked(from.x, from.y))?;
    let mut route = InspectionRoute {
        poses: Vec::with_capacity(points.len()),
        unreachable: Vec::new(),
        length_m: 0.0,
    };
    // Points off the map or blocked cannot be reached at all.
    let mut left: Vec<((usize, usize), (f64, f64))> = Vec::with_capacity(points.len());
    for &p in points {
        match map
            .cell_at(p.0, p.1)
            .filter(|&(c, r)| map.is_free_cell(c, r))
        {
            Some(cell) => left.push((cell, p)),
            None => route.unreachable.push(p),
        }
    }
    let margin = (1.0 / map.resolution()).ceil() as usize;
    let mut yaw = from.yaw;
    while !left.is_empty() {
        let cells: Vec<(usize, usize)> = left.iter().map(|(c, _)| *c).collect();
        let Some((k, path)) = nearest_in_window(map, at, &cells, margin) else {
            route.unreachable.extend(left.iter().map(|(_, p)| *p));
            break;
        };
        if let [.., a, b] = path.cells.as_slice() {
            yaw = (a.1 as f64 - b.1 as f64).atan2(b.0 as f64 - a.0 as f64) + map_yaw(map);
        }
        let (_, p) = left.remove(k);
        route.poses.push(Pose2D::new(p.0, p.1, yaw));
        route.length_m += path.length_m(map.resolution());
        at = cells[k];
    }
    Ok(route)
}

/// The yaw of the map's image axes in the map frame.
fn map_yaw(map: &InflatedMap) -> f64 {
    map.transform().origin().yaw
}

/// [`nearest_target`] in the bounding window of `from` and `targets` plus `margin`, then on
/// the whole map if nothing is reachable inside the window.
fn nearest_in_window(
    map: &InflatedMap,
    from: (usize, usize),
    targets: &[(usize, usize)],
    margin: usize,
) -> Option<(usize, roomtour_robot::grid::path::GridPath)> {
    let (mut c0, mut r0, mut c1, mut r1) = (from.0, from.1, from.0, from.1);
    for &(c, r) in targets {
        (c0, r0, c1, r1) = (c0.min(c), r0.min(r), c1.max(c), r1.max(r));
    }
    let c0 = c0.saturating_sub(margin);
    let r0 = r0.saturating_sub(margin);
    let c1 = (c1 + margin).min(map.width() - 1);
    let r1 = (r1 + margin).min(map.height() - 1);
    let whole = c0 == 0 && r0 == 0 && c1 == map.width() - 1 && r1 == map.height() - 1;
    if !whole {
        let window = PassFn::new(c1 + 1 - c0, r1 + 1 - r0, |c, r| {
            map.is_passable(c + c0, r + r0)
        });
        let local: Vec<(usize, usize)> = targets.iter().map(|&(c, r)| (c - c0, r - r0)).collect();
        if let Ok(Some((k, mut path))) = nearest_target(&window, (from.0 - c0, from.1 - r0), &local)
        {
            for cell in &mut path.cells {
                *cell = (cell.0 + c0, cell.1 + r0);
            }
            return Some((k, path));
        }
    }
    nearest_target(map, from, targets).ok().flatten()
}

/// A candidate pose near a target.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ApproachPose {
    /// The pose, facing the target.
    pub pose: Pose2D,
    /// Whether the inflated map is free there.
    pub free: bool,
}

/// `count` poses on the circle of `radius_m` around `target`, each facing the target. Free
/// poses come first; within each group the poses nearest (in angle) to the direction of
/// `from` come first, so the robot approaches from its own side.
pub fn perimeter_poses(
    map: &InflatedMap,
    target: (f64, f64),
    radius_m: f64,
    count: usize,
    from: Option<(f64, f64)>,
) -> Result<Vec<ApproachPose>, InspectionError> {
    if !(radius_m.is_finite() && radius_m > 0.0) || count == 0 || count > 3600 {
        return Err(InspectionError::BadPerimeter {
            radius: radius_m,
            count,
        });
    }
    let toward = from
        .map(|(x, y)| (y - target.1).atan2(x - target.0))
        .filter(|a| a.is_finite())
        .unwrap_or(0.0);
    let mut out: Vec<(f64, ApproachPose)> = (0..count)
        .map(|k| {
            let off = TAU * k as f64 / count as f64;
            let a = toward + off;
            let (x, y) = (target.0 + radius_m * a.cos(), target.1 + radius_m * a.sin());
            let yaw = (target.1 - y).atan2(target.0 - x);
            let angular = off.min(TAU - off);
            let pose = Pose2D::new(x, y, yaw);
            (
                angular,
                ApproachPose {
                    pose,
                    free: map.is_free(x, y),
                },
            )
        })
        .collect();
    out.sort_by(|a, b| b.1.free.cmp(&a.1.free).then(a.0.total_cmp(&b.0)));
    Ok(out.into_iter().map(|(_, p)| p).collect())
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]

    use super::*;
    use crate::inflation::InflationOptions;
    use proptest::prelude::*;
    use roomtour_robot::grid::{Cell, OccupancyGrid};

    /// Two rooms (0.05 m cells): room 1 is columns 0..100, room 2 columns 100..160, a wall
    /// at columns 98..102 with a door in rows 40..60, and a 20×20 table in room 1.
    fn two_rooms() -> (OccupancyGrid, Vec<u32>) {
        let (w, h) = (160, 100);
        let mut g =
            OccupancyGrid::filled(w, h, Cell::Free, 0.05, Pose2D::new(1.0, -2.0, 0.0)).unwrap();
        let mut labels = vec![0u32; w * h];
        for r in 0..h {
            for c in 0..w {
                let frame = c < 2 || r < 2 || c >= w - 2 || r >= h - 2;
                let wall = (98..102).contains(&c) && !(40..60).contains(&r);
                let table = (30..50).contains(&c) && (30..50).contains(&r);
                if frame || wall || table {
                    g.set(c, r, Cell::Occupied);
                } else {
                    labels[r * w + c] = if c < 100 { 1 } else { 2 };
                }
            }
        }
        (g, labels)
    }

    fn map_of(g: &OccupancyGrid) -> InflatedMap {
        InflatedMap::new(
            g,
            InflationOptions {
                robot_radius: 0.25,
                unknown_is_obstacle: true,
            },
        )
        .unwrap()
    }

    #[test]
    fn bbox_of_a_room() {
        let (g, labels) = two_rooms();
        let b = room_bbox(&labels, g.width(), 2).unwrap();
        assert_eq!(
            b,
            CellBox {
                min_col: 100,
                min_row: 2,
                max_col: 157,
                max_row: 97
            }
        );
        assert_eq!(room_bbox(&labels, g.width(), 9), None);
    }

    #[test]
    fn points_are_in_the_room_free_and_clear() {
        let (g, labels) = two_rooms();
        let map = map_of(&g);
        let opts = InspectionOptions {
            step_m: 0.5,
            clearance_m: 0.4,
        };
        let bbox = room_bbox(&labels, g.width(), 1).unwrap();
        let pts = inspection_points(&map, &labels, 1, bbox, opts).unwrap();
        assert!(pts.len() > 10, "{}", pts.len());
        for &(x, y) in &pts {
            let (c, r) = map.cell_at(x, y).unwrap();
            assert_eq!(labels[r * g.width() + c], 1);
            assert!(map.is_free(x, y));
            assert!(map.clearance_m(c, r).unwrap() >= 0.4 - 1e-9);
        }
        // Neighbouring points are one step apart (10 cells).
        let (a, b) = (pts[0], pts[1]);
        assert!(((a.0 - b.0).abs() - 0.5).abs() < 1e-9 && (a.1 - b.1).abs() < 1e-9);
        // Nothing on or next to the table.
        assert!(pts.iter().all(|&(x, y)| {
            let (c, r) = map.cell_at(x, y).unwrap();
            !((22..58).contains(&c) && (22..58).contains(&r))
        }));
        assert!(matches!(
            inspection_points(&map, &labels[1..], 1, bbox, opts),
            Err(InspectionError::LabelSize { .. })
        ));
        assert!(matches!(
            inspection_points(
                &map,
                &labels,
                1,
                bbox,
                InspectionOptions {
                    step_m: 0.0,
                    ..opts
                }
            ),
            Err(InspectionError::Option(BadOption {
                field: "step_m",
                ..
            }))
        ));
    }

    #[test]
    fn cheapest_next_is_greedy_by_path_and_reports_unreachable() {
        let (g, labels) = two_rooms();
        let map = map_of(&g);
        let opts = InspectionOptions {
            step_m: 1.0,
            clearance_m: 0.3,
        };
        let bbox = room_bbox(&labels, g.width(), 2).unwrap();
        let mut pts = inspection_points(&map, &labels, 2, bbox, opts).unwrap();
        let outside = (-50.0, -50.0);
        pts.push(outside);
        let start = Pose2D::new(g.cell_center(20, 50).0, g.cell_center(20, 50).1, 0.0);
        let route = order_cheapest_next(&map, start, &pts).unwrap();
        assert_eq!(route.unreachable, vec![outside]);
        assert_eq!(route.poses.len(), pts.len() - 1);
        // The first point is in the room's west column (x = 119), next to the door.
        let first = map.cell_at(route.poses[0].x, route.poses[0].y).unwrap();
        assert!(
            first.0 == 119 && (first.1 == 40 || first.1 == 60),
            "{first:?}"
        );
        // Greedy by path: each chosen point is the nearest by path among those left.
        let mut at = map.nearest_free_cell(start.x, start.y, 0.5).unwrap();
        let mut left: Vec<(usize, usize)> = route
            .poses
            .iter()
            .map(|p| map.cell_at(p.x, p.y).unwrap())
            .collect();
        let mut total = 0.0;
        while !left.is_empty() {
            let tree = roomtour_robot::grid::path::dijkstra(&map, at).unwrap();
            let d = |c: &(usize, usize)| tree.distance(c.0, c.1).unwrap();
            let best = left.iter().map(d).fold(f64::INFINITY, f64::min);
            let chosen = left.remove(0);
            assert!(d(&chosen) <= best + 1e-9);
            total += d(&chosen) * 0.05;
            at = chosen;
        }
        assert!((total - route.length_m).abs() < 1e-6);
        for p in &route.poses {
            assert!(map.is_free(p.x, p.y));
        }
    }

    #[test]
    fn closed_off_points_are_unreachable() {
        let (mut g, labels) = two_rooms();
        for r in 40..60 {
            for c in 98..102 {
                g.set(c, r, Cell::Occupied);
            }
        }
        let map = map_of(&g);
        let bbox = room_bbox(&labels, g.width(), 2).unwrap();
        let pts = inspection_points(&map, &labels, 2, bbox, InspectionOptions::default()).unwrap();
        let (x, y) = g.cell_center(20, 50);
        let route = order_cheapest_next(&map, Pose2D::new(x, y, 0.0), &pts).unwrap();
        assert!(route.poses.is_empty());
        assert_eq!(route.unreachable, pts);
    }

    #[test]
    fn perimeter_free_first_and_robot_side_first() {
        let (g, _) = two_rooms();
        let map = map_of(&g);
        // Target next to the north frame: the northern half of the circle is blocked.
        let target = g.cell_center(150, 8);
        let from = g.cell_center(150, 60);
        let poses = perimeter_poses(&map, target, 0.3, 8, Some(from)).unwrap();
        assert_eq!(poses.len(), 8);
        let firsts_free = poses.iter().take_while(|p| p.free).count();
        assert!(firsts_free >= 1 && poses[firsts_free..].iter().all(|p| !p.free));
        // The first pose is straight south of the target (towards the robot).
        assert!((poses[0].pose.x - target.0).abs() < 1e-9 && poses[0].pose.y < target.1);
        assert!(perimeter_poses(&map, target, 0.0, 8, None).is_err());
        assert!(perimeter_poses(&map, target, 1.0, 0, None).is_err());
    }

    proptest! {
        #[test]
        fn inspection_points_are_in_the_room_free_and_clear(
            step in 0.1f64..1.5,
            clearance in 0.0f64..0.8,
            room in 1u32..3,
        ) {
            let (g, labels) = two_rooms();
            let map = map_of(&g);
            let bbox = room_bbox(&labels, g.width(), room).unwrap();
            let opts = InspectionOptions { step_m: step, clearance_m: clearance };
            let pts = inspection_points(&map, &labels, room, bbox, opts).unwrap();
            for &(x, y) in &pts {
                let (c, r) = map.cell_at(x, y).unwrap();
                prop_assert_eq!(labels[r * g.width() + c], room);
                prop_assert!(map.is_free(x, y));
                prop_assert!(map.clearance_m(c, r).unwrap() + 1e-9 >= clearance);
            }
            // A coarse step over a wide room keeps some points unless the clearance is more
            // than the room allows (rooms are 2.4+ m wide, so 0.8 m clearance fits).
            prop_assert!(!pts.is_empty());
        }

        #[test]
        fn perimeter_poses_face_the_target(
            tx in 1.5f64..8.0, ty in -1.5f64..2.5, radius in 0.1f64..2.0, count in 1usize..24,
            fx in -5.0f64..15.0, fy in -5.0f64..5.0,
        ) {
            let (g, _) = two_rooms();
            let map = map_of(&g);
            let poses = perimeter_poses(&map, (tx, ty), radius, count, Some((fx, fy))).unwrap();
            prop_assert_eq!(poses.len(), count);
            for p in poses {
                let d = (p.pose.x - tx).hypot(p.pose.y - ty);
                prop_assert!((d - radius).abs() < 1e-9);
                // Heading vector points at the target.
                let (hx, hy) = (p.pose.yaw.cos(), p.pose.yaw.sin());
                prop_assert!(((tx - p.pose.x) * hx + (ty - p.pose.y) * hy - radius).abs() < 1e-9);
                prop_assert_eq!(p.free, map.is_free(p.pose.x, p.pose.y));
            }
        }
    }
}
