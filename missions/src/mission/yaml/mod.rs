//! A located YAML tree: every node keeps the file, line and column it came from, so that every
//! later check (unknown behaviour, bad parameter, missing state…) can point at the right place.
//!
//! Parsing goes through serde-saphyr with tight budgets, so hostile input (alias bombs, deep
//! nesting, huge files, millions of nodes) is refused with a located error before it can use
//! much memory or stack.

mod de;

pub use de::{NodeDeserializer, NodeError};

use std::fmt;
use std::sync::Arc;

use serde::de::{self as serde_de, Deserialize, Deserializer, MapAccess, SeqAccess, Visitor};
use serde_saphyr::Spanned;

use crate::mission::diagnostic::{Diagnostic, Loc};

/// Largest mission file accepted, bytes. Real missions are a few kilobytes.
pub const MAX_FILE_BYTES: u64 = 1024 * 1024;
/// Deepest nesting of YAML collections accepted.
pub const MAX_DEPTH: usize = 48;
/// Most YAML nodes accepted in one file.
pub const MAX_NODES: usize = 100_000;
/// Most events replayed through aliases in one file (stops billion-laughs expansion).
pub const MAX_ALIAS_REPLAY: usize = 20_000;

/// One YAML value and where it starts.
#[derive(Debug, Clone, PartialEq)]
pub struct Node {
    /// The value.
    pub kind: NodeKind,
    /// Where it starts.
    pub loc: Loc,
}

/// The shape of a YAML value.
#[derive(Debug, Clone, PartialEq)]
pub enum NodeKind {
    /// `~`, `null` or nothing.
    Null,
    /// `true` / `false`.
    Bool(bool),
    /// An integer.
    Int(i64),
    /// A floating-point number (also integers beyond `i64`).
    Float(f64),
    /// A string.
    Str(String),
    /// A sequence.
    Seq(Vec<Node>),
    /// A mapping, in file order.
    Map(Vec<(Node, Node)>),
}

impl NodeKind {
    /// What the value is, for messages ("a string", "a mapping", …).
    pub fn describe(&self) -> &'static str {
        match self {
            NodeKind::Null => "null",
            NodeKind::Bool(_) => "a boolean",
            NodeKind::Int(_) => "an integer",
            NodeKind::Float(_) => "a number",
            NodeKind::Str(_) => "a string",
            NodeKind::Seq(_) => "a sequence",
            NodeKind::Map(_) => "a mapping",
        }
    }
}

impl Node {
    /// The string value, if this is a string.
    pub fn as_str(&self) -> Option<&str> {
        match &self.kind {
            NodeKind::Str(s) => Some(s),
            _ => None,
        }
    }

    /// The entries, if this is a mapping.
    pub fn as_map(&self) -> Option<&[(Node, Node)]> {
        match &self.kind {
            NodeKind::Map(m) => Some(m),
            _ => None,
        }
    }

    /// The items, if this is a sequence.
    pub fn as_seq(&self) -> Option<&[Node]> {
        match &self.kind {
            NodeKind::Seq(s) => Some(s),
            _ => None,
        }
    }

    /// The value of key `key` in a mapping.
    pub fn get(&self, key: &str) -> Option<&Node> {
        self.as_map()?
            .iter()
            .find(|(k, _)| k.as_str() == Some(key))
            .map(|(_, v)| v)
    }

    /// A short rendering of a scalar key for messages.
    pub fn key_text(&self) -> String {
        match &self.kind {
            NodeKind::Str(s) => s.clone(),
            NodeKind::Int(i) => i.to_string(),
            NodeKind::Float(f) => f.to_string(),
            NodeKind::Bool(b) => b.to_string(),
            NodeKind::Null => "~".into(),
            other => other.describe().into(),
        }
    }
}

/// Parses `text` (the contents of `file`) into a located tree, refusing hostile input.
pub fn parse(text: &str, file: &Arc<str>) -> Result<Node, Diagnostic> {
    if text.len() as u64 > MAX_FILE_BYTES {
        return Err(too_big(file, text.len() as u64));
    }
    let options = serde_saphyr::options! {
        budget: serde_saphyr::budget! {
            max_depth: MAX_DEPTH,
            max_nodes: MAX_NODES,
            max_documents: 1,
            max_aliases: 1_000,
            max_anchors: 1_000,
            max_total_scalar_bytes: MAX_FILE_BYTES as usize,
            flow_nesting_limit: MAX_DEPTH,
        },
        alias_limits: alias_limits(),
        strict_booleans: true,
    };
    let raw: RawNode = serde_saphyr::from_str_with_options(text, options)
        .map_err(|e| saphyr_diagnostic(&e, file))?;
    raw.into_node(file, 0)
        .map_err(|loc| Diagnostic::new(loc, format!("nesting deeper than {MAX_DEPTH} levels")))
}

/// The error for a file over [`MAX_FILE_BYTES`].
pub fn too_big(file: &Arc<str>, bytes: u64) -> Diagnostic {
    Diagnostic::new(
        Loc::file_start(file.clone()),
        format!("file is {bytes} bytes; mission files may be at most {MAX_FILE_BYTES} bytes"),
    )
    .with_hint("split the mission with `include:`")
}

fn alias_limits() -> serde_saphyr::options::AliasLimits {
    let mut limits = serde_saphyr::options::AliasLimits::default();
    limits.max_total_replayed_events = MAX_ALIAS_REPLAY;
    limits.max_replay_stack_depth = 16;
    limits
}

/// Turns a serde-saphyr error into a located diagnostic.
fn saphyr_diagnostic(e: &serde_saphyr::Error, file: &Arc<str>) -> Diagnostic {
    let (line, column) = e
        .location()
        .filter(|l| l.line() > 0)
        .map(|l| (clamp(l.line()), clamp(l.column())))
        .unwrap_or((1, 1));
    let text = e.without_snippet().to_string();
    // serde-saphyr appends its own "at line X column Y"; we print the location up front.
    let mut message = strip_location_suffix(&text);
    // serde-saphyr's advice is for programmers embedding it, not for mission authors.
    if let Some(i) = message.find(", set DuplicateKeyPolicy") {
        message.truncate(i);
    }
    let lower = message.to_lowercase();
    let hint = if lower.contains("alias") || lower.contains("budget") || lower.contains("depth") {
        Some(
            "mission files are small and hand-written: deep nesting and alias expansion are limited",
        )
    } else if lower.contains("duplicate") {
        Some("each key may appear only once in a mapping")
    } else {
        None
    };
    let d = Diagnostic::new(
        Loc::new(file.clone(), line, column),
        format!("invalid YAML: {message}"),
    );
    match hint {
        Some(h) => d.with_hint(h),
        None => d,
    }
}

fn strip_location_suffix(text: &str) -> String {
    let first = text.lines().next().unwrap_or(text).trim();
    match first.rfind(" at line ") {
        Some(i) => first[..i].to_string(),
        None => first.to_string(),
    }
}

fn clamp(v: u64) -> u32 {
    u32::try_from(v).unwrap_or(u32::MAX)
}

/// What serde-saphyr gives us: values with their spans, before the file name is attached.
struct RawNode(Spanned<RawKind>);

enum RawKind {
    Null,
    Bool(bool),
    Int(i64),
    Float(f64),
    Str(String),
    Seq(Vec<RawNode>),
    Map(Vec<(RawNode, RawNode)>),
}

impl RawNode {
    /// Attaches the file name; the depth guard keeps even a budget miss from recursing deeply.
    fn into_node(self, file: &Arc<str>, depth: usize) -> Result<Node, Loc> {
        let l = self.0.referenced;
        let loc = Loc::new(file.clone(), clamp(l.line()), clamp(l.column()));
        if depth > MAX_DEPTH {
            return Err(loc);
        }
        let kind = match self.0.value {
            RawKind::Null => NodeKind::Null,
            RawKind::Bool(b) => NodeKind::Bool(b),
            RawKind::Int(i) => NodeKind::Int(i),
            RawKind::Float(f) => NodeKind::Float(f),
            RawKind::Str(s) => NodeKind::Str(s),
            RawKind::Seq(items) => NodeKind::Seq(
                items
                    .into_iter()
                    .map(|n| n.into_node(file, depth + 1))
                    .collect::<Result<_, _>>()?,
            ),
            RawKind::Map(entries) => NodeKind::Map(
                entries
                    .into_iter()
                    .map(|(k, v)| {
                        Ok((k.into_node(file, depth + 1)?, v.into_node(file, depth + 1)?))
                    })
                    .collect::<Result<_, _>>()?,
            ),
        };
        Ok(Node { kind, loc })
    }
}

impl<'de> Deserialize<'de> for RawNode {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        Spanned::<RawKind>::deserialize(d).map(RawNode)
    }
}

impl<'de> Deserialize<'de> for RawKind {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(RawVisitor)
    }
}

struct RawVisitor;

impl<'de> Visitor<'de> for RawVisitor {
    type Value = RawKind;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("any YAML value")
    }
    fn visit_unit<E>(self) -> Result<RawKind, E> {
        Ok(RawKind::Null)
    }
    fn visit_none<E>(self) -> Result<RawKind, E> {
        Ok(RawKind::Null)
    }
    fn visit_some<D: Deserializer<'de>>(self, d: D) -> Result<RawKind, D::Error> {
        RawKind::deserialize(d)
    }
    fn visit_bool<E>(self, v: bool) -> Result<RawKind, E> {
        Ok(RawKind::Bool(v))
    }
    fn visit_i64<E>(self, v: i64) -> Result<RawKind, E> {
        Ok(RawKind::Int(v))
    }
    fn visit_u64<E>(self, v: u64) -> Result<RawKind, E> {
        Ok(i64::try_from(v).map_or(RawKind::Float(v as f64), RawKind::Int))
    }
    fn visit_i128<E>(self, v: i128) -> Result<RawKind, E> {
        Ok(i64::try_from(v).map_or(RawKind::Float(v as f64), RawKind::Int))
    }
    fn visit_u128<E>(self, v: u128) -> Result<RawKind, E> {
        Ok(i64::try_from(v).map_or(RawKind::Float(v as f64), RawKind::Int))
    }
    fn visit_f64<E>(self, v: f64) -> Result<RawKind, E> {
        Ok(RawKind::Float(v))
    }
    fn visit_str<E>(self, v: &str) -> Result<RawKind, E> {
        Ok(RawKind::Str(v.to_owned()))
    }
    fn visit_string<E>(self, v: String) -> Result<RawKind, E> {
        Ok(RawKind::Str(v))
    }
    fn visit_bytes<E: serde_de::Error>(self, v: &[u8]) -> Result<RawKind, E> {
        Ok(RawKind::Str(String::from_utf8_lossy(v).into_owned()))
    }
    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<RawKind, A::Error> {
        let mut items = Vec::new();
        while let Some(item) = seq.next_element::<RawNode>()? {
            items.push(item);
        }
        Ok(RawKind::Seq(items))
    }
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<RawKind, A::Error> {
        let mut entries = Vec::new();
        while let Some((k, v)) = map.next_entry::<RawNode, RawNode>()? {
            entries.push((k, v));
        }
        Ok(RawKind::Map(entries))
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;

    fn file() -> Arc<str> {
        "t.yaml".into()
    }

    #[test]
    fn keeps_lines_and_columns() {
        let n = parse("a: 1\nb:\n  - x\n  - {c: true}\n", &file()).unwrap();
        let b = n.get("b").unwrap();
        let items = b.as_seq().unwrap();
        assert_eq!((items[0].loc.line, items[0].loc.column), (3, 5));
        assert_eq!(items[1].get("c").unwrap().kind, NodeKind::Bool(true));
        assert_eq!(items[1].get("c").unwrap().loc.line, 4);
    }

    #[test]
    fn syntax_error_is_located() {
        let e = parse("a: [1, 2\nb: 3\n", &file()).unwrap_err();
        assert!(e.loc.line >= 1, "{e}");
        assert!(e.message.starts_with("invalid YAML"), "{e}");
    }

    #[test]
    fn refuses_alias_bomb() {
        let mut s = String::from("a0: &a0 [x, x, x, x, x, x, x, x, x, x]\n");
        for i in 1..12 {
            let p = i - 1;
            s.push_str(&format!(
                "a{i}: &a{i} [*a{p}, *a{p}, *a{p}, *a{p}, *a{p}, *a{p}, *a{p}, *a{p}, *a{p}, *a{p}]\n"
            ));
        }
        let e = parse(&s, &file()).unwrap_err();
        assert!(e.message.contains("invalid YAML"), "{e}");
    }

    #[test]
    fn refuses_deep_nesting() {
        let s = format!("{}{}", "[".repeat(100_000), "]".repeat(100_000));
        assert!(parse(&s, &file()).is_err());
        let mut block = String::new();
        for i in 0..200 {
            block.push_str(&" ".repeat(i));
            block.push_str("k:\n");
        }
        assert!(parse(&block, &file()).is_err());
    }

    #[test]
    fn refuses_huge_file() {
        let s = "a: 1\n".repeat(300_000);
        let e = parse(&s, &file()).unwrap_err();
        assert!(e.message.contains("at most"), "{e}");
    }

    #[test]
    fn refuses_duplicate_keys() {
        let e = parse("a: 1\na: 2\n", &file()).unwrap_err();
        assert_eq!(e.loc.line, 2, "{e}");
    }
}
