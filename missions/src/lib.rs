//! roomtour-missions: mission files, their loader, and the `roomtour` command-line tool.
//!
//! * [`viewer`]: the live mission viewer and trace replay served to a browser.

pub mod viewer;
