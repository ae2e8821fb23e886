//! `roomtour schema`: print the JSON Schema of mission files (generated from the loader's
//! types, with every behaviour's parameters).

use super::CliError;
use crate::catalog;

/// Arguments of `roomtour schema`.
#[derive(Debug, clap::Args)]
pub struct Args {}

/// Runs `roomtour schema`.
pub fn run(_args: &Args) -> Result<(), CliError> {
    let schema = crate::schema::mission_schema(&catalog::standard());
    let text = serde_json::to_string_pretty(&schema)
        .map_err(|e| CliError::Failed(format!("cannot print the schema: {e}")))?;
    println!("{text}");
    Ok(())
}
