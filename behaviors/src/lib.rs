//! roomtour-behaviors: everything roomtour derives from a building's occupancy map, and the
//! mission behaviours built on it.
//!
//! * [`map`]: loading maps (ROS map_server YAML + PGM/PNG, bare images) and synthetic buildings.
//! * [`segmentation`]: splitting a map into rooms (morphological, distance-tree, Voronoi).

pub mod map;
pub mod segmentation;
