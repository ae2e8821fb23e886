//! roomtour-behaviors: everything roomtour derives from a building's occupancy map, and the
//! mission behaviours built on it.
//!
//! * [`mission`]: the mission's domain model (room plan, room and dirt ledgers, markers) and
//!   domain events.

pub mod mission;
