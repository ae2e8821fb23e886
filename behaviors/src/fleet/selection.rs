//! The rooms one robot of a fleet is given, and the checksum that proves it segmented the same
//! map the same way as the dispatcher.
//!
//! Segmentation is deterministic: the same grid segmented with the same method gives the same
//! room ids on every machine. [`rooms_checksum`] hashes exactly what the ids depend on — the
//! grid's size, resolution, origin and cells, and the method's name — so two parties whose
//! checksums agree talk about the same rooms.

use roomtour_robot::grid::OccupancyGrid;

use crate::segmentation::Method;

/// FNV-1a (64 bit) of `bytes`, as 16 hex digits: a stable checksum (not a secure hash) for
/// telling inputs apart — maps, missions, worlds.
pub fn fnv1a_hex(bytes: impl IntoIterator<Item = u8>) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    format!("{h:016x}")
}

/// Origin coordinates are compared to this many parts of a metre (or radian).
const ORIGIN_STEPS_PER_M: f64 = 1e6;

/// The checksum of the rooms `method` makes of `grid`: width, height, resolution, origin
/// (x, y, yaw), every cell, and the method's name. The resolution counts as a 32-bit float
/// and the origin to the micrometre: a map sent over ROS 2 (`nav_msgs/OccupancyGrid` carries
/// the resolution as a float32) has the checksum of the file it was loaded from.
pub fn rooms_checksum(grid: &OccupancyGrid, method: Method) -> String {
    let o = grid.origin();
    let micro = |v: f64| (v * ORIGIN_STEPS_PER_M).round() as i64 as u64;
    let head: Vec<u8> = [
        grid.width() as u64,
        grid.height() as u64,
        u64::from((grid.resolution() as f32).to_bits()),
        micro(o.x),
        micro(o.y),
        micro(o.yaw),
    ]
    .into_iter()
    .flat_map(u64::to_le_bytes)
    .collect();
    fnv1a_hex(
        head.into_iter()
            .chain(grid.cells().iter().map(|&c| c as u8))
            .chain(method.name().bytes()),
    )
}

/// Which rooms of the segmentation a mission visits (all when [`RoomSelection::rooms`] is
/// `None`), and the [`rooms_checksum`] the robot's map must have.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct RoomSelection {
    /// Room ids to visit; `None` visits every room.
    pub rooms: Option<Vec<u32>>,
    /// The checksum the rooms were chosen on; `None` checks nothing.
    pub map_checksum: Option<String>,
}

/// Why a selection does not fit the map.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum SelectionError {
    /// The map (or method) is not the one the rooms were chosen on.
    #[error(
        "map checksum {ours} (this map, segmented with {method}) differs from {expected}, the one the rooms were chosen on: the map or the segmentation method is not the same"
    )]
    Checksum {
        /// This map's checksum.
        ours: String,
        /// The checksum asked for.
        expected: String,
        /// The segmentation method.
        method: &'static str,
    },
    /// Room ids the segmentation does not have.
    #[error("rooms {unknown:?} are not in this map's segmentation (its rooms: {known:?})")]
    Unknown {
        /// The ids not found.
        unknown: Vec<u32>,
        /// The segmentation's ids.
        known: Vec<u32>,
    },
}

impl RoomSelection {
    /// Every room, nothing checked.
    pub fn all() -> Self {
        Self::default()
    }

    /// Checks the selection against `grid` segmented with `method` into rooms `known` (ids);
    /// the indices into `known` of the rooms to visit, in `known`'s order.
    pub fn pick(
        &self,
        grid: &OccupancyGrid,
        method: Method,
        known: &[u32],
    ) -> Result<Vec<usize>, SelectionError> {
        if let Some(expected) = &self.map_checksum {
            let ours = rooms_checksum(grid, method);
            if !ours.eq_ignore_ascii_case(expected.trim()) {
                return Err(SelectionError::Checksum {
                    ours,
                    expected: expected.clone(),
                    method: method.name(),
                });
            }
        }
        let Some(rooms) = &self.rooms else {
            return Ok((0..known.len()).collect());
        };
        let unknown: Vec<u32> = rooms
            .iter()
            .copied()
            .filter(|id| !known.contains(id))
            .collect();
        if !unknown.is_empty() {
            return Err(SelectionError::Unknown {
                unknown,
                known: known.to_vec(),
            });
        }
        Ok((0..known.len())
            .filter(|&i| rooms.contains(&known[i]))
            .collect())
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use roomtour_robot::Pose2D;
    use roomtour_robot::grid::Cell;

    fn grid(cell: Cell) -> OccupancyGrid {
        OccupancyGrid::filled(4, 3, cell, 0.1, Pose2D::new(1.0, 2.0, 0.0)).unwrap()
    }

    #[test]
    fn the_checksum_covers_cells_geometry_and_method() {
        let a = rooms_checksum(&grid(Cell::Free), Method::Voronoi);
        assert_eq!(a, rooms_checksum(&grid(Cell::Free), Method::Voronoi));
        assert_eq!(a.len(), 16);
        assert_ne!(a, rooms_checksum(&grid(Cell::Occupied), Method::Voronoi));
        assert_ne!(a, rooms_checksum(&grid(Cell::Free), Method::Morphological));
        let moved = OccupancyGrid::filled(4, 3, Cell::Free, 0.1, Pose2D::new(1.5, 2.0, 0.0));
        assert_ne!(a, rooms_checksum(&moved.unwrap(), Method::Voronoi));
        // The same map as a ROS message brings it: resolution in float32.
        let sent = OccupancyGrid::filled(
            4,
            3,
            Cell::Free,
            f64::from(0.1f32),
            Pose2D::new(1.0, 2.0, 0.0),
        );
        assert_eq!(a, rooms_checksum(&sent.unwrap(), Method::Voronoi));
    }

    #[test]
    fn a_selection_picks_known_rooms_on_the_same_map() {
        let g = grid(Cell::Free);
        let known = [1, 2, 5, 9];
        assert_eq!(
            RoomSelection::all().pick(&g, Method::Voronoi, &known),
            Ok(vec![0, 1, 2, 3])
        );
        let sel = RoomSelection {
            rooms: Some(vec![9, 2]),
            map_checksum: Some(rooms_checksum(&g, Method::Voronoi)),
        };
        assert_eq!(sel.pick(&g, Method::Voronoi, &known), Ok(vec![1, 3]));
        let e = sel.pick(&g, Method::Morphological, &known).unwrap_err();
        assert!(matches!(e, SelectionError::Checksum { .. }), "{e}");
        assert!(e.to_string().contains("morphological"), "{e}");
        let bad = RoomSelection {
            rooms: Some(vec![2, 4]),
            map_checksum: None,
        };
        assert_eq!(
            bad.pick(&g, Method::Voronoi, &known),
            Err(SelectionError::Unknown {
                unknown: vec![4],
                known: known.to_vec()
            })
        );
    }
}
