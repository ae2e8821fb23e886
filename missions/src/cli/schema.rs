//! `roomtour schema`: print the JSON Schema of mission files (generated from the loader's
//! types, with every behaviour's parameters), or with `--report` that of the run report.

use super::CliError;
use crate::catalog;

/// Arguments of `roomtour schema`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Print the schema of the report `roomtour run --report` writes instead.
    #[arg(long)]
    pub report: bool,
}

/// Runs `roomtour schema`.
pub fn run(args: &Args) -> Result<(), CliError> {
    let schema = if args.report {
        crate::report::report_schema().to_value()
    } else {
        crate::schema::mission_schema(&catalog::standard())
    };
    let text = serde_json::to_string_pretty(&schema)
        .map_err(|e| CliError::Failed(format!("cannot print the schema: {e}")))?;
    println!("{text}");
    Ok(())
}
