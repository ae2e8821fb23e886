#![allow(clippy::unwrap_used, clippy::expect_used)]
//! StateMachine: transitions, remapping, build-time checks, events.

mod common;
use common::{finish, key_names};

use roomtour_core::{
    BuildError, Executor, FnState, Key, KeySpec, Outcome, State, StateMachine, Userdata,
    UserdataError,
};
#[cfg(feature = "serde")]
use roomtour_core::{EventKind, to_dot, to_mermaid};

const COUNT: Key<u32> = Key::new("count");
const NAME: Key<String> = Key::new("name");

fn counter(
    limit: u32,
) -> FnState<
    impl FnMut(&mut roomtour_core::Context<'_>) -> Result<Outcome, roomtour_core::StateError> + Send,
> {
    FnState::new(["again", "enough"], move |ctx| {
        let n = ctx.get(&COUNT)? + 1;
        ctx.set(&COUNT, n)?;
        Ok(Outcome::from(if n < limit { "again" } else { "enough" }))
    })
    .output(&COUNT)
}

/// A machine `M` whose state `COUNT` counts up to `limit`, then ends `done`.
fn counting(limit: u32) -> StateMachine {
    StateMachine::builder("M")
        .outcomes(["done"])
        .add(
            "COUNT",
            counter(limit),
            [("again", "COUNT"), ("enough", "done")],
        )
        .build()
        .unwrap()
}

#[tokio::test]
async fn loops_until_outcome_and_returns_userdata() {
    let m = counting(5);
    let fin = finish(m, Userdata::new().with(&COUNT, 0)).await;
    assert_eq!(fin.outcome.unwrap(), "done");
    assert_eq!(fin.userdata.get(&COUNT).unwrap(), 5);
}

#[tokio::test]
async fn remapping_renames_keys_per_state() {
    let writer = FnState::new(["ok"], |ctx| {
        ctx.set(&NAME, "kitchen".to_string())?;
        Ok(Outcome::from("ok"))
    })
    .output(&NAME);
    let reader = FnState::new(["ok"], |ctx| {
        let n = ctx.get(&NAME)?;
        ctx.set(&Key::<String>::new("out"), format!("{n}!"))?;
        Ok(Outcome::from("ok"))
    })
    .input(&NAME)
    .output(Key::<String>::new("out"));
    let m = StateMachine::builder("M")
        .outcomes(["done"])
        .add("W", writer, [("ok", "R")])
        .remap("name", "room")
        .add("R", reader, [("ok", "done")])
        .remap("name", "room")
        .remap("out", "greeting")
        .build()
        .unwrap();
    let fin = Executor::new(m).spawn().unwrap().await.unwrap();
    assert_eq!(fin.outcome.unwrap(), "done");
    assert_eq!(
        fin.userdata.get(&Key::<String>::new("greeting")).unwrap(),
        "kitchen!"
    );
    assert!(!fin.userdata.contains("name"));
}

#[tokio::test]
async fn inputs_are_read_only() {
    let bad = FnState::new(["ok"], |ctx| {
        ctx.set(&COUNT, 1)?;
        Ok(Outcome::from("ok"))
    })
    .input(&COUNT);
    let m = StateMachine::builder("M")
        .outcomes(["done"])
        .add("BAD", bad, [("ok", "done")])
        .build()
        .unwrap();
    let fin = finish(m, Userdata::new().with(&COUNT, 0)).await;
    let err = fin.outcome.unwrap_err();
    assert_eq!(err.path(), Some("M/BAD"));
    assert!(matches!(
        err.root_cause(),
        roomtour_core::StateError::Userdata(e) if matches!(**e, UserdataError::UndeclaredWrite { .. })
    ));
}

/// The build error of a machine `M` (outcome `done`) of `ok()` states with these transitions.
fn refused(states: &[(&str, &[(&'static str, &str)])]) -> BuildError {
    let ok = || FnState::new(["ok", "fail"], |_| Ok(Outcome::from("ok")));
    let mut m = StateMachine::builder("M").outcomes(["done"]);
    for (name, transitions) in states {
        m = m.add(*name, ok(), transitions.iter().copied());
    }
    m.build().unwrap_err()
}

#[test]
fn build_errors_name_container_state_outcome() {
    let e = refused(&[("A", &[("ok", "done")])]);
    assert_eq!(
        e,
        BuildError::MissingTransition {
            container: "M".into(),
            state: "A".into(),
            outcome: "fail".into()
        }
    );
    let e = refused(&[("A", &[("ok", "done"), ("fail", "NOWHERE")])]);
    assert!(matches!(e, BuildError::UnknownTarget { ref target, .. } if target == "NOWHERE"));
    let e = refused(&[
        ("A", &[("ok", "done"), ("fail", "done")]),
        ("B", &[("ok", "done"), ("fail", "done")]),
    ]);
    assert!(matches!(e, BuildError::Unreachable { ref state, .. } if state == "B"));
    let e = refused(&[("A", &[("ok", "done"), ("fail", "done"), ("oops", "done")])]);
    assert!(matches!(e, BuildError::UndeclaredOutcome { ref outcome, .. } if outcome == "oops"));
    assert!(e.to_string().contains("'M'"), "{e}");
}

#[test]
fn key_types_must_agree() {
    let w = FnState::new(["ok"], |_| Ok(Outcome::from("ok"))).output(&COUNT);
    let r = FnState::new(["ok"], |_| Ok(Outcome::from("ok"))).input(Key::<String>::new("count"));
    let e = StateMachine::builder("M")
        .outcomes(["done"])
        .add("W", w, [("ok", "R")])
        .add("R", r, [("ok", "done")])
        .build()
        .unwrap_err();
    match e {
        BuildError::KeyTypeMismatch(c) => {
            let roomtour_core::KeyTypeConflict {
                container,
                key,
                first,
                second,
                ..
            } = *c;
            assert_eq!((container.as_str(), key.as_str()), ("M", "count"));
            assert_eq!((first.as_str(), second.as_str()), ("W", "R"));
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn read_before_write_needs_initial_userdata() {
    let r = FnState::new(["ok"], |_| Ok(Outcome::from("ok"))).input(&COUNT);
    let inner = StateMachine::builder("INNER")
        .outcomes(["done"])
        .add("READ", r, [("ok", "done")])
        .build()
        .unwrap();
    let outer = StateMachine::builder("OUTER")
        .outcomes(["done"])
        .add("SUB", inner, [("done", "done")])
        .build()
        .unwrap();
    let e = Executor::new(outer).check().unwrap_err();
    assert_eq!(
        e,
        BuildError::KeyNotWritten {
            key: "count".into(),
            type_name: "u32",
            state: "OUTER/SUB/READ".into()
        }
    );
}

// Names the events by their JSON tag.
#[cfg(feature = "serde")]
#[tokio::test]
async fn events_cover_enter_outcome_exit_write() {
    let m = counting(2);
    let exec = Executor::new(m).with_userdata(Userdata::new().with(&COUNT, 0));
    let rx = exec.events();
    let structure = exec.structure();
    assert!(to_dot(&structure).contains("COUNT"));
    assert!(to_mermaid(&structure).starts_with("stateDiagram-v2"));
    let h = exec.spawn().unwrap();
    let fin = h.await.unwrap();
    assert_eq!(fin.outcome.unwrap(), "done");
    let events = rx.collect().await;
    let seqs: Vec<u64> = events.iter().map(|e| e.seq).collect();
    assert_eq!(seqs, (0..events.len() as u64).collect::<Vec<_>>());
    let kinds: Vec<String> = events
        .iter()
        .map(|e| {
            format!(
                "{} {}",
                e.path,
                serde_json::to_value(&e.kind).unwrap()["event"]
                    .as_str()
                    .unwrap()
            )
        })
        .collect();
    assert_eq!(
        kinds,
        [
            "M started",
            "M enter",
            "M/COUNT enter",
            "M/COUNT write",
            "M/COUNT outcome",
            "M/COUNT exit",
            "M/COUNT enter",
            "M/COUNT write",
            "M/COUNT outcome",
            "M/COUNT exit",
            "M outcome",
            "M exit",
            "M finished"
        ]
    );
    assert!(
        matches!(&events[3].kind, EventKind::Write { key, value, .. } if key == "count" && *value == serde_json::json!(1))
    );
}

/// FIND writes FOUND only on `found`; USE reads it.
fn find_then_use(declare_partial: bool) -> StateMachine {
    const FOUND: Key<u32> = Key::new("found");
    let mut find = FnState::new(["found", "missing"], |ctx| {
        let n = ctx.get(&COUNT)?;
        if n > 0 {
            ctx.set(&FOUND, n)?;
            return Ok(Outcome::from("found"));
        }
        Ok(Outcome::from("missing"))
    })
    .input(&COUNT)
    .output(&FOUND);
    if declare_partial {
        find = find
            .writes_on("found", [&FOUND])
            .writes_on("missing", Vec::<KeySpec>::new());
    }
    StateMachine::builder("M")
        .outcomes(["done"])
        .add("FIND", find, [("found", "USE"), ("missing", "USE")])
        .add(
            "USE",
            FnState::new(["ok"], |ctx| {
                ctx.get(&FOUND)?;
                Ok(Outcome::from("ok"))
            })
            .input(&FOUND),
            [("ok", "done")],
        )
        .build()
        .unwrap()
}

#[tokio::test]
async fn keys_written_on_some_outcomes_only_must_come_from_elsewhere() {
    // By default every output counts as written on every outcome: no input needed...
    let optimistic = find_then_use(false);
    assert_eq!(key_names(&optimistic.input_keys()), ["count"]);
    // ...and the missing path fails only when it runs.
    let fin = Executor::new(optimistic)
        .with_userdata(Userdata::new().with(&COUNT, 0))
        .run()
        .await
        .unwrap();
    assert!(fin.outcome.is_err());

    // Declared per outcome, the check sees that USE may read `found` unwritten.
    let precise = find_then_use(true);
    assert_eq!(key_names(&precise.input_keys()), ["count", "found"]);
    let err = Executor::new(precise)
        .with_userdata(Userdata::new().with(&COUNT, 0))
        .check()
        .unwrap_err();
    assert!(
        matches!(err, BuildError::KeyNotWritten { ref key, ref state, .. } if key == "found" && state == "M/USE")
    );
}

#[test]
fn nested_machines_report_what_each_outcome_wrote() {
    const A: Key<u32> = Key::new("a");
    const B: Key<u32> = Key::new("b");
    let inner = StateMachine::builder("INNER")
        .outcomes(["with_b", "without_b"])
        .add(
            "WRITE_A",
            FnState::new(["more", "stop"], |_| Ok(Outcome::from("stop"))).output(&A),
            [("more", "WRITE_B"), ("stop", "without_b")],
        )
        .add(
            "WRITE_B",
            FnState::new(["ok"], |_| Ok(Outcome::from("ok"))).output(&B),
            [("ok", "with_b")],
        )
        .build()
        .unwrap();
    // Both outputs on `with_b`: `None`, i.e. all of them.
    assert_eq!(inner.written_on(&Outcome::from("with_b")), None);
    let on_without = declared(inner.written_on(&Outcome::from("without_b")));
    assert_eq!(on_without, ["a"]);
}

#[test]
fn written_keys_must_be_outputs() {
    const OTHER: Key<u32> = Key::new("other");
    let e = StateMachine::builder("M")
        .outcomes(["done"])
        .add(
            "S",
            FnState::new(["ok"], |_| Ok(Outcome::from("ok")))
                .output(&COUNT)
                .writes_on("ok", [&OTHER]),
            [("ok", "done")],
        )
        .build()
        .unwrap_err();
    assert!(
        matches!(e, BuildError::WrittenKeyNotOutput { ref state, ref key, ref outcome, .. } if state == "S" && key == "other" && outcome == "ok")
    );
}

#[test]
fn written_keys_follow_remapping() {
    const FOUND: Key<u32> = Key::new("found");
    let child = roomtour_core::Child::new(
        "FIND",
        Box::new(
            FnState::new(["found", "missing"], |_| Ok(Outcome::from("missing")))
                .output(&FOUND)
                .writes_on("missing", Vec::<KeySpec>::new()),
        ),
    )
    .remap("found", "hit");
    // `found` has no declaration: `None`, all outputs.
    assert!(child.written_on(&Outcome::from("found")).is_none());
    assert_eq!(child.written_on(&Outcome::from("missing")), Some(vec![]));

    let child = roomtour_core::Child::new(
        "FIND",
        Box::new(
            FnState::new(["found"], |_| Ok(Outcome::from("found")))
                .output(&FOUND)
                .writes_on("found", [&FOUND]),
        ),
    )
    .remap("found", "hit");
    let names = declared(child.written_on(&Outcome::from("found")));
    assert_eq!(names, ["hit"]);
}

/// The keys a `written_on` declaration names (the declaration must exist).
fn declared(written: Option<Vec<std::sync::Arc<str>>>) -> Vec<String> {
    written.unwrap().iter().map(|k| k.to_string()).collect()
}
