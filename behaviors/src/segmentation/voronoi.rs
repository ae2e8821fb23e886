//! roomtour's Voronoi segmentation, after ipa_room_segmentation's Voronoi method (Thrun &
//! Bücken 1996): rooms are cut apart along the narrow passages of the generalized Voronoi
//! diagram of the free space.
//!
//! 1. The diagram is the ridge of the Euclidean distance map ([`diagram`]): cells whose
//!    clearance is a local maximum across some line through them, the centre line of every
//!    corridor, door and room.
//! 2. Critical points ([`critical`]) are diagram cells where the clearance along the diagram is
//!    a local minimum and that look like a door: the clearance lies between half the narrowest
//!    and half the widest door, the two nearest obstacle points lie on roughly opposite sides,
//!    and on both sides of the passage the free space widens to `depth_ratio` times the
//!    clearance (and by `min_depth_gain_m`) within `side_reach_m`. A critical point closer to
//!    a narrower one than the larger of their clearances is the same passage and is dropped
//!    (the gaps of a dashed wall stay separate critical points).
//! 3. Each critical point is joined to its two nearest obstacle points by straight separation
//!    lines; the connected parts of the free space left between the lines are the regions, and
//!    the line cells go to the region they touch first (wavefront growth).
//! 4. Merging (shared with the other distance-based methods, see `merge`): regions under the
//!    minimum room area join a neighbour, regions joined by a border longer than any door become
//!    one, and ill-shaped regions (more than `max_border_share` of their outline shared with one
//!    neighbour, e.g. a piece of corridor between two cuts) join that neighbour.
//!
//! Every step is linear in the cells except the per-critical-point work, which is bounded by the
//! door size and `side_reach_m` (a disc of a few thousand cells, usually left early).

mod critical;
mod diagram;

use super::components;
use super::frame::Frame;
use super::wavefront;

/// Parameters of the Voronoi method.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct VoronoiParams {
    /// Narrowest opening that can be a door between two rooms (m); narrower gaps are never cut.
    pub min_door_width_m: f64,
    /// Widest opening that can be a door between two rooms (m).
    pub max_door_width_m: f64,
    /// How many times wider than the door both sides must become.
    pub depth_ratio: f64,
    /// How much wider than the door (in clearance) both sides must become (m).
    pub min_depth_gain_m: f64,
    /// How far from the door (m) the free space on each side must have widened.
    pub side_reach_m: f64,
    /// Smallest angle (degrees) at the critical point between its two nearest obstacle points.
    pub min_opposition_deg: f64,
    /// A region sharing more than this fraction of its outline with one neighbour joins it.
    pub max_border_share: f64,
}

impl Default for VoronoiParams {
    fn default() -> Self {
        Self {
            min_door_width_m: 0.4,
            max_door_width_m: 1.5,
            depth_ratio: 1.5,
            min_depth_gain_m: 0.25,
            side_reach_m: 1.5,
            min_opposition_deg: 110.0,
            max_border_share: 0.3,
        }
    }
}

/// Region labels 1.. for every cell where `open` is true (0 elsewhere) of a padded frame, given
/// the squared distance map `d2` of `open`.
pub(crate) fn regions(
    frame: &Frame,
    open: &[bool],
    d2: &[u32],
    resolution: f64,
    params: &VoronoiParams,
) -> Vec<u32> {
    let ridge = diagram::ridge(frame.w, open, d2);
    let cut = critical::separation_cells(frame, open, d2, &ridge, resolution, params);
    let mask: Vec<bool> = open.iter().zip(&cut).map(|(&o, &c)| o && !c).collect();
    let (mut labels, _) = components::label_components(frame.w, frame.h, &mask);
    wavefront::grow(&frame.nb, frame.span_ranges(), open, &mut labels);
    labels
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use roomtour_robot::Pose2D;
    use roomtour_robot::grid::{Cell, OccupancyGrid};

    use crate::segmentation::{Method, segment};

    const RES: f64 = 0.05;

    /// A map of `w × h` cells, occupied except the free rectangles (col0, row0, col1, row1
    /// inclusive), minus the occupied ones.
    fn map(w: usize, h: usize, free: &[[usize; 4]], walls: &[[usize; 4]]) -> OccupancyGrid {
        let mut cells = vec![Cell::Occupied; w * h];
        for (rects, cell) in [(free, Cell::Free), (walls, Cell::Occupied)] {
            for &[c0, r0, c1, r1] in rects {
                for r in r0..=r1 {
                    for c in c0..=c1 {
                        cells[r * w + c] = cell;
                    }
                }
            }
        }
        OccupancyGrid::from_cells(w, h, cells, RES, Pose2D::default()).unwrap()
    }

    #[test]
    fn two_rooms_are_cut_straight_through_their_door() {
        // Two 4 m × 3 m rooms side by side, a 0.25 m wall at columns 81..=85 with a 0.9 m door
        // (rows 31..=48).
        let grid = map(
            168,
            62,
            &[[1, 1, 166, 60]],
            &[[81, 1, 85, 30], [81, 49, 85, 60]],
        );
        let seg = segment(&grid, Method::Voronoi);
        assert_eq!(seg.rooms.len(), 2);
        let (left, right) = (seg.label(40, 30), seg.label(125, 30));
        assert!(left != 0 && right != 0 && left != right);
        // Everything left of the door belongs to the left room, everything right of it to the
        // right room; the cut lies inside the door.
        for r in 1..=60 {
            for c in 1..=166 {
                if grid.is_free(c, r) && !(81..=85).contains(&c) {
                    let want = if c < 81 { left } else { right };
                    assert_eq!(seg.label(c, r), want, "cell ({c}, {r})");
                }
            }
        }
        let area = |id: u32| seg.room(id).unwrap().area_m2;
        assert!((area(left) - 80.0 * 60.0 * RES * RES).abs() <= 5.0 * 18.0 * RES * RES);
        assert_eq!(seg.room(left).unwrap().neighbours, vec![right]);
    }

    #[test]
    fn a_corridor_narrowing_slightly_is_not_a_door() {
        // A 10 m corridor 1.5 m wide that narrows to 1.2 m for 0.5 m in its middle: both sides
        // are only 1.25 times wider than the narrow part, so it stays one room.
        let grid = map(
            202,
            32,
            &[[1, 1, 200, 30]],
            &[[95, 1, 104, 3], [95, 28, 104, 30]],
        );
        let seg = segment(&grid, Method::Voronoi);
        assert_eq!(seg.rooms.len(), 1);
    }

    #[test]
    fn a_gap_beside_a_pillar_does_not_split_a_hall() {
        // A 6 m × 5 m hall with a 1 m square pillar 0.5 m from one wall: the gap between them is
        // door-like, but the hall stays connected around the pillar's other side.
        let grid = map(122, 102, &[[1, 1, 120, 100]], &[[51, 11, 70, 30]]);
        let seg = segment(&grid, Method::Voronoi);
        assert_eq!(seg.rooms.len(), 1);
        assert!((seg.rooms[0].area_m2 - 120.0 * 100.0 * RES * RES).abs() < 1e-9);
    }

    #[test]
    fn free_specks_inside_walls_are_no_rooms() {
        // A 3 m × 3 m room and a single free cell inside its 0.5 m thick right wall.
        let grid = map(80, 62, &[[1, 1, 60, 60], [70, 30, 70, 30]], &[]);
        let seg = segment(&grid, Method::Voronoi);
        assert_eq!(seg.rooms.len(), 1);
        assert_eq!(seg.label(70, 30), 0);
    }
}
