//! roomtour-adapters: the robot backends that implement roomtour-core's robot traits.
//!
//! * [`ros2`] (cargo feature `ros2`, on by default): Nav2 navigation, map, AMCL pose,
//!   detections and a status topic over ROS 2 DDS.

#[cfg(feature = "ros2")]
pub mod ros2;
