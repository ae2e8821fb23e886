//! `roomtour test TESTS...`: run test files (a mission, scenarios, expectations) against the
//! scripted mock on simulated time; one line per case, a summary, `--junit FILE`, and
//! `--coverage` / `--coverage-out FILE` for transition coverage.

use std::path::PathBuf;
use std::time::Instant;

use super::CliError;
use crate::testing::coverage::{CoverageFile, MissionCoverage};
use crate::testing::junit::{CaseResult, SuiteResult};
use crate::testing::{self, expect, run};

/// Arguments of `roomtour test`.
#[derive(Debug, Clone, clap::Args)]
pub struct Args {
    /// Test files (YAML: `mission`, `scenario`, `cases`).
    #[arg(required = true)]
    pub tests: Vec<PathBuf>,
    /// Write JUnit XML here (one testcase per case).
    #[arg(long)]
    pub junit: Option<PathBuf>,
    /// Print which states and transitions of each mission the cases took.
    #[arg(long)]
    pub coverage: bool,
    /// Write the coverage as JSON here (for `roomtour graph --coverage FILE`).
    #[arg(long)]
    pub coverage_out: Option<PathBuf>,
    /// Print only failures and the summary.
    #[arg(long, short)]
    pub quiet: bool,
}

/// Runs `roomtour test`.
pub fn run(args: &Args) -> Result<(), CliError> {
    let started = Instant::now();
    let mut loaded = Vec::new();
    let mut broken = 0;
    for path in &args.tests {
        match testing::load(path) {
            Ok(t) => loaded.push(t),
            Err(d) => {
                for p in d.iter() {
                    eprintln!("{p}");
                }
                broken += 1;
            }
        }
    }
    if broken > 0 {
        return Err(CliError::Input(format!(
            "{broken} test file{} with problems; nothing was run",
            if broken == 1 { "" } else { "s" }
        )));
    }
    let mut suites = Vec::new();
    let mut coverage: Vec<MissionCoverage> = Vec::new();
    let (mut passed, mut failed) = (0usize, 0usize);
    for test in &loaded {
        let file = test.path.display().to_string();
        let mut tally = MissionCoverage::new(&test.mission, &test.structure);
        let mut results = Vec::new();
        for case in &test.cases {
            let (failures, details, time_s, line) = match run::run_case(&test.mission, case) {
                Ok(r) => {
                    tally.record(&r.events);
                    let failures = expect::check(&case.expect, &r, &test.mission_name);
                    let details = format!(
                        "  outcome `{}`{}, {:.1} s simulated\n  path: {}",
                        r.outcome,
                        r.outcome_reason
                            .as_ref()
                            .map(|x| format!(" ({x})"))
                            .unwrap_or_default(),
                        r.sim_time_s,
                        expect::path_text(&r, &test.mission_name)
                    );
                    let rooms = expect::rooms_summary(&r);
                    let line = format!(
                        "{}, {:.0} s simulated{}",
                        r.outcome,
                        r.sim_time_s,
                        if rooms.is_empty() {
                            String::new()
                        } else {
                            format!(", rooms: {rooms}")
                        }
                    );
                    (failures, details, r.wall_time_s, line)
                }
                Err(e) => (
                    vec![format!("run: {e}")],
                    String::new(),
                    0.0,
                    "did not run".into(),
                ),
            };
            let ok = failures.is_empty();
            if ok {
                passed += 1;
                if !args.quiet {
                    println!(
                        "ok    {file}: {} ({line}; {:.0} ms)",
                        case.name,
                        time_s * 1000.0
                    );
                }
            } else {
                failed += 1;
                println!("FAIL  {file}: {} ({})", case.name, case.loc);
                for f in &failures {
                    println!("      {f}");
                }
                for l in details.lines() {
                    println!("    {l}");
                }
            }
            results.push(CaseResult {
                name: case.name.clone(),
                time_s,
                failures,
                details,
            });
        }
        suites.push(SuiteResult {
            name: file,
            cases: results,
        });
        match coverage.iter_mut().find(|c| c.mission == tally.mission) {
            Some(c) => c.merge(&tally),
            None => coverage.push(tally),
        }
    }
    if args.coverage {
        for c in &coverage {
            println!();
            print!("{}", c.table());
        }
    }
    let total_t: usize = coverage.iter().map(|c| c.transitions_covered().1).sum();
    let taken_t: usize = coverage.iter().map(|c| c.transitions_covered().0).sum();
    println!(
        "\n{passed} passed, {failed} failed ({} cases in {} files, {:.2} s); transition coverage {taken_t}/{total_t} ({})",
        passed + failed,
        loaded.len(),
        started.elapsed().as_secs_f64(),
        crate::testing::coverage::percent(taken_t, total_t)
    );
    if let Some(p) = &args.junit {
        std::fs::write(p, crate::testing::junit::render(&suites))
            .map_err(|e| CliError::Failed(format!("cannot write {}: {e}", p.display())))?;
    }
    if let Some(p) = &args.coverage_out {
        let text = serde_json::to_string_pretty(&CoverageFile { missions: coverage })
            .map_err(|e| CliError::Failed(format!("coverage: {e}")))?;
        std::fs::write(p, text + "\n")
            .map_err(|e| CliError::Failed(format!("cannot write {}: {e}", p.display())))?;
    }
    if failed > 0 {
        Err(CliError::Failed(format!(
            "{failed} case{} failed",
            if failed == 1 { "" } else { "s" }
        )))
    } else {
        Ok(())
    }
}
