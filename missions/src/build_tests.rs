#![allow(clippy::unwrap_used, clippy::expect_used)]

use roomtour_core::{Executor, FnState, Key, Outcome};
use schemars::JsonSchema;
use serde::Deserialize;

use super::*;
use crate::catalog::offline_env;
use crate::check::check;
use crate::parse::load_str;
use crate::registry::ParamProblem;

const COUNT: Key<u32> = Key::new("count");
const LABEL: Key<String> = Key::new("label");

#[derive(Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
struct CountParams {
    /// Stop at this count.
    limit: u32,
    /// Step.
    #[serde(default = "one")]
    by: u32,
}

fn one() -> u32 {
    1
}

#[derive(Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
struct NoParams {}

pub(crate) fn test_registry() -> Registry {
    let mut r = Registry::new();
    r.register("Init", "count = 0", |_: NoParams, _| {
        Ok(Box::new(
            FnState::new(["done"], |ctx| {
                ctx.set(&COUNT, 0)?;
                Ok(Outcome::from("done"))
            })
            .output(&COUNT),
        ))
    });
    r.register("Count", "count += by until limit", |p: CountParams, _| {
        if p.by == 0 {
            return Err(ParamProblem {
                field: "by".into(),
                message: "must be at least 1".into(),
            });
        }
        Ok(Box::new(
            FnState::new(["more", "done"], move |ctx| {
                let n = ctx.get(&COUNT)? + p.by;
                ctx.set(&COUNT, n)?;
                Ok(Outcome::from(if n >= p.limit { "done" } else { "more" }))
            })
            .input(&COUNT)
            .output(&COUNT),
        ))
    });
    r.register("Label", "reads a label", |_: NoParams, _| {
        Ok(Box::new(
            FnState::new(["done"], |ctx| {
                ctx.get(&LABEL)?;
                Ok(Outcome::from("done"))
            })
            .input(&LABEL),
        ))
    });
    r
}

fn load(text: &str) -> Result<BuiltMission, Vec<String>> {
    let file = load_str(text, "m.yaml", std::path::Path::new("."))
        .map_err(|d| d.iter().map(|d| d.to_string()).collect::<Vec<_>>())?;
    let problems = check(&file);
    build_with(&file, &test_registry(), &offline_env(), None, problems)
        .map_err(|d| d.iter().map(|d| d.to_string()).collect())
}

fn errors(text: &str) -> Vec<String> {
    match load(text) {
        Ok(_) => Vec::new(),
        Err(e) => e,
    }
}

const GOOD: &str = "\
version: 1
name: counting
outcomes: [succeeded]
initial: INIT
states:
  INIT: {behavior: Init, transitions: {done: LOOP}}
  LOOP:
    machine:
      outcomes: [finished]
      initial: STEP
      states:
        STEP:
          behavior: Count
          params: {limit: 5, by: 2}
          transitions: {more: STEP, done: finished}
    transitions: {finished: succeeded}
";

#[tokio::test]
async fn a_good_mission_builds_and_runs() {
    let m = load(GOOD).unwrap();
    assert_eq!(m.name, "counting");
    assert!(m.locations.contains_key("LOOP/STEP"));
    let done = Executor::new(m.root)
        .with_name(m.name)
        .with_userdata(m.userdata)
        .run()
        .await
        .unwrap();
    assert_eq!(done.outcome.unwrap(), Outcome::from("succeeded"));
    assert_eq!(done.userdata.get(&COUNT).unwrap(), 6);
}

#[test]
fn behaviour_and_parameter_errors_are_located_and_all_reported() {
    let text = "\
version: 1
outcomes: [succeeded]
initial: A
states:
  A: {behavior: Init, params: {speed: 3}, transitions: {done: B}}
  B: {behavior: Cuont, transitions: {done: C}}
  C: {behavior: Count, params: {limit: many}, transitions: {done: D, more: C}}
  D: {behavior: Count, params: {by: 2}, transitions: {done: E, more: D}}
  E: {behavior: Count, params: {limit: 1, by: 0}, transitions: {done: succeeded, more: E}}
";
    let e = errors(text);
    let has = |at: &str, what: &str| e.iter().any(|m| m.starts_with(at) && m.contains(what));
    assert!(has("m.yaml:5:32:", "no parameter `speed`"), "{e:#?}");
    assert!(has("m.yaml:6:17:", "unknown behaviour `Cuont`"), "{e:#?}");
    assert!(has("m.yaml:6:17:", "did you mean `Count`"), "{e:#?}");
    assert!(has("m.yaml:7:40:", "parameter of `Count`"), "{e:#?}");
    assert!(has("m.yaml:8:", "needs parameter `limit`"), "{e:#?}");
    assert!(has("m.yaml:9:47:", "`by`: must be at least 1"), "{e:#?}");
    assert_eq!(e.len(), 5, "{e:#?}");
}

#[test]
fn every_outcome_needs_a_transition_and_transitions_need_outcomes() {
    let text = "\
version: 1
outcomes: [succeeded]
initial: A
states:
  A: {behavior: Init, transitions: {done: B}}
  B: {behavior: Count, params: {limit: 2}, transitions: {done: succeeded, mroe: B}}
";
    let e = errors(text);
    let has = |at: &str, what: &str| e.iter().any(|m| m.starts_with(at) && m.contains(what));
    assert!(
        has("m.yaml:6:3:", "no transition for its outcome `more`"),
        "{e:#?}"
    );
    assert!(has("m.yaml:6:75:", "has no outcome `mroe`"), "{e:#?}");
    assert!(has("m.yaml:6:75:", "did you mean `more`"), "{e:#?}");
}

#[test]
fn keys_read_before_written_and_type_mismatches_are_located() {
    let text = "\
version: 1
outcomes: [succeeded]
initial: B
states:
  B: {behavior: Count, params: {limit: 2}, transitions: {done: L, more: B}}
  L: {behavior: Label, remap: {label: count}, transitions: {done: succeeded}}
";
    let e = errors(text);
    assert!(
        e.iter()
            .any(|m| m.starts_with("m.yaml:6:3:") && m.contains("key `count` is a")),
        "{e:#?}"
    );
    let text = "\
version: 1
outcomes: [succeeded]
initial: B
states:
  B: {behavior: Count, params: {limit: 2}, transitions: {done: succeeded, more: B}}
";
    let e = errors(text);
    assert!(
        e.iter().any(|m| m.starts_with("m.yaml:5:3:")
            && m.contains("reads key `count`")
            && m.contains("before any state writes it")),
        "{e:#?}"
    );
}

#[test]
fn initial_userdata_is_typed_by_the_states_that_read_it() {
    let ok = "\
version: 1
outcomes: [succeeded]
userdata: {count: 3}
initial: B
states:
  B: {behavior: Count, params: {limit: 2}, transitions: {done: succeeded, more: B}}
";
    let m = load(ok).unwrap();
    assert_eq!(m.userdata.get(&COUNT).unwrap(), 3);
    let bad = ok
        .replace("count: 3", "count: three")
        .replace("{count", "{cuont: 1, count");
    let e = errors(&bad);
    assert!(
        e.iter()
            .any(|m| m.starts_with("m.yaml:3:29:") && m.contains("not a valid u32")),
        "{e:#?}"
    );
    assert!(
        e.iter()
            .any(|m| m.starts_with("m.yaml:3:12:") && m.contains("not used by any state")),
        "{e:#?}"
    );
}

#[test]
fn remapping_an_undeclared_key_is_located() {
    let text = "\
version: 1
outcomes: [succeeded]
initial: A
states:
  A: {behavior: Init, remap: {cnt: x}, transitions: {done: succeeded}}
";
    let e = errors(text);
    assert!(
        e.iter()
            .any(|m| m.starts_with("m.yaml:5:31:") && m.contains("no key `cnt`")),
        "{e:#?}"
    );
}
