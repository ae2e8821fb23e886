//! roomtour-core: the executor of roomtour missions and the robot interface that every part
//! of roomtour shares.
//!
//! * [`action`]: long-running, cancellable, action-server-style work (goal → feedback → end).
//! * [`grid`]: the occupancy grid and the spatial primitives on it that both map analysis and the
//!   simulator need (distance transform, grid path search).
//! * [`robot`]: poses and the adapter traits (navigation, perception, tools) that missions talk to.

pub mod action;
pub mod grid;
pub mod robot;
