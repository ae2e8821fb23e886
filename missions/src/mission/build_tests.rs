#![allow(clippy::unwrap_used, clippy::expect_used)]

use roomtour_core::{Executor, FnState, Key, Outcome};
use schemars::JsonSchema;
use serde::Deserialize;

use super::*;
use crate::mission::catalog::offline_env;
use crate::mission::check::check;
use crate::mission::parse::load_str;
use roomtour_behaviors::states::ParamError;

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
            return Err(ParamError::new("by", "must be at least 1"));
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
    r.register(
        "Tally",
        "count += 1; failed while count <= fail_until",
        |p: TallyParams, _| {
            Ok(Box::new(
                FnState::new(["succeeded", "failed"], move |ctx| {
                    let n = ctx.get(&COUNT)? + 1;
                    ctx.set(&COUNT, n)?;
                    Ok(Outcome::from(if n <= p.fail_until {
                        "failed"
                    } else {
                        "succeeded"
                    }))
                })
                .input(&COUNT)
                .output(&COUNT),
            ))
        },
    );
    r.register("Tag", "count += len(label)", |_: NoParams, _| {
        Ok(Box::new(
            FnState::new(["succeeded"], |ctx| {
                let label = ctx.get(&LABEL)?;
                let n = ctx.get(&COUNT)? + label.len() as u32;
                ctx.set(&COUNT, n)?;
                Ok(Outcome::from("succeeded"))
            })
            .input(&LABEL)
            .input(&COUNT)
            .output(&COUNT),
        ))
    });
    r.register("Sleep", "sleeps", |p: SleepParams, _| {
        Ok(Box::new(Sleep(p.ms)))
    });
    r
}

#[derive(Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
struct TallyParams {
    /// Fail while the count is at most this.
    #[serde(default)]
    fail_until: u32,
}

#[derive(Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
struct SleepParams {
    /// Milliseconds.
    ms: u64,
}

/// A state that sleeps (preemptible, as every future the executor drops).
struct Sleep(u64);

#[roomtour_core::async_trait]
impl State for Sleep {
    fn outcomes(&self) -> Vec<Outcome> {
        vec![Outcome::SUCCEEDED]
    }
    async fn execute(
        &mut self,
        ctx: &mut roomtour_core::Context<'_>,
    ) -> Result<Outcome, roomtour_core::StateError> {
        let handle = ctx.preempt_handle();
        let token = handle.token();
        tokio::select! {
            _ = tokio::time::sleep(std::time::Duration::from_millis(self.0)) => Ok(Outcome::SUCCEEDED),
            _ = token.cancelled() => Ok(Outcome::PREEMPTED),
        }
    }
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

/// Builds and runs `text`; the outcome and the final count.
async fn run(text: &str) -> (String, u32) {
    let m = load(text).unwrap_or_else(|e| panic!("{e:#?}"));
    let done = Executor::new(m.root)
        .with_userdata(m.userdata)
        .run()
        .await
        .unwrap();
    let count = done.userdata.get(&COUNT).unwrap();
    (done.outcome.unwrap().to_string(), count)
}

fn one_state(userdata: &str, state: &str) -> String {
    format!(
        "version: 1\noutcomes: [ok, bad, late]\nuserdata: {userdata}\ninitial: S\nstates:\n  S:\n{state}"
    )
}

#[tokio::test]
async fn sequence_and_fallback_build_and_run() {
    let seq = one_state(
        "{count: 0}",
        "    sequence: [{behavior: Tally}, {behavior: Tally}, {behavior: Tally}]\n    transitions: {succeeded: ok, failed: bad}\n",
    );
    assert_eq!(run(&seq).await, ("ok".into(), 3));
    let stops = seq.replace(
        "[{behavior: Tally}",
        "[{behavior: Tally, params: {fail_until: 1}}",
    );
    assert_eq!(run(&stops).await, ("bad".into(), 1));
    let fb = one_state(
        "{count: 0}",
        "    fallback: [{behavior: Tally, params: {fail_until: 5}}, {behavior: Tally}]\n    transitions: {succeeded: ok, failed: bad}\n",
    );
    assert_eq!(run(&fb).await, ("ok".into(), 2));
}

#[tokio::test]
async fn retry_runs_the_body_again_up_to_its_attempts() {
    let text = one_state(
        "{count: 0}",
        "    retry: {attempts: 3, retry_on: [failed], body: {behavior: Tally, params: {fail_until: 2}}}\n    transitions: {succeeded: ok, failed: bad}\n",
    );
    assert_eq!(run(&text).await, ("ok".into(), 3));
    let fewer = text.replace("attempts: 3", "attempts: 2");
    assert_eq!(run(&fewer).await, ("bad".into(), 2));
}

#[tokio::test]
async fn for_each_runs_the_body_per_item() {
    let text = one_state(
        "{count: 0, labels: [ab, cde]}",
        "    for_each: {items: labels, item: label, body: {behavior: Tag}}\n    transitions: {succeeded: ok}\n",
    );
    assert_eq!(run(&text).await, ("ok".into(), 5));
}

#[tokio::test]
async fn timeout_preempts_a_slow_body() {
    let text = one_state(
        "{count: 0}",
        "    sequence:\n      - {behavior: Tally}\n      - timeout: {seconds: 0.05, body: {behavior: Sleep, params: {ms: 20000}}}\n    transitions: {succeeded: ok, failed: bad, timed_out: late}\n",
    );
    assert_eq!(run(&text).await, ("late".into(), 1));
    let quick = text.replace("ms: 20000", "ms: 1");
    assert_eq!(run(&quick).await, ("ok".into(), 1));
}

#[tokio::test]
async fn concurrence_decides_by_its_outcome_map_and_preempts_the_rest() {
    let text = one_state(
        "{count: 0}",
        "    concurrence:\n      outcomes: [done, stuck]\n      children:\n        SLOW: {behavior: Sleep, params: {ms: 20000}}\n        TALLY: {behavior: Tally}\n      outcome_map:\n        - {outcome: done, any: {TALLY: succeeded}}\n      default_outcome: stuck\n    transitions: {done: ok, stuck: bad}\n",
    );
    let started = std::time::Instant::now();
    assert_eq!(run(&text).await, ("ok".into(), 1));
    assert!(started.elapsed() < std::time::Duration::from_secs(10));
}

#[test]
fn container_errors_are_located() {
    // Two concurrent children write `count`: reported at the second one.
    let text = one_state(
        "{count: 0}",
        "    concurrence:\n      outcomes: [done]\n      children:\n        A: {behavior: Tally}\n        B: {behavior: Tally}\n      outcome_map: [{outcome: done, all: {A: succeeded}}]\n      default_outcome: done\n    transitions: {done: ok}\n",
    );
    let e = errors(&text);
    assert!(
        e.iter()
            .any(|m| m.starts_with("m.yaml:11:9:") && m.contains("key 'count'")),
        "{e:#?}"
    );
    // A retry on an outcome the body does not have: at the body.
    let text = one_state(
        "{count: 0}",
        "    retry: {attempts: 2, retry_on: [aborted], body: {behavior: Tally}}\n    transitions: {succeeded: ok, failed: bad}\n",
    );
    let e = errors(&text);
    assert!(
        e.iter()
            .any(|m| m.starts_with("m.yaml:7:") && m.contains("no outcome `aborted`")),
        "{e:#?}"
    );
    // A for_each item the body does not use, and a zero timeout.
    let text = one_state(
        "{count: 0, labels: [a]}",
        "    for_each: {items: labels, item: lable, body: {behavior: Tag}}\n    transitions: {succeeded: ok}\n",
    );
    let e = errors(&text);
    assert!(
        e.iter().any(|m| m.starts_with("m.yaml:7:37:")
            && m.contains("no key `lable`")
            && m.contains("did you mean `label`")),
        "{e:#?}"
    );
    let text = one_state(
        "{count: 0}",
        "    timeout: {seconds: 0, body: {behavior: Tally}}\n    transitions: {succeeded: ok, failed: bad, timed_out: late}\n",
    );
    let e = errors(&text);
    assert!(
        e.iter()
            .any(|m| m.starts_with("m.yaml:7:24:") && m.contains("positive number")),
        "{e:#?}"
    );
}
