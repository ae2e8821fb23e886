//! [`Concurrence`]: children run at the same time; an outcome map decides.

use std::sync::Arc;

use async_trait::async_trait;
use futures_util::StreamExt;
use futures_util::stream::FuturesUnordered;

use super::check_children;
use crate::context::{Context, PreemptHandle};
use crate::error::{BuildError, StateError};
use crate::keyflow::{KeyTypes, push_unique};
use crate::outcome::Outcome;
use crate::state::{Child, State, join};
use crate::structure::StructureNode;
use crate::userdata::{KeySpec, Userdata};

/// When an outcome of a [`Concurrence`] applies.
#[derive(Debug, Clone, PartialEq)]
pub enum Rule {
    /// Every listed child has ended with its listed outcome.
    All(Vec<(String, Outcome)>),
    /// One of the listed children has ended with its listed outcome.
    Any(Vec<(String, Outcome)>),
}

/// The `(child, outcome)` pairs of a rule, from anything that converts to them.
fn collect_pairs(
    pairs: impl IntoIterator<Item = (impl Into<String>, impl Into<Outcome>)>,
) -> Vec<(String, Outcome)> {
    pairs
        .into_iter()
        .map(|(c, o)| (c.into(), o.into()))
        .collect()
}

impl Rule {
    /// Every `(child, outcome)` pair has happened.
    pub fn all(pairs: impl IntoIterator<Item = (impl Into<String>, impl Into<Outcome>)>) -> Self {
        Rule::All(collect_pairs(pairs))
    }

    /// One `(child, outcome)` pair has happened.
    pub fn any(pairs: impl IntoIterator<Item = (impl Into<String>, impl Into<Outcome>)>) -> Self {
        Rule::Any(collect_pairs(pairs))
    }

    fn pairs(&self) -> &[(String, Outcome)] {
        match self {
            Rule::All(p) | Rule::Any(p) => p,
        }
    }

    /// Whether the rule holds for the outcomes so far (`None`: still running).
    fn holds(&self, index: &[usize], results: &[Option<Outcome>]) -> bool {
        let happened = |(i, o): (&usize, &(String, Outcome))| results[*i].as_ref() == Some(&o.1);
        match self {
            Rule::All(p) => index.iter().zip(p).all(happened),
            Rule::Any(p) => index.iter().zip(p).any(happened),
        }
    }
}

/// Runs its children concurrently. After each child ends, the outcome map is checked in the
/// order it was given; the first rule that holds decides the outcome, and the children still
/// running are preempted (each gets the preempt deadline). When all children ended without a
/// rule holding, the default outcome applies, unless a child ended `preempted` (as after a
/// soft cancel, [`Controller::cancel_state`](crate::Controller::cancel_state)): then it ends
/// `preempted`.
///
/// Userdata: each child works on its own copy, and what it wrote is copied back when the
/// concurrence ends. So no two children may write the same key, and no child may read a key a
/// sibling writes; both are build errors.
pub struct Concurrence {
    name: Arc<str>,
    children: Vec<Child>,
    outcomes: Vec<Outcome>,
    rules: Vec<(Outcome, Rule, Vec<usize>)>,
    default: Outcome,
    inputs: Vec<KeySpec>,
    outputs: Vec<KeySpec>,
}

impl Concurrence {
    /// Starts building a concurrence called `name`.
    pub fn builder(name: impl Into<Arc<str>>) -> ConcurrenceBuilder {
        ConcurrenceBuilder {
            name: name.into(),
            outcomes: Vec::new(),
            children: Vec::new(),
            rules: Vec::new(),
            default: None,
        }
    }
}

/// Builds a [`Concurrence`].
pub struct ConcurrenceBuilder {
    name: Arc<str>,
    outcomes: Vec<Outcome>,
    children: Vec<Child>,
    rules: Vec<(Outcome, Rule)>,
    default: Option<Outcome>,
}

impl ConcurrenceBuilder {
    outcomes_method!("concurrence");

    /// The outcome when every child ended and no rule holds (required).
    pub fn default_outcome(mut self, outcome: impl Into<Outcome>) -> Self {
        self.default = Some(outcome.into());
        self
    }

    /// Adds a child.
    pub fn add(mut self, name: impl Into<Arc<str>>, state: impl State + 'static) -> Self {
        self.children.push(Child::new(name, Box::new(state)));
        self
    }

    children_methods!(add_child);

    /// The concurrence ends with `outcome` when `rule` holds (rules are checked in order).
    pub fn outcome_map(mut self, outcome: impl Into<Outcome>, rule: Rule) -> Self {
        self.rules.push((outcome.into(), rule));
        self
    }

    /// Checks and builds.
    pub fn build(self) -> Result<Concurrence, BuildError> {
        let name = self.name.as_ref();
        check_children(name, &self.children)?;
        let invalid = |message: String| BuildError::Invalid {
            container: name.to_string(),
            message,
        };
        let default = self
            .default
            .ok_or_else(|| invalid("no default outcome".into()))?;
        let declared = |o: &Outcome| self.outcomes.contains(o);
        if !declared(&default) {
            return Err(invalid(format!(
                "default outcome '{default}' is not one of its outcomes ({})",
                join(&self.outcomes)
            )));
        }
        let mut rules = Vec::with_capacity(self.rules.len());
        for (outcome, rule) in self.rules {
            if !declared(&outcome) {
                return Err(invalid(format!(
                    "outcome map names '{outcome}', which is not one of its outcomes ({})",
                    join(&self.outcomes)
                )));
            }
            let mut index = Vec::new();
            for (child, child_outcome) in rule.pairs() {
                let Some(i) = self.children.iter().position(|c| c.name() == child) else {
                    return Err(invalid(format!(
                        "outcome map for '{outcome}' names child '{child}', which does not exist"
                    )));
                };
                super::require_outcome(name, &self.children[i], child_outcome)?;
                index.push(i);
            }
            rules.push((outcome, rule, index));
        }

        let mut types = KeyTypes::default();
        let (mut inputs, mut outputs) = (Vec::new(), Vec::new());
        let reads: Vec<Vec<KeySpec>> = self.children.iter().map(Child::input_keys).collect();
        let writes: Vec<Vec<KeySpec>> = self.children.iter().map(Child::output_keys).collect();
        for (i, c) in self.children.iter().enumerate() {
            types.add_all(name, c.name(), &reads[i])?;
            types.add_all(name, c.name(), &writes[i])?;
            for (j, d) in self.children.iter().enumerate() {
                if i == j {
                    continue;
                }
                for k in &writes[i] {
                    let conflict = if j < i && writes[j].iter().any(|w| w.name() == k.name()) {
                        Some("written")
                    } else if reads[j].iter().any(|r| r.name() == k.name()) {
                        Some("written/read")
                    } else {
                        None
                    };
                    if let Some(conflict) = conflict {
                        return Err(BuildError::ConcurrentKey {
                            container: name.to_string(),
                            key: k.name().to_string(),
                            conflict,
                            first: c.name().to_string(),
                            second: d.name().to_string(),
                        });
                    }
                }
            }
        }
        reads
            .into_iter()
            .flatten()
            .for_each(|k| push_unique(&mut inputs, k));
        writes
            .into_iter()
            .flatten()
            .for_each(|k| push_unique(&mut outputs, k));
        Ok(Concurrence {
            name: self.name,
            children: self.children,
            outcomes: self.outcomes,
            rules,
            default,
            inputs,
            outputs,
        })
    }
}

type Rules = [(Outcome, Rule, Vec<usize>)];

/// The outcome of the first rule that holds.
fn decide(rules: &Rules, results: &[Option<Outcome>]) -> Option<Outcome> {
    rules
        .iter()
        .find(|(_, rule, index)| rule.holds(index, results))
        .map(|(o, _, _)| o.clone())
}

#[async_trait]
impl State for Concurrence {
    container_face!();

    fn describe(&self, name: &str) -> StructureNode {
        let mut node = super::container_node(self, name, "Concurrence");
        node.children = self.children.iter().map(Child::describe).collect();
        for (outcome, rule, _) in &self.rules {
            let (word, pairs) = match rule {
                Rule::All(p) => ("all", p),
                Rule::Any(p) => ("any", p),
            };
            let pairs: Vec<String> = pairs.iter().map(|(c, o)| format!("{c}={o}")).collect();
            node.notes
                .push(format!("{outcome} if {word} of [{}]", pairs.join(", ")));
        }
        node.notes.push(format!("otherwise {}", self.default));
        node
    }
    async fn execute(&mut self, ctx: &mut Context<'_>) -> Result<Outcome, StateError> {
        let n = self.children.len();
        let handles: Vec<PreemptHandle> = (0..n).map(|_| ctx.preempt_handle()).collect();
        let mut copies: Vec<Userdata> = (0..n).map(|_| ctx.userdata_copy()).collect();
        let mut results: Vec<Option<Outcome>> = vec![None; n];
        let mut decided: Option<Outcome> = None;
        let mut failure: Option<StateError> = None;
        {
            let shared: &Context<'_> = ctx;
            let mut running: FuturesUnordered<_> = self
                .children
                .iter_mut()
                .zip(copies.iter_mut())
                .zip(&handles)
                .enumerate()
                .map(|(i, ((child, ud), handle))| async move {
                    (i, shared.run_child_in(child, ud, handle.token()).await)
                })
                .collect();
            while let Some((i, result)) = running.next().await {
                match result {
                    Ok(outcome) => results[i] = Some(outcome),
                    Err(e) => {
                        failure.get_or_insert(e);
                        results[i] = Some(Outcome::ABORTED);
                    }
                }
                if decided.is_none() && failure.is_none() {
                    decided = decide(&self.rules, &results);
                }
                if decided.is_some() || failure.is_some() {
                    for (h, r) in handles.iter().zip(&results) {
                        if r.is_none() {
                            h.preempt();
                        }
                    }
                }
            }
        }
        for copy in &mut copies {
            ctx.merge_userdata(copy);
        }
        if let Some(e) = failure {
            return Err(e);
        }
        if ctx.preempt_requested() {
            return Ok(Outcome::PREEMPTED);
        }
        // No rule holds and a branch was cancelled (a soft cancel reaches every branch): the
        // concurrence ends `preempted`, so its machine follows its `preempted` transition.
        let cancelled = results.iter().flatten().any(Outcome::is_preempted);
        Ok(decided
            .or_else(|| decide(&self.rules, &results))
            .unwrap_or_else(|| match cancelled {
                true => Outcome::PREEMPTED,
                false => self.default.clone(),
            }))
    }
}
