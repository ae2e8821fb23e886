//! Loading a mission in one call: parse → check → build, each step with its own errors, all
//! of them reported together.

use std::path::Path;

use crate::build::{BuiltMission, JournalSink, build_with};
use crate::check::check;
use crate::diagnostic::Diagnostics;
use crate::format::MissionFile;
use crate::parse::load_file;
use crate::registry::{Env, Registry};

/// Parses and checks the file at `path` (steps 1 and 2).
pub fn parse_and_check(path: &Path) -> Result<(MissionFile, Diagnostics), Diagnostics> {
    let file = load_file(path)?;
    let problems = check(&file);
    Ok((file, problems))
}

/// Loads the mission at `path` ready to run.
pub fn load(
    path: &Path,
    registry: &Registry,
    env: &Env,
    journal: Option<JournalSink>,
) -> Result<(MissionFile, BuiltMission), Diagnostics> {
    let (file, problems) = parse_and_check(path)?;
    let built = build_with(&file, registry, env, journal, problems)?;
    Ok((file, built))
}
