//! roomtour-behaviors: map analysis and mission behaviours.
//!
//! * [`map`]: loading maps (ROS map_server YAML + PGM/PNG, bare images) and synthetic buildings.
//! * [`segmentation`]: splitting a map into rooms (distance tree, distance, morphological).
//! * [`inflation`]: the map inflated by the robot radius, with live obstacles.
//! * [`tour`]: the order of the rooms (distance matrix, exact and heuristic tours).
//! * [`inspection`]: inspection poses over a room and approach poses around a target.
//! * [`detections`]: detections in the map frame, filtered and merged.
//! * [`drawing`]: what the pictures share (bitmap font, room colours and labels).
//! * [`mission`]: the mission's domain model (room plan, room and dirt ledgers, markers) and
//!   domain events.
//! * [`states`]: the mission behaviours (executor states driving the robot).

pub mod coverage;
pub mod detections;
pub mod drawing;
pub mod fleet;
pub mod inflation;
pub mod inspection;
pub mod map;
pub mod mission;
pub mod segmentation;
pub mod states;
#[cfg(test)]
mod test_rng;
pub mod tour;
