//! The static structure of a machine: a serialisable tree of containers and states with their
//! outcomes, transitions and keys. Viewers consume it as JSON; [`to_dot`] and [`to_mermaid`]
//! draw it.

use std::fmt::Write as _;

use crate::userdata::KeySpec;

/// One state or container in the structure tree.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct StructureNode {
    /// The name its container gives it (the root: the machine's name).
    pub name: String,
    /// What it is: `StateMachine`, `Concurrence`, ..., or the leaf's type name.
    pub kind: String,
    /// Its declared outcomes.
    pub outcomes: Vec<String>,
    /// Keys it reads (in its own names).
    pub input_keys: Vec<KeyInfo>,
    /// Keys it writes (in its own names).
    pub output_keys: Vec<KeyInfo>,
    /// Its key remapping in its container: (its name, the container's name).
    #[cfg_attr(
        feature = "serde",
        serde(default, skip_serializing_if = "Vec::is_empty")
    )]
    pub remapping: Vec<(String, String)>,
    /// For containers: the child that runs first.
    #[cfg_attr(
        feature = "serde",
        serde(default, skip_serializing_if = "Option::is_none")
    )]
    pub initial: Option<String>,
    /// For containers: the children.
    #[cfg_attr(
        feature = "serde",
        serde(default, skip_serializing_if = "Vec::is_empty")
    )]
    pub children: Vec<StructureNode>,
    /// For containers: edges from a child's outcome to a sibling or to one of the container's
    /// outcomes.
    #[cfg_attr(
        feature = "serde",
        serde(default, skip_serializing_if = "Vec::is_empty")
    )]
    pub transitions: Vec<TransitionInfo>,
    /// Container-specific settings in words (e.g. `attempts: 3`, outcome-map rules).
    #[cfg_attr(
        feature = "serde",
        serde(default, skip_serializing_if = "Vec::is_empty")
    )]
    pub notes: Vec<String>,
}

impl StructureNode {
    /// A leaf node.
    pub fn leaf(
        name: &str,
        kind: &str,
        outcomes: &[crate::Outcome],
        input_keys: &[KeySpec],
        output_keys: &[KeySpec],
    ) -> Self {
        StructureNode {
            name: name.to_string(),
            kind: kind.to_string(),
            outcomes: outcomes.iter().map(|o| o.to_string()).collect(),
            input_keys: input_keys.iter().map(KeyInfo::from).collect(),
            output_keys: output_keys.iter().map(KeyInfo::from).collect(),
            remapping: Vec::new(),
            initial: None,
            children: Vec::new(),
            transitions: Vec::new(),
            notes: Vec::new(),
        }
    }

    /// Adds the transition of child `from` on its `outcome` to `to`: a sibling, or one of this
    /// container's outcomes when `to_outcome`.
    pub fn add_transition(&mut self, from: &str, outcome: &str, to: &str, to_outcome: bool) {
        self.transitions.push(TransitionInfo {
            from: from.to_string(),
            outcome: outcome.to_string(),
            to: to.to_string(),
            to_outcome,
        });
    }

    /// Whether this node has children.
    pub fn is_container(&self) -> bool {
        !self.children.is_empty()
    }

    /// The descendant at `path` (names separated by `/`, relative to this node).
    pub fn find(&self, path: &str) -> Option<&StructureNode> {
        let mut node = self;
        for part in path.split('/').filter(|p| !p.is_empty()) {
            node = node.children.iter().find(|c| c.name == part)?;
        }
        Some(node)
    }
}

/// A key as shown in the structure.
#[derive(Debug, Clone, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct KeyInfo {
    /// The key name.
    pub name: String,
    /// The Rust type name.
    pub type_name: String,
}

impl From<&KeySpec> for KeyInfo {
    fn from(spec: &KeySpec) -> Self {
        KeyInfo {
            name: spec.name().to_string(),
            type_name: spec.value_type().name().to_string(),
        }
    }
}

/// An edge of a container.
#[derive(Debug, Clone, PartialEq, Eq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct TransitionInfo {
    /// The child.
    pub from: String,
    /// The child's outcome.
    pub outcome: String,
    /// A sibling's name, or one of the container's outcomes.
    pub to: String,
    /// Whether `to` is an outcome of the container (not a sibling).
    pub to_outcome: bool,
}

/// What tests exercised, for drawing coverage: both take full paths (`ROOT/A/B`).
pub struct Exercised<'a> {
    /// Whether the transition from the child at this path on this outcome was taken.
    pub taken: &'a dyn Fn(&str, &str) -> bool,
    /// Whether the state at this path was entered.
    pub entered: &'a dyn Fn(&str) -> bool,
}

/// What a drawing of the structure needs on its way down: where it writes, and what tests
/// exercised (`None`: draw everything as exercised).
struct Drawing<'a> {
    out: String,
    exercised: Option<&'a Exercised<'a>>,
}

impl Drawing<'_> {
    /// Whether the state at `path` is drawn as never entered.
    fn unentered(&self, path: &str) -> bool {
        self.exercised.is_some_and(|e| !(e.entered)(path))
    }

    /// Whether the transition from the child at `from` on `outcome` is drawn as never taken.
    fn untaken(&self, from: &str, outcome: &str) -> bool {
        self.exercised.is_some_and(|e| !(e.taken)(from, outcome))
    }
}

/// Graphviz DOT for the structure (containers drawn as nested clusters).
pub fn to_dot(root: &StructureNode) -> String {
    dot_with(root, None)
}

/// [`to_dot`] with what tests never exercised dashed and grey: transitions never taken,
/// states never entered.
pub fn to_dot_exercised(root: &StructureNode, exercised: &Exercised<'_>) -> String {
    dot_with(root, Some(exercised))
}

fn dot_with(root: &StructureNode, exercised: Option<&Exercised<'_>>) -> String {
    let out =
        String::from("digraph roomtour {\n  compound=true;\n  node [shape=box, style=rounded];\n");
    let mut d = Drawing { out, exercised };
    d.dot_node(root, "", 1);
    d.out.push_str("}\n");
    d.out
}

/// The DOT attributes that mark what was never exercised.
const DOT_UNEXERCISED: &str = ", style=dashed, color=gray50, fontcolor=gray40";

fn dot_id(path: &str) -> String {
    format!("\"{}\"", path.replace('"', "'"))
}

impl Drawing<'_> {
    /// Draws `node` (below `parent`, at `depth`) as DOT.
    fn dot_node(&mut self, node: &StructureNode, parent: &str, depth: usize) {
        let path = join(parent, &node.name);
        let pad = "  ".repeat(depth);
        if !node.is_container() {
            let style = match self.unentered(&path) {
                true => ", style=\"rounded,dashed\", color=gray50",
                false => "",
            };
            let _ = writeln!(
                self.out,
                "{pad}{} [label={}{style}];",
                dot_id(&path),
                dot_id(&node.name)
            );
            return;
        }
        let _ = writeln!(
            self.out,
            "{pad}subgraph {} {{",
            dot_id(&format!("cluster_{path}"))
        );
        let _ = writeln!(
            self.out,
            "{pad}  label={};",
            dot_id(&format!("{} ({})", node.name, node.kind))
        );
        for outcome in &node.outcomes {
            let _ = writeln!(
                self.out,
                "{pad}  {} [label={}, shape=doublecircle];",
                dot_id(&format!("{path}:{outcome}")),
                dot_id(outcome)
            );
        }
        for child in &node.children {
            self.dot_node(child, &path, depth + 1);
        }
        for t in &node.transitions {
            let from = dot_anchor(node, &path, &t.from);
            let to = if t.to_outcome {
                dot_id(&format!("{path}:{}", t.to))
            } else {
                dot_anchor(node, &path, &t.to)
            };
            let style = match self.untaken(&join(&path, &t.from), &t.outcome) {
                true => DOT_UNEXERCISED,
                false => "",
            };
            let _ = writeln!(
                self.out,
                "{pad}  {from} -> {to} [label={}{style}];",
                dot_id(&t.outcome)
            );
        }
        let _ = writeln!(self.out, "{pad}}}");
    }
}

/// The node an edge attaches to: a leaf itself, or a container's first outcome node.
fn dot_anchor(container: &StructureNode, path: &str, child: &str) -> String {
    let child_path = join(path, child);
    match container.children.iter().find(|c| c.name == child) {
        Some(c) if c.is_container() => match c.outcomes.first() {
            Some(o) => dot_id(&format!("{child_path}:{o}")),
            None => dot_id(&child_path),
        },
        _ => dot_id(&child_path),
    }
}

/// Mermaid `stateDiagram-v2` for the structure (containers drawn as composite states).
pub fn to_mermaid(root: &StructureNode) -> String {
    mermaid_with(root, None)
}

/// [`to_mermaid`] with what tests never exercised marked: Mermaid's state diagrams have no
/// dashed arrows, so never-taken transitions are labelled `(never taken)`, and states never
/// entered get the dashed class `unexercised`.
pub fn to_mermaid_exercised(root: &StructureNode, exercised: &Exercised<'_>) -> String {
    let mut out = mermaid_with(root, Some(exercised));
    out.push_str("    classDef unexercised stroke-dasharray: 5 5, color: gray\n");
    out
}

fn mermaid_with(root: &StructureNode, exercised: Option<&Exercised<'_>>) -> String {
    let out = String::from("stateDiagram-v2\n");
    let mut d = Drawing { out, exercised };
    d.mermaid_node(root, "", 1);
    d.out
}

fn mermaid_id(path: &str) -> String {
    path.chars()
        .map(|c| if c.is_ascii_alphanumeric() { c } else { '_' })
        .collect()
}

impl Drawing<'_> {
    /// Draws `node` (below `parent`, at `depth`) as Mermaid.
    fn mermaid_node(&mut self, node: &StructureNode, parent: &str, depth: usize) {
        let path = join(parent, &node.name);
        let id = mermaid_id(&path);
        let pad = "    ".repeat(depth);
        if !node.is_container() {
            let _ = writeln!(self.out, "{pad}state \"{}\" as {id}", node.name);
            if self.unentered(&path) {
                let _ = writeln!(self.out, "{pad}class {id} unexercised");
            }
            return;
        }
        let _ = writeln!(
            self.out,
            "{pad}state \"{} ({})\" as {id} {{",
            node.name, node.kind
        );
        for child in &node.children {
            self.mermaid_node(child, &path, depth + 1);
        }
        for outcome in &node.outcomes {
            let _ = writeln!(
                self.out,
                "{pad}    state \"{outcome}\" as {}",
                mermaid_id(&format!("{path}__out__{outcome}"))
            );
        }
        if let Some(initial) = &node.initial {
            let _ = writeln!(
                self.out,
                "{pad}    [*] --> {}",
                mermaid_id(&join(&path, initial))
            );
        }
        for t in &node.transitions {
            let to = if t.to_outcome {
                mermaid_id(&format!("{path}__out__{}", t.to))
            } else {
                mermaid_id(&join(&path, &t.to))
            };
            let note = match self.untaken(&join(&path, &t.from), &t.outcome) {
                true => " (never taken)",
                false => "",
            };
            let _ = writeln!(
                self.out,
                "{pad}    {} --> {to} : {}{note}",
                mermaid_id(&join(&path, &t.from)),
                t.outcome
            );
        }
        let _ = writeln!(self.out, "{pad}}}");
    }
}

fn join(parent: &str, name: &str) -> String {
    if parent.is_empty() {
        name.to_string()
    } else {
        format!("{parent}/{name}")
    }
}
