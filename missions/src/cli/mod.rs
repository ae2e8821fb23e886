//! The subcommands of the `roomtour` binary, one module each.

pub mod check;
pub mod common;
pub mod fleet;
pub mod fleet_file;
pub mod graph;
pub mod interrupt;
pub mod plan;
pub mod run;
pub mod run_fleet;
pub mod run_ros2;
pub mod schema;
pub mod segment;
pub mod serve;
pub mod serve_goal;
pub mod test;
pub mod view;

use thiserror::Error;

/// Why a subcommand failed; decides the exit code.
#[derive(Debug, Error)]
pub enum CliError {
    /// The user's input is invalid (bad file, bad option): exit code 2.
    #[error("{0}")]
    Input(String),
    /// Something else went wrong (e.g. an output file could not be written): exit code 1.
    #[error("{0}")]
    Failed(String),
}

impl CliError {
    /// The process exit code for this error.
    pub fn exit_code(&self) -> u8 {
        match self {
            CliError::Input(_) => 2,
            CliError::Failed(_) => 1,
        }
    }
}

/// The error for a mission file with problems: prints them (to stderr) and says how many.
pub fn invalid_mission(
    path: &std::path::Path,
    diags: &crate::mission::diagnostic::Diagnostics,
) -> CliError {
    for d in diags.iter() {
        eprintln!("{d}");
    }
    let n = diags.len();
    CliError::Input(format!(
        "{}: {n} error{} found; nothing was run",
        path.display(),
        if n == 1 { "" } else { "s" }
    ))
}
