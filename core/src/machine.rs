//! [`StateMachine`]: named states, transitions from each outcome to a state or to an outcome of
//! the machine, checked when built.

use std::collections::{BTreeSet, VecDeque};
use std::sync::Arc;

use async_trait::async_trait;

use crate::activation::{Later, Now};
use crate::context::Context;
use crate::error::{BuildError, StateError};
use crate::keyflow::{KeyTypes, names, needed, push_unique};
use crate::outcome::Outcome;
use crate::state::{Child, State, join};
use crate::structure::StructureNode;
use crate::userdata::KeySpec;

#[derive(Debug, Clone)]
enum Target {
    State(usize),
    Outcome(Outcome),
}

/// A hierarchical state machine: named states, each outcome of each state leading to another
/// state or to an outcome of the machine. It is itself a [`State`], so machines nest.
///
/// Built with [`StateMachine::builder`]; [`StateMachineBuilder::build`] checks that every
/// outcome has a transition, every target exists, every state is reachable and every key has
/// one type. Keys that a state reads before any state writes them become the machine's input
/// keys (checked against the initial userdata by the executor, or against the parent).
///
/// When the machine is preempted it ends with [`Outcome::PREEMPTED`] at its next state
/// boundary. A child that returns `preempted` on its own follows its transition for it, if
/// it has one, and otherwise ends the machine with `preempted`.
pub struct StateMachine {
    name: Arc<str>,
    outcomes: Vec<Outcome>,
    children: Vec<Child>,
    transitions: Vec<Vec<(Outcome, Target)>>,
    /// `by_position[i][k]`: where outcome `k` of child `i` (in its declared order) leads;
    /// `None` only for a declared `preempted` without a transition.
    by_position: Vec<Vec<Option<Target>>>,
    initial: usize,
    inputs: Vec<KeySpec>,
    outputs: Vec<KeySpec>,
    /// Per machine outcome: the keys surely written (or given) when the machine ends with it.
    written_on: Vec<(Outcome, Vec<Arc<str>>)>,
}

impl StateMachine {
    /// Starts building a machine called `name`.
    pub fn builder(name: impl Into<String>) -> StateMachineBuilder {
        StateMachineBuilder {
            name: name.into(),
            outcomes: Vec::new(),
            inputs: Vec::new(),
            children: Vec::new(),
            initial: None,
            error: None,
        }
    }

    /// The machine's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The names of its states, in the order they were added.
    pub fn state_names(&self) -> Vec<&str> {
        self.children.iter().map(|c| c.name()).collect()
    }
}

impl std::fmt::Debug for StateMachine {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("StateMachine")
            .field("name", &self.name)
            .field("states", &self.state_names())
            .field("outcomes", &self.outcomes)
            .finish_non_exhaustive()
    }
}

/// Builds a [`StateMachine`]; names and outcomes are plain strings, so machines can be built
/// from files at run time as easily as in code.
pub struct StateMachineBuilder {
    name: String,
    outcomes: Vec<Outcome>,
    inputs: Vec<KeySpec>,
    children: Vec<(Child, Vec<(Outcome, String)>)>,
    initial: Option<String>,
    error: Option<BuildError>,
}

impl StateMachineBuilder {
    outcomes_method!("machine");

    /// Declares a key the machine is given from outside (optional: keys read before they are
    /// written become inputs anyway; declaring them fixes their type up front).
    pub fn input(mut self, key: impl Into<KeySpec>) -> Self {
        push_unique(&mut self.inputs, key.into());
        self
    }

    /// Which state runs first (default: the first added).
    pub fn initial(mut self, state: impl Into<String>) -> Self {
        self.initial = Some(state.into());
        self
    }

    /// Adds a state with its transitions `(outcome, target)`, where a target is another
    /// state's name or one of the machine's outcomes.
    pub fn add<S, I, O, T>(self, name: impl Into<Arc<str>>, state: S, transitions: I) -> Self
    where
        S: State + 'static,
        I: IntoIterator<Item = (O, T)>,
        O: Into<Outcome>,
        T: Into<String>,
    {
        self.add_child(Child::new(name, Box::new(state)), transitions)
    }

    /// Adds a boxed state (as a loader has them).
    pub fn add_boxed<I, O, T>(
        self,
        name: impl Into<Arc<str>>,
        state: Box<dyn State>,
        transitions: I,
    ) -> Self
    where
        I: IntoIterator<Item = (O, T)>,
        O: Into<Outcome>,
        T: Into<String>,
    {
        self.add_child(Child::new(name, state), transitions)
    }

    /// Adds a prepared [`Child`] (with its remapping).
    pub fn add_child<I, O, T>(mut self, child: Child, transitions: I) -> Self
    where
        I: IntoIterator<Item = (O, T)>,
        O: Into<Outcome>,
        T: Into<String>,
    {
        let transitions = transitions
            .into_iter()
            .map(|(o, t)| (o.into(), t.into()))
            .collect();
        self.children.push((child, transitions));
        self
    }

    /// Adds (or replaces) one transition of an already added state.
    pub fn transition(
        mut self,
        state: &str,
        outcome: impl Into<Outcome>,
        target: impl Into<String>,
    ) -> Self {
        let outcome = outcome.into();
        let target = target.into();
        match self.children.iter_mut().find(|(c, _)| c.name() == state) {
            Some((_, transitions)) => {
                transitions.retain(|(o, _)| *o != outcome);
                transitions.push((outcome, target));
            }
            None => {
                self.error.get_or_insert(BuildError::UnknownTarget {
                    container: self.name.clone(),
                    state: state.to_string(),
                    outcome: outcome.to_string(),
                    target,
                });
            }
        }
        self
    }

    /// Remaps a key of the state added last: its key `from` is the machine's key `to`.
    pub fn remap(mut self, from: impl Into<Arc<str>>, to: impl Into<Arc<str>>) -> Self {
        let (from, to) = (from.into(), to.into());
        match self.children.last_mut() {
            Some((child, _)) => child.add_remap(from, to),
            None => {
                self.error.get_or_insert(BuildError::RemapWithoutState {
                    container: self.name.clone(),
                    key: from.to_string(),
                });
            }
        }
        self
    }

    /// Checks the machine and builds it.
    pub fn build(self) -> Result<StateMachine, BuildError> {
        if let Some(e) = self.error {
            return Err(e);
        }
        let container = self.name.as_str();
        if self.children.is_empty() {
            return Err(BuildError::Empty {
                container: self.name,
            });
        }
        let mut index = std::collections::HashMap::new();
        for (i, (child, _)) in self.children.iter().enumerate() {
            if index.insert(child.name().to_string(), i).is_some() {
                return Err(BuildError::DuplicateState {
                    container: container.to_string(),
                    state: child.name().to_string(),
                });
            }
            if self.outcomes.iter().any(|o| o == child.name()) {
                return Err(BuildError::AmbiguousTarget {
                    container: container.to_string(),
                    name: child.name().to_string(),
                });
            }
            child.check_remap(container)?;
        }
        let initial = match &self.initial {
            Some(name) => *index.get(name).ok_or_else(|| BuildError::UnknownInitial {
                container: container.to_string(),
                state: name.clone(),
            })?,
            None => 0,
        };

        let mut transitions = Vec::with_capacity(self.children.len());
        for (child, given) in &self.children {
            let mut resolved = Vec::with_capacity(given.len());
            for (outcome, target) in given {
                if !child.declares(outcome.as_str()) && !outcome.is_preempted() {
                    return Err(BuildError::UndeclaredOutcome {
                        container: container.to_string(),
                        state: child.name().to_string(),
                        outcome: outcome.to_string(),
                        declared: join(child.outcomes()),
                    });
                }
                let target = if let Some(&i) = index.get(target) {
                    Target::State(i)
                } else if let Some(o) = self.outcomes.iter().find(|o| *o == target.as_str()) {
                    Target::Outcome(o.clone())
                } else {
                    return Err(BuildError::UnknownTarget {
                        container: container.to_string(),
                        state: child.name().to_string(),
                        outcome: outcome.to_string(),
                        target: target.clone(),
                    });
                };
                resolved.push((outcome.clone(), target));
            }
            for outcome in child.outcomes() {
                if !outcome.is_preempted() && !resolved.iter().any(|(o, _)| o == outcome) {
                    return Err(BuildError::MissingTransition {
                        container: container.to_string(),
                        state: child.name().to_string(),
                        outcome: outcome.to_string(),
                    });
                }
            }
            transitions.push(resolved);
        }

        let reachable = reachable(initial, &transitions);
        if let Some(i) = (0..self.children.len()).find(|i| !reachable[*i]) {
            return Err(BuildError::Unreachable {
                container: container.to_string(),
                state: self.children[i].0.name().to_string(),
            });
        }

        let children: Vec<Child> = self.children.into_iter().map(|(c, _)| c).collect();
        let by_position = children
            .iter()
            .zip(&transitions)
            .map(|(child, ts)| {
                child
                    .outcomes()
                    .iter()
                    .map(|o| ts.iter().find(|(t, _)| t == o).map(|(_, t)| t.clone()))
                    .collect()
            })
            .collect();
        let (inputs, outputs, written_on) =
            key_flow(container, &self.inputs, &children, &transitions, initial)?;
        Ok(StateMachine {
            name: self.name.into(),
            outcomes: self.outcomes,
            children,
            transitions,
            by_position,
            initial,
            inputs,
            outputs,
            written_on,
        })
    }
}

fn reachable(initial: usize, transitions: &[Vec<(Outcome, Target)>]) -> Vec<bool> {
    let mut seen = vec![false; transitions.len()];
    let mut queue = VecDeque::from([initial]);
    seen[initial] = true;
    while let Some(i) = queue.pop_front() {
        for (_, target) in &transitions[i] {
            if let Target::State(j) = target
                && !seen[*j]
            {
                seen[*j] = true;
                queue.push_back(*j);
            }
        }
    }
    seen
}

/// What [`key_flow`] finds: the machine's input keys, its output keys and, per outcome of the
/// machine, the keys surely written when it ends with it.
type KeyFlow = (Vec<KeySpec>, Vec<KeySpec>, Vec<(Outcome, Vec<Arc<str>>)>);

/// Types every key, then finds which keys are surely written before each state runs (a
/// "must" data-flow analysis over the transitions, following what each state writes on each
/// outcome, see [`State::written_on`]). Reads not surely written become inputs.
fn key_flow(
    container: &str,
    declared_inputs: &[KeySpec],
    children: &[Child],
    transitions: &[Vec<(Outcome, Target)>],
    initial: usize,
) -> Result<KeyFlow, BuildError> {
    let mut types = KeyTypes::default();
    types.add_all(container, "inputs", declared_inputs)?;
    let reads: Vec<Vec<KeySpec>> = children.iter().map(Child::input_keys).collect();
    let writes: Vec<Vec<KeySpec>> = children.iter().map(Child::output_keys).collect();
    for (i, child) in children.iter().enumerate() {
        types.add_all(container, child.name(), &reads[i])?;
        types.add_all(container, child.name(), &writes[i])?;
    }

    let given = names(declared_inputs);
    let universe: BTreeSet<Arc<str>> = given
        .iter()
        .cloned()
        .chain(writes.iter().flatten().map(|k| k.name_arc().clone()))
        .collect();
    // What state p surely writes when it ends with outcome o (container names).
    let written_by = |p: usize, o: &Outcome| -> Vec<Arc<str>> {
        children[p]
            .written_on(o)
            .unwrap_or_else(|| writes[p].iter().map(|k| k.name_arc().clone()).collect())
    };
    let after = |before: &BTreeSet<Arc<str>>, p: usize, o: &Outcome| -> BTreeSet<Arc<str>> {
        before.iter().cloned().chain(written_by(p, o)).collect()
    };
    let n = children.len();
    // written_before[i]: keys surely written whenever state i starts.
    let mut written_before: Vec<BTreeSet<Arc<str>>> = vec![universe; n];
    written_before[initial] = given.clone();
    let mut changed = true;
    while changed {
        changed = false;
        for j in 0..n {
            let mut incoming: Option<BTreeSet<Arc<str>>> = if j == initial {
                Some(given.clone())
            } else {
                None
            };
            for (p, ts) in transitions.iter().enumerate() {
                for (o, t) in ts {
                    if !matches!(t, Target::State(x) if *x == j) {
                        continue;
                    }
                    let out = after(&written_before[p], p, o);
                    incoming = Some(match incoming {
                        Some(acc) => acc.intersection(&out).cloned().collect(),
                        None => out,
                    });
                }
            }
            let new = incoming.unwrap_or_default();
            if new != written_before[j] {
                written_before[j] = new;
                changed = true;
            }
        }
    }

    let mut inputs: Vec<KeySpec> = declared_inputs.to_vec();
    for (i, r) in reads.iter().enumerate() {
        needed(r, &written_before[i], &mut inputs);
    }
    // Per outcome of the machine: what every path ending with it surely wrote.
    let mut written_on: Vec<(Outcome, BTreeSet<Arc<str>>)> = Vec::new();
    for (p, ts) in transitions.iter().enumerate() {
        for (o, t) in ts {
            let Target::Outcome(end) = t else { continue };
            let out = after(&written_before[p], p, o);
            match written_on.iter_mut().find(|(e, _)| e == end) {
                Some((_, acc)) => *acc = acc.intersection(&out).cloned().collect(),
                None => written_on.push((end.clone(), out)),
            }
        }
    }
    let mut outputs = Vec::new();
    for w in &writes {
        for k in w {
            push_unique(&mut outputs, k.clone());
        }
    }
    // Only output keys count as written (a given input the machine does not write is not
    // one of its outputs).
    // An outcome that wrote every output needs no entry (that is the default).
    let written_on = written_on
        .into_iter()
        .filter_map(|(o, keys)| {
            let keys: Vec<Arc<str>> = keys
                .into_iter()
                .filter(|k| outputs.iter().any(|s| s.name() == k.as_ref()))
                .collect();
            (keys.len() < outputs.len()).then_some((o, keys))
        })
        .collect();
    Ok((inputs, outputs, written_on))
}

#[async_trait]
impl State for StateMachine {
    container_face!();

    fn written_on(&self, outcome: &Outcome) -> Option<Vec<Arc<str>>> {
        crate::state::written_on(&self.written_on, outcome)
    }

    fn describe(&self, name: &str) -> StructureNode {
        let mut node = crate::containers::container_node(self, name, "StateMachine");
        node.initial = Some(self.children[self.initial].name().to_string());
        node.children = self.children.iter().map(Child::describe).collect();
        for (child, ts) in self.children.iter().zip(&self.transitions) {
            for (outcome, target) in ts {
                let (to, to_outcome) = match target {
                    Target::State(j) => (self.children[*j].name(), false),
                    Target::Outcome(o) => (o.as_str(), true),
                };
                node.add_transition(child.name(), outcome.as_str(), to, to_outcome);
            }
        }
        node
    }

    async fn execute(&mut self, ctx: &mut Context<'_>) -> Result<Outcome, StateError> {
        let mut current = self.initial;
        loop {
            let from = match self.run_instant(ctx, &mut current) {
                Chain::End(result) => return result,
                Chain::Later(from) => from,
            };
            let (result, position) = ctx.run_child_later(&mut self.children[current], from).await;
            match self.follow(ctx, current, &result?, position) {
                Step::To(next) => current = next,
                Step::End(outcome) => return Ok(outcome),
            }
        }
    }
}

impl StateMachine {
    #[inline(never)]
    fn find_transition(&self, current: usize, outcome: &Outcome) -> Option<&Target> {
        self.transitions[current]
            .iter()
            .find(|(o, _)| o == outcome)
            .map(|(_, t)| t)
    }
}

/// Where [`StateMachine::run_instant`] stopped.
enum Chain {
    /// The machine ended.
    End(Result<Outcome, StateError>),
    /// The current state needs awaiting, from here.
    Later(Later),
}

/// Where a transition leads.
enum Step {
    To(usize),
    End(Outcome),
}

impl StateMachine {
    /// Runs states one after another for as long as each finishes without awaiting (see
    /// [`State::execute_now`]), in a plain loop rather than through the machine's future.
    fn run_instant(&mut self, ctx: &mut Context<'_>, current: &mut usize) -> Chain {
        loop {
            let (result, position) = match ctx.run_child_now(&mut self.children[*current]) {
                Now::Done(result, position) => (result, position),
                Now::Later(from) => return Chain::Later(from),
            };
            let outcome = match result {
                Ok(outcome) => outcome,
                Err(e) => return Chain::End(Err(e)),
            };
            match self.follow(ctx, *current, &outcome, position) {
                Step::To(next) => *current = next,
                Step::End(outcome) => return Chain::End(Ok(outcome)),
            }
        }
    }

    /// The transition of state `current` for `outcome` (at `position` among its declared
    /// outcomes, when known).
    #[inline(always)]
    fn follow(
        &self,
        ctx: &Context<'_>,
        current: usize,
        outcome: &Outcome,
        position: Option<usize>,
    ) -> Step {
        if ctx.preempt_requested() {
            return Step::End(Outcome::PREEMPTED);
        }
        let target = match position {
            Some(k) => self.by_position[current][k].as_ref(),
            None => self.find_transition(current, outcome),
        };
        match target {
            Some(Target::State(next)) => Step::To(*next),
            Some(Target::Outcome(o)) => Step::End(o.clone()),
            // Only `preempted` can lack a transition (outcomes were checked on the way).
            None => Step::End(Outcome::PREEMPTED),
        }
    }
}
