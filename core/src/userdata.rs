//! Userdata: the typed blackboard that states read and write through keys.
//!
//! A value is any `T: Clone + Send + Sync + Serialize + DeserializeOwned + 'static` (see
//! [`Value`]); values are serialisable so that events, journals and mission files can carry
//! them. Keys are typed ([`Key<T>`]) in Rust code and described at run time by a [`KeySpec`]
//! (name plus [`ValueType`]), which is what states declare and what the build-time check uses.

use std::any::{Any, TypeId};
use std::borrow::Cow;
use std::collections::HashMap;
use std::fmt;
use std::marker::PhantomData;
use std::sync::Arc;

use serde::Serialize;
use serde::de::DeserializeOwned;
use thiserror::Error;

/// What can live in userdata. Implemented for every type that qualifies.
pub trait Value: Clone + Send + Sync + Serialize + DeserializeOwned + 'static {}

impl<T> Value for T where T: Clone + Send + Sync + Serialize + DeserializeOwned + 'static {}

/// The object-safe face of a stored value.
trait ErasedValue: Send + Sync {
    fn as_any(&self) -> &dyn Any;
    fn to_json(&self) -> Result<serde_json::Value, serde_json::Error>;
}

impl<T: Value> ErasedValue for T {
    fn as_any(&self) -> &dyn Any {
        self
    }
    fn to_json(&self) -> Result<serde_json::Value, serde_json::Error> {
        serde_json::to_value(self)
    }
}

/// The run-time description of a value type: its `TypeId`, its name and how to read it from
/// JSON. Two `ValueType`s are equal when their `TypeId`s are.
#[derive(Clone, Copy)]
pub struct ValueType {
    id: TypeId,
    name: &'static str,
    from_json: fn(serde_json::Value) -> Result<AnyValue, serde_json::Error>,
}

impl ValueType {
    /// The description of `T`.
    pub fn of<T: Value>() -> Self {
        fn parse<T: Value>(json: serde_json::Value) -> Result<AnyValue, serde_json::Error> {
            serde_json::from_value::<T>(json).map(AnyValue::new)
        }
        ValueType {
            id: TypeId::of::<T>(),
            name: std::any::type_name::<T>(),
            from_json: parse::<T>,
        }
    }

    /// The Rust type's id.
    pub fn id(&self) -> TypeId {
        self.id
    }

    /// The Rust type's name (as `std::any::type_name` spells it).
    pub fn name(&self) -> &'static str {
        self.name
    }

    /// Reads a value of this type from JSON (for initial userdata from files).
    pub fn from_json(&self, json: serde_json::Value) -> Result<AnyValue, serde_json::Error> {
        (self.from_json)(json)
    }
}

impl PartialEq for ValueType {
    fn eq(&self, other: &Self) -> bool {
        self.id == other.id
    }
}

impl Eq for ValueType {}

impl fmt::Debug for ValueType {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name)
    }
}

impl fmt::Display for ValueType {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name)
    }
}

/// A type-erased userdata value. Cloning shares the value (it is behind an `Arc`).
#[derive(Clone)]
pub struct AnyValue {
    inner: Arc<dyn ErasedValue>,
    ty: ValueType,
}

impl AnyValue {
    /// Wraps a value.
    pub fn new<T: Value>(value: T) -> Self {
        AnyValue {
            inner: Arc::new(value),
            ty: ValueType::of::<T>(),
        }
    }

    /// The value's type.
    pub fn value_type(&self) -> ValueType {
        self.ty
    }

    /// The value, if it is a `T`.
    pub fn downcast_ref<T: Value>(&self) -> Option<&T> {
        self.inner.as_any().downcast_ref::<T>()
    }

    /// The value as JSON.
    pub fn to_json(&self) -> Result<serde_json::Value, serde_json::Error> {
        self.inner.to_json()
    }
}

impl fmt::Debug for AnyValue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.to_json() {
            Ok(json) => write!(f, "{json} ({})", self.ty.name),
            Err(_) => write!(f, "<unserialisable> ({})", self.ty.name),
        }
    }
}

/// A userdata key as declared by a state or container: a name and a value type.
#[derive(Clone, Debug)]
pub struct KeySpec {
    name: Arc<str>,
    ty: ValueType,
    origin: Option<Arc<str>>,
}

impl KeySpec {
    /// A key named `name` holding a `T`.
    pub fn of<T: Value>(name: impl Into<Arc<str>>) -> Self {
        KeySpec::new(name, ValueType::of::<T>())
    }

    /// A key from a run-time type description (for loaders).
    pub fn new(name: impl Into<Arc<str>>, ty: ValueType) -> Self {
        KeySpec {
            name: name.into(),
            ty,
            origin: None,
        }
    }

    /// The key name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The name, shared.
    pub fn name_arc(&self) -> &Arc<str> {
        &self.name
    }

    /// The value type.
    pub fn value_type(&self) -> ValueType {
        self.ty
    }

    /// For a container's input keys: the path (relative to the container) of the state that
    /// first needs this key. Used to name the state in error messages.
    pub fn origin(&self) -> Option<&str> {
        self.origin.as_deref()
    }

    /// The same key, renamed (remapping) and with an origin.
    pub(crate) fn renamed(&self, name: Arc<str>, origin: Option<Arc<str>>) -> Self {
        KeySpec {
            name,
            ty: self.ty,
            origin,
        }
    }
}

impl PartialEq for KeySpec {
    fn eq(&self, other: &Self) -> bool {
        self.name == other.name && self.ty == other.ty
    }
}

/// A typed userdata key: `const ROOMS: Key<Vec<String>> = Key::new("rooms");`.
pub struct Key<T> {
    name: Cow<'static, str>,
    _type: PhantomData<fn() -> T>,
}

impl<T> Key<T> {
    /// A key with a static name.
    pub const fn new(name: &'static str) -> Self {
        Key {
            name: Cow::Borrowed(name),
            _type: PhantomData,
        }
    }

    /// A key with a name known at run time.
    pub fn named(name: impl Into<String>) -> Self {
        Key {
            name: Cow::Owned(name.into()),
            _type: PhantomData,
        }
    }

    /// The key name.
    pub fn name(&self) -> &str {
        &self.name
    }
}

impl<T: Value> Key<T> {
    /// The run-time description of this key.
    pub fn spec(&self) -> KeySpec {
        KeySpec::of::<T>(self.name.as_ref())
    }
}

impl<T> Clone for Key<T> {
    fn clone(&self) -> Self {
        Key {
            name: self.name.clone(),
            _type: PhantomData,
        }
    }
}

impl<T> fmt::Debug for Key<T> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "Key<{}>({:?})", std::any::type_name::<T>(), self.name)
    }
}

impl<T: Value> From<&Key<T>> for KeySpec {
    fn from(key: &Key<T>) -> Self {
        key.spec()
    }
}

impl<T: Value> From<Key<T>> for KeySpec {
    fn from(key: Key<T>) -> Self {
        key.spec()
    }
}

/// Why a userdata access failed.
#[derive(Debug, Clone, Error, PartialEq)]
pub enum UserdataError {
    /// The key holds no value.
    #[error("userdata key '{key}' has no value")]
    Missing {
        /// The key (after remapping).
        key: String,
    },
    /// The key holds a value of another type.
    #[error("userdata key '{key}' holds a {found}, but a {expected} was asked for")]
    WrongType {
        /// The key (after remapping).
        key: String,
        /// The type asked for.
        expected: &'static str,
        /// The type stored.
        found: &'static str,
    },
    /// The state read a key it does not declare as input or output.
    #[error("state '{state}' reads userdata key '{key}', which it does not declare as an input")]
    UndeclaredRead {
        /// The state's path.
        state: String,
        /// The key as the state names it.
        key: String,
    },
    /// The state wrote a key it does not declare as output (input keys are read-only).
    #[error("state '{state}' writes userdata key '{key}', which it does not declare as an output")]
    UndeclaredWrite {
        /// The state's path.
        state: String,
        /// The key as the state names it.
        key: String,
    },
    /// The state wrote a value of another type than it declared.
    #[error("state '{state}' writes a {found} to userdata key '{key}', declared as {declared}")]
    WriteType {
        /// The state's path.
        state: String,
        /// The key as the state names it.
        key: String,
        /// The declared type.
        declared: &'static str,
        /// The type written.
        found: &'static str,
    },
    /// A value could not be read from JSON.
    #[error("userdata key '{key}': not a valid {expected}: {message}")]
    Json {
        /// The key.
        key: String,
        /// The type expected.
        expected: &'static str,
        /// What serde said.
        message: String,
    },
}

/// The blackboard: values by key name.
#[derive(Clone, Default)]
pub struct Userdata {
    slots: HashMap<Arc<str>, AnyValue>,
    written: Option<Vec<Arc<str>>>,
}

impl Userdata {
    /// Empty userdata.
    pub fn new() -> Self {
        Self::default()
    }

    /// Builder style: this userdata with `key` set to `value`.
    pub fn with<T: Value>(mut self, key: &Key<T>, value: T) -> Self {
        self.insert(key, value);
        self
    }

    /// Sets `key` to `value`.
    pub fn insert<T: Value>(&mut self, key: &Key<T>, value: T) {
        self.insert_value(key.name(), AnyValue::new(value));
    }

    /// Sets a key by name to a type-erased value.
    pub fn insert_value(&mut self, name: &str, value: AnyValue) {
        let name: Arc<str> = match self.slots.get_key_value(name) {
            Some((existing, _)) => existing.clone(),
            None => Arc::from(name),
        };
        if let Some(written) = &mut self.written {
            written.push(name.clone());
        }
        self.slots.insert(name, value);
    }

    /// Sets a key from JSON, typed by `spec` (for initial userdata given in files).
    pub fn insert_json(
        &mut self,
        spec: &KeySpec,
        json: serde_json::Value,
    ) -> Result<(), UserdataError> {
        let value = spec
            .value_type()
            .from_json(json)
            .map_err(|e| UserdataError::Json {
                key: spec.name().to_string(),
                expected: spec.value_type().name(),
                message: e.to_string(),
            })?;
        self.insert_value(spec.name(), value);
        Ok(())
    }

    /// The value of `key`, cloned.
    pub fn get<T: Value>(&self, key: &Key<T>) -> Result<T, UserdataError> {
        self.get_ref(key.name()).cloned()
    }

    /// A reference to the value named `name`, if it is a `T`.
    pub fn get_ref<T: Value>(&self, name: &str) -> Result<&T, UserdataError> {
        let value = self.value(name).ok_or_else(|| UserdataError::Missing {
            key: name.to_string(),
        })?;
        value
            .downcast_ref::<T>()
            .ok_or_else(|| UserdataError::WrongType {
                key: name.to_string(),
                expected: std::any::type_name::<T>(),
                found: value.value_type().name(),
            })
    }

    /// The type-erased value named `name`.
    pub fn value(&self, name: &str) -> Option<&AnyValue> {
        self.slots.get(name)
    }

    /// Removes a key, returning its value.
    pub fn remove(&mut self, name: &str) -> Option<AnyValue> {
        self.slots.remove(name)
    }

    /// Whether `name` holds a value.
    pub fn contains(&self, name: &str) -> bool {
        self.slots.contains_key(name)
    }

    /// The key names, sorted.
    pub fn keys(&self) -> Vec<&str> {
        let mut keys: Vec<&str> = self.slots.keys().map(|k| k.as_ref()).collect();
        keys.sort_unstable();
        keys
    }

    /// The number of keys holding values.
    pub fn len(&self) -> usize {
        self.slots.len()
    }

    /// Whether no key holds a value.
    pub fn is_empty(&self) -> bool {
        self.slots.is_empty()
    }

    /// All values as a JSON object (values that fail to serialise are left out).
    pub fn to_json(&self) -> serde_json::Map<String, serde_json::Value> {
        let mut keys: Vec<&Arc<str>> = self.slots.keys().collect();
        keys.sort_unstable();
        keys.into_iter()
            .filter_map(|k| {
                let v = self.slots.get(k)?.to_json().ok()?;
                Some((k.to_string(), v))
            })
            .collect()
    }

    /// A copy that records which keys are written to it (for concurrent children).
    pub(crate) fn tracked_copy(&self) -> Self {
        Userdata {
            slots: self.slots.clone(),
            written: Some(Vec::new()),
        }
    }

    /// Copies the keys written to `other` (a tracked copy) into this userdata.
    pub(crate) fn merge_written(&mut self, other: &mut Userdata) {
        if let Some(written) = other.written.as_mut() {
            for name in written.drain(..) {
                if let Some(v) = other.slots.get(&name) {
                    self.insert_value(&name, v.clone());
                }
            }
        }
    }
}

impl fmt::Debug for Userdata {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut keys: Vec<&Arc<str>> = self.slots.keys().collect();
        keys.sort_unstable();
        let mut map = f.debug_map();
        for k in keys {
            map.entry(&k.as_ref(), &self.slots[k]);
        }
        map.finish()
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;

    const ROOMS: Key<Vec<String>> = Key::new("rooms");
    const COUNT: Key<u32> = Key::new("count");

    #[test]
    fn typed_round_trip_and_type_errors() {
        let mut ud = Userdata::new().with(&ROOMS, vec!["a".into()]);
        ud.insert(&COUNT, 3);
        assert_eq!(ud.get(&COUNT).unwrap(), 3);
        assert_eq!(ud.get(&ROOMS).unwrap(), vec!["a".to_string()]);
        let wrong: Key<String> = Key::new("count");
        assert!(matches!(
            ud.get(&wrong),
            Err(UserdataError::WrongType { .. })
        ));
        assert!(matches!(
            ud.get(&Key::<u8>::new("nope")),
            Err(UserdataError::Missing { .. })
        ));
    }

    #[test]
    fn json_in_and_out() {
        let mut ud = Userdata::new();
        ud.insert_json(&COUNT.spec(), serde_json::json!(7)).unwrap();
        assert_eq!(ud.get(&COUNT).unwrap(), 7);
        let err = ud
            .insert_json(&COUNT.spec(), serde_json::json!("seven"))
            .unwrap_err();
        assert!(err.to_string().contains("count"), "{err}");
        assert_eq!(ud.to_json()["count"], serde_json::json!(7));
    }

    #[test]
    fn tracked_copy_merges_only_writes() {
        let mut ud = Userdata::new().with(&COUNT, 1);
        let mut copy = ud.tracked_copy();
        copy.insert(&ROOMS, vec![]);
        ud.insert(&COUNT, 2);
        ud.merge_written(&mut copy);
        assert_eq!(ud.get(&COUNT).unwrap(), 2);
        assert!(ud.contains("rooms"));
    }
}
