//! roomtour-missions: mission files, their loader, and the `roomtour` command-line tool.

pub mod cli;
