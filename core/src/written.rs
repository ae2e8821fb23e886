//! The value a userdata write event carries ([`crate::EventKind::Write`]).
//!
//! A write event holds the written value itself (an [`AnyValue`], shared: O(1) to make,
//! whatever the value's size) and turns it into JSON only when a consumer asks (a trace, a
//! viewer). A machine whose listeners only look at a few keys, or only downcast them, pays
//! nothing per write for serialisation. Read back from JSON (a trace), the value is JSON.

use std::borrow::Cow;
use std::fmt;

use crate::userdata::{AnyValue, Value};

/// The value of a userdata write: the live value or, read back from a trace, its JSON.
///
/// Serialised (with the `serde` feature), both forms give the JSON the value serialises to
/// through `serde_json::Value`, `null` when it cannot be serialised. Two written values are
/// equal when their JSON forms are. Userdata values are immutable once written, so the live
/// form shows the value as written (a value sharing mutable state, e.g. an `Arc<Mutex<_>>`,
/// shows that state as it is when serialised).
#[derive(Clone)]
pub struct WrittenValue(Form);

#[derive(Clone)]
enum Form {
    Live(AnyValue),
    Json(serde_json::Value),
}

impl WrittenValue {
    /// The written value itself (shared, not copied).
    pub fn live(value: AnyValue) -> Self {
        WrittenValue(Form::Live(value))
    }

    /// A value known only as JSON (read from a trace, or made by a test).
    pub fn json(value: serde_json::Value) -> Self {
        WrittenValue(Form::Json(value))
    }

    /// The live value; `None` for a value read back from JSON.
    pub fn value(&self) -> Option<&AnyValue> {
        match &self.0 {
            Form::Live(v) => Some(v),
            Form::Json(_) => None,
        }
    }

    /// The value as a `T`: borrowed when it is a live `T`, read from the JSON form otherwise;
    /// `None` when it is neither.
    pub fn read<T: Value>(&self) -> Option<Cow<'_, T>> {
        match &self.0 {
            Form::Live(v) => v.downcast_ref::<T>().map(Cow::Borrowed),
            Form::Json(j) => T::deserialize(j).ok().map(Cow::Owned),
        }
    }

    /// The value as JSON (`null` when it cannot be serialised). Costs a serialisation for a
    /// live value, a copy for a JSON one.
    pub fn to_json(&self) -> serde_json::Value {
        match &self.0 {
            Form::Live(v) => v.to_json().unwrap_or(serde_json::Value::Null),
            Form::Json(j) => j.clone(),
        }
    }

    /// The JSON form, borrowed when the value is JSON already.
    pub fn as_json(&self) -> Cow<'_, serde_json::Value> {
        match &self.0 {
            Form::Live(v) => Cow::Owned(v.to_json().unwrap_or(serde_json::Value::Null)),
            Form::Json(j) => Cow::Borrowed(j),
        }
    }
}

impl From<serde_json::Value> for WrittenValue {
    fn from(json: serde_json::Value) -> Self {
        WrittenValue::json(json)
    }
}

impl From<AnyValue> for WrittenValue {
    fn from(value: AnyValue) -> Self {
        WrittenValue::live(value)
    }
}

impl PartialEq for WrittenValue {
    fn eq(&self, other: &Self) -> bool {
        *self.as_json() == *other.as_json()
    }
}

impl PartialEq<serde_json::Value> for WrittenValue {
    fn eq(&self, other: &serde_json::Value) -> bool {
        *self.as_json() == *other
    }
}

impl fmt::Debug for WrittenValue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.0 {
            Form::Live(v) => v.fmt(f),
            Form::Json(j) => write!(f, "{j}"),
        }
    }
}

#[cfg(feature = "serde")]
impl serde::Serialize for WrittenValue {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        // Through `serde_json::Value`, as write events always were: the same bytes in traces
        // (object keys in its order) whatever the value's own field order.
        serde::Serialize::serialize(&*self.as_json(), serializer)
    }
}

#[cfg(feature = "serde")]
impl<'de> serde::Deserialize<'de> for WrittenValue {
    fn deserialize<D: serde::Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        serde_json::Value::deserialize(deserializer).map(WrittenValue::json)
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;

    /// Fields declared out of alphabetical order, a nested map and a value JSON cannot hold,
    /// so that the JSON form's key order and `null`s are what is checked.
    #[cfg(feature = "serde")]
    #[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
    struct Ledger {
        zeta: Vec<u32>,
        alpha: Option<String>,
        inner: std::collections::BTreeMap<String, f64>,
    }

    #[cfg(feature = "serde")]
    fn ledger() -> Ledger {
        Ledger {
            zeta: vec![3, 1],
            alpha: None,
            inner: [("b".to_string(), 0.5), ("a".to_string(), f64::NAN)].into(),
        }
    }

    #[cfg(feature = "serde")]
    #[test]
    fn live_value_is_shared_and_read_without_json() {
        let any = AnyValue::new(ledger());
        let written = WrittenValue::live(any.clone());
        let read = written.read::<Ledger>().unwrap();
        assert!(matches!(read, Cow::Borrowed(_)));
        assert_eq!(read.zeta, vec![3, 1]);
        assert!(std::ptr::eq(
            written.value().unwrap().downcast_ref::<Ledger>().unwrap(),
            any.downcast_ref::<Ledger>().unwrap()
        ));
        assert!(written.read::<u32>().is_none());
    }

    #[test]
    fn json_value_is_read_by_deserialising_and_equals_its_live_twin() {
        let live = WrittenValue::live(AnyValue::new(vec![1u32, 2]));
        let json = WrittenValue::json(serde_json::json!([1, 2]));
        assert_eq!(live, json);
        assert_eq!(live, serde_json::json!([1, 2]));
        assert_ne!(live, WrittenValue::json(serde_json::json!([2, 1])));
        assert!(json.value().is_none());
        assert_eq!(json.read::<Vec<u32>>().unwrap().into_owned(), vec![1, 2]);
        assert!(json.read::<String>().is_none());
        assert_eq!(format!("{json:?}"), "[1,2]");
    }

    /// A trace line of a write event is byte for byte what it was when events carried
    /// `serde_json::Value` (`to_value` of the written value): keys sorted, NaN as `null`.
    #[cfg(feature = "serde")]
    #[test]
    fn write_event_serialises_as_the_json_value_form_did_and_reads_back() {
        use crate::{Event, EventKind};
        let event = |value: WrittenValue| Event {
            seq: 7,
            t: 1.25,
            wall_ms: 9,
            sim_time: Some(2.5),
            path: "M/S".into(),
            kind: EventKind::Write {
                key: "rooms".into(),
                type_name: "Ledger".into(),
                value,
            },
        };
        let new = event(WrittenValue::live(AnyValue::new(ledger())));
        let old_form = event(WrittenValue::json(serde_json::to_value(ledger()).unwrap()));
        let line = serde_json::to_string(&new).unwrap();
        let expected = concat!(
            r#"{"seq":7,"t":1.25,"wall_ms":9,"sim_time":2.5,"path":"M/S","event":"write","#,
            r#""key":"rooms","type_name":"Ledger","#,
            r#""value":{"alpha":null,"inner":{"a":null,"b":0.5},"zeta":[3,1]}}"#
        );
        assert_eq!(line, expected);
        assert_eq!(serde_json::to_string(&old_form).unwrap(), expected);
        let back: Event = serde_json::from_str(&line).unwrap();
        assert_eq!(back, new);
        let EventKind::Write { value, .. } = &back.kind else {
            panic!("not a write: {back:?}");
        };
        assert!(value.value().is_none());
        // Read back as JSON: the NaN became `null`, which is no `f64`, as with any trace.
        assert!(value.read::<Ledger>().is_none());
        assert_eq!(
            value.read::<serde_json::Value>().unwrap()["zeta"],
            serde_json::json!([3, 1])
        );
    }

    #[cfg(feature = "serde")]
    #[test]
    fn unserialisable_value_is_null() {
        use std::collections::HashMap;
        // JSON object keys must be strings: a map keyed by pairs cannot be written.
        let map: HashMap<(u8, u8), u8> = [((1, 2), 3)].into();
        let written = WrittenValue::live(AnyValue::new(map));
        assert_eq!(written.to_json(), serde_json::Value::Null);
        assert_eq!(serde_json::to_string(&written).unwrap(), "null");
    }
}
