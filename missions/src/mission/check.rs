//! Step 2 of loading: structural checks that need no behaviour — every transition target and
//! initial state exists, every state is reachable, names do not clash, concurrence rules name
//! real children, wrapped bodies have no transitions. All problems are reported.
//!
//! Checks that need the behaviours (outcomes without transitions, parameters, key types) are
//! made while building (step 3, [`crate::mission::build`]).

use std::collections::{BTreeSet, VecDeque};

use crate::mission::diagnostic::{Diagnostic, Diagnostics, did_you_mean};
use crate::mission::format::{
    ConcurrenceSpec, Located, MachineSpec, MissionFile, NamedMap, StateKind, StateSpec,
};

/// Checks a parsed mission file.
pub fn check(file: &MissionFile) -> Diagnostics {
    let mut out = Diagnostics::default();
    let root = MachineSpec {
        outcomes: file.outcomes.clone(),
        initial: file.initial.clone(),
        states: file.states.clone(),
    };
    machine(&root, &mut out);
    out.sort();
    out
}

fn machine(m: &MachineSpec, out: &mut Diagnostics) {
    let outcomes: BTreeSet<&str> = m.outcomes.iter().map(|o| o.value.as_str()).collect();
    let names: Vec<&str> = m.states.names().collect();
    let mut seen = BTreeSet::new();
    for (name, _) in m.states.iter() {
        if !seen.insert(name.value.as_str()) {
            out.push(Diagnostic::new(
                name.loc.clone(),
                format!("there are two states named `{}`", name.value),
            ));
        }
        if outcomes.contains(name.value.as_str()) {
            out.push(
                Diagnostic::new(
                    name.loc.clone(),
                    format!(
                        "`{}` is both a state and an outcome of the machine",
                        name.value
                    ),
                )
                .with_hint("rename the state or the outcome, so that transitions are unambiguous"),
            );
        }
    }
    if !names.contains(&m.initial.value.as_str()) {
        out.push(missing_state(&m.initial, "initial state", &names));
    }
    for (name, state) in m.states.iter() {
        for (outcome, target) in state.transitions.iter() {
            let t = target.value.as_str();
            if !names.contains(&t) && !outcomes.contains(t) {
                let mut d = Diagnostic::new(
                    target.loc.clone(),
                    format!(
                        "state `{}`: outcome `{}` goes to `{t}`, which is neither a state nor an outcome of the machine",
                        name.value, outcome.value
                    ),
                );
                let candidates = names.iter().copied().chain(outcomes.iter().copied());
                d = match did_you_mean(t, candidates) {
                    Some(s) => d.with_hint(format!("did you mean `{s}`?")),
                    None => d.with_hint(format!(
                        "states: {}; machine outcomes: {}",
                        names.join(", "),
                        outcomes.iter().copied().collect::<Vec<_>>().join(", ")
                    )),
                };
                out.push(d);
            }
        }
        state_inner(state, out);
    }
    // Reachability over the transitions (independent of which outcomes a state declares).
    if names.contains(&m.initial.value.as_str()) {
        let mut reached = BTreeSet::new();
        let mut queue = VecDeque::from([m.initial.value.as_str()]);
        while let Some(s) = queue.pop_front() {
            if !reached.insert(s) {
                continue;
            }
            if let Some(spec) = m.states.get(s) {
                for (_, t) in spec.transitions.iter() {
                    if names.contains(&t.value.as_str()) {
                        queue.push_back(t.value.as_str());
                    }
                }
            }
        }
        for (name, _) in m.states.iter() {
            if !reached.contains(name.value.as_str()) {
                out.push(
                    Diagnostic::new(
                        name.loc.clone(),
                        format!(
                            "state `{}` is unreachable: no transition leads to it from the initial state `{}`",
                            name.value, m.initial.value
                        ),
                    )
                    .with_hint("add a transition to it, or remove it"),
                );
            }
        }
    }
}

fn missing_state(name: &Located<String>, what: &str, names: &[&str]) -> Diagnostic {
    let d = Diagnostic::new(
        name.loc.clone(),
        format!("{what} `{}` does not exist", name.value),
    );
    match did_you_mean(&name.value, names.iter().copied()) {
        Some(s) => d.with_hint(format!("did you mean `{s}`?")),
        None => d.with_hint(format!("states: {}", names.join(", "))),
    }
}

/// Checks inside one state (its nested machine, children, bodies).
fn state_inner(state: &StateSpec, out: &mut Diagnostics) {
    match state.kind() {
        Some(StateKind::Machine(m)) => machine(m, out),
        Some(StateKind::Concurrence(c)) => concurrence(c, out),
        Some(StateKind::ForEach(f)) => body(&f.body, "for_each", out),
        Some(StateKind::Retry(r)) => body(&r.body, "retry", out),
        Some(StateKind::Timeout(t)) => body(&t.body, "timeout", out),
        Some(StateKind::Sequence(list)) => list.iter().for_each(|s| body(s, "sequence", out)),
        Some(StateKind::Fallback(list)) => list.iter().for_each(|s| body(s, "fallback", out)),
        Some(StateKind::Behavior(..)) | None => {}
    }
}

/// A wrapped body or child: its outcomes go to the wrapper, so it has no transitions.
fn body(state: &StateSpec, wrapper: &str, out: &mut Diagnostics) {
    if let Some((first, _)) = state.transitions.iter().next() {
        out.push(
            Diagnostic::new(
                first.loc.clone(),
                format!("a state inside a {wrapper} has no transitions: its outcomes are the {wrapper}'s"),
            )
            .with_hint("put the transitions on the state that holds the wrapper"),
        );
    }
    state_inner(state, out);
}

fn concurrence(c: &ConcurrenceSpec, out: &mut Diagnostics) {
    let outcomes: Vec<&str> = c.outcomes.iter().map(|o| o.value.as_str()).collect();
    let children: Vec<&str> = c.children.names().collect();
    let check_outcome = |o: &Located<String>, what: &str, out: &mut Diagnostics| {
        if !outcomes.contains(&o.value.as_str()) {
            let d = Diagnostic::new(
                o.loc.clone(),
                format!(
                    "{what} `{}` is not one of the concurrence's outcomes",
                    o.value
                ),
            );
            out.push(match did_you_mean(&o.value, outcomes.iter().copied()) {
                Some(s) => d.with_hint(format!("did you mean `{s}`?")),
                None => d.with_hint(format!("its outcomes: {}", outcomes.join(", "))),
            });
        }
    };
    check_outcome(&c.default_outcome, "default outcome", out);
    for rule in &c.outcome_map {
        check_outcome(&rule.outcome, "rule outcome", out);
        let conds: &NamedMap<Located<String>> = match (&rule.all, &rule.any) {
            (Some(a), _) => a,
            (_, Some(a)) => a,
            _ => continue,
        };
        for (child, _) in conds.iter() {
            if !children.contains(&child.value.as_str()) {
                out.push(missing_state(child, "child", &children));
            }
        }
    }
    for (_, child) in c.children.iter() {
        body(child, "concurrence", out);
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;
    use crate::mission::parse::load_str;

    fn problems(text: &str) -> Vec<String> {
        match load_str(text, "m.yaml", std::path::Path::new(".")) {
            Ok(f) => check(&f).iter().map(|d| d.to_string()).collect(),
            Err(d) => d.iter().map(|d| d.to_string()).collect(),
        }
    }

    const GOOD: &str = "\
version: 1
outcomes: [succeeded, failed]
initial: A
states:
  A:
    behavior: X
    transitions: {done: B, failed: failed}
  B:
    machine:
      outcomes: [ok]
      initial: C
      states:
        C: {behavior: Y, transitions: {done: ok}}
    transitions: {ok: succeeded}
";

    #[test]
    fn a_good_file_has_no_problems() {
        assert!(problems(GOOD).is_empty(), "{:?}", problems(GOOD));
    }

    #[test]
    fn every_problem_is_reported_with_its_place() {
        let text = "\
version: 1
outcomes: [succeeded]
initial: STRT
states:
  A:
    behavior: X
    transitions: {done: BACKK, failed: nowhere}
  BACK:
    behavior: Y
    transitions: {done: succeeded}
  succeeded: {behavior: Z}
";
        let p = problems(text);
        assert!(
            p.iter()
                .any(|m| m.starts_with("m.yaml:3:10:") && m.contains("initial state `STRT`")),
            "{p:?}"
        );
        assert!(
            p.iter().any(|m| m.starts_with("m.yaml:7:25:")
                && m.contains("`BACKK`")
                && m.contains("did you mean `BACK`")),
            "{p:?}"
        );
        assert!(
            p.iter()
                .any(|m| m.starts_with("m.yaml:7:40:") && m.contains("nowhere")),
            "{p:?}"
        );
        assert!(p.iter().any(|m| m.starts_with("m.yaml:11:3:") && m.contains("both a state and an outcome")), "{p:?}");
        assert_eq!(p.len(), 4, "{p:?}");
    }

    #[test]
    fn unreachable_states_are_found() {
        let text = "\
version: 1
outcomes: [succeeded]
initial: A
states:
  A: {behavior: X, transitions: {done: succeeded}}
  LONELY: {behavior: X, transitions: {done: A}}
";
        let p = problems(text);
        assert_eq!(p.len(), 1, "{p:?}");
        assert!(
            p[0].starts_with("m.yaml:6:3:") && p[0].contains("unreachable"),
            "{p:?}"
        );
    }

    #[test]
    fn shape_errors_are_all_reported() {
        let text = "\
version: 2
outcomes: succeeded
initial: A
stats: {}
states:
  A: {behavior: X, machine: {}, transitions: {done: succeeded}}
  B: {behaviour: X}
  C: {retry: {attempts: 0, body: {behavior: X}}}
  D: {timeout: {seconds: fast, body: {behavior: X}}}
";
        let p = problems(text);
        let has = |at: &str, what: &str| p.iter().any(|m| m.starts_with(at) && m.contains(what));
        assert!(has("m.yaml:1:10:", "unsupported format version 2"), "{p:?}");
        assert!(has("m.yaml:2:11:", "expected a list of outcomes"), "{p:?}");
        assert!(has("m.yaml:4:1:", "unknown field `stats`"), "{p:?}");
        assert!(has("m.yaml:6:20:", "exactly one kind"), "{p:?}");
        assert!(has("m.yaml:7:7:", "did you mean `behavior`"), "{p:?}");
        assert!(has("m.yaml:8:25:", "at least 1"), "{p:?}");
        assert!(has("m.yaml:9:26:", "must be a number"), "{p:?}");
    }

    #[test]
    fn concurrence_rules_name_real_children_and_outcomes() {
        let text = "\
version: 1
outcomes: [succeeded]
initial: P
states:
  P:
    concurrence:
      outcomes: [done, failed]
      children:
        A: {behavior: X}
        B: {behavior: X, transitions: {x: y}}
      outcome_map:
        - {outcome: done, all: {A: succeeded, C: succeeded}}
        - {outcome: broke, any: {A: failed}}
      default_outcome: failed
    transitions: {done: succeeded, failed: succeeded}
";
        let p = problems(text);
        let has = |at: &str, what: &str| p.iter().any(|m| m.starts_with(at) && m.contains(what));
        assert!(has("m.yaml:10:40:", "no transitions"), "{p:?}");
        assert!(has("m.yaml:12:47:", "child `C` does not exist"), "{p:?}");
        assert!(has("m.yaml:13:21:", "`broke`"), "{p:?}");
        assert_eq!(p.len(), 3, "{p:?}");
    }
}
