//! [`ForEach`]: run a body once per item of a list key (e.g. once per room).

use std::sync::Arc;

use async_trait::async_trait;

use super::{check_children, require_outcome, union};
use crate::context::Context;
use crate::error::{BuildError, StateError};
use crate::keyflow::{KeyTypes, push_unique};
use crate::outcome::Outcome;
use crate::state::{Child, State};
use crate::structure::StructureNode;
use crate::userdata::{AnyValue, Key, KeySpec, UserdataError, Value};

type Split = fn(&AnyValue, &KeySpec) -> Result<Vec<AnyValue>, UserdataError>;

fn split_typed<T: Value>(list: &AnyValue, _item: &KeySpec) -> Result<Vec<AnyValue>, UserdataError> {
    let items = list
        .downcast_ref::<Vec<T>>()
        .ok_or_else(|| UserdataError::WrongType {
            key: String::new(),
            expected: std::any::type_name::<Vec<T>>(),
            found: list.value_type().name(),
        })?;
    Ok(items.iter().cloned().map(AnyValue::new).collect())
}

/// For lists whose types are known only at run time: through JSON.
fn split_json(list: &AnyValue, item: &KeySpec) -> Result<Vec<AnyValue>, UserdataError> {
    let json_error = |message: String| UserdataError::Json {
        key: item.name().to_string(),
        expected: item.value_type().name(),
        message,
    };
    let json = list.to_json().map_err(|e| json_error(e.to_string()))?;
    let serde_json::Value::Array(values) = json else {
        return Err(json_error(format!(
            "the list key holds a {}, which is not a JSON array",
            list.value_type().name()
        )));
    };
    values
        .into_iter()
        .map(|v| {
            item.value_type()
                .from_json(v)
                .map_err(|e| json_error(e.to_string()))
        })
        .collect()
}

/// Runs its body once per item of the list key, in order, writing each item to the item key
/// (and its index to the optional index key) first. A body outcome in `continue_on` (default
/// `succeeded`) goes on to the next item; any other ends the loop with that outcome. When the
/// list is exhausted the loop ends with the exhausted outcome (default `succeeded`).
pub struct ForEach {
    name: Arc<str>,
    list: KeySpec,
    item: KeySpec,
    index: Option<Key<usize>>,
    split: Split,
    body: Child,
    continue_on: Vec<Outcome>,
    exhausted: Outcome,
    outcomes: Vec<Outcome>,
    inputs: Vec<KeySpec>,
    outputs: Vec<KeySpec>,
}

impl ForEach {
    /// Runs `body` (child name `body_name`) for each item of `list`, written to `item`.
    pub fn builder<T: Value>(
        name: impl Into<Arc<str>>,
        list: Key<Vec<T>>,
        item: Key<T>,
        body_name: impl Into<Arc<str>>,
        body: impl State + 'static,
    ) -> ForEachBuilder {
        let body = Child::new(body_name, Box::new(body));
        let mut builder = Self::dynamic(name, list.spec(), item.spec(), body);
        builder.0.split = split_typed::<T>;
        builder
    }

    /// Like [`ForEach::builder`] with key types known only at run time (for loaders): the list
    /// value must serialise to a JSON array whose elements read as the item type.
    pub fn dynamic(
        name: impl Into<Arc<str>>,
        list: KeySpec,
        item: KeySpec,
        body: Child,
    ) -> ForEachBuilder {
        ForEachBuilder(ForEach {
            name: name.into(),
            list,
            item,
            index: None,
            split: split_json,
            body,
            continue_on: vec![Outcome::SUCCEEDED],
            exhausted: Outcome::SUCCEEDED,
            outcomes: Vec::new(),
            inputs: Vec::new(),
            outputs: Vec::new(),
        })
    }
}

/// Builds a [`ForEach`] (the loop itself, its outcomes and keys worked out by `build`).
pub struct ForEachBuilder(ForEach);

impl ForEachBuilder {
    /// Body outcomes that go on to the next item (default `succeeded`).
    pub fn continue_on(mut self, outcomes: impl IntoIterator<Item = impl Into<Outcome>>) -> Self {
        self.0.continue_on = crate::outcome::outcomes(outcomes);
        self
    }

    /// The outcome when every item was done (default `succeeded`).
    pub fn exhausted(mut self, outcome: impl Into<Outcome>) -> Self {
        self.0.exhausted = outcome.into();
        self
    }

    /// Writes the item's index (from 0) to `key` too.
    pub fn index_key(mut self, key: Key<usize>) -> Self {
        self.0.index = Some(key);
        self
    }

    /// Remaps a key of the body.
    pub fn remap(mut self, from: impl Into<Arc<str>>, to: impl Into<Arc<str>>) -> Self {
        self.0.body.add_remap(from.into(), to.into());
        self
    }

    /// Checks and builds.
    pub fn build(self) -> Result<ForEach, BuildError> {
        let this = self.0;
        let name = this.name.as_ref();
        check_children(name, std::slice::from_ref(&this.body))?;
        for o in &this.continue_on {
            require_outcome(name, &this.body, o)?;
        }
        let mut outcomes = vec![this.exhausted.clone()];
        let rest: Vec<Outcome> = this
            .body
            .outcomes()
            .iter()
            .filter(|o| !this.continue_on.contains(o))
            .cloned()
            .collect();
        union(&mut outcomes, &rest);

        let mut types = KeyTypes::default();
        types.add(name, "list", &this.list)?;
        types.add(name, "item", &this.item)?;
        let index_spec = this.index.as_ref().map(Key::spec);
        if let Some(ix) = &index_spec {
            types.add(name, "index", ix)?;
        }
        let (r, w) = (this.body.input_keys(), this.body.output_keys());
        types.add_all(name, this.body.name(), &r)?;
        types.add_all(name, this.body.name(), &w)?;
        let mut inputs = vec![this.list.clone()];
        let provided = |k: &KeySpec| {
            k.name() == this.item.name()
                || index_spec.as_ref().is_some_and(|i| i.name() == k.name())
        };
        for k in r {
            if !provided(&k) {
                push_unique(&mut inputs, k);
            }
        }
        let mut outputs = vec![this.item.clone()];
        if let Some(ix) = index_spec {
            push_unique(&mut outputs, ix);
        }
        w.into_iter().for_each(|k| push_unique(&mut outputs, k));
        Ok(ForEach {
            outcomes,
            inputs,
            outputs,
            ..this
        })
    }
}

#[async_trait]
impl State for ForEach {
    container_face!();

    fn describe(&self, name: &str) -> StructureNode {
        let each = format!(
            "for each {} in {} (exhausted: {})",
            self.item.name(),
            self.list.name(),
            self.exhausted
        );
        super::describe_single(
            self,
            name,
            "ForEach",
            &self.body,
            &self.continue_on,
            vec![each],
        )
    }
    async fn execute(&mut self, ctx: &mut Context<'_>) -> Result<Outcome, StateError> {
        let list = ctx.value(self.list.name())?.clone();
        let items = (self.split)(&list, &self.item).map_err(|e| match e {
            UserdataError::WrongType {
                expected, found, ..
            } => UserdataError::WrongType {
                key: self.list.name().to_string(),
                expected,
                found,
            },
            e => e,
        })?;
        for (i, item) in items.into_iter().enumerate() {
            ctx.set_value(self.item.name(), item)?;
            if let Some(k) = &self.index {
                ctx.set(k, i)?;
            }
            let outcome = run_child!(ctx, &mut self.body)?;
            if ctx.preempt_requested() || outcome.is_preempted() {
                return Ok(Outcome::PREEMPTED);
            }
            if !self.continue_on.contains(&outcome) {
                return Ok(outcome);
            }
        }
        Ok(self.exhausted.clone())
    }
}
