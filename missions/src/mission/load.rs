//! Loading a mission in one call: parse → check → build, each step with its own errors, all
//! of them reported together.

use std::path::{Path, PathBuf};

use crate::mission::build::{BuiltMission, build_with};
use crate::mission::check::check;
use crate::mission::diagnostic::Diagnostics;
use crate::mission::format::MissionFile;
use crate::mission::parse::load_file_with;
use crate::mission::registry::{Env, Registry};
use crate::output::journal::JournalSink;

/// Parses and checks the file at `path` (steps 1 and 2); includes resolve inside its
/// directory tree.
pub fn parse_and_check(path: &Path) -> Result<(MissionFile, Diagnostics), Diagnostics> {
    parse_and_check_with(path, &[])
}

/// [`parse_and_check`] with more directories includes may resolve into (`--include-path`).
pub fn parse_and_check_with(
    path: &Path,
    include_path: &[PathBuf],
) -> Result<(MissionFile, Diagnostics), Diagnostics> {
    let file = load_file_with(path, include_path)?;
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
    load_with(path, &[], registry, env, journal)
}

/// [`load`] with more directories includes may resolve into (`--include-path`).
pub fn load_with(
    path: &Path,
    include_path: &[PathBuf],
    registry: &Registry,
    env: &Env,
    journal: Option<JournalSink>,
) -> Result<(MissionFile, BuiltMission), Diagnostics> {
    let (file, problems) = parse_and_check_with(path, include_path)?;
    let built = build_with(&file, registry, env, journal, problems)?;
    Ok((file, built))
}
