//! roomtour-missions: the mission file format, its loader and checks, and the `roomtour`
//! command-line tool.

pub mod diagnostic;
pub mod format;
pub mod parse;
pub mod yaml;
pub mod journal;
pub mod report;
pub mod check;
// pub mod registry; (needs the core executor API)
