//! Containers besides [`StateMachine`](crate::StateMachine): all are states and nest freely.
//! Behaviour-tree style composition ([`Sequence`], [`Fallback`], [`Retry`], [`Timeout`],
//! [`Concurrence`]) lives inside the same typed machines.

/// The methods of a builder that keeps its children in a `children` list: `$prepared` appends
/// a prepared [`Child`], `remap` remaps a key of the child added last.
macro_rules! children_methods {
    ($prepared:ident) => {
        /// Appends a prepared child.
        pub fn $prepared(mut self, child: $crate::Child) -> Self {
            self.children.push(child);
            self
        }

        /// Remaps a key of the child added last.
        pub fn remap(
            mut self,
            from: impl Into<std::sync::Arc<str>>,
            to: impl Into<std::sync::Arc<str>>,
        ) -> Self {
            super::remap_last(&mut self.children, from, to);
            self
        }
    };
}

mod chain;
mod concurrence;
mod for_each;
mod retry;
mod timeout;

pub use chain::{
    Chain, ChainBuilder, ChainRule, Fallback, FallbackBuilder, Sequence, SequenceBuilder,
    UntilSucceeded, WhileSucceeding,
};
pub use concurrence::{Concurrence, ConcurrenceBuilder, Rule};
pub use for_each::{ForEach, ForEachBuilder};
pub use retry::{Retry, RetryBuilder};
pub use timeout::Timeout;

use std::sync::Arc;

use crate::error::BuildError;
use crate::outcome::Outcome;
use crate::state::{Child, State, join};
use crate::structure::StructureNode;
use crate::userdata::KeySpec;

/// Adds the outcomes of `more` to `all`, without duplicates and without `preempted` (which
/// every state may return without declaring it).
fn union(all: &mut Vec<Outcome>, more: &[Outcome]) {
    for o in more {
        if !o.is_preempted() && !all.contains(o) {
            all.push(o.clone());
        }
    }
}

/// Checks that `child` declares `outcome`, which the container relies on.
fn require_outcome(container: &str, child: &Child, outcome: &Outcome) -> Result<(), BuildError> {
    if child.declares(outcome.as_str()) {
        Ok(())
    } else {
        Err(BuildError::UndeclaredOutcome {
            container: container.to_string(),
            state: child.name().to_string(),
            outcome: outcome.to_string(),
            declared: join(child.outcomes()),
        })
    }
}

/// Checks the children's names are unique and their remappings valid.
fn check_children(container: &str, children: &[Child]) -> Result<(), BuildError> {
    if children.is_empty() {
        return Err(BuildError::Empty {
            container: container.to_string(),
        });
    }
    for (i, c) in children.iter().enumerate() {
        if children[..i].iter().any(|d| d.name() == c.name()) {
            return Err(BuildError::DuplicateState {
                container: container.to_string(),
                state: c.name().to_string(),
            });
        }
        c.check_remap(container)?;
    }
    Ok(())
}

/// The structure of a container that runs `children` in order, moving on to the next child
/// when `moves_on` holds for a child's outcome and ending with that outcome otherwise
/// (Sequence moves on after success, Fallback after anything else).
fn describe_chain(
    name: &str,
    kind: &str,
    outcomes: &[Outcome],
    keys: (&[KeySpec], &[KeySpec]),
    children: &[Child],
    moves_on: impl Fn(&Outcome) -> bool,
) -> StructureNode {
    let mut node = StructureNode::leaf(name, kind, outcomes, keys.0, keys.1);
    node.children = children.iter().map(Child::describe).collect();
    node.initial = children.first().map(|c| c.name().to_string());
    for (i, c) in children.iter().enumerate() {
        for o in c.outcomes() {
            match (moves_on(o), children.get(i + 1)) {
                (true, Some(next)) => node.add_transition(c.name(), o.as_str(), next.name(), false),
                _ => node.add_transition(c.name(), o.as_str(), o.as_str(), true),
            }
        }
    }
    node
}

/// The structure of a container of one `child` (Retry, Timeout, ForEach; `kind`, named
/// `given` by its parent, with `notes` on its settings): a child outcome in `again` runs the
/// child once more (a retried outcome, the next item), any other ends the container with that
/// outcome.
fn describe_single(
    container: &impl State,
    given: &str,
    kind: &str,
    child: &Child,
    again: &[Outcome],
    notes: Vec<String>,
) -> StructureNode {
    let mut node = container_node(container, given, kind);
    node.initial = Some(child.name().to_string());
    node.children = vec![child.describe()];
    node.notes = notes;
    for o in child.outcomes() {
        if again.contains(o) {
            node.add_transition(child.name(), o.as_str(), child.name(), false);
        } else {
            node.add_transition(child.name(), o.as_str(), o.as_str(), true);
        }
    }
    node
}

/// A container's node, with its outcomes and keys: named as its parent calls it (`given`),
/// else by its own name.
pub(crate) fn container_node(container: &impl State, given: &str, kind: &str) -> StructureNode {
    let name = if given.is_empty() {
        container.name().unwrap_or_default()
    } else {
        given
    };
    let (inputs, outputs) = (container.input_keys(), container.output_keys());
    StructureNode::leaf(name, kind, &container.outcomes(), &inputs, &outputs)
}

/// Remaps a key of the child added last (the builders' `remap`).
fn remap_last(children: &mut [Child], from: impl Into<Arc<str>>, to: impl Into<Arc<str>>) {
    if let Some(c) = children.last_mut() {
        c.add_remap(from.into(), to.into());
    }
}
