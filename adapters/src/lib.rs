//! roomtour-adapters: the robot backends that implement roomtour-core's robot traits.
//!
//! * [`mock`]: scripted, recording doubles for tests (`--nav mock`).
//! * [`sim`]: the built-in deterministic 2D simulator (`--nav sim`, the default backend).
//! * [`ros2`] (cargo feature `ros2`, on by default): Nav2 navigation, map, AMCL pose,
//!   detections and a status topic over ROS 2 DDS.

pub mod mock;
#[cfg(feature = "ros2")]
pub mod ros2;
pub mod sim;
