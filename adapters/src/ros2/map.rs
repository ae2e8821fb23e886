//! The static map from `map` (`nav_msgs/OccupancyGrid`, transient local, as Nav2's map_server
//! publishes it) as a [`MapSource`].

use std::sync::Arc;
use std::time::Duration;

use async_trait::async_trait;
use roomtour_robot::grid::{Cell, OccupancyGrid};
use roomtour_robot::{MapSource, Pose2D, RobotError};
use tokio::sync::watch;

use super::geometry::yaw_of;
use super::messages::OccupancyGridMsg;
use super::node::NodeHandle;

/// Largest map accepted, in cells (a 10 000 × 10 000 grid: 500 m square at 5 cm).
pub const MAX_MAP_CELLS: usize = 100_000_000;

/// Converts a ROS occupancy grid into roomtour's grid.
///
/// ROS stores `data[x + y * width]` with row `y = 0` at the map origin, i.e. the bottom of the
/// map; roomtour's rows run from the top down, so ROS row `y` becomes row `height - 1 - y`. Both
/// put the origin pose at the lower-left corner of the grid. Values follow Nav2: `-1` unknown,
/// `0..=100` occupancy probability in percent, read as free up to [`FREE_MAX`], occupied from
/// [`OCCUPIED_MIN`] on and unknown in between.
pub fn grid_from_msg(msg: &OccupancyGridMsg) -> Result<OccupancyGrid, String> {
    let info = &msg.info;
    let (width, height) = (info.width as usize, info.height as usize);
    let expected = width
        .checked_mul(height)
        .filter(|n| *n <= MAX_MAP_CELLS)
        .ok_or_else(|| {
            format!(
                "map info.width × info.height = {width} × {height} exceeds {MAX_MAP_CELLS} cells"
            )
        })?;
    if msg.data.len() != expected {
        return Err(format!(
            "map data holds {} cells, but info.width × info.height = {width} × {height} = {expected}",
            msg.data.len()
        ));
    }
    let resolution = f64::from(info.resolution);
    if !(resolution.is_finite() && resolution > 0.0) {
        return Err(format!(
            "map info.resolution = {resolution}, expected a positive number of metres per cell"
        ));
    }
    let o = &info.origin;
    let yaw = yaw_of(&o.orientation).ok_or_else(|| {
        format!(
            "map info.origin.orientation {:?} is not a rotation",
            o.orientation
        )
    })?;
    if !(o.position.x.is_finite() && o.position.y.is_finite()) {
        return Err(format!(
            "map info.origin.position ({}, {}) is not finite",
            o.position.x, o.position.y
        ));
    }
    let mut cells = Vec::with_capacity(expected);
    for row in 0..height {
        let y = height - 1 - row;
        for (x, &v) in msg.data[y * width..(y + 1) * width].iter().enumerate() {
            cells.push(cell_of(v).ok_or_else(|| {
                format!(
                    "map data[{}] (cell x={x}, y={y}) = {v}, expected -1 (unknown) or 0..=100",
                    x + y * width
                )
            })?);
        }
    }
    OccupancyGrid::from_cells(
        width,
        height,
        cells,
        resolution,
        Pose2D::new(o.position.x, o.position.y, yaw),
    )
    .map_err(|e| format!("map: {e}"))
}

/// Highest occupancy value read as free (Nav2 map_server's trinary maps use only 0).
pub const FREE_MAX: i8 = 25;
/// Lowest occupancy value read as occupied (Nav2's default `occupied_thresh` 0.65).
pub const OCCUPIED_MIN: i8 = 65;

fn cell_of(v: i8) -> Option<Cell> {
    match v {
        -1 => Some(Cell::Unknown),
        0..=FREE_MAX => Some(Cell::Free),
        OCCUPIED_MIN..=100 => Some(Cell::Occupied),
        v if (0..=100).contains(&v) => Some(Cell::Unknown),
        _ => None,
    }
}

/// What the map subscription has seen: nothing yet, or the latest map (converted, or why not).
pub(crate) type LatestMap = Option<Result<Arc<OccupancyGrid>, String>>;

/// The latest map received on the map topic.
pub struct Ros2MapSource {
    pub(crate) latest: watch::Receiver<LatestMap>,
    pub(crate) topic: String,
    pub(crate) deadline: Duration,
    /// Keeps the node (and its subscription task) alive.
    pub(crate) _node: Arc<NodeHandle>,
}

debug_by_name!(Ros2MapSource, "topic" => topic);

#[async_trait]
impl MapSource for Ros2MapSource {
    /// The latest map; waits up to the map deadline for the first one.
    async fn map(&self) -> Result<OccupancyGrid, RobotError> {
        let mut rx = self.latest.clone();
        let got = tokio::time::timeout(self.deadline, rx.wait_for(Option::is_some)).await;
        match got {
            Err(_) => Err(RobotError::Timeout {
                what: format!("waiting for a map on {}", self.topic),
                seconds: self.deadline.as_secs_f64(),
            }),
            Ok(Err(_)) => Err(RobotError::Unavailable(format!(
                "the subscription to {} has stopped",
                self.topic
            ))),
            Ok(Ok(latest)) => match &*latest {
                Some(Ok(grid)) => Ok(grid.as_ref().clone()),
                Some(Err(why)) => Err(RobotError::BadData(format!("{}: {why}", self.topic))),
                None => Err(RobotError::Unavailable(format!("no map on {}", self.topic))),
            },
        }
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;
    use crate::ros2::geometry::quaternion_of_yaw;
    use crate::ros2::messages::{MapMetaData, Point, Pose};

    /// 3 × 2 map; ROS row 0 (bottom) = [100, 0, -1], row 1 (top) = [0, 0, 50].
    fn msg() -> OccupancyGridMsg {
        OccupancyGridMsg {
            info: MapMetaData {
                resolution: 0.5,
                width: 3,
                height: 2,
                origin: Pose {
                    position: Point {
                        x: -1.0,
                        y: 2.0,
                        z: 0.0,
                    },
                    orientation: quaternion_of_yaw(0.25),
                },
                ..MapMetaData::default()
            },
            data: vec![100, 0, -1, 0, 0, 50],
            ..OccupancyGridMsg::default()
        }
    }

    #[test]
    fn converts_and_flips_rows() {
        let grid = grid_from_msg(&msg()).unwrap();
        assert_eq!((grid.width(), grid.height()), (3, 2));
        assert_eq!(grid.resolution(), 0.5);
        let o = grid.origin();
        assert_eq!((o.x, o.y), (-1.0, 2.0));
        assert!((o.yaw - 0.25).abs() < 1e-9);
        // Our row 1 is the bottom: ROS row 0.
        assert_eq!(grid.get(0, 1), Some(Cell::Occupied));
        assert_eq!(grid.get(1, 1), Some(Cell::Free));
        assert_eq!(grid.get(2, 1), Some(Cell::Unknown));
        // Our row 0 is the top: ROS row 1; 50 lies between the thresholds.
        assert_eq!(grid.get(0, 0), Some(Cell::Free));
        assert_eq!(grid.get(2, 0), Some(Cell::Unknown));
    }

    #[test]
    fn bottom_left_cell_sits_at_the_origin() {
        let mut m = msg();
        m.info.origin.orientation = quaternion_of_yaw(0.0);
        let grid = grid_from_msg(&m).unwrap();
        // ROS cell (0, 0) spans [-1, -0.5] × [2, 2.5] and is occupied.
        let (col, row) = grid.cell_at(-0.75, 2.25).unwrap();
        assert_eq!(grid.get(col, row), Some(Cell::Occupied));
    }

    #[test]
    fn bad_maps_give_clear_errors() {
        let mut m = msg();
        m.data.pop();
        assert!(grid_from_msg(&m).unwrap_err().contains("holds 5 cells"));
        let mut m = msg();
        m.data[4] = 101;
        let e = grid_from_msg(&m).unwrap_err();
        assert!(e.contains("data[4]") && e.contains("101"), "{e}");
        let mut m = msg();
        m.info.resolution = 0.0;
        assert!(grid_from_msg(&m).unwrap_err().contains("resolution"));
        let mut m = msg();
        m.info.width = u32::MAX;
        m.info.height = u32::MAX;
        assert!(grid_from_msg(&m).unwrap_err().contains("exceeds"));
        let mut m = msg();
        m.info.origin.orientation.w = 0.0;
        m.info.origin.orientation.z = 0.0;
        assert!(grid_from_msg(&m).unwrap_err().contains("orientation"));
    }
}
