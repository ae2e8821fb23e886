//! The behaviour registry: which behaviour type names a mission file may use, their parameter
//! types (serde + JSON Schema) and how to make a state from them.
//!
//! Parameters are checked in two passes so that a user sees every problem at once: first every
//! key against the parameter type's schema (unknown keys, with a "did you mean"), then the
//! values by deserializing the parameter type from the located YAML tree (a wrong type points
//! at the value).

use std::collections::BTreeMap;
use std::sync::Arc;

use roomtour_behaviors::states::ParamError;
use schemars::{JsonSchema, Schema};
use serde::de::DeserializeOwned;

use crate::mission::diagnostic::{Diagnostic, Loc, did_you_mean};
use crate::mission::format::{Located, Params};
use crate::mission::yaml::{Node, NodeDeserializer, NodeError, NodeKind};

/// A made state, as the executor takes it.
pub type BoxedState = Box<dyn roomtour_core::State>;

/// What behaviours are made with: the robot they drive and what the mission's behaviours
/// share (maps, detection session, settings).
#[derive(Clone)]
pub struct Env {
    /// The robot (simulator, mock or ROS 2).
    pub robot: roomtour_robot::Robot,
    /// The shared mission context of roomtour-behaviors.
    pub mission: Arc<roomtour_behaviors::states::MissionContext>,
}

impl std::fmt::Debug for Env {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Env").finish_non_exhaustive()
    }
}

type Make = Arc<dyn Fn(&Node, &Env) -> Result<BoxedState, NodeError> + Send + Sync>;

/// Where a parameter is written: its key's location, else the parameters' mapping.
fn param_loc(node: &Node, field: &str) -> Loc {
    node.as_map()
        .and_then(|m| m.iter().find(|(k, _)| k.as_str() == Some(field)))
        .map(|(_, v)| v.loc.clone())
        .unwrap_or_else(|| node.loc.clone())
}

/// One behaviour type.
#[derive(Clone)]
pub struct BehaviorType {
    /// Its name in mission files.
    pub name: String,
    /// One line on what it does.
    pub summary: String,
    /// The JSON Schema of its parameters.
    pub params_schema: Schema,
    /// The parameter names it accepts (from the schema), or `None` when it takes any.
    pub param_names: Option<Vec<String>>,
    /// Parameters it requires.
    pub required: Vec<String>,
    make: Make,
}

impl std::fmt::Debug for BehaviorType {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("BehaviorType")
            .field("name", &self.name)
            .finish_non_exhaustive()
    }
}

/// Behaviour types by name.
#[derive(Debug, Clone, Default)]
pub struct Registry {
    types: BTreeMap<String, BehaviorType>,
}

impl Registry {
    /// An empty registry.
    pub fn new() -> Self {
        Self::default()
    }

    /// Registers behaviour `name` with parameter type `P`, made by `make` (which may refuse
    /// parameter values that make no sense).
    pub fn register<P, F>(&mut self, name: &str, summary: &str, make: F)
    where
        P: DeserializeOwned + JsonSchema + 'static,
        F: Fn(P, &Env) -> Result<BoxedState, ParamError> + Send + Sync + 'static,
    {
        let params_schema = schemars::schema_for!(P);
        // Only a closed parameter type (`deny_unknown_fields`) has a fixed set of names.
        let closed =
            params_schema.get("additionalProperties") == Some(&serde_json::Value::Bool(false));
        let param_names = closed.then(|| {
            params_schema
                .get("properties")
                .and_then(|p| p.as_object())
                .map(|p| p.keys().cloned().collect::<Vec<_>>())
                .unwrap_or_default()
        });
        let required = params_schema
            .get("required")
            .and_then(|r| r.as_array())
            .map(|r| {
                r.iter()
                    .filter_map(|v| v.as_str().map(str::to_string))
                    .collect()
            })
            .unwrap_or_default();
        let make: Make = Arc::new(move |node: &Node, env: &Env| {
            let params: P = NodeDeserializer::read(node)?;
            make(params, env).map_err(|p| NodeError {
                loc: Some(param_loc(node, &p.field)),
                message: format!("`{}`: {}", p.field, p.message),
            })
        });
        self.types.insert(
            name.to_string(),
            BehaviorType {
                name: name.to_string(),
                summary: summary.to_string(),
                params_schema,
                param_names,
                required,
                make,
            },
        );
    }

    /// The behaviour type called `name`.
    pub fn get(&self, name: &str) -> Option<&BehaviorType> {
        self.types.get(name)
    }

    /// Every behaviour type, by name.
    pub fn types(&self) -> impl Iterator<Item = &BehaviorType> {
        self.types.values()
    }

    /// Makes the state of a behaviour written in a mission file, or says everything that is
    /// wrong with it.
    pub fn make(
        &self,
        name: &Located<String>,
        params: Option<&Located<Params>>,
        env: &Env,
    ) -> Result<BoxedState, Vec<Diagnostic>> {
        let Some(ty) = self.get(&name.value) else {
            let mut d = Diagnostic::new(
                name.loc.clone(),
                format!("unknown behaviour `{}`", name.value),
            );
            d = match did_you_mean(&name.value, self.types.keys().map(String::as_str)) {
                Some(s) => d.with_hint(format!("did you mean `{s}`?")),
                None => d.with_hint(
                    "`roomtour schema` lists the behaviours; known: ".to_string()
                        + &self.types.keys().cloned().collect::<Vec<_>>().join(", "),
                ),
            };
            return Err(vec![d]);
        };
        let empty;
        let node = match params {
            Some(p) if p.value.0.kind != NodeKind::Null => &p.value.0,
            Some(p) => {
                empty = Node {
                    kind: NodeKind::Map(Vec::new()),
                    loc: p.loc.clone(),
                };
                &empty
            }
            None => {
                empty = Node {
                    kind: NodeKind::Map(Vec::new()),
                    loc: name.loc.clone(),
                };
                &empty
            }
        };
        let mut errors = Vec::new();
        if let (Some(names), Some(entries)) = (&ty.param_names, node.as_map()) {
            for (k, _) in entries {
                let key = k.key_text();
                if !names.contains(&key) {
                    let d = Diagnostic::new(
                        k.loc.clone(),
                        format!("behaviour `{}` has no parameter `{key}`", ty.name),
                    );
                    errors.push(match did_you_mean(&key, names.iter().map(String::as_str)) {
                        Some(s) => d.with_hint(format!("did you mean `{s}`?")),
                        None if names.is_empty() => {
                            d.with_hint(format!("`{}` takes no parameters", ty.name))
                        }
                        None => d.with_hint(format!("its parameters: {}", names.join(", "))),
                    });
                }
            }
        }
        if let Some(entries) = node.as_map() {
            for r in &ty.required {
                if !entries.iter().any(|(k, _)| k.as_str() == Some(r)) {
                    errors.push(Diagnostic::new(
                        params
                            .map(|p| p.loc.clone())
                            .unwrap_or_else(|| name.loc.clone()),
                        format!("behaviour `{}` needs parameter `{r}`", ty.name),
                    ));
                }
            }
        }
        if !errors.is_empty() {
            return Err(errors);
        }
        (ty.make)(node, env).map_err(|e| {
            let loc: Loc = e.loc.clone().unwrap_or_else(|| node.loc.clone());
            vec![
                Diagnostic::new(loc, format!("parameter of `{}`: {}", ty.name, e.message))
                    .with_hint(format!(
                        "`roomtour schema` shows the parameters of `{}`",
                        ty.name
                    )),
            ]
        })
    }
}
