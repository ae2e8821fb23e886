//! Detections from one `geometry_msgs/PoseArray` topic per label, as a [`Detector`].
//!
//! Every pose of a PoseArray on a label's topic is one [`Detection`] with that label, in the
//! header's frame and at the header's stamp. Its chain to the map frame is, in this order:
//! empty for the map frame itself; `[map ← frame]` from the tf buffer at the header's stamp when
//! tf knows the frame (any chain, e.g. `camera_optical → camera_link → base_link → odom → map`);
//! only for frames tf has never heard of, the base frame (`[map ← base]` from the latest
//! `amcl_pose`) and the configured fixed sensor mounts (`[map ← base, base ← sensor]`).
//! Detections that cannot be placed are dropped and counted ([`Ros2Detector::dropped`]), with a
//! rate-limited warning; lookups never wait for a transform.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, PoisonError};

use async_trait::async_trait;
use nalgebra::Isometry3;
use roomtour_robot::{Detection, Detector, Pose2D, RobotError};
use tokio::sync::broadcast;

use super::config::SensorFrame;
use super::drops::DropCounter;
use super::geometry::isometry_of;
use super::messages::PoseArray;
use super::node::NodeHandle;
use super::tf::TfBuffer;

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
    /// The chain `[map ← …]` for `frame` at `stamp` seconds (innermost first): from `tf` when it
    /// knows the frame, else from the robot's pose and the configured mounts.
    pub fn chain_to_map(
        &self,
        frame: &str,
        stamp: f64,
        tf: &TfBuffer,
        robot: Option<Pose2D>,
    ) -> Result<Vec<Isometry3<f64>>, String> {
        if frame == self.map_frame {
            return Ok(Vec::new());
        }
        if tf.is_known(frame) {
            // tf knows the frame: its answer or its reason, never mixed with the AMCL pose,
            // which may disagree with tf.
            return tf
                .lookup(&self.map_frame, frame, stamp)
                .map(|map_from_frame| vec![map_from_frame])
                .map_err(|e| format!("tf: {e}"));
        }
        let sensor = self.sensors.iter().find(|s| s.frame_id == frame);
        if frame != self.base_frame && sensor.is_none() {
            return Err(format!(
                "unknown frame {frame:?}: not on tf, and neither {:?}, {:?} nor a configured \
                 sensor frame",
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
    tf: &TfBuffer,
    robot: Option<Pose2D>,
) -> Result<Vec<Detection>, String> {
    let stamp = msg.header.stamp.as_secs_f64();
    let to_map = frames.chain_to_map(&msg.header.frame_id, stamp, tf, robot)?;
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
                stamp,
                to_map: to_map.clone(),
            })
        })
        .collect()
}

/// What a detection topic's reader needs to place and forward detections.
#[derive(Debug, Clone)]
pub(crate) struct Placement {
    pub(crate) frames: Arc<KnownFrames>,
    pub(crate) tf: Arc<Mutex<TfBuffer>>,
    pub(crate) drops: Arc<DropCounter>,
}

impl Placement {
    /// The detections of `msg` from `topic`, or none (counted, rate-limited warning) when they
    /// cannot be placed. Holds the tf lock only for the lookup.
    pub(crate) fn place(
        &self,
        msg: &PoseArray,
        label: &str,
        topic: &str,
        robot: Option<Pose2D>,
    ) -> Vec<Detection> {
        let tf = self.tf.lock().unwrap_or_else(PoisonError::into_inner);
        match detections_from_msg(msg, label, &self.frames, &tf, robot) {
            Ok(ds) => ds,
            Err(why) => {
                let n = u64::try_from(msg.poses.len()).unwrap_or(u64::MAX);
                self.drops.record("detections", topic, n, &why);
                Vec::new()
            }
        }
    }
}

/// Detections of every configured label, forwarded while enabled.
pub struct Ros2Detector {
    pub(crate) enabled: Arc<AtomicBool>,
    pub(crate) tx: broadcast::Sender<Detection>,
    pub(crate) labels: Vec<String>,
    pub(crate) drops: Arc<DropCounter>,
    /// Keeps the node (and its subscription tasks) alive.
    pub(crate) _node: Arc<NodeHandle>,
}

debug_by_name!(Ros2Detector, "labels" => labels);

impl Ros2Detector {
    /// The labels with a topic.
    pub fn labels(&self) -> &[String] {
        &self.labels
    }

    /// How many detections were dropped so far because they could not be placed in the map
    /// (frame unknown, transform not available at their stamp, no robot pose yet).
    pub fn dropped(&self) -> u64 {
        self.drops.dropped()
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
        let d = detections_from_msg(
            &array("camera"),
            "dirt",
            &frames(),
            &TfBuffer::default(),
            Some(robot),
        )
        .unwrap();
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
        let tf = TfBuffer::default();
        let d = detections_from_msg(&array("map"), "marker/1", &frames(), &tf, None).unwrap();
        assert!(d[0].to_map.is_empty());
        assert!(detections_from_msg(&array("base_link"), "x", &frames(), &tf, None).is_err());
        let e = detections_from_msg(&array("lidar"), "x", &frames(), &tf, None).unwrap_err();
        assert!(e.contains("\"lidar\""), "{e}");
    }

    #[test]
    fn tf_places_any_frame_and_refuses_stamps_outside_its_history() {
        let mut tf = TfBuffer::default();
        let at =
            |x, y| Isometry3::from_parts(Translation3::new(x, y, 0.0), UnitQuaternion::identity());
        tf.set_transform("map", "odom", 0.0, at(1.0, 0.0), true)
            .unwrap();
        tf.set_transform("odom", "base_link", 2.0, at(0.0, 0.0), false)
            .unwrap();
        tf.set_transform("odom", "base_link", 4.0, at(2.0, 0.0), false)
            .unwrap();
        tf.set_transform("base_link", "lidar", 0.0, at(0.0, 1.0), true)
            .unwrap();
        // Stamp 3 s: the base is half-way, at odom (1, 0) = map (2, 0); no AMCL pose needed.
        let d = detections_from_msg(&array("lidar"), "x", &frames(), &tf, None).unwrap();
        let in_map = d[0].to_map.iter().fold(Isometry3::identity(), |a, b| a * b)
            * d[0].pose
            * Point3::origin();
        assert!(
            (in_map - Point3::new(3.0, 1.0, -0.5)).norm() < 1e-9,
            "{in_map}"
        );
        // tf knows the frame, but not at 5 s: dropped, not placed with the AMCL pose instead.
        let mut late = array("base_link");
        late.header.stamp.sec = 5;
        let robot = Some(Pose2D::new(0.0, 0.0, 0.0));
        let e = detections_from_msg(&late, "x", &frames(), &tf, robot).unwrap_err();
        assert!(e.contains("future"), "{e}");
        // A frame tf knows but cannot connect to the map is not placed with the AMCL pose.
        let mut loose = TfBuffer::default();
        loose
            .set_transform("odom", "base_link", 3.0, at(0.0, 0.0), false)
            .unwrap();
        let e =
            detections_from_msg(&array("base_link"), "x", &frames(), &loose, robot).unwrap_err();
        assert!(e.contains("unknown frame \"map\""), "{e}");
        // Counted, with at most one warning per interval.
        let place = Placement {
            frames: Arc::new(frames()),
            tf: Arc::new(Mutex::new(tf)),
            drops: Arc::new(DropCounter::default()),
        };
        assert!(place.place(&late, "x", "t", robot).is_empty());
        assert!(place.place(&late, "x", "t", robot).is_empty());
        assert_eq!(place.drops.dropped(), 2);
        assert_eq!(place.place(&array("lidar"), "x", "t", None).len(), 1);
    }
}
