//! `roomtour graph MISSION [--format dot|mermaid] [--coverage FILE]`: print the mission's
//! structure as a graph; with the coverage `roomtour test --coverage-out FILE` wrote, what the
//! tests never exercised is drawn dashed.

use std::path::{Path, PathBuf};

use super::CliError;
use crate::mission::catalog;
use crate::mission::load::load_with;
use crate::testing::coverage::{CoverageFile, MissionCoverage};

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
    /// Coverage JSON from `roomtour test --coverage-out`: never-taken transitions and
    /// never-entered states are drawn dashed.
    #[arg(long)]
    pub coverage: Option<PathBuf>,
}

/// Runs `roomtour graph`.
pub fn run(args: &Args) -> Result<(), CliError> {
    let registry = catalog::standard();
    let env = catalog::offline_env();
    let (_, built) = load_with(&args.mission, &args.include_path, &registry, &env, None)
        .map_err(|d| super::invalid_mission(&args.mission, &d))?;
    let structure = roomtour_core::State::describe(&built.root, &built.name);
    let coverage = match &args.coverage {
        Some(path) => Some(read_coverage(path, &args.mission, &built.name)?),
        None => None,
    };
    let text = match (args.format, &coverage) {
        (Format::Dot, None) => roomtour_core::to_dot(&structure),
        (Format::Mermaid, None) => roomtour_core::to_mermaid(&structure),
        (format, Some(c)) => {
            let below = |p: &str| {
                p.strip_prefix(&built.name)
                    .and_then(|r| r.strip_prefix('/'))
                    .unwrap_or(p)
                    .to_owned()
            };
            let taken = |from: &str, outcome: &str| c.taken(&below(from), outcome);
            let entered = |path: &str| c.entered(&below(path));
            let exercised = roomtour_core::Exercised {
                taken: &taken,
                entered: &entered,
            };
            match format {
                Format::Dot => roomtour_core::to_dot_exercised(&structure, &exercised),
                Format::Mermaid => roomtour_core::to_mermaid_exercised(&structure, &exercised),
            }
        }
    };
    println!("{text}");
    Ok(())
}

/// The coverage of the mission named `name` (file `mission`) in the coverage file at `path`.
fn read_coverage(path: &Path, mission: &Path, name: &str) -> Result<MissionCoverage, CliError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| CliError::Input(format!("--coverage {}: {e}", path.display())))?;
    let file: CoverageFile = serde_json::from_str(&text).map_err(|e| {
        CliError::Input(format!(
            "--coverage {}: not a coverage file of `roomtour test --coverage-out`: {e}",
            path.display()
        ))
    })?;
    let same_file = |c: &MissionCoverage| match (
        Path::new(&c.mission).canonicalize(),
        mission.canonicalize(),
    ) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    };
    let found = file
        .missions
        .iter()
        .find(|c| same_file(c))
        .or_else(|| file.missions.iter().find(|c| c.name == name));
    found.cloned().ok_or_else(|| {
        CliError::Input(format!(
            "--coverage {}: no coverage of mission `{name}` ({}) in it",
            path.display(),
            mission.display()
        ))
    })
}
