//! roomtour-missions: the mission file format, its loader and checks, and the `roomtour`
//! command-line tool.
//!
//! * [`mission`]: loading a mission file — parse, check, build, each step with its own
//!   errors, all reported together as `FILE:LINE:COLUMN: message`; [`mission::load::load`]
//!   does all three.
//! * [`output`]: what a run leaves — journal, report, picture.
//! * [`viewer`]: the live mission viewer and trace replay served to a browser.
//! * [`scenario`] and [`testing`]: scenario files for the scripted mock and `roomtour test`.
//! * [`cli`]: the `roomtour` subcommands.

pub mod cli;
pub mod malloc;
pub mod mission;
pub mod output;
pub mod scenario;
pub mod testing;
pub mod viewer;
