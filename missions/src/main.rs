//! The `roomtour` command-line tool.
fn main() {}
