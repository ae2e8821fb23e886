//! roomtour-behaviors: everything roomtour derives from a building's occupancy map, and the
//! mission behaviours built on it.
//!
//! * [`map`]: loading maps (ROS map_server YAML + PGM/PNG, bare images) and synthetic buildings.
//! * [`segmentation`]: splitting a map into rooms (morphological, distance-tree, Voronoi).
//! * [`inflation`]: the map inflated by the robot radius, with live obstacles.
//! * [`sequence`]: the order of the rooms (distance matrix, exact and heuristic tours).
//! * [`inspection`]: inspection poses over a room and approach poses around a target.
//! * [`detections`]: detections in the map frame, filtered and merged.
//! * [`mission`]: the mission's domain model (room plan, room and dirt ledgers, markers) and
//!   domain events.
//! * [`states`]: the mission behaviours (executor states driving the robot).

pub mod detections;
pub mod inflation;
pub mod inspection;
pub mod map;
pub mod mission;
pub mod segmentation;
pub mod sequence;
pub mod states;
