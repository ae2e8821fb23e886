//! Checks on a scenario beyond its types (which fields go together, ranges), each located at
//! the field it concerns.

use crate::mission::diagnostic::{Diagnostic, Diagnostics, Loc};
use crate::mission::yaml::Node;

use super::format::{ReplyKind, Rule, ScenarioFile};

/// The location of the value at `path` (mapping keys, or sequence indices as numbers); the
/// deepest part of the path that exists when the rest does not.
pub(crate) fn loc(node: &Node, path: &[&str]) -> Loc {
    let mut at = node;
    for part in path {
        let next = match at.as_seq() {
            Some(items) => part.parse::<usize>().ok().and_then(|i| items.get(i)),
            None => at.get(part),
        };
        match next {
            Some(n) => at = n,
            None => break,
        }
    }
    at.loc.clone()
}

struct Checker<'a> {
    node: &'a Node,
    problems: Diagnostics,
}

impl Checker<'_> {
    fn fail(&mut self, path: &[&str], message: impl Into<String>) {
        let d = Diagnostic::new(loc(self.node, path), message);
        self.problems.push(d);
    }

    fn positive(&mut self, path: &[&str], value: Option<f64>) {
        if let Some(v) = value
            && !(v.is_finite() && v > 0.0)
        {
            self.fail(
                path,
                format!("`{}`: expected a number > 0, found {v}", path.join(".")),
            );
        }
    }

    fn non_negative(&mut self, path: &[&str], value: Option<f64>) {
        if let Some(v) = value
            && !(v.is_finite() && v >= 0.0)
        {
            self.fail(
                path,
                format!("`{}`: expected a number ≥ 0, found {v}", path.join(".")),
            );
        }
    }

    fn count(&mut self, path: &[&str], value: Option<usize>) {
        if value == Some(0) {
            self.fail(path, format!("`{}`: counts from 1", path.join(".")));
        }
    }

    fn pose(&mut self, path: &[&str], pose: &[f64]) {
        if !(2..=3).contains(&pose.len()) || pose.iter().any(|v| !v.is_finite()) {
            self.fail(
                path,
                format!(
                    "`{}`: expected [x, y] or [x, y, yaw] (finite numbers)",
                    path.join(".")
                ),
            );
        }
    }

    fn rules(&mut self, action: &str, rules: &[Rule]) {
        for (i, r) in rules.iter().enumerate() {
            let i = i.to_string();
            let at = |f: &'static str| [action, i.as_str(), f];
            let only = |field: &str, allowed: &[&str]| {
                (!allowed.contains(&action)).then(|| {
                    format!(
                        "`{field}` does not apply to `{action}` rules (only to {})",
                        allowed.join(", ")
                    )
                })
            };
            let checks = [
                (
                    r.purpose.is_some(),
                    "purpose",
                    only("purpose", &["navigate"]),
                ),
                (
                    r.room.is_some(),
                    "room",
                    only("room", &["navigate", "clean"]),
                ),
                (
                    r.region.is_some(),
                    "region",
                    only("region", &["navigate", "clean"]),
                ),
                (r.tool.is_some(), "tool", only("tool", &["change_tool"])),
                (r.error.is_some(), "error", only("error", &["navigate"])),
                (r.code.is_some(), "code", only("code", &["navigate"])),
            ];
            for (given, field, problem) in checks {
                if let (true, Some(message)) = (given, problem) {
                    self.fail(&at(field), message);
                }
            }
            if r.reply != ReplyKind::Fail {
                for (given, field) in [
                    (r.reason.is_some(), "reason"),
                    (r.error.is_some(), "error"),
                    (r.code.is_some(), "code"),
                ] {
                    if given {
                        self.fail(&at(field), format!("`{field}` needs `reply: fail`"));
                    }
                }
            }
            self.count(&at("call"), r.call);
            self.count(&at("times"), r.times);
            self.non_negative(&at("after_s"), r.after_s);
            if let Some(region) = &r.region
                && (region.min[0] > region.max[0] || region.min[1] > region.max[1])
            {
                self.fail(&at("region"), "`region`: `min` must not exceed `max`");
            }
        }
    }
}

/// Every problem of `spec` (read from `node`); `is_file`: a scenario file, which must say
/// `version: 1`.
pub(crate) fn check(node: &Node, spec: &ScenarioFile, is_file: bool) -> Diagnostics {
    let mut c = Checker {
        node,
        problems: Diagnostics::default(),
    };
    match spec.version {
        Some(1) => {}
        None if !is_file => {}
        None => c.fail(&[], "missing `version: 1`"),
        Some(v) => c.fail(&["version"], format!("`version`: expected 1, found {v}")),
    }
    if let Some(map) = &spec.map {
        match (&map.file, &map.rows) {
            (Some(_), Some(_)) => {
                c.fail(&["map", "rows"], "`map`: give `file` or `rows`, not both")
            }
            (None, None) => c.fail(&["map"], "`map`: expected `file: PATH` or `rows: [...]`"),
            (Some(_), None) => {
                if map.resolution.is_some() || map.origin.is_some() {
                    c.fail(
                        &["map", "file"],
                        "`map`: `resolution` and `origin` are for inline `rows` (a map file has its own)",
                    );
                }
            }
            (None, Some(rows)) => {
                let width = rows.first().map_or(0, |r| r.chars().count());
                if width == 0 {
                    c.fail(
                        &["map", "rows"],
                        "`map.rows`: expected rows of at least one cell",
                    );
                }
                for (i, row) in rows.iter().enumerate() {
                    let n = row.chars().count();
                    if n != width {
                        c.fail(
                            &["map", "rows", &i.to_string()],
                            format!("`map.rows`: row {} has {n} cells, row 1 has {width}", i + 1),
                        );
                    }
                    if let Some(bad) = row.chars().find(|ch| !matches!(ch, '#' | '.' | ' ' | '?')) {
                        c.fail(
                            &["map", "rows", &i.to_string()],
                            format!(
                                "`map.rows`: `{bad}` in row {}: expected `#`, `.`, ` ` or `?`",
                                i + 1
                            ),
                        );
                    }
                }
                c.positive(&["map", "resolution"], map.resolution);
            }
        }
    }
    if let Some(start) = &spec.start {
        c.pose(&["start"], start);
    }
    c.positive(&["speed_m_s"], spec.speed_m_s);
    c.non_negative(&["tool_change_s"], spec.tool_change_s);
    c.non_negative(&["clean_s"], spec.clean_s);
    c.positive(&["sight_m"], spec.sight_m);
    c.positive(&["clean_radius_m"], spec.clean_radius_m);
    c.positive(&["max_sim_time_s"], spec.max_sim_time_s);
    if let Some(w) = &spec.wagon {
        c.positive(&["wagon", "reach_m"], w.reach_m);
    }
    for (action, rules) in [
        ("navigate", &spec.navigate),
        ("change_tool", &spec.change_tool),
        ("clean", &spec.clean),
    ] {
        if let Some(rules) = rules {
            c.rules(action, rules);
        }
    }
    for (i, r) in spec.detector.iter().flatten().enumerate() {
        let i = i.to_string();
        c.count(&["detector", &i, "call"], r.call);
        c.count(&["detector", &i, "times"], r.times);
    }
    for (i, d) in spec.detections.iter().flatten().enumerate() {
        let i = i.to_string();
        c.pose(&["detections", &i, "pose"], &d.pose);
        match (d.near.is_some(), d.at_s.is_some()) {
            (true, true) => c.fail(
                &["detections", &i, "at_s"],
                "a detection has `near` or `at_s`, not both",
            ),
            (false, false) => c.fail(
                &["detections", &i],
                "a detection needs a condition: `near: [x, y]` (with `within_m`) or `at_s: T`",
            ),
            _ => {}
        }
        if d.within_m.is_some() && d.near.is_none() {
            c.fail(&["detections", &i, "within_m"], "`within_m` needs `near`");
        }
        c.positive(&["detections", &i, "within_m"], d.within_m);
        c.non_negative(&["detections", &i, "at_s"], d.at_s);
        if d.repeat && d.at_s.is_some() {
            c.fail(
                &["detections", &i, "repeat"],
                "`repeat` needs `near` (a time comes once)",
            );
        }
    }
    for (i, v) in spec.interventions.iter().flatten().enumerate() {
        let i = i.to_string();
        let given = [v.at_s.is_some(), v.on_enter.is_some(), v.on_event.is_some()];
        if given.iter().filter(|g| **g).count() != 1 {
            c.fail(
                &["interventions", &i],
                "an intervention needs exactly one of `at_s`, `on_enter`, `on_event`",
            );
        }
        if v.nth.is_some() && v.at_s.is_some() {
            c.fail(
                &["interventions", &i, "nth"],
                "`nth` is for `on_enter` and `on_event`",
            );
        }
        c.count(&["interventions", &i, "nth"], v.nth);
        c.non_negative(&["interventions", &i, "at_s"], v.at_s);
        c.non_negative(&["interventions", &i, "after_s"], v.after_s);
    }
    c.problems
}
