//! Detections from one `geometry_msgs/PoseArray` topic per label, as a [`Detector`].
//!
//! Every pose of a PoseArray on a label's topic is one [`Detection`] with that label, in the
//! header's frame and at the header's stamp. There is no tf here: a detection's chain to the map
//! frame is built from the frames the adapter knows — the map frame itself (empty chain), the
//! base frame (`[map ← base]` from the latest `amcl_pose`) and the configured fixed sensor mounts
//! (`[map ← base, base ← sensor]`). Detections in any other frame are dropped with a warning.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use async_trait::async_trait;
use nalgebra::Isometry3;
use roomtour_core::robot::{Detection, Detector, Pose2D, RobotError};
use tokio::sync::broadcast;

use super::config::SensorFrame;
use super::geometry::isometry_of;
use super::messages::PoseArray;
use super::node::NodeHandle;

/// The frames detections may be expressed in, and how each reaches the map frame.
#[derive(Debug, Clone)]
pub struct KnownFrames {
    /// The map frame.
    pub map_frame: String,
    /// The robot's base frame.
    pub base_frame: String,
    /// Fixed sensor mounts on the base.
    pub sensors: Vec<SensorFrame>,
}

impl KnownFrames {
    /// The chain `[map ← …]` for `frame` (innermost first), given the robot's pose.
    pub fn chain_to_map(
        &self,
        frame: &str,
        robot: Option<Pose2D>,
    ) -> Result<Vec<Isometry3<f64>>, String> {
        if frame == self.map_frame {
            return Ok(Vec::new());
        }
        let sensor = self.sensors.iter().find(|s| s.frame_id == frame);
        if frame != self.base_frame && sensor.is_none() {
            return Err(format!(
                "unknown frame {frame:?} (known: {:?}, {:?} and the configured sensor frames)",
                self.map_frame, self.base_frame
            ));
        }
        let robot = robot
            .ok_or_else(|| format!("no robot pose yet to place detections in frame {frame:?}"))?;
        let mut chain = vec![robot.to_isometry3()];
        if let Some(s) = sensor {
            chain.push(s.base_from_sensor);
        }
        Ok(chain)
    }
}

/// The detections of one PoseArray message.
pub fn detections_from_msg(
    msg: &PoseArray,
    label: &str,
    frames: &KnownFrames,
    robot: Option<Pose2D>,
) -> Result<Vec<Detection>, String> {
    let to_map = frames.chain_to_map(&msg.header.frame_id, robot)?;
    msg.poses
        .iter()
        .enumerate()
        .map(|(i, p)| {
            let pose =
                isometry_of(p).ok_or_else(|| format!("poses[{i}] has a non-finite position"))?;
            Ok(Detection {
                label: label.to_owned(),
                pose,
                frame_id: msg.header.frame_id.clone(),
                stamp: msg.header.stamp.as_secs_f64(),
                to_map: to_map.clone(),
            })
        })
        .collect()
}

/// Detections of every configured label, forwarded while enabled.
pub struct Ros2Detector {
    pub(crate) enabled: Arc<AtomicBool>,
    pub(crate) tx: broadcast::Sender<Detection>,
    pub(crate) labels: Vec<String>,
    /// Keeps the node (and its subscription tasks) alive.
    pub(crate) _node: Arc<NodeHandle>,
}

impl std::fmt::Debug for Ros2Detector {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Ros2Detector")
            .field("labels", &self.labels)
            .finish_non_exhaustive()
    }
}

impl Ros2Detector {
    /// The labels with a topic.
    pub fn labels(&self) -> &[String] {
        &self.labels
    }
}

#[async_trait]
impl Detector for Ros2Detector {
    /// Starts or stops forwarding detections (the topics stay subscribed).
    async fn set_enabled(&self, on: bool) -> Result<(), RobotError> {
        self.enabled.store(on, Ordering::SeqCst);
        Ok(())
    }

    fn subscribe(&self) -> broadcast::Receiver<Detection> {
        self.tx.subscribe()
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;
    use crate::ros2::messages::{Point, Pose};
    use nalgebra::{Point3, Translation3, UnitQuaternion};

    fn frames() -> KnownFrames {
        KnownFrames {
            map_frame: "map".into(),
            base_frame: "base_link".into(),
            sensors: vec![SensorFrame {
                frame_id: "camera".into(),
                base_from_sensor: Isometry3::from_parts(
                    Translation3::new(0.2, 0.0, 0.5),
                    UnitQuaternion::identity(),
                ),
            }],
        }
    }

    fn array(frame: &str) -> PoseArray {
        let mut msg = PoseArray::default();
        msg.header.frame_id = frame.into();
        msg.header.stamp.sec = 3;
        msg.poses.push(Pose {
            position: Point {
                x: 1.0,
                y: 0.0,
                z: -0.5,
            },
            ..Pose::default()
        });
        msg
    }

    #[test]
    fn camera_detections_chain_to_the_map() {
        let robot = Pose2D::new(2.0, 1.0, std::f64::consts::FRAC_PI_2);
        let d = detections_from_msg(&array("camera"), "dirt", &frames(), Some(robot)).unwrap();
        assert_eq!(d.len(), 1);
        assert_eq!(
            (d[0].label.as_str(), d[0].frame_id.as_str()),
            ("dirt", "camera")
        );
        assert_eq!(d[0].stamp, 3.0);
        let in_map = d[0].to_map[0] * d[0].to_map[1] * d[0].pose * Point3::origin();
        // 1.2 m ahead of a robot at (2, 1) facing +y, on the floor.
        assert!(
            (in_map - Point3::new(2.0, 2.2, 0.0)).norm() < 1e-9,
            "{in_map}"
        );
    }

    #[test]
    fn map_frame_needs_no_pose_and_unknown_frames_fail() {
        let d = detections_from_msg(&array("map"), "marker/1", &frames(), None).unwrap();
        assert!(d[0].to_map.is_empty());
        assert!(detections_from_msg(&array("base_link"), "x", &frames(), None).is_err());
        let e = detections_from_msg(&array("lidar"), "x", &frames(), None).unwrap_err();
        assert!(e.contains("\"lidar\""), "{e}");
    }
}
