//! `roomtour check MISSION`: load a mission (parse, check, build) without running it and
//! print every problem as `FILE:LINE:COLUMN: message`.

use std::path::PathBuf;

use super::CliError;
use crate::mission::catalog;
use crate::mission::load::load_with;

/// Arguments of `roomtour check`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The mission file.
    pub mission: PathBuf,
    /// A directory `include:` may also resolve into (besides the mission's own); repeatable.
    #[arg(long = "include-path", value_name = "DIR")]
    pub include_path: Vec<PathBuf>,
}

/// Runs `roomtour check`.
pub fn run(args: &Args) -> Result<(), CliError> {
    let registry = catalog::standard();
    let env = catalog::offline_env();
    match load_with(&args.mission, &args.include_path, &registry, &env, None) {
        Ok((_, built)) => {
            let structure = roomtour_core::State::describe(&built.root, &built.name);
            println!(
                "{}: ok ({} states, outcomes: {})",
                args.mission.display(),
                count_states(&structure),
                structure.outcomes.join(", ")
            );
            Ok(())
        }
        Err(diags) => Err(super::invalid_mission(&args.mission, &diags)),
    }
}

/// States in a structure tree, containers included, the root not.
pub fn count_states(node: &roomtour_core::StructureNode) -> usize {
    node.children.iter().map(|c| 1 + count_states(c)).sum()
}
