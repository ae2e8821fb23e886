//! The robot's pose from `amcl_pose` (`geometry_msgs/PoseWithCovarianceStamped`, transient
//! local like Nav2's AMCL publishes it) as a [`PoseSource`].

use std::sync::Arc;
use std::time::Duration;

use async_trait::async_trait;
use roomtour_robot::{Pose2D, PoseSource, RobotError};
use tokio::sync::watch;

use super::geometry::pose2d_of;
use super::messages::PoseWithCovarianceStamped;
use super::node::NodeHandle;

/// A pose as received: its stamp (seconds) and the pose, or why it is unusable.
pub(crate) type LatestPose = Option<Result<StampedPose, String>>;

/// A pose in the map frame with its header stamp.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StampedPose {
    /// The header stamp, seconds.
    pub stamp: f64,
    /// The pose.
    pub pose: Pose2D,
}

/// Checks and converts one AMCL pose message.
pub fn pose_from_msg(
    msg: &PoseWithCovarianceStamped,
    map_frame: &str,
) -> Result<StampedPose, String> {
    if msg.header.frame_id != map_frame {
        return Err(format!(
            "pose in frame {:?}, expected the map frame {map_frame:?}",
            msg.header.frame_id
        ));
    }
    let pose = pose2d_of(&msg.pose.pose)
        .ok_or_else(|| format!("pose.pose {:?} is not a finite pose", msg.pose.pose))?;
    Ok(StampedPose {
        stamp: msg.header.stamp.as_secs_f64(),
        pose,
    })
}

/// The latest localised pose.
pub struct Ros2PoseSource {
    pub(crate) latest: watch::Receiver<LatestPose>,
    pub(crate) topic: String,
    pub(crate) deadline: Duration,
    /// Keeps the node (and its subscription task) alive.
    pub(crate) _node: Arc<NodeHandle>,
}

debug_by_name!(Ros2PoseSource, "topic" => topic);

impl Ros2PoseSource {
    /// The latest pose with its stamp; waits up to the pose deadline for the first one.
    pub async fn stamped_pose(&self) -> Result<StampedPose, RobotError> {
        let mut rx = self.latest.clone();
        let got = tokio::time::timeout(self.deadline, rx.wait_for(Option::is_some)).await;
        match got {
            Err(_) => Err(RobotError::Timeout {
                what: format!("waiting for a pose on {}", self.topic),
                seconds: self.deadline.as_secs_f64(),
            }),
            Ok(Err(_)) => Err(RobotError::Unavailable(format!(
                "the subscription to {} has stopped",
                self.topic
            ))),
            Ok(Ok(latest)) => match &*latest {
                Some(Ok(p)) => Ok(*p),
                Some(Err(why)) => Err(RobotError::BadData(format!("{}: {why}", self.topic))),
                None => Err(RobotError::Unavailable(format!(
                    "no pose on {}",
                    self.topic
                ))),
            },
        }
    }
}

#[async_trait]
impl PoseSource for Ros2PoseSource {
    async fn pose(&self) -> Result<Pose2D, RobotError> {
        self.stamped_pose().await.map(|p| p.pose)
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;
    use crate::ros2::geometry::pose_of;

    #[test]
    fn converts_map_frame_poses_only() {
        let mut msg = PoseWithCovarianceStamped::default();
        msg.header.frame_id = "map".into();
        msg.header.stamp.sec = 12;
        msg.header.stamp.nanosec = 500_000_000;
        msg.pose.pose = pose_of(&Pose2D::new(1.0, 2.0, -0.5));
        let p = pose_from_msg(&msg, "map").unwrap();
        assert_eq!(p.stamp, 12.5);
        assert!((p.pose.yaw + 0.5).abs() < 1e-9 && p.pose.x == 1.0 && p.pose.y == 2.0);
        msg.header.frame_id = "odom".into();
        assert!(pose_from_msg(&msg, "map").unwrap_err().contains("\"odom\""));
    }
}
