//! `roomtour graph MISSION [--format dot|mermaid]`: print the mission's structure as a graph.

use std::path::PathBuf;

use super::CliError;
use crate::catalog;
use crate::load::load_with;

/// Graph formats.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Format {
    /// Graphviz DOT.
    Dot,
    /// Mermaid flowchart.
    Mermaid,
}

/// Arguments of `roomtour graph`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The mission file.
    pub mission: PathBuf,
    /// A directory `include:` may also resolve into (besides the mission's own); repeatable.
    #[arg(long = "include-path", value_name = "DIR")]
    pub include_path: Vec<PathBuf>,
    /// Output format.
    #[arg(long, value_enum, default_value = "dot")]
    pub format: Format,
}

/// Runs `roomtour graph`.
pub fn run(args: &Args) -> Result<(), CliError> {
    let registry = catalog::standard();
    let env = catalog::offline_env();
    let (_, built) = load_with(&args.mission, &args.include_path, &registry, &env, None)
        .map_err(|d| super::invalid_mission(&args.mission, &d))?;
    let structure = roomtour_core::State::describe(&built.root, &built.name);
    let text = match args.format {
        Format::Dot => roomtour_core::to_dot(&structure),
        Format::Mermaid => roomtour_core::to_mermaid(&structure),
    };
    println!("{text}");
    Ok(())
}
