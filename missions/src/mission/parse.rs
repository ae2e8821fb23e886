//! Step 1 of loading: YAML text → [`MissionFile`] (shape only: field names and value kinds),
//! with includes resolved. Every problem is collected, not only the first.

use std::collections::HashSet;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use crate::mission::diagnostic::{Diagnostic, Diagnostics, Loc, did_you_mean};
use crate::mission::format::{
    ConcurrenceSpec, FORMAT_VERSION, ForEachSpec, KIND_FIELDS, Located, MachineSpec, MissionFile,
    NamedMap, OutcomeRule, Params, RetrySpec, StateSpec, TimeoutSpec, Value,
};
use crate::mission::yaml::{self, Node, NodeKind};
use roomtour_core::input;

/// How deep includes may nest.
pub const MAX_INCLUDE_DEPTH: usize = 8;
/// How many files one mission may consist of.
pub const MAX_FILES: usize = 64;
/// Longest mission `name` or `description`, characters.
pub const MAX_TEXT_CHARS: usize = 1000;

const FILE_KEYS: &[&str] = &[
    "version",
    "name",
    "description",
    "userdata",
    "journal",
    "outcomes",
    "initial",
    "states",
];
const MACHINE_KEYS: &[&str] = &["outcomes", "initial", "states"];
const STATE_KEYS: &[&str] = &[
    "description",
    "behavior",
    "params",
    "machine",
    "concurrence",
    "for_each",
    "retry",
    "timeout",
    "sequence",
    "fallback",
    "include",
    "remap",
    "transitions",
];
const CONCURRENCE_KEYS: &[&str] = &["outcomes", "children", "outcome_map", "default_outcome"];
const RULE_KEYS: &[&str] = &["outcome", "all", "any"];
const FOR_EACH_KEYS: &[&str] = &["items", "item", "continue_on", "body"];
const RETRY_KEYS: &[&str] = &["attempts", "retry_on", "body"];
const TIMEOUT_KEYS: &[&str] = &["seconds", "body"];

/// The entry of a mapping whose key is `key`.
fn entry<'n>(entries: &'n [(Node, Node)], key: &str) -> Option<&'n (Node, Node)> {
    entries.iter().find(|(k, _)| k.as_str() == Some(key))
}

/// Reads and parses the mission file at `path`, with its includes (which must lie inside
/// the mission's directory tree).
pub fn load_file(path: &Path) -> Result<MissionFile, Diagnostics> {
    load_file_with(path, &[])
}

/// [`load_file`] where includes may also lie inside the directories `include_path`
/// (`--include-path DIR`).
pub fn load_file_with(path: &Path, include_path: &[PathBuf]) -> Result<MissionFile, Diagnostics> {
    let mut diags = Diagnostics::default();
    let mut roots: Vec<PathBuf> = include_path.iter().map(|d| normalize(d)).collect();
    if let Some(dir) = normalize(path).parent() {
        roots.insert(0, dir.to_path_buf());
    }
    let mut ctx = Context {
        diags: &mut diags,
        stack: Vec::new(),
        files: 0,
        roots,
    };
    let file = ctx.load(path, None);
    diags.sort();
    match file {
        Some(f) if diags.is_empty() => Ok(f),
        _ => Err(diags),
    }
}

/// Parses mission text that did not come from a file (includes resolve against `base_dir`).
pub fn load_str(text: &str, name: &str, base_dir: &Path) -> Result<MissionFile, Diagnostics> {
    let mut diags = Diagnostics::default();
    let mut ctx = Context {
        diags: &mut diags,
        stack: vec![base_dir.join(name)],
        files: 1,
        roots: vec![normalize(base_dir)],
    };
    let file_name: Arc<str> = name.into();
    let file = match yaml::parse(text, &file_name) {
        Ok(node) => {
            let mut f = ctx.mission(&node);
            if let Some(f) = &mut f {
                ctx.resolve_includes_in_states(&mut f.states, base_dir, &mut f.userdata);
            }
            f
        }
        Err(d) => {
            ctx.diags.push(d);
            None
        }
    };
    diags.sort();
    match file {
        Some(f) if diags.is_empty() => Ok(f),
        _ => Err(diags),
    }
}

struct Context<'d> {
    diags: &'d mut Diagnostics,
    /// Canonical paths of the files being loaded (include cycle detection).
    stack: Vec<PathBuf>,
    files: usize,
    /// Directories includes may resolve into (absolute, without `.` or `..`): the
    /// mission's own, then `--include-path`.
    roots: Vec<PathBuf>,
}

impl Context<'_> {
    fn err(&mut self, loc: &Loc, msg: impl Into<String>) {
        self.diags.push(Diagnostic::new(loc.clone(), msg));
    }

    fn err_hint(&mut self, loc: &Loc, msg: impl Into<String>, hint: impl Into<String>) {
        self.diags
            .push(Diagnostic::new(loc.clone(), msg).with_hint(hint));
    }

    /// Loads one file; `from` is the include that asked for it.
    fn load(&mut self, path: &Path, from: Option<&Loc>) -> Option<MissionFile> {
        let shown: Arc<str> = path.display().to_string().into();
        let at = from
            .cloned()
            .unwrap_or_else(|| Loc::file_start(shown.clone()));
        self.files += 1;
        if self.files > MAX_FILES {
            self.err(
                &at,
                format!("a mission may consist of at most {MAX_FILES} files"),
            );
            return None;
        }
        let what = if from.is_some() {
            "an included mission file"
        } else {
            "a mission file"
        };
        let text = match input::read_text(path, yaml::MAX_FILE_BYTES, what) {
            Ok(t) => t,
            Err(input::ReadError::TooBig { bytes, .. }) => {
                let mut d = yaml::too_big(&shown, bytes);
                if let Some(f) = from {
                    d.loc = f.clone();
                }
                self.diags.push(d);
                return None;
            }
            Err(input::ReadError::Io { source, .. }) => {
                let shown = if from.is_some() {
                    "included file"
                } else {
                    "mission file"
                };
                self.err(
                    &at,
                    format!("cannot read {shown} {}: {source}", path.display()),
                );
                return None;
            }
            Err(e) => {
                self.err(&at, e.to_string());
                return None;
            }
        };
        let node = match yaml::parse(&text, &shown) {
            Ok(n) => n,
            Err(d) => {
                self.diags.push(d);
                return None;
            }
        };
        if !looks_like_mission(&node) {
            // Say so once, quoting nothing: the file may be anything (even a secret).
            self.err_hint(
                &at,
                format!("{} is not a mission file", path.display()),
                "a mission file is a YAML mapping with `version`, `outcomes`, `initial` and `states`",
            );
            return None;
        }
        let canonical = path.canonicalize().unwrap_or_else(|_| path.to_path_buf());
        self.stack.push(canonical);
        let mut file = self.mission(&node);
        if let Some(f) = &mut file {
            let dir = path.parent().unwrap_or(Path::new(".")).to_path_buf();
            self.resolve_includes_in_states(&mut f.states, &dir, &mut f.userdata);
        }
        self.stack.pop();
        file
    }

    fn resolve_includes_in_states(
        &mut self,
        states: &mut NamedMap<StateSpec>,
        dir: &Path,
        userdata: &mut NamedMap<Value>,
    ) {
        for (_, s) in states.0.iter_mut() {
            self.resolve_includes(s, dir, userdata);
        }
    }

    /// Replaces every `include:` below `state` by the machine of the included file.
    fn resolve_includes(
        &mut self,
        state: &mut StateSpec,
        dir: &Path,
        userdata: &mut NamedMap<Value>,
    ) {
        if let Some(inc) = state.include.clone() {
            if self.stack.len() > MAX_INCLUDE_DEPTH {
                self.err(
                    &inc.loc,
                    format!("includes nest deeper than {MAX_INCLUDE_DEPTH} files"),
                );
                return;
            }
            let path = dir.join(&inc.value);
            // Judged on the path as written (`..` and absolute paths cannot leave the tree);
            // a symlink inside the tree is followed: whoever owns the tree put it there.
            if !self.roots.iter().any(|r| normalize(&path).starts_with(r)) {
                let dirs: Vec<String> =
                    self.roots.iter().map(|r| r.display().to_string()).collect();
                self.err_hint(
                    &inc.loc,
                    format!(
                        "include `{}` lies outside the mission's directory",
                        input::excerpt(&inc.value)
                    ),
                    format!(
                        "includes resolve inside {} only; add a directory with `--include-path DIR`",
                        dirs.join(", ")
                    ),
                );
                return;
            }
            let canonical = path.canonicalize().unwrap_or_else(|_| path.clone());
            if self.stack.contains(&canonical) {
                self.err_hint(
                    &inc.loc,
                    format!("{} includes itself (include cycle)", inc.value),
                    "a file may not include itself, directly or through other files",
                );
                return;
            }
            if let Some(f) = self.load(&path, Some(&inc.loc)) {
                // The included file's initial userdata fills keys the including file leaves out.
                for (k, v) in f.userdata.0 {
                    if userdata.get(&k.value).is_none() {
                        userdata.0.push((k, v));
                    }
                }
                state.machine = Some(MachineSpec {
                    outcomes: f.outcomes,
                    initial: f.initial,
                    states: f.states,
                });
            }
            return;
        }
        if let Some(m) = &mut state.machine {
            self.resolve_includes_in_states(&mut m.states, dir, userdata);
        }
        if let Some(c) = &mut state.concurrence {
            self.resolve_includes_in_states(&mut c.children, dir, userdata);
        }
        for body in [
            state.for_each.as_mut().map(|f| &mut *f.body),
            state.retry.as_mut().map(|r| &mut *r.body),
            state.timeout.as_mut().map(|t| &mut *t.body),
        ]
        .into_iter()
        .flatten()
        {
            self.resolve_includes(body, dir, userdata);
        }
        for list in [state.sequence.as_mut(), state.fallback.as_mut()]
            .into_iter()
            .flatten()
        {
            for s in list {
                self.resolve_includes(s, dir, userdata);
            }
        }
    }

    // ---- shapes ----

    fn map<'n>(&mut self, node: &'n Node, what: &str) -> Option<&'n [(Node, Node)]> {
        match &node.kind {
            NodeKind::Map(m) => Some(m),
            other => {
                self.err(
                    &node.loc,
                    format!("{what} must be a mapping, found {}", other.describe()),
                );
                None
            }
        }
    }

    /// Reports keys that are not in `allowed` (and non-string keys).
    fn check_keys(&mut self, entries: &[(Node, Node)], allowed: &[&str], what: &str) {
        for (k, _) in entries {
            match k.as_str() {
                Some(name) if allowed.contains(&name) => {}
                Some(name) => {
                    let msg = format!("unknown field `{}` in {what}", input::excerpt(name));
                    match did_you_mean(name, allowed.iter().copied()) {
                        Some(s) => self.err_hint(&k.loc, msg, format!("did you mean `{s}`?")),
                        None => self.err_hint(
                            &k.loc,
                            msg,
                            format!("expected one of: {}", allowed.join(", ")),
                        ),
                    }
                }
                None => self.err(&k.loc, format!("keys in {what} must be strings")),
            }
        }
    }

    fn string(&mut self, node: &Node, what: &str) -> Option<Located<String>> {
        match &node.kind {
            NodeKind::Str(s) if !s.is_empty() => Some(Located::new(s.clone(), node.loc.clone())),
            NodeKind::Str(_) => {
                self.err(&node.loc, format!("{what} must not be empty"));
                None
            }
            other => {
                self.err(
                    &node.loc,
                    format!("{what} must be a string, found {}", other.describe()),
                );
                None
            }
        }
    }

    /// Free text shown on terminals and in graph output (`name`, `description`): a string
    /// without control characters (NUL, ESC, newlines), at most [`MAX_TEXT_CHARS`].
    fn text(&mut self, node: &Node, what: &str) -> Option<Located<String>> {
        let s = self.string(node, what)?;
        if let Some(c) = input::control_char(&s.value) {
            self.err_hint(
                &s.loc,
                format!(
                    "{what} \"{}\" holds the control character {}",
                    input::excerpt(&s.value),
                    c.escape_default()
                ),
                "names and descriptions are one line of printable text",
            );
            return None;
        }
        if s.value.chars().count() > MAX_TEXT_CHARS {
            self.err(
                &s.loc,
                format!("{what} is longer than {MAX_TEXT_CHARS} characters"),
            );
            return None;
        }
        Some(s)
    }

    /// A name used as a state, outcome or key: letters, digits, `_`, `-`, `.`.
    fn name(&mut self, node: &Node, what: &str) -> Option<Located<String>> {
        let s = self.string(node, what)?;
        if s.value.len() > 128
            || !s
                .value
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'))
        {
            self.err_hint(
                &s.loc,
                format!("{what} `{}` is not a valid name", input::excerpt(&s.value)),
                "names use letters, digits, `_`, `-` and `.` (at most 128 characters)",
            );
            return None;
        }
        Some(s)
    }

    fn names(&mut self, node: &Node, what: &str) -> Option<Vec<Located<String>>> {
        match &node.kind {
            NodeKind::Seq(items) => {
                let mut seen = HashSet::new();
                let mut out = Vec::new();
                for n in items {
                    if let Some(s) = self.name(n, what) {
                        if !seen.insert(s.value.clone()) {
                            self.err(&s.loc, format!("{what} `{}` is listed twice", s.value));
                        } else {
                            out.push(s);
                        }
                    }
                }
                Some(out)
            }
            other => {
                self.err(
                    &node.loc,
                    format!("expected a list of {what}s, found {}", other.describe()),
                );
                None
            }
        }
    }

    /// A mapping of names to names (transitions, remap, outcome rules).
    fn name_map(
        &mut self,
        node: &Node,
        key_what: &str,
        value_what: &str,
    ) -> NamedMap<Located<String>> {
        let mut out = NamedMap::default();
        let Some(entries) = self.map(node, &format!("the {key_what} mapping")) else {
            return out;
        };
        for (k, v) in entries {
            if let (Some(k), Some(v)) = (self.name(k, key_what), self.name(v, value_what)) {
                out.0.push((k, v));
            }
        }
        out
    }

    fn u32_field(&mut self, node: &Node, what: &str) -> Option<Located<u32>> {
        match node.kind {
            NodeKind::Int(i) if i >= 0 && i <= i64::from(u32::MAX) => {
                Some(Located::new(i as u32, node.loc.clone()))
            }
            ref other => {
                self.err(
                    &node.loc,
                    format!(
                        "{what} must be a non-negative integer, found {}",
                        describe_value(other)
                    ),
                );
                None
            }
        }
    }

    fn f64_field(&mut self, node: &Node, what: &str) -> Option<Located<f64>> {
        let v = match node.kind {
            NodeKind::Int(i) => i as f64,
            NodeKind::Float(f) => f,
            ref other => {
                self.err(
                    &node.loc,
                    format!("{what} must be a number, found {}", describe_value(other)),
                );
                return None;
            }
        };
        Some(Located::new(v, node.loc.clone()))
    }

    fn required<'n>(
        &mut self,
        entries: &'n [(Node, Node)],
        at: &Loc,
        key: &str,
        what: &str,
    ) -> Option<&'n Node> {
        let found = entry(entries, key).map(|(_, v)| v);
        if found.is_none() {
            self.err(at, format!("{what} has no `{key}`"));
        }
        found
    }

    // ---- the format ----

    fn mission(&mut self, node: &Node) -> Option<MissionFile> {
        let entries = self.map(node, "a mission file")?;
        self.check_keys(entries, FILE_KEYS, "the mission file");
        let version = match self.required(entries, &node.loc, "version", "the mission file") {
            Some(v) => self.u32_field(v, "`version`"),
            None => None,
        };
        if let Some(v) = &version
            && v.value != FORMAT_VERSION
        {
            self.err_hint(
                &v.loc,
                format!("unsupported format version {}", v.value),
                format!("this roomtour reads version {FORMAT_VERSION}"),
            );
        }
        let get = |k: &str| {
            entries
                .iter()
                .find(|(key, _)| key.as_str() == Some(k))
                .map(|(_, v)| v)
        };
        let name = get("name")
            .and_then(|n| self.text(n, "`name`"))
            .map(|s| s.value);
        let description = get("description")
            .and_then(|n| self.text(n, "`description`"))
            .map(|s| s.value);
        let mut userdata = NamedMap::default();
        if let Some(u) = get("userdata")
            && let Some(ue) = self.map(u, "`userdata`")
        {
            for (k, v) in ue {
                if let Some(k) = self.name(k, "a userdata key") {
                    userdata.0.push((k, Value(v.clone())));
                }
            }
        }
        let journal = get("journal")
            .and_then(|n| self.names(n, "journaled key"))
            .unwrap_or_default();
        let machine = self.machine_body(entries, &node.loc, "the mission file")?;
        Some(MissionFile {
            version: version.unwrap_or_else(|| Located::new(FORMAT_VERSION, node.loc.clone())),
            name,
            description,
            userdata,
            journal,
            outcomes: machine.outcomes,
            initial: machine.initial,
            states: machine.states,
        })
    }

    fn machine(&mut self, node: &Node) -> Option<MachineSpec> {
        let entries = self.map(node, "`machine`")?;
        self.check_keys(entries, MACHINE_KEYS, "a machine");
        self.machine_body(entries, &node.loc, "the machine")
    }

    fn machine_body(
        &mut self,
        entries: &[(Node, Node)],
        at: &Loc,
        what: &str,
    ) -> Option<MachineSpec> {
        let outcomes = self
            .required(entries, at, "outcomes", what)
            .and_then(|n| self.names(n, "outcome"));
        let initial = self
            .required(entries, at, "initial", what)
            .and_then(|n| self.name(n, "`initial`"));
        let states = self
            .required(entries, at, "states", what)
            .map(|n| self.states(n, "`states`"));
        if let Some(o) = &outcomes
            && o.is_empty()
            && let Some(n) = entry(entries, "outcomes")
        {
            self.err(&n.1.loc, "a machine needs at least one outcome");
        }
        Some(MachineSpec {
            outcomes: outcomes?,
            initial: initial?,
            states: states?,
        })
    }

    fn states(&mut self, node: &Node, what: &str) -> NamedMap<StateSpec> {
        let mut out = NamedMap::default();
        let Some(entries) = self.map(node, what) else {
            return out;
        };
        if entries.is_empty() {
            self.err(&node.loc, format!("{what} must name at least one state"));
        }
        for (k, v) in entries {
            let name = self.name(k, "a state name");
            let state = self.state(v);
            if let (Some(n), Some(s)) = (name, state) {
                out.0.push((n, s));
            }
        }
        out
    }

    fn state_list(&mut self, node: &Node, what: &str) -> Option<Vec<StateSpec>> {
        match &node.kind {
            NodeKind::Seq(items) if !items.is_empty() => {
                Some(items.iter().filter_map(|n| self.state(n)).collect())
            }
            NodeKind::Seq(_) => {
                self.err(&node.loc, format!("{what} needs at least one child"));
                None
            }
            other => {
                self.err(
                    &node.loc,
                    format!(
                        "{what} must be a list of states, found {}",
                        other.describe()
                    ),
                );
                None
            }
        }
    }

    fn state(&mut self, node: &Node) -> Option<StateSpec> {
        let entries = self.map(node, "a state")?;
        self.check_keys(entries, STATE_KEYS, "a state");
        let mut s = StateSpec::empty(node.loc.clone());
        let kinds: Vec<&Node> = entries
            .iter()
            .filter(|(k, _)| k.as_str().is_some_and(|k| KIND_FIELDS.contains(&k)))
            .map(|(k, _)| k)
            .collect();
        match kinds.as_slice() {
            [] => {
                self.err_hint(
                    &node.loc,
                    "the state does not say what it is",
                    format!("give exactly one of: {}", KIND_FIELDS.join(", ")),
                );
                return None;
            }
            [_] => {}
            [_, second, ..] => {
                self.err_hint(
                    &second.loc,
                    format!(
                        "a state has exactly one kind, but this one has {}",
                        kinds
                            .iter()
                            .map(|k| format!("`{}`", k.key_text()))
                            .collect::<Vec<_>>()
                            .join(" and ")
                    ),
                    "put the others into a nested `machine` or `sequence`",
                );
                return None;
            }
        }
        let mut ok = true;
        for (k, v) in entries {
            let Some(key) = k.as_str() else { continue };
            match key {
                "description" => s.description = self.text(v, "`description`").map(|d| d.value),
                "behavior" => {
                    s.behavior = self.string(v, "`behavior`");
                    ok &= s.behavior.is_some();
                }
                "params" => {
                    if matches!(v.kind, NodeKind::Map(_) | NodeKind::Null) {
                        s.params = Some(Located::new(Params(v.clone()), v.loc.clone()));
                    } else {
                        self.err(
                            &v.loc,
                            format!("`params` must be a mapping, found {}", v.kind.describe()),
                        );
                    }
                }
                "machine" => {
                    s.machine = self.machine(v);
                    ok &= s.machine.is_some();
                }
                "concurrence" => {
                    s.concurrence = self.concurrence(v);
                    ok &= s.concurrence.is_some();
                }
                "for_each" => {
                    s.for_each = self.for_each(v);
                    ok &= s.for_each.is_some();
                }
                "retry" => {
                    s.retry = self.retry(v);
                    ok &= s.retry.is_some();
                }
                "timeout" => {
                    s.timeout = self.timeout(v);
                    ok &= s.timeout.is_some();
                }
                "sequence" => {
                    s.sequence = self.state_list(v, "`sequence`");
                    ok &= s.sequence.is_some();
                }
                "fallback" => {
                    s.fallback = self.state_list(v, "`fallback`");
                    ok &= s.fallback.is_some();
                }
                "include" => {
                    s.include = self.string(v, "`include`");
                    ok &= s.include.is_some();
                }
                "remap" => s.remap = self.name_map(v, "key", "key"),
                "transitions" => s.transitions = self.name_map(v, "outcome", "transition target"),
                _ => {}
            }
        }
        if s.params.is_some() && s.behavior.is_none() {
            let at = entry(entries, "params")
                .map(|(k, _)| k.loc.clone())
                .unwrap_or(node.loc.clone());
            self.err_hint(
                &at,
                "`params` belongs to a behaviour",
                "only states with `behavior:` take `params`",
            );
        }
        ok.then_some(s)
    }

    fn concurrence(&mut self, node: &Node) -> Option<ConcurrenceSpec> {
        let entries = self.map(node, "`concurrence`")?;
        self.check_keys(entries, CONCURRENCE_KEYS, "a concurrence");
        let what = "the concurrence";
        let outcomes = self
            .required(entries, &node.loc, "outcomes", what)
            .and_then(|n| self.names(n, "outcome"));
        let children = self
            .required(entries, &node.loc, "children", what)
            .map(|n| self.states(n, "`children`"));
        let default_outcome = self
            .required(entries, &node.loc, "default_outcome", what)
            .and_then(|n| self.name(n, "`default_outcome`"));
        let mut rules = Vec::new();
        if let Some(m) = self.required(entries, &node.loc, "outcome_map", what) {
            match &m.kind {
                NodeKind::Seq(items) => {
                    for r in items {
                        if let Some(rule) = self.rule(r) {
                            rules.push(rule);
                        }
                    }
                }
                other => self.err(
                    &m.loc,
                    format!(
                        "`outcome_map` must be a list of rules, found {}",
                        other.describe()
                    ),
                ),
            }
        }
        Some(ConcurrenceSpec {
            outcomes: outcomes?,
            children: children?,
            outcome_map: rules,
            default_outcome: default_outcome?,
        })
    }

    fn rule(&mut self, node: &Node) -> Option<OutcomeRule> {
        let entries = self.map(node, "an outcome rule")?;
        self.check_keys(entries, RULE_KEYS, "an outcome rule");
        let outcome = self
            .required(entries, &node.loc, "outcome", "the rule")
            .and_then(|n| self.name(n, "`outcome`"));
        let get = |k: &str| {
            entries
                .iter()
                .find(|(key, _)| key.as_str() == Some(k))
                .map(|(_, v)| v)
        };
        let all = get("all").map(|n| self.name_map(n, "child", "outcome"));
        let any = get("any").map(|n| self.name_map(n, "child", "outcome"));
        if all.is_some() == any.is_some() {
            self.err_hint(
                &node.loc,
                "a rule needs exactly one of `all` and `any`",
                "all: {CHILD: outcome, …} or any: {CHILD: outcome, …}",
            );
            return None;
        }
        Some(OutcomeRule {
            outcome: outcome?,
            all,
            any,
        })
    }

    fn body(&mut self, entries: &[(Node, Node)], at: &Loc, what: &str) -> Option<Box<StateSpec>> {
        let b = self.required(entries, at, "body", what)?;
        self.state(b).map(Box::new)
    }

    fn for_each(&mut self, node: &Node) -> Option<ForEachSpec> {
        let entries = self.map(node, "`for_each`")?;
        self.check_keys(entries, FOR_EACH_KEYS, "a for_each");
        let what = "the for_each";
        let items = self
            .required(entries, &node.loc, "items", what)
            .and_then(|n| self.name(n, "`items`"));
        let item = self
            .required(entries, &node.loc, "item", what)
            .and_then(|n| self.name(n, "`item`"));
        let continue_on = entry(entries, "continue_on").and_then(|(_, v)| self.names(v, "outcome"));
        let body = self.body(entries, &node.loc, what);
        Some(ForEachSpec {
            items: items?,
            item: item?,
            continue_on,
            body: body?,
        })
    }

    fn retry(&mut self, node: &Node) -> Option<RetrySpec> {
        let entries = self.map(node, "`retry`")?;
        self.check_keys(entries, RETRY_KEYS, "a retry");
        let what = "the retry";
        let attempts = self
            .required(entries, &node.loc, "attempts", what)
            .and_then(|n| self.u32_field(n, "`attempts`"));
        if let Some(a) = &attempts
            && a.value == 0
        {
            self.err(&a.loc, "`attempts` must be at least 1");
        }
        let retry_on = entry(entries, "retry_on").and_then(|(_, v)| self.names(v, "outcome"));
        let body = self.body(entries, &node.loc, what);
        Some(RetrySpec {
            attempts: attempts?,
            retry_on,
            body: body?,
        })
    }

    fn timeout(&mut self, node: &Node) -> Option<TimeoutSpec> {
        let entries = self.map(node, "`timeout`")?;
        self.check_keys(entries, TIMEOUT_KEYS, "a timeout");
        let what = "the timeout";
        let seconds = self
            .required(entries, &node.loc, "seconds", what)
            .and_then(|n| self.f64_field(n, "`seconds`"));
        if let Some(s) = &seconds
            && !(s.value.is_finite() && s.value > 0.0)
        {
            self.err(&s.loc, "`seconds` must be a positive number");
        }
        let body = self.body(entries, &node.loc, what);
        Some(TimeoutSpec {
            seconds: seconds?,
            body: body?,
        })
    }
}

fn describe_value(kind: &NodeKind) -> String {
    match kind {
        NodeKind::Int(i) => format!("{i}"),
        NodeKind::Float(f) => format!("{f}"),
        NodeKind::Str(s) => format!("\"{}\"", input::excerpt(s)),
        other => other.describe().to_string(),
    }
}

/// `path` made absolute (against the current directory) with `.` and `..` resolved by
/// name, without touching the file system.
fn normalize(path: &Path) -> PathBuf {
    use std::path::Component;
    let absolute = if path.is_absolute() {
        path.to_path_buf()
    } else {
        std::env::current_dir()
            .unwrap_or_else(|_| PathBuf::from("/"))
            .join(path)
    };
    let mut out = PathBuf::new();
    for c in absolute.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir => {
                out.pop();
            }
            other => out.push(other),
        }
    }
    out
}

/// Whether a parsed mapping has at least one of the mission file's fields, before anything
/// from it (its keys) is quoted in an error. Other shapes are refused by the shape checks,
/// which quote nothing.
fn looks_like_mission(node: &Node) -> bool {
    node.as_map().is_none_or(|entries| {
        entries
            .iter()
            .any(|(k, _)| k.as_str().is_some_and(|k| FILE_KEYS.contains(&k)))
    })
}
