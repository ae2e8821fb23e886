//! The subcommands of the `roomtour` binary, one module each.

pub mod segment;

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
