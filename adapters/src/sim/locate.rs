//! Where a field of a world file is written: the line and column of a path such as
//! `robot.camera.range_m` or `dirt[3].x`, so that a value that fails validation (which runs
//! on the typed [`super::World`]) is reported at its place in the file.

use std::fmt;

use serde::de::{Deserialize, Deserializer, IgnoredAny, MapAccess, SeqAccess, Visitor};
use serde_saphyr::Spanned;

/// A YAML value reduced to its shape and its location.
struct Located(Spanned<Shape>);

enum Shape {
    Scalar,
    Seq(Vec<Located>),
    Map(Vec<(String, Located)>),
}

/// The 1-based (line, column) of the value at `path` in `text`; when the path's last parts
/// are absent (a defaulted field), the deepest part that is written. `None` when the text
/// does not parse or not even the first part is there.
pub fn locate(text: &str, path: &str) -> Option<(u64, u64)> {
    // The world file may hold `.nan` (that is what is being reported): let it through.
    let options = serde_saphyr::options! {
        non_finite_float_policy: serde_saphyr::options::NonFiniteFloatPolicy::PassThrough,
    };
    let root: Located = serde_saphyr::from_str_with_options(text, options).ok()?;
    let mut node = &root;
    let mut found = None;
    for part in parts(path) {
        let next = match (&node.0.value, part) {
            (Shape::Map(entries), Part::Key(k)) => {
                entries.iter().find(|(key, _)| key == k).map(|(_, v)| v)
            }
            (Shape::Seq(items), Part::Index(i)) => items.get(i),
            _ => None,
        };
        match next {
            Some(n) => {
                node = n;
                found = Some((n.0.referenced.line(), n.0.referenced.column()));
            }
            None => break,
        }
    }
    found
}

enum Part<'a> {
    Key(&'a str),
    Index(usize),
}

/// `a.b[3].c` → `a`, `b`, `3`, `c`.
fn parts(path: &str) -> Vec<Part<'_>> {
    let mut out = Vec::new();
    for piece in path.split('.') {
        let mut rest = piece;
        if let Some(i) = rest.find('[') {
            out.push(Part::Key(&rest[..i]));
            rest = &rest[i..];
            while let Some(stripped) = rest.strip_prefix('[') {
                let Some(end) = stripped.find(']') else { break };
                if let Ok(n) = stripped[..end].parse() {
                    out.push(Part::Index(n));
                }
                rest = &stripped[end + 1..];
            }
        } else {
            out.push(Part::Key(rest));
        }
    }
    out
}

impl<'de> Deserialize<'de> for Located {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        Spanned::<Shape>::deserialize(d).map(Located)
    }
}

impl<'de> Deserialize<'de> for Shape {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(ShapeVisitor)
    }
}

struct ShapeVisitor;

impl<'de> Visitor<'de> for ShapeVisitor {
    type Value = Shape;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("any YAML value")
    }
    fn visit_unit<E>(self) -> Result<Shape, E> {
        Ok(Shape::Scalar)
    }
    fn visit_none<E>(self) -> Result<Shape, E> {
        Ok(Shape::Scalar)
    }
    fn visit_some<D: Deserializer<'de>>(self, d: D) -> Result<Shape, D::Error> {
        Shape::deserialize(d)
    }
    fn visit_bool<E>(self, _: bool) -> Result<Shape, E> {
        Ok(Shape::Scalar)
    }
    fn visit_i64<E>(self, _: i64) -> Result<Shape, E> {
        Ok(Shape::Scalar)
    }
    fn visit_u64<E>(self, _: u64) -> Result<Shape, E> {
        Ok(Shape::Scalar)
    }
    fn visit_i128<E>(self, _: i128) -> Result<Shape, E> {
        Ok(Shape::Scalar)
    }
    fn visit_u128<E>(self, _: u128) -> Result<Shape, E> {
        Ok(Shape::Scalar)
    }
    fn visit_f64<E>(self, _: f64) -> Result<Shape, E> {
        Ok(Shape::Scalar)
    }
    fn visit_str<E>(self, _: &str) -> Result<Shape, E> {
        Ok(Shape::Scalar)
    }
    fn visit_bytes<E>(self, _: &[u8]) -> Result<Shape, E> {
        Ok(Shape::Scalar)
    }
    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Shape, A::Error> {
        let mut items = Vec::new();
        while let Some(item) = seq.next_element::<Located>()? {
            items.push(item);
        }
        Ok(Shape::Seq(items))
    }
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Shape, A::Error> {
        let mut entries = Vec::new();
        while let Some(key) = map.next_key::<Key>()? {
            let value = map.next_value::<Located>()?;
            if let Key(Some(k)) = key {
                entries.push((k, value));
            }
        }
        Ok(Shape::Map(entries))
    }
}

/// A mapping key as text (`None` for keys that are not scalars; a world file has none).
struct Key(Option<String>);

impl<'de> Deserialize<'de> for Key {
    /// As text, the way the world's fields are named (`y` is a key, not YAML 1.1's `true`).
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_str(KeyVisitor)
    }
}

struct KeyVisitor;

impl<'de> Visitor<'de> for KeyVisitor {
    type Value = Key;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        f.write_str("a mapping key")
    }
    fn visit_str<E>(self, v: &str) -> Result<Key, E> {
        Ok(Key(Some(v.to_owned())))
    }
    fn visit_i64<E>(self, v: i64) -> Result<Key, E> {
        Ok(Key(Some(v.to_string())))
    }
    fn visit_u64<E>(self, v: u64) -> Result<Key, E> {
        Ok(Key(Some(v.to_string())))
    }
    fn visit_bool<E>(self, v: bool) -> Result<Key, E> {
        Ok(Key(Some(v.to_string())))
    }
    fn visit_f64<E>(self, v: f64) -> Result<Key, E> {
        Ok(Key(Some(v.to_string())))
    }
    fn visit_unit<E>(self) -> Result<Key, E> {
        Ok(Key(None))
    }
    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Key, A::Error> {
        while seq.next_element::<IgnoredAny>()?.is_some() {}
        Ok(Key(None))
    }
    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<Key, A::Error> {
        while map.next_entry::<IgnoredAny, IgnoredAny>()?.is_some() {}
        Ok(Key(None))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TEXT: &str = "seed: 3\ndirt:\n  - {x: 1.0, y: 2.0}\n  - x: 3.0\n    y: .nan\nrobot:\n  camera:\n    range_m: 1e9\n";

    #[test]
    fn finds_nested_fields_and_list_items() {
        assert_eq!(locate(TEXT, "seed"), Some((1, 7)));
        assert_eq!(locate(TEXT, "dirt[1].y"), Some((5, 8)));
        assert_eq!(locate(TEXT, "dirt[0].x"), Some((3, 9)));
        assert_eq!(locate(TEXT, "robot.camera.range_m"), Some((8, 14)));
    }

    #[test]
    fn a_defaulted_field_points_at_its_parent() {
        assert_eq!(locate(TEXT, "robot.camera.fov_deg"), Some((8, 5)));
        assert_eq!(locate(TEXT, "wagon.x"), None);
        assert_eq!(locate("[not, a, world", "seed"), None);
        assert_eq!(locate("start: {x: .inf, y: 0}\n", "start.x"), Some((1, 12)));
    }
}
