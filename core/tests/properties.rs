#![allow(clippy::unwrap_used, clippy::expect_used)]
//! Property tests: transitions, remapping, key checking, concurrence outcome maps, nesting.

mod common;

use std::collections::BTreeSet;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use common::{Scripted, Tally, key_names};
use proptest::prelude::*;
use roomtour_core::{
    BuildError, Child, Concurrence, Context, Executor, Fallback, FnState, Key, KeySpec, Outcome,
    Retry, Rule, Sequence, State, StateError, StateMachine, Timeout, Userdata, async_trait,
};

fn runtime() -> tokio::runtime::Runtime {
    tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .start_paused(true)
        .build()
        .unwrap()
}

/// A state that follows its script of outcome indices and logs its name; after `budget`
/// activations of the whole machine it returns `stop`.
struct Walker {
    name: String,
    outcomes: Vec<Outcome>,
    script: Vec<usize>,
    next: usize,
    log: Arc<Mutex<Vec<String>>>,
    budget: usize,
}

#[async_trait]
impl State for Walker {
    fn outcomes(&self) -> Vec<Outcome> {
        let mut o = self.outcomes.clone();
        o.push("stop".into());
        o
    }
    async fn execute(&mut self, _ctx: &mut Context<'_>) -> Result<Outcome, StateError> {
        let mut log = self.log.lock().unwrap();
        log.push(self.name.clone());
        if log.len() >= self.budget {
            return Ok("stop".into());
        }
        let o = self.outcomes[self.script[self.next % self.script.len()]].clone();
        self.next += 1;
        Ok(o)
    }
}

/// A random machine: per state, its outcomes' targets (a state index, or a container
/// outcome when >= n) and its script.
fn graphs() -> impl Strategy<Value = Vec<(Vec<usize>, Vec<usize>)>> {
    (1usize..7).prop_flat_map(|n| {
        prop::collection::vec(
            (1usize..4).prop_flat_map(move |k| {
                (
                    prop::collection::vec(0..n + 2, k),
                    prop::collection::vec(0..k, 1..5),
                )
            }),
            n,
        )
    })
}

fn reachable(graph: &[(Vec<usize>, Vec<usize>)]) -> BTreeSet<usize> {
    let mut seen = BTreeSet::from([0]);
    let mut stack = vec![0];
    while let Some(i) = stack.pop() {
        for &t in &graph[i].0 {
            if t < graph.len() && seen.insert(t) {
                stack.push(t);
            }
        }
    }
    seen
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    #[test]
    fn transitions_follow_the_table(graph in graphs()) {
        let n = graph.len();
        let budget = 40;
        let log = Arc::new(Mutex::new(Vec::new()));
        let target_name = |t: usize| match t {
            t if t < n => format!("S{t}"),
            t if t == n => "left".to_string(),
            _ => "right".to_string(),
        };
        let mut b = StateMachine::builder("M").outcomes(["left", "right", "stopped"]);
        for (i, (targets, script)) in graph.iter().enumerate() {
            let outcomes: Vec<Outcome> = (0..targets.len()).map(|j| Outcome::from(format!("o{j}"))).collect();
            let walker = Walker {
                name: format!("S{i}"),
                outcomes: outcomes.clone(),
                script: script.clone(),
                next: 0,
                log: log.clone(),
                budget,
            };
            let mut ts: Vec<(String, String)> = targets
                .iter()
                .enumerate()
                .map(|(j, &t)| (format!("o{j}"), target_name(t)))
                .collect();
            ts.push(("stop".into(), "stopped".into()));
            b = b.add(format!("S{i}"), walker, ts);
        }
        let reach = reachable(&graph);
        let built = b.build();
        if reach.len() < n {
            let unreachable = matches!(built, Err(BuildError::Unreachable { .. }));
            prop_assert!(unreachable, "expected Unreachable");
            return Ok(());
        }
        let machine = built.unwrap();
        let fin = runtime().block_on(Executor::new(machine).run()).unwrap();

        // Reference walk.
        let mut expected = Vec::new();
        let mut next = vec![0usize; n];
        let mut current = 0;
        let expected_outcome = loop {
            expected.push(format!("S{current}"));
            if expected.len() >= budget {
                break "stopped".to_string();
            }
            let (targets, script) = &graph[current];
            let j = script[next[current] % script.len()];
            next[current] += 1;
            let t = targets[j];
            if t >= n {
                break target_name(t);
            }
            current = t;
        };
        let outcome = fin.outcome.unwrap();
        prop_assert_eq!(outcome.as_str(), expected_outcome.as_str());
        prop_assert_eq!(log.lock().unwrap().clone(), expected);
    }

    #[test]
    fn remapping_composes_through_nesting(names in prop::collection::vec("[a-d]", 1..6), value in any::<u32>()) {
        // The leaf writes "k"; level i remaps the key of its child to names[i].
        const K: Key<u32> = Key::new("k");
        let leaf = FnState::new(["done"], move |ctx| {
            ctx.set(&K, value)?;
            Ok(Outcome::from("done"))
        })
        .output(&K);
        let mut inner: Box<dyn State> = Box::new(leaf);
        let mut key = "k".to_string();
        for (i, to) in names.iter().enumerate() {
            let m = StateMachine::builder(format!("L{i}"))
                .outcomes(["done"])
                .add_child(Child::new("X", inner).remap(key.clone(), to.clone()), [("done", "done")])
                .build()
                .unwrap();
            key = to.clone();
            inner = Box::new(m);
        }
        let fin = runtime().block_on(Executor::new(inner).run()).unwrap();
        let outcome = fin.outcome.unwrap();
        prop_assert_eq!(outcome.as_str(), "done");
        prop_assert_eq!(fin.userdata.keys(), vec![key.as_str()]);
        prop_assert_eq!(fin.userdata.get(&Key::<u32>::named(key)).unwrap(), value);
    }

    #[test]
    fn key_checking_matches_a_linear_reference(
        uses in prop::collection::vec(
            prop::collection::vec((0usize..4, any::<bool>(), prop::bool::weighted(0.1)), 0..4),
            1..6,
        ),
        given in prop::collection::btree_set(0usize..4, 0..4),
    ) {
        // uses[i]: (key, writes?, as String instead of u32?) for state i, in a chain.
        let name = |k: usize| ["a", "b", "c", "d"][k];
        let spec = |k: usize, s: bool| if s { KeySpec::of::<String>(name(k)) } else { KeySpec::of::<u32>(name(k)) };
        let mut b = StateMachine::builder("M").outcomes(["done"]);
        for (i, u) in uses.iter().enumerate() {
            let mut st = FnState::new(["ok"], |_| Ok(Outcome::from("ok")));
            for &(k, w, s) in u {
                st = if w { st.output(spec(k, s)) } else { st.input(spec(k, s)) };
            }
            let next = if i + 1 < uses.len() { format!("S{}", i + 1) } else { "done".into() };
            b = b.add(format!("S{i}"), st, [("ok", next)]);
        }
        let types_clash = (0..4).any(|k| {
            let kinds: BTreeSet<bool> = uses.iter().flatten().filter(|u| u.0 == k).map(|u| u.2).collect();
            kinds.len() > 1
        });
        let built = b.build();
        if types_clash {
            let mismatch = matches!(built, Err(BuildError::KeyTypeMismatch(_)));
            prop_assert!(mismatch, "expected a type mismatch");
            return Ok(());
        }
        let machine = built.unwrap();
        let mut written: BTreeSet<usize> = given.clone();
        let mut missing = None;
        for (i, u) in uses.iter().enumerate() {
            for &(k, w, _) in u {
                if !w && !written.contains(&k) && missing.is_none() {
                    missing = Some((k, i));
                }
            }
            for &(k, w, _) in u {
                if w {
                    written.insert(k);
                }
            }
        }
        let mut ud = Userdata::new();
        for &k in &given {
            // Given keys take the type their users have (u32 unless a user says String).
            let s = uses.iter().flatten().any(|u| u.0 == k && u.2);
            if s {
                ud.insert(&Key::<String>::new(name(k)), String::new());
            } else {
                ud.insert(&Key::<u32>::new(name(k)), 0);
            }
        }
        let check = Executor::new(machine).with_userdata(ud).check();
        match missing {
            None => prop_assert!(check.is_ok(), "{check:?}"),
            Some((k, i)) => match check {
                Err(BuildError::KeyNotWritten { key, state, .. }) => {
                    prop_assert_eq!(key.as_str(), name(k));
                    // The first reader that lacks it is named (a later state may read it too).
                    let first = uses.iter().position(|u| u.iter().any(|x| x.0 == k && !x.1)).unwrap();
                    prop_assert_eq!(state, format!("M/S{}", first.min(i)));
                }
                other => prop_assert!(false, "expected KeyNotWritten, got {other:?}"),
            },
        }
    }

    #[test]
    fn concurrence_outcome_maps_match_a_reference(
        children in prop::collection::vec(any::<bool>(), 1..5),
        order in Just(()).prop_perturb(|_, mut rng| {
            let mut v: Vec<u64> = (1..=4).collect();
            for i in (1..v.len()).rev() { v.swap(i, rng.random_range(0..=i)); }
            v
        }),
        rules in prop::collection::vec(
            (0usize..2, any::<bool>(), prop::collection::vec((0usize..4, any::<bool>()), 1..4)),
            0..4,
        ),
    ) {
        // Child i ends after order[i]*10 ms with "s" (true) or "f"; rule outcomes are "x"/"y".
        let n = children.len();
        let tally = Tally::new();
        let mut b = Concurrence::builder("PAR").outcomes(["x", "y", "none"]).default_outcome("none");
        for (i, &ok) in children.iter().enumerate() {
            let o = if ok { "s" } else { "f" };
            b = b.add(format!("C{i}"), Scripted::new(&["s", "f"], &[o], &tally).delay(Duration::from_millis(order[i] * 10)));
        }
        let mut parsed = Vec::new();
        for (label, all, pairs) in &rules {
            let pairs: Vec<(usize, bool)> = pairs.iter().filter(|(c, _)| *c < n).cloned().collect();
            if pairs.is_empty() {
                continue;
            }
            let named: Vec<(String, &str)> = pairs.iter().map(|(c, s)| (format!("C{c}"), if *s { "s" } else { "f" })).collect();
            let rule = if *all { Rule::all(named) } else { Rule::any(named) };
            let label = ["x", "y"][*label];
            b = b.outcome_map(label, rule);
            parsed.push((label, *all, pairs));
        }
        let par = b.build().unwrap();
        let fin = runtime().block_on(Executor::new(par).run()).unwrap();

        // Reference: completions in time order; the first rule that holds decides.
        let mut by_time: Vec<usize> = (0..n).collect();
        by_time.sort_by_key(|&i| order[i]);
        let mut done: Vec<Option<bool>> = vec![None; n];
        let mut expected = "none";
        'outer: for &i in &by_time {
            done[i] = Some(children[i]);
            for (label, all, pairs) in &parsed {
                let hit = |&(c, s): &(usize, bool)| done[c] == Some(s);
                let holds = if *all { pairs.iter().all(hit) } else { pairs.iter().any(hit) };
                if holds {
                    expected = label;
                    break 'outer;
                }
            }
        }
        let outcome = fin.outcome.unwrap();
        prop_assert_eq!(outcome.as_str(), expected);
        prop_assert_eq!(tally.live(), 0);
    }

    #[test]
    fn outcomes_and_attempts_propagate_through_any_nesting(
        kinds in prop::collection::vec(0u8..5, 1..8),
        succeed in any::<bool>(),
    ) {
        let tally = Tally::new();
        let o = if succeed { "succeeded" } else { "aborted" };
        let mut state: Box<dyn State> = Box::new(Scripted::new(&["succeeded", "aborted"], &[o], &tally));
        let mut retries = 0;
        for (i, kind) in kinds.iter().enumerate() {
            let name = format!("N{i}");
            state = match kind {
                0 => {
                    let outs: Vec<String> = state.outcomes().iter().map(|o| o.to_string()).collect();
                    let map: Vec<(String, String)> = outs.iter().map(|o| (o.clone(), o.clone())).collect();
                    Box::new(
                        StateMachine::builder(name.clone())
                            .outcomes(outs)
                            .add_boxed("X", state, map)
                            .build()
                            .unwrap(),
                    )
                }
                1 => Box::new(Sequence::builder(name).then_child(Child::new("X", state)).build().unwrap()),
                2 => {
                    retries += 1;
                    Box::new(Retry::with_child(Child::new("X", state), 2).build().unwrap())
                }
                3 => Box::new(Timeout::with_child(Child::new("X", state), Duration::from_secs(60)).unwrap()),
                _ => Box::new(Fallback::builder(name).or_child(Child::new("X", state)).build().unwrap()),
            };
        }
        let fin = runtime().block_on(Executor::new(state).run()).unwrap();
        let outcome = fin.outcome.unwrap();
        prop_assert_eq!(outcome.as_str(), o);
        let runs = if succeed { 1 } else { 1u32 << retries };
        prop_assert_eq!(tally.runs(), runs);
    }
}

#[test]
fn branches_that_may_skip_a_write_make_the_key_an_input() {
    const K: Key<u32> = Key::new("k");
    let a = FnState::new(["x", "y"], |_| Ok(Outcome::from("x")));
    let b = FnState::new(["ok"], |_| Ok(Outcome::from("ok"))).output(&K);
    let c = FnState::new(["ok"], |_| Ok(Outcome::from("ok")));
    let d = FnState::new(["ok"], |_| Ok(Outcome::from("ok"))).input(&K);
    let m = StateMachine::builder("M")
        .outcomes(["done"])
        .add("A", a, [("x", "B"), ("y", "C")])
        .add("B", b, [("ok", "D")])
        .add("C", c, [("ok", "D")])
        .add("D", d, [("ok", "done")])
        .build()
        .unwrap();
    assert_eq!(key_names(&m.input_keys()), ["k"]);
    assert_eq!(m.input_keys()[0].origin(), Some("D"));
}
