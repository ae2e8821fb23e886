//! Checks a run against a case's expectations; every mismatch is one line saying what was
//! expected and what happened.

use std::collections::BTreeSet;

use roomtour_core::EventKind;
use serde_json::Value;

use super::format::Expect;
use super::run::CaseRun;
use crate::output::report::RoomStatus;
use crate::scenario::script::path_ends_with;

/// Steps of the run's path shown with a failure before it is cut short.
pub const PATH_SHOWN: usize = 40;

/// The state paths the run entered, in order, below the root (`A/B`).
pub fn entered(run: &CaseRun, root: &str) -> Vec<String> {
    run.events
        .iter()
        .filter(|e| matches!(e.kind, EventKind::Enter))
        .filter_map(|e| below_root(&e.path, root))
        .collect()
}

fn below_root(path: &str, root: &str) -> Option<String> {
    path.strip_prefix(root)
        .and_then(|p| p.strip_prefix('/'))
        .map(str::to_owned)
}

/// The run's path: each state's outcome in order, `STATE=outcome`, below the root.
pub fn path(run: &CaseRun, root: &str) -> Vec<String> {
    run.events
        .iter()
        .filter_map(|e| match &e.kind {
            EventKind::Outcome { outcome, .. } => {
                below_root(&e.path, root).map(|p| format!("{p}={outcome}"))
            }
            _ => None,
        })
        .collect()
}

/// The path shown with a failure: the first [`PATH_SHOWN`] steps.
pub fn path_text(run: &CaseRun, root: &str) -> String {
    let steps = path(run, root);
    let mut text = steps
        .iter()
        .take(PATH_SHOWN)
        .cloned()
        .collect::<Vec<_>>()
        .join(" → ");
    if steps.len() > PATH_SHOWN {
        text.push_str(&format!(" → … ({} more steps)", steps.len() - PATH_SHOWN));
    }
    text
}

/// Every mismatch between `run` and `expect` (empty: the case passes).
pub fn check(expect: &Expect, run: &CaseRun, root: &str) -> Vec<String> {
    let mut out = Vec::new();
    if let Some(why) = &run.stopped {
        out.push(format!("run: {why}"));
    }
    if let Some(want) = &expect.outcome
        && *want != run.outcome
    {
        out.push(format!("outcome: expected `{want}`, got `{}`", run.outcome));
    }
    if let Some(want) = &expect.outcome_reason {
        match &run.outcome_reason {
            Some(got) if got.contains(want.as_str()) => {}
            Some(got) => out.push(format!(
                "outcome_reason: expected text containing `{want}`, got `{got}`"
            )),
            None => out.push(format!(
                "outcome_reason: expected text containing `{want}`, got none (outcome `{}`)",
                run.outcome
            )),
        }
    }
    let enters = entered(run, root);
    if let Some(order) = &expect.entered {
        check_order(order, &enters, &mut out);
    }
    for name in expect.entered_any_order.iter().flatten() {
        if !enters.iter().any(|p| path_ends_with(p, name)) {
            out.push(format!("entered_any_order: `{name}` was never entered"));
        }
    }
    for name in expect.not_entered.iter().flatten() {
        let times = enters.iter().filter(|p| path_ends_with(p, name)).count();
        if times > 0 {
            out.push(format!(
                "not_entered: `{name}` was entered {times} time{}",
                if times == 1 { "" } else { "s" }
            ));
        }
    }
    for (key, want) in expect.userdata.iter().flatten() {
        match run.userdata.get(key) {
            Some(got) => subset(want, got, &format!("userdata.{key}"), &mut out),
            None => out.push(format!(
                "userdata.{key}: expected {want}, but the key is not set"
            )),
        }
    }
    if let Some(r) = &expect.report {
        let rooms = &run.report.rooms;
        if let Some(n) = r.room_count
            && n != rooms.len()
        {
            out.push(format!(
                "report.room_count: expected {n}, got {}",
                rooms.len()
            ));
        }
        for (id, want) in r.rooms.iter().flatten() {
            match rooms.iter().find(|x| x.id == *id) {
                Some(got) if got.status == *want => {}
                Some(got) => out.push(format!(
                    "report.rooms.{id}: expected `{}`, got `{}`",
                    want.as_str(),
                    got.status.as_str()
                )),
                None => out.push(format!(
                    "report.rooms.{id}: expected `{}`, but there is no room {id} (rooms: {})",
                    want.as_str(),
                    rooms
                        .iter()
                        .map(|x| x.id.to_string())
                        .collect::<Vec<_>>()
                        .join(", ")
                )),
            }
        }
        if let Some(want) = r.other_rooms {
            let named: BTreeSet<u32> = r.rooms.iter().flatten().map(|(id, _)| *id).collect();
            let wrong: Vec<String> = rooms
                .iter()
                .filter(|x| !named.contains(&x.id) && x.status != want)
                .map(|x| format!("{} is `{}`", x.id, x.status.as_str()))
                .collect();
            if !wrong.is_empty() {
                out.push(format!(
                    "report.other_rooms: expected `{}`, but room {}",
                    want.as_str(),
                    wrong.join(", room ")
                ));
            }
        }
        if let Some(c) = &r.room_counts {
            for (status, want) in [
                (RoomStatus::Inspected, c.inspected),
                (RoomStatus::Unreachable, c.unreachable),
                (RoomStatus::Incomplete, c.incomplete),
                (RoomStatus::NotAttempted, c.not_attempted),
            ] {
                let got = rooms.iter().filter(|x| x.status == status).count();
                if let Some(want) = want
                    && want != got
                {
                    out.push(format!(
                        "report.room_counts.{}: expected {want}, got {got} (rooms: {})",
                        status.as_str(),
                        rooms_summary(run)
                    ));
                }
            }
        }
        if let Some(want) = &r.dirt {
            let mut want = want.clone();
            let mut got: Vec<_> = run.report.dirt.iter().map(|d| d.status).collect();
            let key = |s: &crate::output::report::DirtStatus| *s as u8;
            want.sort_by_key(key);
            got.sort_by_key(key);
            if want != got {
                out.push(format!(
                    "report.dirt: expected {}, got {}",
                    statuses(&want),
                    statuses(&got)
                ));
            }
        }
    }
    if let Some(max) = expect.max_sim_time_s
        && run.sim_time_s > max
    {
        out.push(format!(
            "max_sim_time_s: expected the run to end within {max} s simulated, it took {:.1} s",
            run.sim_time_s
        ));
    }
    out
}

fn statuses<T: serde::Serialize>(list: &[T]) -> String {
    serde_json::to_string(list).unwrap_or_default()
}

/// `order` must be a subsequence of `enters` (matching by path suffix).
fn check_order(order: &[String], enters: &[String], out: &mut Vec<String>) {
    let mut from = 0;
    for (i, name) in order.iter().enumerate() {
        match enters[from..].iter().position(|p| path_ends_with(p, name)) {
            Some(k) => from += k + 1,
            None => {
                let ever = enters.iter().any(|p| path_ends_with(p, name));
                out.push(if i == 0 || !ever {
                    format!("entered: expected `{name}` to be entered, it never was")
                } else {
                    format!(
                        "entered: expected `{name}` after `{}`, but it was entered only before",
                        order[i - 1]
                    )
                });
                return;
            }
        }
    }
}

/// `want` ⊆ `got`: mappings match on the keys given, sequences element by element, numbers
/// within a billionth.
fn subset(want: &Value, got: &Value, at: &str, out: &mut Vec<String>) {
    match (want, got) {
        (Value::Object(w), Value::Object(g)) => {
            for (k, wv) in w {
                match g.get(k) {
                    Some(gv) => subset(wv, gv, &format!("{at}.{k}"), out),
                    None => out.push(format!("{at}.{k}: expected {wv}, but it is absent")),
                }
            }
        }
        (Value::Array(w), Value::Array(g)) => {
            if w.len() != g.len() {
                out.push(format!(
                    "{at}: expected {} items, got {}: {got}",
                    w.len(),
                    g.len()
                ));
                return;
            }
            for (i, (wv, gv)) in w.iter().zip(g).enumerate() {
                subset(wv, gv, &format!("{at}[{i}]"), out);
            }
        }
        (Value::Number(w), Value::Number(g)) => {
            let (w, g) = (
                w.as_f64().unwrap_or(f64::NAN),
                g.as_f64().unwrap_or(f64::NAN),
            );
            if (w - g).abs() > 1e-9 * w.abs().max(1.0) {
                out.push(format!("{at}: expected {w}, got {g}"));
            }
        }
        (w, g) if w == g => {}
        (w, g) => out.push(format!("{at}: expected {w}, got {g}")),
    }
}

/// Room statuses in words, for the line of a passing case (`3 inspected, 1 unreachable`).
pub fn rooms_summary(run: &CaseRun) -> String {
    let mut parts = Vec::new();
    for s in [
        RoomStatus::Inspected,
        RoomStatus::Unreachable,
        RoomStatus::Incomplete,
        RoomStatus::NotAttempted,
    ] {
        let n = run.report.rooms.iter().filter(|r| r.status == s).count();
        if n > 0 {
            parts.push(format!("{n} {}", s.as_str().replace('_', " ")));
        }
    }
    parts.join(", ")
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::json;

    #[test]
    fn subset_reports_each_difference_by_path() {
        let mut out = Vec::new();
        subset(
            &json!({"a": 1, "b": {"c": [1, 2]}, "d": "x"}),
            &json!({"a": 1.0, "b": {"c": [1, 3], "e": 0}, "d": "y"}),
            "userdata.k",
            &mut out,
        );
        assert_eq!(
            out,
            [
                "userdata.k.b.c[1]: expected 2, got 3",
                "userdata.k.d: expected \"x\", got \"y\""
            ]
        );
    }

    #[test]
    fn order_is_a_subsequence() {
        let enters: Vec<String> = ["A", "B/C", "A", "D"]
            .iter()
            .map(|s| s.to_string())
            .collect();
        let mut out = Vec::new();
        check_order(&["A".into(), "C".into(), "D".into()], &enters, &mut out);
        assert!(out.is_empty(), "{out:?}");
        check_order(&["D".into(), "C".into()], &enters, &mut out);
        assert_eq!(
            out,
            ["entered: expected `C` after `D`, but it was entered only before"]
        );
    }
}
