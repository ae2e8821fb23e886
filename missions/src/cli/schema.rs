//! `roomtour schema`: print the JSON Schema of mission files (generated from the loader's
//! types, with every behaviour's parameters), or with `--report` that of the run report,
//! `--scenario` that of scenario files, `--test` that of test files.

use super::CliError;
use crate::mission::catalog;

/// Arguments of `roomtour schema`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Print the schema of the report `roomtour run --report` writes instead.
    #[arg(long, conflicts_with_all = ["scenario", "test"])]
    pub report: bool,
    /// Print the schema of scenario files (`run --nav mock --scenario`, `roomtour test`).
    #[arg(long, conflicts_with = "test")]
    pub scenario: bool,
    /// Print the schema of test files (`roomtour test`).
    #[arg(long)]
    pub test: bool,
}

/// Runs `roomtour schema`.
pub fn run(args: &Args) -> Result<(), CliError> {
    let schema = if args.report {
        crate::output::report::report_schema().to_value()
    } else if args.scenario {
        schemars::schema_for!(crate::scenario::ScenarioFile).to_value()
    } else if args.test {
        schemars::schema_for!(crate::testing::format::TestFile).to_value()
    } else {
        crate::mission::schema::mission_schema(&catalog::standard())
    };
    let text = serde_json::to_string_pretty(&schema)
        .map_err(|e| CliError::Failed(format!("cannot print the schema: {e}")))?;
    println!("{text}");
    Ok(())
}
