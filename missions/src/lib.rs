//! roomtour-missions: the mission file format, its loader and checks, and the `roomtour`
//! command-line tool.
//!
//! Loading is three steps, each with its own errors, all reported together as
//! `FILE:LINE:COLUMN: message`: [`parse`] (YAML → [`format`] types, includes resolved),
//! [`check`] (structure: targets, reachability, names) and [`build`] (behaviours from the
//! [`registry`], transitions for every outcome, the core's containers and key checks).
//! [`load::load`] does all three.
//!
//! * [`viewer`]: the live mission viewer and trace replay served to a browser.
//! * [`scenario`] and [`testing`]: scenario files for the scripted mock and `roomtour test`.

pub mod build;
pub mod catalog;
pub mod check;
pub mod cli;
pub mod diagnostic;
pub mod format;
pub mod journal;
pub mod journaled;
pub mod load;
pub mod malloc;
pub mod parse;
pub mod picture;
pub mod registry;
pub mod report;
pub mod scenario;
pub mod schema;
pub mod testing;
pub mod viewer;
pub mod wagon;
pub mod yaml;
