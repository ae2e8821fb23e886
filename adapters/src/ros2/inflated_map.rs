//! The inflated map offered to the rest of the robot: `roomtour/get_inflated_map`
//! (`nav_msgs/srv/GetMap`), `roomtour/check_points` (`roomtour_interfaces/srv/CheckPoints`)
//! and `roomtour/inflated_map` (`nav_msgs/OccupancyGrid`, transient local, published when it
//! changed, at most once per [`PUBLISH_PERIOD`]). All answer from the live map the mission
//! attaches ([`Costmaps::attach`]); before that, `check_points` answers an error and
//! `get_inflated_map` an empty map.

use std::sync::{Arc, Mutex, PoisonError};
use std::time::{Duration, SystemTime};

use nalgebra::{Isometry2, Point2};
use roomtour_robot::live_map::{BlockedGrid, LiveMap};
use ros2_client::{Publisher, Server};
use tokio::runtime::Handle;
use tokio::task::JoinHandle;
use tracing::warn;

use super::costmap::{Costmaps, map_from_frame};
use super::geometry::pose_of;
use super::messages::{
    CheckPointsRequest, CheckPointsResponse, GetMapRequest, GetMapResponse, Header, MapMetaData,
    OccupancyGridMsg, Time,
};
use super::tf::TfBuffer;

/// The shortest time between two messages on `roomtour/inflated_map`.
pub const PUBLISH_PERIOD: Duration = Duration::from_secs(1);

/// The value of a blocked cell in the published map (Nav2's occupied).
pub const BLOCKED: i8 = 100;
/// The value of a free cell.
pub const FREE: i8 = 0;

/// The most points one `check_points` request may hold (more is refused, not answered
/// slowly).
pub const MAX_CHECK_POINTS: usize = 1_000_000;

/// `grid` as a `nav_msgs/OccupancyGrid` in `frame` stamped `stamp`: blocked cells
/// [`BLOCKED`], free ones [`FREE`], ROS row 0 at the bottom.
pub fn grid_msg(grid: &BlockedGrid, frame: &str, stamp: Time) -> OccupancyGridMsg {
    let (w, h) = (grid.width, grid.height);
    let mut data = Vec::with_capacity(w * h);
    for y in 0..h {
        let row = h - 1 - y;
        data.extend((0..w).map(|c| {
            if grid.blocked.get(row * w + c) {
                BLOCKED
            } else {
                FREE
            }
        }));
    }
    OccupancyGridMsg {
        header: Header {
            stamp,
            frame_id: frame.to_owned(),
        },
        info: MapMetaData {
            map_load_time: stamp,
            resolution: grid.resolution as f32,
            width: u32::try_from(w).unwrap_or(u32::MAX),
            height: u32::try_from(h).unwrap_or(u32::MAX),
            origin: pose_of(&grid.origin),
        },
        data,
    }
}

/// The answer to a `check_points` request on `map` (`None`: not attached yet), placing points
/// in another frame than `map_frame` with `tf`.
pub fn answer_check_points(
    map: Option<&dyn LiveMap>,
    tf: &TfBuffer,
    map_frame: &str,
    req: &CheckPointsRequest,
) -> CheckPointsResponse {
    let error = |e: String| CheckPointsResponse {
        free: Vec::new(),
        error: e,
    };
    let Some(map) = map else {
        return error("the inflated map is not ready yet (no mission map)".into());
    };
    if req.points.len() > MAX_CHECK_POINTS {
        return error(format!(
            "{} points: at most {MAX_CHECK_POINTS} per request",
            req.points.len()
        ));
    }
    let place: Isometry2<f64> = match map_from_frame(tf, map_frame, &req.header.frame_id) {
        Ok(p) => p,
        Err(e) => return error(format!("header.frame_id {:?}: {e}", req.header.frame_id)),
    };
    let points: Vec<(f64, f64)> = req
        .points
        .iter()
        .map(|p| {
            let q = place * Point2::new(p.x, p.y);
            (q.x, q.y)
        })
        .collect();
    CheckPointsResponse {
        free: map.check_points(&points),
        error: String::new(),
    }
}

/// The answer to a `get_inflated_map` request: the whole map now, or an empty one before the
/// mission's map is attached.
pub fn answer_get_map(map: Option<&dyn LiveMap>, map_frame: &str) -> GetMapResponse {
    GetMapResponse {
        map: match map {
            Some(m) => grid_msg(&m.blocked_grid(), map_frame, now()),
            None => OccupancyGridMsg {
                header: Header {
                    stamp: now(),
                    frame_id: map_frame.to_owned(),
                },
                ..OccupancyGridMsg::default()
            },
        },
    }
}

/// The wall time as a ROS stamp.
fn now() -> Time {
    let t = SystemTime::now()
        .duration_since(SystemTime::UNIX_EPOCH)
        .unwrap_or_default();
    Time {
        sec: i32::try_from(t.as_secs()).unwrap_or(i32::MAX),
        nanosec: t.subsec_nanos(),
    }
}

/// The endpoints the tasks serve.
pub(crate) struct Endpoints {
    pub get_map: Server<GetMapRequest, GetMapResponse>,
    pub check_points: Server<CheckPointsRequest, CheckPointsResponse>,
    pub publisher: Publisher<OccupancyGridMsg>,
    /// Their names, for messages.
    pub names: [String; 3],
}

/// Spawns the tasks answering the two services and publishing the map on change.
pub(crate) fn spawn(
    rt: &Handle,
    endpoints: Endpoints,
    costmaps: Arc<Costmaps>,
    tf: Arc<Mutex<TfBuffer>>,
) -> Vec<JoinHandle<()>> {
    let Endpoints {
        get_map,
        check_points,
        publisher,
        names: [get_name, check_name, pub_name],
    } = endpoints;
    let mut tasks = Vec::new();
    let c = costmaps.clone();
    tasks.push(rt.spawn(async move {
        loop {
            match get_map.async_receive_request().await {
                Ok((id, _)) => {
                    let map = c.map();
                    // Building a large map is CPU work: off the async workers.
                    let frame = c.map_frame().to_owned();
                    let answer =
                        tokio::task::spawn_blocking(move || answer_get_map(map.as_deref(), &frame))
                            .await;
                    if let Ok(answer) = answer
                        && let Err(e) = get_map.async_send_response(id, answer).await
                    {
                        warn!(service = %get_name, error = ?e.forget_data(), "cannot send the answer");
                    }
                }
                Err(e) => warn!(service = %get_name, error = %e, "unreadable request"),
            }
        }
    }));
    let c = costmaps.clone();
    tasks.push(rt.spawn(async move {
        loop {
            match check_points.async_receive_request().await {
                Ok((id, req)) => {
                    let map = c.map();
                    let answer = {
                        let tf = tf.lock().unwrap_or_else(PoisonError::into_inner);
                        answer_check_points(map.as_deref(), &tf, c.map_frame(), &req)
                    };
                    if let Err(e) = check_points.async_send_response(id, answer).await {
                        warn!(service = %check_name, error = ?e.forget_data(), "cannot send the answer");
                    }
                }
                Err(e) => warn!(service = %check_name, error = %e, "unreadable request"),
            }
        }
    }));
    tasks.push(rt.spawn(async move {
        let mut published: Option<u64> = None;
        let mut tick = tokio::time::interval(PUBLISH_PERIOD);
        tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
        loop {
            tick.tick().await;
            let Some(map) = costmaps.map() else {
                continue;
            };
            let revision = map.revision();
            if published == Some(revision) {
                continue;
            }
            let frame = costmaps.map_frame().to_owned();
            let msg =
                tokio::task::spawn_blocking(move || grid_msg(&map.blocked_grid(), &frame, now()))
                    .await;
            if let Ok(msg) = msg {
                match publisher.async_publish(msg).await {
                    Ok(()) => published = Some(revision),
                    Err(e) => warn!(topic = %pub_name, error = ?e.forget_data(), "cannot publish"),
                }
            }
        }
    }));
    tasks
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;
    use crate::ros2::messages::Point;
    use nalgebra::{Isometry3, Translation3};
    use roomtour_robot::Pose2D;
    use roomtour_robot::grid::BitSet;
    use roomtour_robot::live_map::{LiveMapError, ObstacleLayer};

    /// A 3 × 2 map of 1 m cells at the origin, blocked only at image (col 0, row 0) — the top
    /// left, i.e. map point (0.5, 1.5).
    struct Fixed;

    impl LiveMap for Fixed {
        fn set_layer(&self, _: &str, _: &ObstacleLayer) -> Result<(), LiveMapError> {
            Ok(())
        }
        fn check_points(&self, points: &[(f64, f64)]) -> Vec<bool> {
            points
                .iter()
                .map(|&(x, y)| !((0.0..1.0).contains(&x) && (1.0..2.0).contains(&y)))
                .collect()
        }
        fn blocked_grid(&self) -> BlockedGrid {
            let mut blocked = BitSet::new(6);
            blocked.set(0, true);
            BlockedGrid {
                width: 3,
                height: 2,
                resolution: 1.0,
                origin: Pose2D::default(),
                blocked,
            }
        }
        fn revision(&self) -> u64 {
            1
        }
    }

    #[test]
    fn the_map_goes_out_bottom_row_first() {
        let m = grid_msg(&Fixed.blocked_grid(), "map", Time::default());
        assert_eq!((m.info.width, m.info.height), (3, 2));
        // ROS row 1 (the top) holds the blocked cell.
        assert_eq!(m.data, vec![FREE, FREE, FREE, BLOCKED, FREE, FREE]);
        assert_eq!(m.header.frame_id, "map");
        let empty = answer_get_map(None, "map");
        assert!(empty.map.data.is_empty() && empty.map.info.width == 0);
        assert_eq!(answer_get_map(Some(&Fixed), "map").map.data.len(), 6);
    }

    #[test]
    fn points_are_checked_in_their_frame_and_unknown_frames_are_errors() {
        let mut tf = TfBuffer::new(10.0);
        let map_from_odom = Isometry3::from_parts(
            Translation3::new(0.0, 1.0, 0.0),
            nalgebra::UnitQuaternion::identity(),
        );
        tf.set_transform("map", "odom", 0.0, map_from_odom, true)
            .unwrap();
        let req = |frame: &str| CheckPointsRequest {
            header: Header {
                frame_id: frame.into(),
                ..Header::default()
            },
            points: vec![
                Point {
                    x: 0.5,
                    y: 1.5,
                    z: 0.0,
                },
                Point {
                    x: 0.5,
                    y: 0.5,
                    z: 0.0,
                },
            ],
        };
        let a = answer_check_points(Some(&Fixed), &tf, "map", &req("map"));
        assert_eq!((a.free, a.error.as_str()), (vec![false, true], ""));
        let a = answer_check_points(Some(&Fixed), &tf, "map", &req(""));
        assert_eq!(a.free, vec![false, true]);
        // In odom, (0.5, 0.5) is map (0.5, 1.5).
        let a = answer_check_points(Some(&Fixed), &tf, "map", &req("odom"));
        assert_eq!(a.free, vec![true, false]);
        let a = answer_check_points(Some(&Fixed), &tf, "map", &req("camera"));
        assert!(a.free.is_empty() && a.error.contains("camera"), "{a:?}");
        let a = answer_check_points(None, &tf, "map", &req("map"));
        assert!(a.free.is_empty() && a.error.contains("not ready"), "{a:?}");
    }
}
