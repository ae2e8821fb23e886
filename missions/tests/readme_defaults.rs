//! The README's table of behaviours states each parameter's default as the code has it: every
//! default in a behaviour's parameter schema (taken from its `Default`) appears in its row as
//! `` `name` (DEFAULT``.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use serde_json::Value;

fn readme() -> String {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../README.md");
    std::fs::read_to_string(path).unwrap()
}

/// How the README writes a default: numbers plain, strings in backticks.
fn written(value: &Value) -> Option<String> {
    match value {
        Value::Number(n) => Some(n.to_string()),
        Value::String(s) => Some(format!("`{s}`")),
        _ => None,
    }
}

#[test]
fn every_default_in_the_behaviour_table_is_the_codes() {
    let readme = readme();
    let registry = roomtour_missions::mission::catalog::standard();
    let mut checked = 0;
    let mut wrong = Vec::new();
    for ty in registry.types() {
        let row = readme
            .lines()
            .find(|l| l.starts_with(&format!("| `{}` |", ty.name)))
            .unwrap_or_else(|| panic!("README has no row for `{}`", ty.name));
        let schema = serde_json::to_value(&ty.params_schema).unwrap();
        let Some(props) = schema["properties"].as_object() else {
            continue;
        };
        for (name, prop) in props {
            let Some(default) = prop.get("default").and_then(written) else {
                continue;
            };
            checked += 1;
            let expected = format!("`{name}` ({default}");
            if !row.contains(&expected) {
                wrong.push(format!("{}: expected {expected}", ty.name));
            }
        }
    }
    assert!(
        checked >= 20,
        "only {checked} defaults found in the schemas"
    );
    assert!(
        wrong.is_empty(),
        "README defaults differ from the code:\n{}",
        wrong.join("\n")
    );
}

#[test]
fn the_robot_radius_in_the_readme_is_the_codes() {
    let readme = readme();
    let radius = roomtour_robot::DEFAULT_ROBOT_RADIUS_M;
    for needle in [
        format!("`--robot-radius` ({radius} m)"),
        format!("The robot radius is the behaviours' default ({radius} m)"),
    ] {
        assert!(readme.contains(&needle), "README lacks {needle:?}");
    }
}
