//! Step 3 of loading: make every behaviour (checking its parameters), check that every
//! outcome has a transition, build the core's containers bottom-up, and type the initial
//! userdata. Errors of the core's build-time checks (key types, remapping, keys read before
//! anything writes them) are mapped back to the place in the file they concern.

use std::collections::BTreeMap;

use std::time::Duration;

use roomtour_core::{
    BuildError, Child, Concurrence, Fallback, ForEach, KeySpec, KeyTypeConflict, Outcome, Retry,
    Rule, Sequence, State, StateMachine, Timeout, Userdata, ValueType,
};

use crate::mission::diagnostic::{Diagnostic, Diagnostics, Loc, did_you_mean};
use crate::mission::format::{Located, MachineSpec, MissionFile, NamedMap, StateKind, StateSpec};
use crate::mission::registry::{BoxedState, Env, Registry};
use crate::mission::yaml::{Node, NodeKind};
use crate::output::journal::JournalSink;
use crate::output::journaled::Journaled;

/// A mission ready to run.
pub struct BuiltMission {
    /// The mission's name (the root machine's name in events and traces).
    pub name: String,
    /// The root machine.
    pub root: StateMachine,
    /// The initial userdata from the file, typed.
    pub userdata: Userdata,
    /// Where each state (by path below the root, `A/B`) is written.
    pub locations: BTreeMap<String, Loc>,
    /// The keys the root reads and writes, with their types.
    pub keys: Vec<KeySpec>,
}

impl std::fmt::Debug for BuiltMission {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("BuiltMission")
            .field("name", &self.name)
            .finish_non_exhaustive()
    }
}

/// Builds a checked mission file.
pub fn build(
    file: &MissionFile,
    registry: &Registry,
    env: &Env,
    journal: Option<JournalSink>,
) -> Result<BuiltMission, Diagnostics> {
    build_with(file, registry, env, journal, Diagnostics::default())
}

/// Builds a mission file whose structural check found `known` problems: behaviours and
/// transitions are still checked (to report everything at once), the core containers are
/// only built when there is no problem at all.
pub fn build_with(
    file: &MissionFile,
    registry: &Registry,
    env: &Env,
    journal: Option<JournalSink>,
    known: Diagnostics,
) -> Result<BuiltMission, Diagnostics> {
    let name = file.name.clone().unwrap_or_else(|| "MISSION".to_string());
    let journaled: Vec<String> = file.journal.iter().map(|k| k.value.clone()).collect();
    let mut b = Builder {
        registry,
        env,
        diags: known,
        locations: BTreeMap::new(),
        journal,
        journaled,
    };
    let root_spec = MachineSpec {
        outcomes: file.outcomes.clone(),
        initial: file.initial.clone(),
        states: file.states.clone(),
    };
    let root = b.machine(&name, &root_spec, "", &[]);
    let mut diags = std::mem::take(&mut b.diags);
    let Some(root) = root else {
        diags.sort();
        return Err(diags);
    };
    let keys: Vec<KeySpec> = root
        .input_keys()
        .into_iter()
        .chain(root.output_keys())
        .collect();
    let userdata = initial_userdata(file, &root, &b.locations, &mut diags);
    for k in &file.journal {
        if !keys.iter().any(|s| s.name() == k.value) {
            let d = Diagnostic::new(
                k.loc.clone(),
                format!("journaled key `{}` is not used by any state", k.value),
            );
            diags.push(hint_key(d, &k.value, &keys));
        }
    }
    diags.sort();
    if !diags.is_empty() {
        return Err(diags);
    }
    Ok(BuiltMission {
        name,
        root,
        userdata,
        locations: b.locations,
        keys,
    })
}

fn hint_key(d: Diagnostic, key: &str, keys: &[KeySpec]) -> Diagnostic {
    let mut names: Vec<&str> = keys.iter().map(|k| k.name()).collect();
    names.sort_unstable();
    names.dedup();
    match did_you_mean(key, names.iter().copied()) {
        Some(s) => d.with_hint(format!("did you mean `{s}`?")),
        None if names.is_empty() => d.with_hint("no state uses any key"),
        None => d.with_hint(format!("the keys: {}", names.join(", "))),
    }
}

/// Types the file's initial userdata by the root's keys and checks that every key the
/// mission reads before writing it is given.
fn initial_userdata(
    file: &MissionFile,
    root: &StateMachine,
    locations: &BTreeMap<String, Loc>,
    diags: &mut Diagnostics,
) -> Userdata {
    let inputs = root.input_keys();
    let all: Vec<KeySpec> = inputs.iter().cloned().chain(root.output_keys()).collect();
    let mut ud = Userdata::new();
    let mut given = Vec::new();
    for (k, v) in file.userdata.iter() {
        given.push(k.value.as_str());
        let Some(spec) = all.iter().find(|s| s.name() == k.value) else {
            let d = Diagnostic::new(
                k.loc.clone(),
                format!("userdata key `{}` is not used by any state", k.value),
            );
            diags.push(hint_key(d, &k.value, &all));
            continue;
        };
        if let Err(e) = ud.insert_json(spec, node_to_json(&v.0)) {
            diags.push(
                Diagnostic::new(v.0.loc.clone(), format!("{e}")).with_hint(format!(
                    "`{}` is a {}",
                    k.value,
                    short_type(spec.value_type().name())
                )),
            );
        }
    }
    for key in &inputs {
        if given.contains(&key.name()) {
            continue;
        }
        let origin = key.origin().unwrap_or("");
        let loc = locations
            .get(origin)
            .cloned()
            .unwrap_or_else(|| file.initial.loc.clone());
        diags.push(
            Diagnostic::new(
                loc,
                format!(
                    "state `{origin}` reads key `{}` ({}) before any state writes it",
                    key.name(),
                    short_type(key.value_type().name())
                ),
            )
            .with_hint("give it under `userdata:`, remap it to a key written earlier, or run a state that writes it first"),
        );
    }
    ud
}

/// A key's two types, in the words of the mission file (short type names).
fn key_type_message(c: &KeyTypeConflict) -> String {
    format!(
        "key `{}` is a {} for `{}` but a {} for `{}`",
        c.key,
        short_type(c.first_type),
        c.first,
        short_type(c.second_type),
        c.second
    )
}

/// `alloc::vec::Vec<roomtour_behaviors::Room>` → `Vec<Room>`.
pub fn short_type(name: &str) -> String {
    let mut out = String::new();
    let mut word = String::new();
    for c in name.chars() {
        if c.is_alphanumeric() || c == '_' || c == ':' {
            word.push(c);
        } else {
            out.push_str(word.rsplit("::").next().unwrap_or(&word));
            word.clear();
            out.push(c);
        }
    }
    out.push_str(word.rsplit("::").next().unwrap_or(&word));
    out
}

/// A YAML node as JSON (for typed initial userdata).
pub fn node_to_json(node: &Node) -> serde_json::Value {
    use serde_json::Value as J;
    match &node.kind {
        NodeKind::Null => J::Null,
        NodeKind::Bool(b) => J::Bool(*b),
        NodeKind::Int(i) => J::from(*i),
        NodeKind::Float(f) => serde_json::Number::from_f64(*f).map_or(J::Null, J::Number),
        NodeKind::Str(s) => J::String(s.clone()),
        NodeKind::Seq(items) => J::Array(items.iter().map(node_to_json).collect()),
        NodeKind::Map(entries) => J::Object(
            entries
                .iter()
                .map(|(k, v)| (k.key_text(), node_to_json(v)))
                .collect(),
        ),
    }
}

struct Builder<'a> {
    registry: &'a Registry,
    env: &'a Env,
    diags: Diagnostics,
    locations: BTreeMap<String, Loc>,
    journal: Option<JournalSink>,
    journaled: Vec<String>,
}

/// The remappings from a state up to the root, innermost first.
type Scopes<'s> = [&'s NamedMap<Located<String>>];

fn top_name(name: &str, scopes: &Scopes<'_>) -> String {
    let mut n = name.to_string();
    for s in scopes {
        if let Some(to) = s.get(&n) {
            n = to.value.clone();
        }
    }
    n
}

fn join_path(prefix: &str, name: &str) -> String {
    if prefix.is_empty() {
        name.to_string()
    } else {
        format!("{prefix}/{name}")
    }
}

impl Builder<'_> {
    fn machine(
        &mut self,
        name: &str,
        spec: &MachineSpec,
        path: &str,
        scopes: &Scopes<'_>,
    ) -> Option<StateMachine> {
        let mut children = Vec::new();
        let mut ok = true;
        for (state_name, state) in spec.states.iter() {
            let child_path = join_path(path, &state_name.value);
            self.locations
                .insert(child_path.clone(), state_name.loc.clone());
            let mut inner: Vec<&NamedMap<Located<String>>> = vec![&state.remap];
            inner.extend_from_slice(scopes);
            match self.state(state, &child_path, &inner) {
                Some(s) => children.push((state_name, state, s)),
                None => ok = false,
            }
        }
        // Every declared outcome needs a transition (all of them, for every state).
        for (state_name, spec_state, s) in &children {
            self.check_transitions(state_name, spec_state, s.as_ref(), &spec.outcomes);
            self.check_remap(state_name, spec_state, s.as_ref());
        }
        if !ok || !self.diags.is_empty() {
            return None;
        }
        let mut b = StateMachine::builder(name)
            .outcomes(spec.outcomes.iter().map(|o| o.value.clone()))
            .initial(spec.initial.value.as_str());
        for (state_name, spec_state, s) in children {
            let mut child = Child::new(state_name.value.as_str(), s);
            for (from, to) in spec_state.remap.iter() {
                child = child.remap(from.value.as_str(), to.value.as_str());
            }
            let transitions: Vec<(String, String)> = spec_state
                .transitions
                .iter()
                .map(|(o, t)| (o.value.clone(), t.value.clone()))
                .collect();
            b = b.add_child(child, transitions);
        }
        self.kept(b.build(), |me, e| me.locate(e, spec, path))
    }

    fn check_transitions(
        &mut self,
        name: &Located<String>,
        spec: &StateSpec,
        state: &dyn State,
        _machine_outcomes: &[Located<String>],
    ) {
        let declared: Vec<Outcome> = state.outcomes();
        for o in &declared {
            if o.is_preempted() || spec.transitions.get(o.as_str()).is_some() {
                continue;
            }
            self.diags.push(
                Diagnostic::new(
                    name.loc.clone(),
                    format!(
                        "state `{}` has no transition for its outcome `{}`",
                        name.value, o
                    ),
                )
                .with_hint(format!("add `{o}: TARGET` under its `transitions:`")),
            );
        }
        for (o, _) in spec.transitions.iter() {
            if o.value == Outcome::PREEMPTED.as_str()
                || declared.iter().any(|d| d == o.value.as_str())
            {
                continue;
            }
            let names: Vec<&str> = declared.iter().map(|d| d.as_str()).collect();
            let d = Diagnostic::new(
                o.loc.clone(),
                format!("state `{}` has no outcome `{}`", name.value, o.value),
            );
            self.diags
                .push(match did_you_mean(&o.value, names.iter().copied()) {
                    Some(s) => d.with_hint(format!("did you mean `{s}`?")),
                    None => d.with_hint(format!("its outcomes: {}", names.join(", "))),
                });
        }
    }

    fn check_remap(&mut self, name: &Located<String>, spec: &StateSpec, state: &dyn State) {
        let keys: Vec<KeySpec> = state
            .input_keys()
            .into_iter()
            .chain(state.output_keys())
            .collect();
        for (from, _) in spec.remap.iter() {
            if !keys.iter().any(|k| k.name() == from.value) {
                let d = Diagnostic::new(
                    from.loc.clone(),
                    format!(
                        "state `{}` has no key `{}` to remap",
                        name.value, from.value
                    ),
                );
                self.diags.push(hint_key(d, &from.value, &keys));
            }
        }
    }

    /// Maps a core build error of the machine at `path` to the place in the file.
    /// What was built, or `None` with the build error recorded as the diagnostic `diagnose`
    /// makes of it.
    fn kept<T>(
        &mut self,
        built: Result<T, BuildError>,
        diagnose: impl FnOnce(&Self, &BuildError) -> Diagnostic,
    ) -> Option<T> {
        match built {
            Ok(t) => Some(t),
            Err(e) => {
                let d = diagnose(self, &e);
                self.diags.push(d);
                None
            }
        }
    }

    fn locate(&self, e: &BuildError, spec: &MachineSpec, path: &str) -> Diagnostic {
        let state_loc = |state: &str| {
            spec.states
                .entry(state)
                .map(|(k, _)| k.loc.clone())
                .unwrap_or_else(|| spec.initial.loc.clone())
        };
        let loc = match e {
            BuildError::KeyTypeMismatch(c) => {
                let child = c.second.split('/').next().unwrap_or(&c.second);
                state_loc(child)
            }
            BuildError::MissingTransition { state, .. }
            | BuildError::Unreachable { state, .. }
            | BuildError::DuplicateState { state, .. }
            | BuildError::RemapUnknownKey { state, .. } => state_loc(state),
            BuildError::UndeclaredOutcome { state, outcome, .. }
            | BuildError::UnknownTarget { state, outcome, .. } => spec
                .states
                .get(state)
                .and_then(|s| s.transitions.entry(outcome))
                .map(|(k, _)| k.loc.clone())
                .unwrap_or_else(|| state_loc(state)),
            BuildError::ConcurrentKey { first, .. } => {
                let p = join_path(path, first);
                self.locations
                    .get(&p)
                    .cloned()
                    .unwrap_or_else(|| state_loc(first))
            }
            _ => spec.initial.loc.clone(),
        };
        let message = match e {
            BuildError::KeyTypeMismatch(c) => key_type_message(c),
            _ => e.to_string(),
        };
        Diagnostic::new(loc, message)
    }

    /// Makes one state (leaf or container) at `path`.
    fn state(&mut self, spec: &StateSpec, path: &str, scopes: &Scopes<'_>) -> Option<BoxedState> {
        let short = path.rsplit('/').next().unwrap_or(path).to_string();
        match spec.kind()? {
            StateKind::Behavior(name, params) => match self.registry.make(name, params, self.env) {
                Ok(s) => Some(self.journal_wrap(s, scopes)),
                Err(ds) => {
                    for d in ds {
                        self.diags.push(d);
                    }
                    None
                }
            },
            StateKind::Machine(m) => {
                let built = self.machine(&short, m, path, scopes)?;
                Some(Box::new(built))
            }
            kind => self.container(kind, &short, path, scopes),
        }
    }

    /// Makes a container other than a machine: its children first, then the core container.
    fn container(
        &mut self,
        kind: StateKind<'_>,
        short: &str,
        path: &str,
        scopes: &Scopes<'_>,
    ) -> Option<BoxedState> {
        let loc = self.locations.get(path).cloned()?;
        let built: Result<BoxedState, BuildError> = match kind {
            StateKind::Concurrence(c) => {
                let mut children = Vec::new();
                for (name, spec) in c.children.iter() {
                    children.push(self.child(
                        &name.value,
                        Some(name.loc.clone()),
                        spec,
                        path,
                        scopes,
                    ));
                }
                let children: Vec<Child> = children.into_iter().collect::<Option<_>>()?;
                let mut b = Concurrence::builder(short)
                    .outcomes(c.outcomes.iter().map(|o| o.value.clone()))
                    .default_outcome(c.default_outcome.value.clone());
                for child in children {
                    b = b.add_child(child);
                }
                for rule in &c.outcome_map {
                    let pairs = |m: &NamedMap<Located<String>>| -> Vec<(String, String)> {
                        m.iter()
                            .map(|(c, o)| (c.value.clone(), o.value.clone()))
                            .collect()
                    };
                    let r = match (&rule.all, &rule.any) {
                        (Some(all), None) => Rule::all(pairs(all)),
                        (None, Some(any)) => Rule::any(pairs(any)),
                        _ => {
                            self.diags.push(
                                Diagnostic::new(
                                    rule.outcome.loc.clone(),
                                    "an outcome rule needs exactly one of `all` and `any`",
                                )
                                .with_hint("e.g. `{outcome: done, all: {A: succeeded}}`"),
                            );
                            return None;
                        }
                    };
                    b = b.outcome_map(rule.outcome.value.clone(), r);
                }
                b.build().map(|s| Box::new(s) as BoxedState)
            }
            StateKind::ForEach(f) => {
                let body = self.child("BODY", f.body.loc.clone(), &f.body, path, scopes)?;
                let item_name = f.item.value.as_str();
                let Some(item) = body
                    .input_keys()
                    .into_iter()
                    .chain(body.output_keys())
                    .find(|k| k.name() == item_name)
                else {
                    let keys: Vec<KeySpec> = body
                        .input_keys()
                        .into_iter()
                        .chain(body.output_keys())
                        .collect();
                    let d = Diagnostic::new(
                        f.item.loc.clone(),
                        format!(
                            "the for_each body uses no key `{item_name}`, so the item has no type"
                        ),
                    );
                    self.diags.push(hint_key(d, item_name, &keys));
                    return None;
                };
                let Some(list_type) = list_type(&item.value_type()) else {
                    self.diags.push(
                        Diagnostic::new(
                            f.item.loc.clone(),
                            format!(
                                "for_each cannot iterate over items of type {}",
                                short_type(item.value_type().name())
                            ),
                        )
                        .with_hint(format!("item types it can iterate over: {LIST_ITEM_TYPES}")),
                    );
                    return None;
                };
                let list = KeySpec::new(f.items.value.as_str(), list_type);
                let item = KeySpec::new(item_name, item.value_type());
                let mut b = ForEach::dynamic(short, list, item, body);
                if let Some(c) = &f.continue_on {
                    b = b.continue_on(c.iter().map(|o| o.value.clone()));
                }
                b.build().map(|s| Box::new(s) as BoxedState)
            }
            StateKind::Retry(r) => {
                let body = self.child("BODY", r.body.loc.clone(), &r.body, path, scopes)?;
                let mut b = Retry::with_child(body, r.attempts.value).named(short);
                if let Some(on) = &r.retry_on {
                    b = b.retry_on(on.iter().map(|o| o.value.clone()));
                }
                b.build().map(|s| Box::new(s) as BoxedState)
            }
            StateKind::Timeout(t) => {
                let secs = t.seconds.value;
                if !(secs.is_finite() && secs > 0.0 && secs <= MAX_TIMEOUT_S) {
                    self.diags.push(
                        Diagnostic::new(
                            t.seconds.loc.clone(),
                            format!("timeout of {secs} s: expected a number of seconds above 0 and at most {MAX_TIMEOUT_S}"),
                        ),
                    );
                    return None;
                }
                let body = self.child("BODY", t.body.loc.clone(), &t.body, path, scopes)?;
                // The robot's clock: simulated seconds in the simulator, whatever its speed.
                Timeout::with_child(body, Duration::from_secs_f64(secs)).map(|s| {
                    Box::new(s.with_clock(self.env.robot.clock.clone()).named(short)) as BoxedState
                })
            }
            StateKind::Sequence(list) | StateKind::Fallback(list) => {
                let mut children = Vec::new();
                for (i, spec) in list.iter().enumerate() {
                    let name = format!("{}_{}", i + 1, kind_label(spec));
                    children.push(self.child(&name, spec.loc.clone(), spec, path, scopes));
                }
                let children: Vec<Child> = children.into_iter().collect::<Option<_>>()?;
                if matches!(kind, StateKind::Sequence(_)) {
                    let mut b = Sequence::builder(short);
                    for c in children {
                        b = b.then_child(c);
                    }
                    b.build().map(|s| Box::new(s) as BoxedState)
                } else {
                    let mut b = Fallback::builder(short);
                    for c in children {
                        b = b.or_child(c);
                    }
                    b.build().map(|s| Box::new(s) as BoxedState)
                }
            }
            StateKind::Behavior(..) | StateKind::Machine(_) => return None,
        };
        self.kept(built, |me, e| me.locate_in_container(e, path, loc))
    }

    /// Makes the child `name` of the container at `path` (a body or a concurrent child),
    /// with its remapping.
    fn child(
        &mut self,
        name: &str,
        loc: Option<Loc>,
        spec: &StateSpec,
        path: &str,
        scopes: &Scopes<'_>,
    ) -> Option<Child> {
        let child_path = join_path(path, name);
        let loc = loc.or_else(|| self.locations.get(path).cloned())?;
        self.locations.insert(child_path.clone(), loc.clone());
        let mut inner: Vec<&NamedMap<Located<String>>> = vec![&spec.remap];
        inner.extend_from_slice(scopes);
        let state = self.state(spec, &child_path, &inner)?;
        self.check_remap(&Located::new(name.to_string(), loc), spec, state.as_ref());
        let mut child = Child::new(name, state);
        for (from, to) in spec.remap.iter() {
            child = child.remap(from.value.as_str(), to.value.as_str());
        }
        Some(child)
    }

    /// Maps a core build error of the container at `path` (written at `loc`) to the place
    /// in the file: the child it names when it names one, else the container.
    fn locate_in_container(&self, e: &BuildError, path: &str, loc: Loc) -> Diagnostic {
        let child = match e {
            BuildError::DuplicateState { state, .. }
            | BuildError::RemapUnknownKey { state, .. }
            | BuildError::UndeclaredOutcome { state, .. } => Some(state.as_str()),
            BuildError::ConcurrentKey { second, .. } => Some(second.as_str()),
            BuildError::KeyTypeMismatch(c) => c.second.split('/').next(),
            _ => None,
        };
        let at = child
            .and_then(|c| self.locations.get(&join_path(path, c)).cloned())
            .unwrap_or(loc);
        let message = match e {
            BuildError::KeyTypeMismatch(c) => key_type_message(c),
            BuildError::UndeclaredOutcome {
                state,
                outcome,
                declared,
                ..
            } => format!(
                "`{state}` has no outcome `{outcome}`, which the container relies on (its outcomes: {declared})"
            ),
            other => other.to_string(),
        };
        Diagnostic::new(at, message)
    }

    fn journal_wrap(&self, s: BoxedState, scopes: &Scopes<'_>) -> BoxedState {
        let Some(sink) = &self.journal else { return s };
        let keys: Vec<(String, String)> = s
            .output_keys()
            .iter()
            .map(|k| (k.name().to_string(), top_name(k.name(), scopes)))
            .filter(|(_, top)| self.journaled.contains(top))
            .collect();
        // Synced in the order of the file's `journal:` list, so that a key recording progress
        // (listed last) never reaches the disk before what it depends on.
        let mut keys = keys;
        keys.sort_by_key(|(_, top)| self.journaled.iter().position(|j| j == top));
        if keys.is_empty() {
            s
        } else {
            Box::new(Journaled::new(s, keys, sink.clone()))
        }
    }
}

/// The longest `timeout:` accepted (a day), so a typo cannot make a deadline that never comes.
const MAX_TIMEOUT_S: f64 = 86_400.0;

/// The item types `for_each` can iterate over, for the hint.
const LIST_ITEM_TYPES: &str = "String, u32, u64, i32, i64, usize, f64, bool";

/// The list type whose items are `item`. The core's dynamic [`ForEach`] needs the list key's
/// Rust type, which only a known item type gives.
fn list_type(item: &ValueType) -> Option<ValueType> {
    macro_rules! lists {
        ($($t:ty),*) => {
            $(if *item == ValueType::of::<$t>() {
                return Some(ValueType::of::<Vec<$t>>());
            })*
        };
    }
    lists!(String, u32, u64, i32, i64, usize, f64, bool);
    None
}

/// A readable name for an anonymous child of a sequence or fallback.
fn kind_label(spec: &StateSpec) -> String {
    match spec.kind() {
        Some(StateKind::Behavior(b, _)) => b.value.clone(),
        Some(StateKind::Machine(_)) => "machine".into(),
        Some(StateKind::Concurrence(_)) => "concurrence".into(),
        Some(StateKind::ForEach(_)) => "for_each".into(),
        Some(StateKind::Retry(_)) => "retry".into(),
        Some(StateKind::Timeout(_)) => "timeout".into(),
        Some(StateKind::Sequence(_)) => "sequence".into(),
        Some(StateKind::Fallback(_)) => "fallback".into(),
        None => "state".into(),
    }
}

#[cfg(test)]
#[path = "build_tests.rs"]
mod tests;
