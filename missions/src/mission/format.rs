//! The mission file format, as Rust types. The loader parses YAML into exactly these types, and
//! `roomtour schema` is generated from them (schemars), so the schema cannot drift from what
//! the loader accepts. Every name or reference that a later check may complain about is
//! [`Located`].
//!
//! A file is a state machine plus a header:
//!
//! ```yaml
//! version: 1
//! name: example
//! outcomes: [succeeded, failed]
//! initial: GO
//! states:
//!   GO:
//!     behavior: GoToNextUnprocessedRoom
//!     transitions: {succeeded: GO, no_rooms_left: succeeded, failed: failed}
//! ```

use std::borrow::Cow;

use schemars::{JsonSchema, Schema, SchemaGenerator, json_schema};

use crate::mission::diagnostic::Loc;
use crate::mission::yaml::Node;

/// The format version this loader reads.
pub const FORMAT_VERSION: u32 = 1;

/// A value and the place in the file it came from.
#[derive(Debug, Clone, PartialEq)]
pub struct Located<T> {
    /// The value.
    pub value: T,
    /// Where it was written.
    pub loc: Loc,
}

impl<T> Located<T> {
    /// A located value.
    pub fn new(value: T, loc: Loc) -> Self {
        Self { value, loc }
    }
}

impl<T: JsonSchema> JsonSchema for Located<T> {
    fn inline_schema() -> bool {
        T::inline_schema()
    }
    fn schema_name() -> Cow<'static, str> {
        T::schema_name()
    }
    fn schema_id() -> Cow<'static, str> {
        T::schema_id()
    }
    fn json_schema(generator: &mut SchemaGenerator) -> Schema {
        T::json_schema(generator)
    }
}

/// A mapping from names to values that keeps file order and where each name was written.
#[derive(Debug, Clone, PartialEq)]
pub struct NamedMap<T>(pub Vec<(Located<String>, T)>);

impl<T> Default for NamedMap<T> {
    fn default() -> Self {
        Self(Vec::new())
    }
}

impl<T> NamedMap<T> {
    /// The value under `name`.
    pub fn get(&self, name: &str) -> Option<&T> {
        self.0.iter().find(|(k, _)| k.value == name).map(|(_, v)| v)
    }

    /// The entry under `name`, with its located key.
    pub fn entry(&self, name: &str) -> Option<(&Located<String>, &T)> {
        self.0
            .iter()
            .find(|(k, _)| k.value == name)
            .map(|(k, v)| (k, v))
    }

    /// The names in file order.
    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.0.iter().map(|(k, _)| k.value.as_str())
    }

    /// Iterates over the entries in file order.
    pub fn iter(&self) -> impl Iterator<Item = (&Located<String>, &T)> {
        self.0.iter().map(|(k, v)| (k, v))
    }

    /// Number of entries.
    pub fn len(&self) -> usize {
        self.0.len()
    }

    /// Whether there are no entries.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }
}

impl<T: JsonSchema> JsonSchema for NamedMap<T> {
    fn schema_name() -> Cow<'static, str> {
        format!("Map_of_{}", T::schema_name()).into()
    }
    fn json_schema(generator: &mut SchemaGenerator) -> Schema {
        let value = generator.subschema_for::<T>();
        json_schema!({
            "type": "object",
            "additionalProperties": value,
        })
    }
}

/// Behaviour parameters: any mapping, checked against the behaviour's own parameter type.
/// The schema printed by `roomtour schema` refines this per behaviour.
#[derive(Debug, Clone, PartialEq)]
pub struct Params(pub Node);

impl JsonSchema for Params {
    fn schema_name() -> Cow<'static, str> {
        "Params".into()
    }
    fn json_schema(_: &mut SchemaGenerator) -> Schema {
        json_schema!({
            "description": "The behaviour's parameters; which ones depends on `behavior` (see the per-behaviour schemas under $defs/behaviors).",
            "type": "object",
        })
    }
}

/// An initial userdata value: a YAML scalar, list or mapping. Its Rust type is taken from the
/// states that read the key.
#[derive(Debug, Clone, PartialEq)]
pub struct Value(pub Node);

impl JsonSchema for Value {
    fn schema_name() -> Cow<'static, str> {
        "Value".into()
    }
    fn json_schema(_: &mut SchemaGenerator) -> Schema {
        json_schema!({ "description": "Any YAML value." })
    }
}

/// A whole mission file.
#[derive(Debug, Clone, PartialEq, JsonSchema)]
#[schemars(deny_unknown_fields, title = "roomtour mission file")]
pub struct MissionFile {
    /// Format version; must be 1.
    pub version: Located<u32>,
    /// The mission's name (the top machine is called this in traces and the viewer).
    pub name: Option<String>,
    /// What the mission does, for people.
    pub description: Option<String>,
    /// Initial userdata: key → value. The type of each value is the type of the states that
    /// read the key.
    #[schemars(default)]
    pub userdata: NamedMap<Value>,
    /// Userdata keys whose every change is appended to the journal (`--journal DIR`) and
    /// restored by `--resume`, e.g. the room and dirt ledgers.
    #[schemars(default)]
    pub journal: Vec<Located<String>>,
    /// The machine's own outcomes (how the whole mission can end).
    pub outcomes: Vec<Located<String>>,
    /// The state that runs first.
    pub initial: Located<String>,
    /// The states, by name.
    pub states: NamedMap<StateSpec>,
}

/// A nested state machine (the same shape as a file, without the header).
#[derive(Debug, Clone, PartialEq, JsonSchema)]
#[schemars(deny_unknown_fields)]
pub struct MachineSpec {
    /// The machine's outcomes; its states' transitions may lead to them.
    pub outcomes: Vec<Located<String>>,
    /// The state that runs first.
    pub initial: Located<String>,
    /// The states, by name.
    pub states: NamedMap<StateSpec>,
}

/// One state. Exactly one of `behavior`, `machine`, `concurrence`, `for_each`, `retry`,
/// `timeout`, `sequence`, `fallback`, `include` says what it is.
#[derive(Debug, Clone, PartialEq, JsonSchema)]
#[schemars(deny_unknown_fields)]
pub struct StateSpec {
    /// What the state is for, for people.
    pub description: Option<String>,
    /// A behaviour (leaf state) by its type name, e.g. `InspectRoom`.
    pub behavior: Option<Located<String>>,
    /// The behaviour's parameters.
    pub params: Option<Located<Params>>,
    /// A nested state machine.
    pub machine: Option<MachineSpec>,
    /// Children that run at the same time.
    pub concurrence: Option<ConcurrenceSpec>,
    /// A body run once per item of a list key.
    pub for_each: Option<ForEachSpec>,
    /// A body run again when it fails.
    pub retry: Option<RetrySpec>,
    /// A body with a deadline.
    pub timeout: Option<TimeoutSpec>,
    /// Children run in order while they succeed (outcome of the first that does not).
    pub sequence: Option<Vec<StateSpec>>,
    /// Children tried in order until one succeeds.
    pub fallback: Option<Vec<StateSpec>>,
    /// Another mission file whose machine is this state (path relative to this file).
    pub include: Option<Located<String>>,
    /// The state's key name → the machine's key name.
    #[schemars(default)]
    pub remap: NamedMap<Located<String>>,
    /// The state's outcome → the next state, or an outcome of the enclosing machine.
    #[schemars(default)]
    pub transitions: NamedMap<Located<String>>,
    /// Where the state's definition starts (not written in the file).
    #[schemars(skip)]
    pub loc: Option<Loc>,
}

/// Concurrent children and how their outcomes decide the container's outcome.
#[derive(Debug, Clone, PartialEq, JsonSchema)]
#[schemars(deny_unknown_fields)]
pub struct ConcurrenceSpec {
    /// The container's outcomes.
    pub outcomes: Vec<Located<String>>,
    /// The children, by name (they have no transitions).
    pub children: NamedMap<StateSpec>,
    /// Rules tried in order; the first that holds gives the outcome, and the remaining
    /// children are preempted.
    pub outcome_map: Vec<OutcomeRule>,
    /// The outcome when every child has ended and no rule holds.
    pub default_outcome: Located<String>,
}

/// One rule of a concurrence's outcome map.
#[derive(Debug, Clone, PartialEq, JsonSchema)]
#[schemars(deny_unknown_fields)]
pub struct OutcomeRule {
    /// The container's outcome when the rule holds.
    pub outcome: Located<String>,
    /// Holds when every listed child ended with the given outcome.
    pub all: Option<NamedMap<Located<String>>>,
    /// Holds when any listed child ended with the given outcome.
    pub any: Option<NamedMap<Located<String>>>,
}

/// Run `body` once for each item of a list key.
#[derive(Debug, Clone, PartialEq, JsonSchema)]
#[schemars(deny_unknown_fields)]
pub struct ForEachSpec {
    /// The list key to iterate.
    pub items: Located<String>,
    /// The key that holds the current item inside the body.
    pub item: Located<String>,
    /// The body's outcomes that go on to the next item (default: `[succeeded]`); any other
    /// outcome ends the loop with that outcome.
    pub continue_on: Option<Vec<Located<String>>>,
    /// The body.
    pub body: Box<StateSpec>,
}

/// Run `body` again when it ends with one of `retry_on`.
#[derive(Debug, Clone, PartialEq, JsonSchema)]
#[schemars(deny_unknown_fields)]
pub struct RetrySpec {
    /// How many times the body may run in all (at least 1).
    pub attempts: Located<u32>,
    /// The body's outcomes that cause another attempt (default: `[aborted]`).
    pub retry_on: Option<Vec<Located<String>>>,
    /// The body.
    pub body: Box<StateSpec>,
}

/// Run `body` with a deadline; when it passes, the body is preempted and the outcome is
/// `timed_out`.
#[derive(Debug, Clone, PartialEq, JsonSchema)]
#[schemars(deny_unknown_fields)]
pub struct TimeoutSpec {
    /// The deadline in wall-clock seconds.
    pub seconds: Located<f64>,
    /// The body.
    pub body: Box<StateSpec>,
}

/// The kind of a state, as a view of [`StateSpec`]'s one kind field.
#[derive(Debug, Clone, Copy)]
pub enum StateKind<'a> {
    /// A behaviour.
    Behavior(&'a Located<String>, Option<&'a Located<Params>>),
    /// A nested machine (also an included file, after loading).
    Machine(&'a MachineSpec),
    /// A concurrence.
    Concurrence(&'a ConcurrenceSpec),
    /// A for-each loop.
    ForEach(&'a ForEachSpec),
    /// A retry wrapper.
    Retry(&'a RetrySpec),
    /// A timeout wrapper.
    Timeout(&'a TimeoutSpec),
    /// A sequence.
    Sequence(&'a [StateSpec]),
    /// A fallback.
    Fallback(&'a [StateSpec]),
}

/// The field names that say what a state is.
pub const KIND_FIELDS: &[&str] = &[
    "behavior",
    "machine",
    "concurrence",
    "for_each",
    "retry",
    "timeout",
    "sequence",
    "fallback",
    "include",
];

impl StateSpec {
    /// An empty state (no kind yet), starting at `loc`.
    pub fn empty(loc: Loc) -> Self {
        Self {
            description: None,
            behavior: None,
            params: None,
            machine: None,
            concurrence: None,
            for_each: None,
            retry: None,
            timeout: None,
            sequence: None,
            fallback: None,
            include: None,
            remap: NamedMap::default(),
            transitions: NamedMap::default(),
            loc: Some(loc),
        }
    }

    /// What the state is. The loader guarantees exactly one kind (includes are replaced by
    /// the machine they load), so `None` only for a state that failed to load.
    pub fn kind(&self) -> Option<StateKind<'_>> {
        if let Some(b) = &self.behavior {
            return Some(StateKind::Behavior(b, self.params.as_ref()));
        }
        if let Some(m) = &self.machine {
            return Some(StateKind::Machine(m));
        }
        if let Some(c) = &self.concurrence {
            return Some(StateKind::Concurrence(c));
        }
        if let Some(f) = &self.for_each {
            return Some(StateKind::ForEach(f));
        }
        if let Some(r) = &self.retry {
            return Some(StateKind::Retry(r));
        }
        if let Some(t) = &self.timeout {
            return Some(StateKind::Timeout(t));
        }
        if let Some(s) = &self.sequence {
            return Some(StateKind::Sequence(s));
        }
        if let Some(f) = &self.fallback {
            return Some(StateKind::Fallback(f));
        }
        None
    }
}
