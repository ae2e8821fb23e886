//! Runs one case: the mission against the scripted mock on a tokio runtime whose time is
//! paused, so every delay and timeout is simulated time and a case costs only its computation.
//!
//! Time only advances when every task waits; blocking work (map analysis) holds it. Two
//! guards stop a run that would not end: simulated time reaching the scenario's
//! `max_sim_time_s` (the scenario's script preempts then), and more than [`MAX_EVENTS`]
//! events (a loop that never waits); both preempt the mission and the case says so.

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;
use std::time::Instant;

use roomtour_adapters::mock::MockRobot;
use roomtour_behaviors::states::MissionSettings;
use roomtour_core::{Event, Executor};
use roomtour_robot::Clock;

use super::LoadedCase;
use crate::output::report::Report;
use crate::scenario::script::Scripted;

/// Events after which a run is preempted as runaway.
pub const MAX_EVENTS: usize = 200_000;
/// Executor event buffer per receiver.
const EVENT_CAPACITY: usize = 64 * 1024;

/// What one run did.
#[derive(Debug, Clone)]
pub struct CaseRun {
    /// The final outcome (`error` when a state failed).
    pub outcome: String,
    /// Why the mission ended other than `succeeded`, when it did.
    pub outcome_reason: Option<String>,
    /// Every event of the run, in order.
    pub events: Vec<Arc<Event>>,
    /// The userdata at the end, as JSON.
    pub userdata: BTreeMap<String, serde_json::Value>,
    /// The run report.
    pub report: Report,
    /// Simulated seconds the run took.
    pub sim_time_s: f64,
    /// Wall-clock seconds the run took.
    pub wall_time_s: f64,
    /// Why the runner stopped the run, if it did.
    pub stopped: Option<String>,
}

/// Why a case could not run at all.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The tokio runtime could not start.
    #[error("cannot start the runtime: {0}")]
    Runtime(std::io::Error),
    /// The mission did not load against the mock.
    #[error("{0}")]
    Mission(String),
}

/// Runs `case` of the mission at `mission`.
pub fn run_case(mission: &Path, case: &LoadedCase) -> Result<CaseRun, RunError> {
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .start_paused(true)
        .build()
        .map_err(RunError::Runtime)?;
    runtime.block_on(run_async(mission, case))
}

async fn run_async(mission_path: &Path, case: &LoadedCase) -> Result<CaseRun, RunError> {
    let wall = Instant::now();
    let scenario = &case.scenario;
    let mock = MockRobot::at((*case.map).clone(), scenario.start());
    let env = crate::mission::catalog::env_for(
        mock.robot(),
        MissionSettings {
            seed: scenario.spec.seed.unwrap_or(0),
            ..MissionSettings::default()
        },
    );
    let registry = crate::mission::catalog::standard();
    let (_, mission) = crate::mission::load::load(mission_path, &registry, &env, None)
        .map_err(|d| RunError::Mission(d.to_string()))?;
    let executor = Executor::new(mission.root)
        .with_name(mission.name.clone())
        .with_userdata(mission.userdata)
        .with_event_capacity(EVENT_CAPACITY);
    let mut record = executor.events();
    let scripted = Scripted::install(scenario, &mock, executor.events());
    let watch = executor.events();
    let handle = executor
        .spawn()
        .map_err(|e| RunError::Mission(format!("{}: {e}", mission_path.display())))?;
    let controller = handle.controller();
    scripted.intervene(handle.controller(), watch);
    let runaway = controller.clone();
    let recorder = tokio::spawn(async move {
        let mut events = Vec::new();
        let mut runaway_at = None;
        while let Some(ev) = record.recv().await {
            events.push(ev);
            if events.len() == MAX_EVENTS {
                runaway_at = Some(events.len());
                runaway.preempt();
            }
        }
        (events, runaway_at, record.lost())
    });
    let mut stopped = None;
    let finished = handle.await;
    let sim_time_s = mock.clock.now();
    let limit = scenario.max_sim_time_s();
    if sim_time_s >= limit {
        stopped = Some(format!(
            "preempted at the scenario's limit of {limit} s simulated (`max_sim_time_s`)"
        ));
    }
    let finished = finished.map_err(|e| RunError::Mission(format!("the mission aborted: {e}")))?;
    let (events, runaway_at, lost) = recorder
        .await
        .map_err(|e| RunError::Mission(format!("event recorder: {e}")))?;
    if let Some(n) = runaway_at {
        stopped = Some(format!(
            "preempted by the test runner after {n} events (a loop that never waits?)"
        ));
    }
    if lost > 0 {
        stopped.get_or_insert(format!(
            "{lost} events were lost; state checks may be wrong"
        ));
    }
    let outcome = match &finished.outcome {
        Ok(o) => o.to_string(),
        Err(_) => "error".to_string(),
    };
    let outcome_reason = crate::output::report::outcome_reason(&finished);
    let mut userdata = BTreeMap::new();
    for key in finished.userdata.keys() {
        if let Some(v) = finished.userdata.value(key)
            && let Ok(json) = v.to_json()
        {
            userdata.insert(key.to_string(), json);
        }
    }
    let wall_time_s = wall.elapsed().as_secs_f64();
    let report = Report::from_userdata(
        &outcome,
        outcome_reason.clone(),
        &finished.userdata,
        None,
        wall_time_s,
    );
    Ok(CaseRun {
        outcome,
        outcome_reason,
        events,
        userdata,
        report,
        sim_time_s,
        wall_time_s,
        stopped,
    })
}
