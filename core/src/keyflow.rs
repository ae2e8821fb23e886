//! Build-time key checking shared by the containers: one type per key name, and which keys a
//! container needs from outside.

use std::collections::{BTreeMap, BTreeSet};
use std::sync::Arc;

use crate::error::{BuildError, KeyTypeConflict};
use crate::userdata::{KeySpec, ValueType};

/// Every key name of a container with the type and the first user, to catch a key used with
/// two types.
#[derive(Default)]
pub(crate) struct KeyTypes {
    seen: BTreeMap<Arc<str>, (String, ValueType)>,
}

impl KeyTypes {
    pub(crate) fn add(
        &mut self,
        container: &str,
        who: &str,
        spec: &KeySpec,
    ) -> Result<(), BuildError> {
        match self.seen.get(spec.name()) {
            Some((first, ty)) if *ty != spec.value_type() => {
                Err(BuildError::KeyTypeMismatch(Box::new(KeyTypeConflict {
                    container: container.to_string(),
                    key: spec.name().to_string(),
                    first: first.clone(),
                    first_type: ty.name(),
                    second: who.to_string(),
                    second_type: spec.value_type().name(),
                })))
            }
            Some(_) => Ok(()),
            None => {
                self.seen.insert(
                    spec.name_arc().clone(),
                    (who.to_string(), spec.value_type()),
                );
                Ok(())
            }
        }
    }

    pub(crate) fn add_all<'k>(
        &mut self,
        container: &str,
        who: &str,
        specs: impl IntoIterator<Item = &'k KeySpec>,
    ) -> Result<(), BuildError> {
        for spec in specs {
            self.add(container, who, spec)?;
        }
        Ok(())
    }
}

/// Adds `spec` to `list` unless a key of that name is already there.
pub(crate) fn push_unique(list: &mut Vec<KeySpec>, spec: KeySpec) {
    if !list.iter().any(|k| k.name() == spec.name()) {
        list.push(spec);
    }
}

/// Keys of `reads` not in `written`: what must come from outside.
pub(crate) fn needed<'k>(
    reads: impl IntoIterator<Item = &'k KeySpec>,
    written: &BTreeSet<Arc<str>>,
    out: &mut Vec<KeySpec>,
) {
    for spec in reads {
        if !written.contains(spec.name()) {
            push_unique(out, spec.clone());
        }
    }
}

/// The names of `specs`.
pub(crate) fn names<'k>(specs: impl IntoIterator<Item = &'k KeySpec>) -> BTreeSet<Arc<str>> {
    specs.into_iter().map(|k| k.name_arc().clone()).collect()
}
