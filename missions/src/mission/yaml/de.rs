//! A serde deserializer over a located [`Node`], so that behaviour parameters (any serde type)
//! are read straight from the tree and every error points at the node that caused it.

use std::fmt;

use serde::de::{
    self, DeserializeSeed, EnumAccess, IntoDeserializer, MapAccess, SeqAccess, VariantAccess,
    Visitor,
};

use super::{Node, NodeKind};
use crate::mission::diagnostic::Loc;

/// A deserialization error, located at the innermost node that caused it.
#[derive(Debug, Clone, PartialEq)]
pub struct NodeError {
    /// Where (set by the deserializer as the error passes the node it came from).
    pub loc: Option<Loc>,
    /// What serde said.
    pub message: String,
}

impl NodeError {
    fn at(mut self, loc: &Loc) -> Self {
        if self.loc.is_none() {
            self.loc = Some(loc.clone());
        }
        self
    }
}

impl fmt::Display for NodeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.message)
    }
}

impl std::error::Error for NodeError {}

impl de::Error for NodeError {
    fn custom<T: fmt::Display>(msg: T) -> Self {
        Self {
            loc: None,
            message: msg.to_string(),
        }
    }
}

/// Deserializes serde types from a [`Node`].
#[derive(Debug, Clone, Copy)]
pub struct NodeDeserializer<'a>(pub &'a Node);

impl<'a> NodeDeserializer<'a> {
    /// Reads a `T` from `node`.
    pub fn read<T: de::DeserializeOwned>(node: &'a Node) -> Result<T, NodeError> {
        T::deserialize(NodeDeserializer(node))
    }
}

impl<'de, 'a> de::Deserializer<'de> for NodeDeserializer<'a> {
    type Error = NodeError;

    fn deserialize_any<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, NodeError> {
        let node = self.0;
        let r = match &node.kind {
            NodeKind::Null => visitor.visit_unit(),
            NodeKind::Bool(b) => visitor.visit_bool(*b),
            NodeKind::Int(i) => visitor.visit_i64(*i),
            NodeKind::Float(f) => visitor.visit_f64(*f),
            NodeKind::Str(s) => visitor.visit_str(s),
            NodeKind::Seq(items) => visitor.visit_seq(Items { iter: items.iter() }),
            NodeKind::Map(entries) => visitor.visit_map(Entries {
                iter: entries.iter(),
                value: None,
            }),
        };
        r.map_err(|e| e.at(&node.loc))
    }

    fn deserialize_option<V: Visitor<'de>>(self, visitor: V) -> Result<V::Value, NodeError> {
        match self.0.kind {
            NodeKind::Null => visitor.visit_none(),
            _ => visitor.visit_some(self),
        }
        .map_err(|e| e.at(&self.0.loc))
    }

    fn deserialize_newtype_struct<V: Visitor<'de>>(
        self,
        _name: &'static str,
        visitor: V,
    ) -> Result<V::Value, NodeError> {
        visitor.visit_newtype_struct(self)
    }

    fn deserialize_enum<V: Visitor<'de>>(
        self,
        _name: &'static str,
        _variants: &'static [&'static str],
        visitor: V,
    ) -> Result<V::Value, NodeError> {
        let node = self.0;
        let r = match &node.kind {
            NodeKind::Str(_) => visitor.visit_enum(Variant {
                tag: node,
                content: None,
            }),
            NodeKind::Map(entries) if entries.len() == 1 => visitor.visit_enum(Variant {
                tag: &entries[0].0,
                content: Some(&entries[0].1),
            }),
            other => Err(de::Error::custom(format!(
                "expected a variant name or a mapping with one key, found {}",
                other.describe()
            ))),
        };
        r.map_err(|e| e.at(&node.loc))
    }

    serde::forward_to_deserialize_any! {
        bool i8 i16 i32 i64 i128 u8 u16 u32 u64 u128 f32 f64 char str string
        bytes byte_buf unit unit_struct seq tuple tuple_struct map struct identifier ignored_any
    }
}

struct Items<'a> {
    iter: std::slice::Iter<'a, Node>,
}

impl<'de, 'a> SeqAccess<'de> for Items<'a> {
    type Error = NodeError;
    fn next_element_seed<T: DeserializeSeed<'de>>(
        &mut self,
        seed: T,
    ) -> Result<Option<T::Value>, NodeError> {
        match self.iter.next() {
            Some(n) => seed
                .deserialize(NodeDeserializer(n))
                .map(Some)
                .map_err(|e| e.at(&n.loc)),
            None => Ok(None),
        }
    }
    fn size_hint(&self) -> Option<usize> {
        Some(self.iter.len())
    }
}

struct Entries<'a> {
    iter: std::slice::Iter<'a, (Node, Node)>,
    value: Option<&'a Node>,
}

impl<'de, 'a> MapAccess<'de> for Entries<'a> {
    type Error = NodeError;
    fn next_key_seed<K: DeserializeSeed<'de>>(
        &mut self,
        seed: K,
    ) -> Result<Option<K::Value>, NodeError> {
        match self.iter.next() {
            Some((k, v)) => {
                self.value = Some(v);
                seed.deserialize(NodeDeserializer(k))
                    .map(Some)
                    .map_err(|e| e.at(&k.loc))
            }
            None => Ok(None),
        }
    }
    fn next_value_seed<V: DeserializeSeed<'de>>(&mut self, seed: V) -> Result<V::Value, NodeError> {
        match self.value.take() {
            Some(v) => seed
                .deserialize(NodeDeserializer(v))
                .map_err(|e| e.at(&v.loc)),
            None => Err(de::Error::custom("value requested before key")),
        }
    }
    fn size_hint(&self) -> Option<usize> {
        Some(self.iter.len())
    }
}

struct Variant<'a> {
    tag: &'a Node,
    content: Option<&'a Node>,
}

impl<'de, 'a> EnumAccess<'de> for Variant<'a> {
    type Error = NodeError;
    type Variant = Self;
    fn variant_seed<V: DeserializeSeed<'de>>(self, seed: V) -> Result<(V::Value, Self), NodeError> {
        let name = match &self.tag.kind {
            NodeKind::Str(s) => s.as_str(),
            other => {
                return Err(NodeError {
                    loc: Some(self.tag.loc.clone()),
                    message: format!("expected a variant name, found {}", other.describe()),
                });
            }
        };
        let v = seed
            .deserialize(name.into_deserializer())
            .map_err(|e: NodeError| e.at(&self.tag.loc))?;
        Ok((v, self))
    }
}

impl<'de, 'a> VariantAccess<'de> for Variant<'a> {
    type Error = NodeError;
    fn unit_variant(self) -> Result<(), NodeError> {
        match self.content {
            None => Ok(()),
            Some(n) if n.kind == NodeKind::Null => Ok(()),
            Some(n) => Err(NodeError {
                loc: Some(n.loc.clone()),
                message: "this variant takes no value".into(),
            }),
        }
    }
    fn newtype_variant_seed<T: DeserializeSeed<'de>>(self, seed: T) -> Result<T::Value, NodeError> {
        match self.content {
            Some(n) => seed.deserialize(NodeDeserializer(n)),
            None => Err(NodeError {
                loc: Some(self.tag.loc.clone()),
                message: "this variant needs a value".into(),
            }),
        }
    }
    fn tuple_variant<V: Visitor<'de>>(
        self,
        _len: usize,
        visitor: V,
    ) -> Result<V::Value, NodeError> {
        match self.content {
            Some(n) => de::Deserializer::deserialize_seq(NodeDeserializer(n), visitor),
            None => Err(NodeError {
                loc: Some(self.tag.loc.clone()),
                message: "this variant needs a sequence".into(),
            }),
        }
    }
    fn struct_variant<V: Visitor<'de>>(
        self,
        _fields: &'static [&'static str],
        visitor: V,
    ) -> Result<V::Value, NodeError> {
        match self.content {
            Some(n) => de::Deserializer::deserialize_map(NodeDeserializer(n), visitor),
            None => Err(NodeError {
                loc: Some(self.tag.loc.clone()),
                message: "this variant needs a mapping".into(),
            }),
        }
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;
    use serde::Deserialize;

    #[derive(Debug, Deserialize, PartialEq)]
    #[serde(deny_unknown_fields)]
    struct P {
        step: f64,
        count: u32,
        name: Option<String>,
        mode: Mode,
    }

    #[derive(Debug, Deserialize, PartialEq)]
    #[serde(rename_all = "snake_case")]
    enum Mode {
        Fast,
        Careful { margin: f64 },
    }

    fn node(s: &str) -> Node {
        super::super::parse(s, &"p.yaml".into()).unwrap()
    }

    #[test]
    fn reads_structs_and_enums() {
        let p: P = NodeDeserializer::read(&node("step: 1\ncount: 3\nmode: fast\n")).unwrap();
        assert_eq!(p.step, 1.0);
        assert_eq!(p.mode, Mode::Fast);
        let p: P = NodeDeserializer::read(&node(
            "step: 0.5\ncount: 3\nname: x\nmode: {careful: {margin: 0.2}}\n",
        ))
        .unwrap();
        assert_eq!(p.mode, Mode::Careful { margin: 0.2 });
    }

    #[test]
    fn wrong_type_points_at_the_value() {
        let e =
            NodeDeserializer::read::<P>(&node("step: 1\ncount: lots\nmode: fast\n")).unwrap_err();
        let loc = e.loc.unwrap();
        assert_eq!((loc.line, loc.column), (2, 8), "{}", e.message);
    }

    #[test]
    fn unknown_field_points_at_the_key() {
        let e = NodeDeserializer::read::<P>(&node("step: 1\ncount: 1\nmode: fast\nspeed: 3\n"))
            .unwrap_err();
        assert_eq!(e.loc.unwrap().line, 4, "{}", e.message);
        assert!(e.message.contains("speed"));
    }

    #[test]
    fn missing_field_points_at_the_mapping() {
        let e = NodeDeserializer::read::<P>(&node("x:\n  step: 1\n")).unwrap_err();
        assert!(e.loc.is_some());
    }
}
