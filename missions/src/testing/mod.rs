//! Testing missions against the scripted mock: test files ([`format::TestFile`]), the case
//! runner on simulated time ([`run`]), expectations ([`expect`]), transition coverage
//! ([`coverage`]) and JUnit XML ([`junit`]). `roomtour test` (`cli/test.rs`) puts them
//! together.

pub mod coverage;
pub mod expect;
pub mod format;
pub mod junit;
pub mod run;

use std::path::{Path, PathBuf};
use std::sync::Arc;

use roomtour_core::StructureNode;
use roomtour_robot::grid::OccupancyGrid;

use crate::mission::diagnostic::{Diagnostic, Diagnostics, Loc};
use crate::mission::yaml::{Node, NodeDeserializer};
use crate::scenario::{self, Scenario};
use format::{Expect, TestFile};

/// One case, ready to run.
#[derive(Debug, Clone)]
pub struct LoadedCase {
    /// Its name.
    pub name: String,
    /// Where it is written.
    pub loc: Loc,
    /// Its scenario.
    pub scenario: Scenario,
    /// The map it runs on.
    pub map: Arc<OccupancyGrid>,
    /// What must hold at the end.
    pub expect: Expect,
}

/// A test file, read and checked.
#[derive(Debug, Clone)]
pub struct LoadedTest {
    /// The test file.
    pub path: PathBuf,
    /// The mission under test.
    pub mission: PathBuf,
    /// The mission's name (its root state).
    pub mission_name: String,
    /// The mission's structure (for coverage).
    pub structure: StructureNode,
    /// The cases, in file order.
    pub cases: Vec<LoadedCase>,
}

/// Reads the test file at `path`: its mission (loaded and checked), scenarios and
/// expectations. Every problem is reported, located.
pub fn load(path: &Path) -> Result<LoadedTest, Diagnostics> {
    let node = scenario::parse_file(path)?;
    let file: TestFile = NodeDeserializer::read(&node).map_err(|e| {
        Diagnostics(vec![Diagnostic::new(
            e.loc.clone().unwrap_or_else(|| node.loc.clone()),
            format!("test file: {}", e.message),
        )])
    })?;
    let dir = path.parent().unwrap_or(Path::new("."));
    let at = |p: &[&str]| scenario::loc(&node, p);
    let mut problems = Diagnostics::default();
    if file.version != 1 {
        problems.push(Diagnostic::new(
            at(&["version"]),
            format!("`version`: expected 1, found {}", file.version),
        ));
    }
    let mission = dir.join(&file.mission);
    let registry = crate::mission::catalog::standard();
    let loaded = crate::mission::load::load(
        &mission,
        &registry,
        &crate::mission::catalog::offline_env(),
        None,
    );
    let (mission_name, structure) = match loaded {
        Ok((_, built)) => {
            let s = roomtour_core::State::describe(&built.root, &built.name);
            (built.name, s)
        }
        Err(d) => {
            problems.push(Diagnostic::new(
                at(&["mission"]),
                format!(
                    "`mission`: `{}` does not load ({} problems, run `roomtour check` on it)",
                    mission.display(),
                    d.len()
                ),
            ));
            problems.0.extend(d.0);
            problems.sort();
            return Err(problems);
        }
    };
    if file.cases.is_empty() {
        problems.push(Diagnostic::new(
            at(&["cases"]),
            "`cases`: expected at least one case",
        ));
    }
    let default_scenario = match node.get("scenario") {
        Some(n) => match read_scenario(n, dir) {
            Ok(s) => Some(s),
            Err(d) => {
                problems.0.extend(d.0);
                None
            }
        },
        None => None,
    };
    let mut cases = Vec::new();
    let mut names = std::collections::BTreeSet::new();
    for (i, case) in file.cases.iter().enumerate() {
        let idx = i.to_string();
        let case_loc = at(&["cases", &idx]);
        if !names.insert(case.name.clone()) {
            problems.push(Diagnostic::new(
                at(&["cases", &idx, "name"]),
                format!(
                    "`name`: a case named `{}` comes earlier in the file",
                    case.name
                ),
            ));
        }
        check_states(&node, &idx, &case.expect, &structure, &mut problems);
        let own = node
            .get("cases")
            .and_then(|c| c.as_seq())
            .and_then(|c| c.get(i))
            .and_then(|c| c.get("scenario"));
        let scenario = match own {
            Some(n) => match read_scenario(n, dir) {
                Ok(s) => Some(s),
                Err(d) => {
                    problems.0.extend(d.0);
                    continue;
                }
            },
            None => default_scenario.clone(),
        };
        let Some(scenario) = scenario else {
            if default_scenario.is_none() && node.get("scenario").is_none() {
                problems.push(Diagnostic::new(
                    case_loc,
                    format!(
                        "case `{}`: no `scenario` (and the file gives none)",
                        case.name
                    ),
                ));
            }
            continue;
        };
        let Some(map) = scenario.map.clone() else {
            problems.push(Diagnostic::new(
                case_loc,
                format!(
                    "case `{}`: its scenario ({}) gives no `map`",
                    case.name, scenario.origin
                ),
            ));
            continue;
        };
        cases.push(LoadedCase {
            name: case.name.clone(),
            loc: case_loc,
            scenario,
            map: Arc::new(map),
            expect: case.expect.clone(),
        });
    }
    if !problems.is_empty() {
        problems.sort();
        return Err(problems);
    }
    Ok(LoadedTest {
        path: path.to_path_buf(),
        mission,
        mission_name,
        structure,
        cases,
    })
}

fn read_scenario(node: &Node, dir: &Path) -> Result<Scenario, Diagnostics> {
    match node.as_str() {
        Some(file) => scenario::load(&dir.join(file)).map_err(|mut d| {
            d.push(Diagnostic::new(
                node.loc.clone(),
                format!("in the scenario `{file}` named here"),
            ));
            d
        }),
        None => Scenario::from_node(node, dir),
    }
}

/// Every state path of `node`'s tree below the root (`A`, `A/B`, …).
pub fn state_paths(root: &StructureNode) -> Vec<String> {
    fn walk(n: &StructureNode, prefix: &str, out: &mut Vec<String>) {
        for c in &n.children {
            let p = if prefix.is_empty() {
                c.name.clone()
            } else {
                format!("{prefix}/{}", c.name)
            };
            out.push(p.clone());
            walk(c, &p, out);
        }
    }
    let mut out = Vec::new();
    walk(root, "", &mut out);
    out
}

/// States named in `expect` must exist in the mission (a typo would make a check vacuous).
fn check_states(
    node: &Node,
    case: &str,
    expect: &Expect,
    structure: &StructureNode,
    problems: &mut Diagnostics,
) {
    let paths = state_paths(structure);
    let lists = [
        ("entered", &expect.entered),
        ("entered_any_order", &expect.entered_any_order),
        ("not_entered", &expect.not_entered),
    ];
    for (field, list) in lists {
        for (j, name) in list.iter().flatten().enumerate() {
            if paths
                .iter()
                .any(|p| scenario::script::path_ends_with(p, name))
            {
                continue;
            }
            let names: Vec<&str> = paths.iter().map(String::as_str).collect();
            let mut d = Diagnostic::new(
                scenario::loc(node, &["cases", case, "expect", field, &j.to_string()]),
                format!("`expect.{field}`: the mission has no state `{name}`"),
            );
            if let Some(m) = crate::mission::diagnostic::did_you_mean(name, names.iter().copied()) {
                d = d.with_hint(format!("did you mean `{m}`?"));
            }
            problems.push(d);
        }
    }
}
