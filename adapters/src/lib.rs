//! roomtour-adapters: the robot backends that implement roomtour-core's robot traits.
//!
//! * [`mock`]: scripted, recording doubles for tests (`--nav mock`).
//! * [`sim`]: the built-in deterministic 2D simulator (`--nav sim`, the default backend).
//! * `ros2` (feature `ros2`): Nav2 and ROS 2 topics over DDS.

pub mod mock;
pub mod sim;
