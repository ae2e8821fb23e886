//! What `roomtour run` hands to the modules around it (the ROS 2 connection, the trace and
//! viewer of `view`), so that they need not import `run` (which imports them).

use std::path::Path;

/// The inputs of one `roomtour run` that other modules read.
#[derive(Debug, Clone, Copy)]
pub struct RunInputs<'a> {
    /// The mission file.
    pub mission: &'a Path,
    /// The `--map` file, if given.
    pub map: Option<&'a Path>,
    /// The simulator-only options given (`--world`, `--dirt`, …), as spelled on the command
    /// line: a robot that is not the simulator refuses them.
    pub sim_only: &'a [&'static str],
}
