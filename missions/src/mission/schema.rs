//! The JSON Schema of mission files (`roomtour schema`): generated from the loader's own types
//! ([`crate::mission::format`]) and refined with every registered behaviour's parameter schema.

use serde_json::{Value, json};

use crate::mission::format::MissionFile;
use crate::mission::registry::Registry;

/// The schema of mission files, with per-behaviour parameter schemas.
pub fn mission_schema(registry: &Registry) -> Value {
    let mut schema = schemars::schema_for!(MissionFile).to_value();
    let mut behaviors = serde_json::Map::new();
    let mut names = Vec::new();
    let mut rules = Vec::new();
    for ty in registry.types() {
        let mut params = ty.params_schema.clone().to_value();
        if let Some(o) = params.as_object_mut() {
            o.remove("$schema");
            o.insert("description".into(), Value::String(ty.summary.clone()));
        }
        // Definitions of parameter types move up so their `$ref`s resolve from the root.
        let defs = params
            .as_object_mut()
            .and_then(|o| o.remove("$defs"))
            .and_then(|d| d.as_object().cloned());
        if let Some(defs) = defs {
            let root_defs = schema
                .as_object_mut()
                .map(|o| o.entry("$defs").or_insert_with(|| json!({})));
            if let Some(Value::Object(root_defs)) = root_defs {
                for (k, v) in defs {
                    root_defs.entry(k).or_insert(v);
                }
            }
        }
        names.push(Value::String(ty.name.clone()));
        rules.push(json!({
            "if": {"properties": {"behavior": {"const": ty.name}}, "required": ["behavior"]},
            "then": {"properties": {"params": {"$ref": format!("#/$defs/behaviors/{}", ty.name)}}},
        }));
        behaviors.insert(ty.name.clone(), params);
    }
    if let Some(defs) = schema.get_mut("$defs").and_then(Value::as_object_mut) {
        defs.insert("behaviors".into(), Value::Object(behaviors));
        if let Some(state) = defs.get_mut("StateSpec").and_then(Value::as_object_mut) {
            if let Some(b) = state
                .get_mut("properties")
                .and_then(|p| p.get_mut("behavior"))
                .and_then(Value::as_object_mut)
            {
                b.insert("enum".into(), Value::Array(names));
                b.remove("type");
            }
            state.insert("allOf".into(), Value::Array(rules));
        }
    }
    schema
}
