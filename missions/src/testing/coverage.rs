//! Transition coverage: which states of a mission the cases entered and which (state,
//! outcome) transitions of its containers they took, counted from the runs' events. The JSON
//! form (`roomtour test --coverage-out FILE`) is what `roomtour graph --coverage FILE` reads
//! to draw never-taken transitions dashed.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use roomtour_core::{Event, EventKind, StructureNode};
use serde::{Deserialize, Serialize};

/// One state and how often it was entered.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StateCoverage {
    /// Its path below the mission (`A/B`).
    pub path: String,
    /// Times entered.
    pub entered: u64,
}

/// One transition and how often it was taken.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TransitionCoverage {
    /// The container's path below the mission (empty: the mission itself).
    pub container: String,
    /// The child whose outcome it is.
    pub from: String,
    /// The outcome.
    pub outcome: String,
    /// Where it leads: a sibling, or one of the container's outcomes.
    pub to: String,
    /// Times taken.
    pub taken: u64,
}

/// The coverage of one mission.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MissionCoverage {
    /// The mission file.
    pub mission: String,
    /// The mission's name (its root state).
    pub name: String,
    /// Every state.
    pub states: Vec<StateCoverage>,
    /// Every transition of its containers.
    pub transitions: Vec<TransitionCoverage>,
}

/// What `--coverage-out` writes.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct CoverageFile {
    /// One entry per mission under test.
    pub missions: Vec<MissionCoverage>,
}

fn join(a: &str, b: &str) -> String {
    if a.is_empty() {
        b.to_owned()
    } else {
        format!("{a}/{b}")
    }
}

impl MissionCoverage {
    /// Nothing covered yet of the mission with `structure` (file `mission`).
    pub fn new(mission: &Path, structure: &StructureNode) -> Self {
        fn walk(n: &StructureNode, at: &str, c: &mut MissionCoverage) {
            for t in &n.transitions {
                c.transitions.push(TransitionCoverage {
                    container: at.to_owned(),
                    from: t.from.clone(),
                    outcome: t.outcome.clone(),
                    to: t.to.clone(),
                    taken: 0,
                });
            }
            for child in &n.children {
                let p = join(at, &child.name);
                c.states.push(StateCoverage {
                    path: p.clone(),
                    entered: 0,
                });
                walk(child, &p, c);
            }
        }
        let mut c = MissionCoverage {
            mission: mission.display().to_string(),
            name: structure.name.clone(),
            states: Vec::new(),
            transitions: Vec::new(),
        };
        walk(structure, "", &mut c);
        c
    }

    /// Counts the enters and outcomes of one run.
    pub fn record(&mut self, events: &[std::sync::Arc<Event>]) {
        let states: BTreeMap<String, usize> = self
            .states
            .iter()
            .enumerate()
            .map(|(i, s)| (s.path.clone(), i))
            .collect();
        let edges: BTreeMap<(String, String), usize> = self
            .transitions
            .iter()
            .enumerate()
            .map(|(i, t)| ((join(&t.container, &t.from), t.outcome.clone()), i))
            .collect();
        let prefix = format!("{}/", self.name);
        for e in events {
            let Some(path) = e.path.strip_prefix(&prefix) else {
                continue;
            };
            match &e.kind {
                EventKind::Enter => {
                    if let Some(&i) = states.get(path) {
                        self.states[i].entered += 1;
                    }
                }
                EventKind::Outcome { outcome, .. } => {
                    if let Some(&i) = edges.get(&(path.to_owned(), outcome.to_string())) {
                        self.transitions[i].taken += 1;
                    }
                }
                _ => {}
            }
        }
    }

    /// (entered, total) states.
    pub fn states_covered(&self) -> (usize, usize) {
        let n = self.states.iter().filter(|s| s.entered > 0).count();
        (n, self.states.len())
    }

    /// (taken, total) transitions.
    pub fn transitions_covered(&self) -> (usize, usize) {
        let n = self.transitions.iter().filter(|t| t.taken > 0).count();
        (n, self.transitions.len())
    }

    /// Whether the transition from `from` (path below the mission) on `outcome` was taken.
    pub fn taken(&self, from: &str, outcome: &str) -> bool {
        self.transitions
            .iter()
            .any(|t| join(&t.container, &t.from) == from && t.outcome == outcome && t.taken > 0)
    }

    /// Whether the state at `path` (below the mission) was entered.
    pub fn entered(&self, path: &str) -> bool {
        self.states.iter().any(|s| s.path == path && s.entered > 0)
    }

    /// Adds another tally of the same mission.
    pub fn merge(&mut self, other: &MissionCoverage) {
        for (a, b) in self.states.iter_mut().zip(&other.states) {
            a.entered += b.entered;
        }
        for (a, b) in self.transitions.iter_mut().zip(&other.transitions) {
            a.taken += b.taken;
        }
    }

    /// The table: a summary line, then every transition with its count.
    pub fn table(&self) -> String {
        let (se, st) = self.states_covered();
        let (te, tt) = self.transitions_covered();
        let mut out = format!(
            "coverage of {} ({}): states {se}/{st} ({}), transitions {te}/{tt} ({})\n",
            self.mission,
            self.name,
            percent(se, st),
            percent(te, tt)
        );
        let rows: Vec<(String, String)> = self
            .transitions
            .iter()
            .map(|t| {
                (
                    format!(
                        "{} --{}--> {}",
                        join(&t.container, &t.from),
                        t.outcome,
                        t.to
                    ),
                    if t.taken == 0 {
                        "NEVER".to_owned()
                    } else {
                        t.taken.to_string()
                    },
                )
            })
            .collect();
        let width = rows
            .iter()
            .map(|(l, _)| l.chars().count())
            .max()
            .unwrap_or(0);
        let _ = writeln!(out, "  {:<width$}  taken", "transition");
        for (l, n) in rows {
            let _ = writeln!(out, "  {l:<width$}  {n:>5}");
        }
        for s in self.states.iter().filter(|s| s.entered == 0) {
            let _ = writeln!(out, "  state never entered: {}", s.path);
        }
        out
    }
}

/// `n` of `total` as a percentage (100 % of nothing).
pub fn percent(n: usize, total: usize) -> String {
    if total == 0 {
        "100 %".into()
    } else {
        format!("{:.0} %", 100.0 * n as f64 / total as f64)
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;
    use roomtour_core::{FnState, Outcome, State, StateMachine};
    use std::sync::Arc;

    #[test]
    fn counts_transitions_from_outcome_events() {
        let machine = StateMachine::builder("M")
            .outcomes(["done", "failed"])
            .add(
                "A",
                FnState::new(["ok", "bad"], |_| Ok(Outcome::from("ok"))),
                [("ok", "done"), ("bad", "failed")],
            )
            .build()
            .unwrap();
        let structure = State::describe(&machine, "M");
        let mut c = MissionCoverage::new(Path::new("m.yaml"), &structure);
        assert_eq!(c.transitions_covered(), (0, 2));
        let ev = |path: &str, kind| {
            Arc::new(Event {
                seq: 0,
                t: 0.0,
                wall_ms: 0,
                sim_time: None,
                path: path.into(),
                kind,
            })
        };
        c.record(&[
            ev("M/A", EventKind::Enter),
            ev(
                "M/A",
                EventKind::Outcome {
                    outcome: Outcome::from("ok"),
                    reason: None,
                },
            ),
        ]);
        assert_eq!(c.transitions_covered(), (1, 2));
        assert_eq!(c.states_covered(), (1, 1));
        assert!(c.taken("A", "ok") && !c.taken("A", "bad"));
        assert!(c.table().contains("A --bad--> failed"));
    }
}
