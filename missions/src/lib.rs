//! roomtour-missions: the mission file format, its loader and checks, and the `roomtour`
//! command-line tool.

pub mod check;
pub mod diagnostic;
pub mod format;
pub mod journal;
pub mod parse;
pub mod report;
pub mod yaml;
