//! `roomtour serve --nav ros2`: missions as a ROS 2 action. A node with a
//! `roomtour_interfaces/action/RunMission` server (`roomtour/run_mission` in the namespace)
//! runs each accepted goal as `roomtour run --nav ros2` would: on the same robot connection
//! ([`run_ros2::open`], [`run_ros2::ready`]), with the same loading, checks, journal, status
//! publishing and report ([`run::prepare_with`], [`run::Session`]).
//!
//! One goal at a time: a goal that arrives while one runs is rejected (its goal response says
//! not accepted). An accepted goal is checked first ([`super::serve_goal`], then the mission
//! itself): a problem ends it at once with outcome `rejected` and the reason, before the robot
//! moves. Feedback is the status document of `roomtour/status`, on every change and at least
//! every [`FEEDBACK_PERIOD`]. A ROS cancel is the hard stop ([`Controller::preempt`]): the
//! robot's running goal (Nav2, tool, clean) is canceled and the mission ends `preempted`
//! without following its `preempted` transitions (a soft cancel, as the first Ctrl-C of `run`,
//! is not what a client asking to cancel expects). Ctrl-C stops the running mission the same
//! way, sends its result and exits.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, PoisonError};
use std::time::{Duration, Instant};

use roomtour_adapters::ros2::{
    GoalEnd, MissionServer, Ros2Config, Ros2Robot, RunningGoal, messages::RunMissionGoal,
    messages::RunMissionResult,
};
use roomtour_behaviors::map::{LoadOptions, load_map};
use roomtour_core::Controller;
use roomtour_core::input::excerpt;
use roomtour_robot::CameraModel;
use tokio::sync::watch;
use tokio_util::sync::CancellationToken;

use super::CliError;
use super::run::{self, Backend, Nav};
use super::run_ros2::{self, Needs, Ros2Args};
use super::serve_goal::{self, MissionSource, Parameters};

/// Feedback goes out at least this often while a mission runs (and on every status change).
pub const FEEDBACK_PERIOD: Duration = Duration::from_millis(500);
/// How long a finished goal waits for its client to ask for the result before giving up.
const RESULT_WAIT: Duration = Duration::from_secs(10);
/// The journal folder inside `$XDG_STATE_HOME`.
const STATE_JOURNAL_DIR: &str = "roomtour/serve";
/// The journal folder inside the current directory when `$XDG_STATE_HOME` is not set.
const LOCAL_JOURNAL_DIR: &str = ".roomtour/serve";
/// The outcome of a goal that did not pass its checks.
pub const REJECTED: &str = "rejected";
/// The outcome of a goal whose robot was not ready or whose run could not start.
const FAILED: &str = "failed";
/// The outcome of a mission that was stopped (canceled, Ctrl-C), as the executor says it.
const PREEMPTED: &str = "preempted";

/// Arguments of `roomtour serve`.
#[derive(Debug, Clone, clap::Args)]
pub struct Args {
    /// The robot backend: `ros2` (the only one serve runs on).
    #[arg(long, value_enum)]
    pub nav: Nav,
    /// The folder whose mission files goals name (goals may also send YAML text).
    #[arg(long, value_name = "DIR", default_value = ".")]
    pub missions: PathBuf,
    /// Journal each goal's run here, one folder per mission, so that a goal with `resume`
    /// goes on from a run that a killed serve left (default: $XDG_STATE_HOME/roomtour/serve,
    /// else .roomtour/serve in the current directory).
    #[arg(long, value_name = "DIR")]
    pub journal_dir: Option<PathBuf>,
    /// The RunMission action's name, relative to the namespace unless it starts with `/`
    /// (default `roomtour/run_mission`).
    #[arg(long, value_name = "NAME")]
    pub ros_run_mission_action: Option<String>,
    /// The robot's camera as FIELD=VALUE pairs (see `roomtour run --help`); a goal's
    /// `parameters.camera` replaces it.
    #[arg(long, value_name = "FIELD=VALUE,...")]
    pub camera: Option<CameraModel>,
    /// The ROS 2 robot: domain, namespace, timeout, detection topics, action names.
    #[command(flatten, next_help_heading = "ROS 2")]
    pub ros2: Ros2Args,
}

/// The goal running now.
#[derive(Clone)]
struct Active {
    goal: RunningGoal,
    /// Stops the goal's mission (hard stop).
    stop: CancellationToken,
    /// Set when the goal's client canceled it.
    canceled: Arc<AtomicBool>,
}

/// What every goal shares.
struct Serve {
    args: Args,
    config: Ros2Config,
    ros: Ros2Robot,
    server: Arc<MissionServer>,
    journal_dir: PathBuf,
    active: Mutex<Option<Active>>,
}

impl Serve {
    fn active(&self) -> Option<Active> {
        self.active
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .clone()
    }

    fn set_active(&self, active: Option<Active>) {
        *self.active.lock().unwrap_or_else(PoisonError::into_inner) = active;
    }
}

/// The journal folder without `--journal-dir`.
fn default_journal_dir() -> PathBuf {
    match std::env::var_os("XDG_STATE_HOME") {
        Some(state) if !state.is_empty() => Path::new(&state).join(STATE_JOURNAL_DIR),
        _ => PathBuf::from(LOCAL_JOURNAL_DIR),
    }
}

/// Runs `roomtour serve` until Ctrl-C.
pub fn run(args: &Args) -> Result<(), CliError> {
    tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .map_err(|e| CliError::Failed(format!("cannot start the runtime: {e}")))?
        .block_on(serve(args))
}

async fn serve(args: &Args) -> Result<(), CliError> {
    if args.nav != Nav::Ros2 {
        return Err(CliError::Input(
            "serve runs missions on a ROS 2 robot: give --nav ros2".into(),
        ));
    }
    if !args.missions.is_dir() {
        return Err(CliError::Input(format!(
            "--missions {}: not a folder",
            args.missions.display()
        )));
    }
    let journal_dir = args.journal_dir.clone().unwrap_or_else(default_journal_dir);
    std::fs::create_dir_all(&journal_dir)
        .map_err(|e| CliError::Input(format!("--journal-dir {}: {e}", journal_dir.display())))?;
    let mut config = run_ros2::config(&args.ros2)?;
    config.serve_missions = true;
    if let Some(name) = &args.ros_run_mission_action {
        if name.trim().is_empty() {
            return Err(CliError::Input(
                "--ros-run-mission-action \"\": expected an action name".into(),
            ));
        }
        config.topics.run_mission = name.clone();
    }
    let ros = run_ros2::open(&config)?;
    let Some(server) = ros.missions.clone() else {
        return Err(CliError::Failed(
            "--nav ros2: the RunMission server was not created".into(),
        ));
    };
    eprintln!(
        "roomtour serve: {} (roomtour_interfaces/action/RunMission) on ROS domain {}; missions from {}, journals in {}",
        server.name(),
        config.domain_id,
        args.missions.display(),
        journal_dir.display()
    );
    let st = Arc::new(Serve {
        args: args.clone(),
        config,
        ros,
        server,
        journal_dir,
        active: Mutex::new(None),
    });
    let cancels = tokio::spawn(answer_cancels(st.clone()));
    let mut running: Option<tokio::task::JoinHandle<()>> = None;
    let ctrl_c = tokio::signal::ctrl_c();
    tokio::pin!(ctrl_c);
    loop {
        tokio::select! {
            _ = &mut ctrl_c => break,
            goal = st.server.next_goal() => {
                let goal = match goal {
                    Ok(g) => g,
                    Err(e) => {
                        eprintln!("roomtour serve: {e}");
                        tokio::time::sleep(Duration::from_millis(100)).await;
                        continue;
                    }
                };
                let what = describe(&goal.goal);
                if st.active().is_some() {
                    eprintln!("roomtour serve: goal for {what} rejected: a mission is running");
                    if let Err(e) = st.server.reject(goal).await {
                        eprintln!("roomtour serve: {e}");
                    }
                    continue;
                }
                let request = goal.goal.clone();
                let accepted = match st.server.accept(goal).await {
                    Ok(a) => a,
                    Err(e) => {
                        eprintln!("roomtour serve: goal for {what}: {e}");
                        continue;
                    }
                };
                eprintln!("roomtour serve: goal for {what} accepted");
                let active = Active {
                    goal: accepted,
                    stop: CancellationToken::new(),
                    canceled: Arc::new(AtomicBool::new(false)),
                };
                st.set_active(Some(active.clone()));
                running = Some(tokio::spawn(run_goal(st.clone(), active, request)));
            }
        }
    }
    if let Some(active) = st.active() {
        eprintln!("roomtour serve: Ctrl-C: stopping the running mission");
        active.stop.cancel();
    } else {
        eprintln!("roomtour serve: Ctrl-C: no mission running; exiting");
    }
    if let Some(goal) = running {
        let _ = goal.await;
    }
    cancels.abort();
    Ok(())
}

/// The mission a goal names, for log lines.
fn describe(goal: &RunMissionGoal) -> String {
    let m = goal.mission.trim();
    match m.lines().next() {
        Some(first) if m.contains('\n') => format!("a mission text ({} ...)", excerpt(first)),
        _ => format!("{:?}", excerpt(m)),
    }
}

/// Answers cancel requests: the running goal's cancel is accepted and stops its mission; any
/// other is refused.
async fn answer_cancels(st: Arc<Serve>) {
    loop {
        let request = match st.server.next_cancel().await {
            Ok(r) => r,
            Err(e) => {
                eprintln!("roomtour serve: {e}");
                tokio::time::sleep(Duration::from_millis(100)).await;
                continue;
            }
        };
        let hit = st.active().filter(|a| request.names(&a.goal));
        if let Err(e) = st
            .server
            .answer_cancel(&request, hit.as_ref().map(|a| &a.goal))
            .await
        {
            eprintln!("roomtour serve: {e}");
        }
        if let Some(active) = hit {
            eprintln!("roomtour serve: goal canceled by its client: stopping the mission");
            active.canceled.store(true, Ordering::SeqCst);
            active.stop.cancel();
        }
    }
}

/// Runs one accepted goal to its end and sends the result.
async fn run_goal(st: Arc<Serve>, active: Active, request: RunMissionGoal) {
    let (mut end, result) = execute(&st, &active, &request).await;
    if result.outcome == PREEMPTED && active.canceled.load(Ordering::SeqCst) {
        end = GoalEnd::Canceled;
    }
    // The mission is over: the next goal may come as soon as the client has the result.
    st.set_active(None);
    eprintln!(
        "roomtour serve: goal for {} ended: {}{}",
        describe(&request),
        result.outcome,
        if result.outcome_reason.is_empty() {
            String::new()
        } else {
            format!(" ({})", result.outcome_reason)
        }
    );
    if let Err(e) = st
        .server
        .finish(active.goal.clone(), end, result, RESULT_WAIT)
        .await
    {
        eprintln!("roomtour serve: {e}");
    }
}

/// A goal's end with no run: `outcome` and why.
fn ended(outcome: &str, reason: impl Into<String>) -> (GoalEnd, RunMissionResult) {
    (
        GoalEnd::Aborted,
        RunMissionResult {
            outcome: outcome.to_string(),
            outcome_reason: reason.into(),
            report: String::new(),
        },
    )
}

/// Checks the goal, waits for the robot, runs the mission; the goal's end and result.
async fn execute(
    st: &Serve,
    active: &Active,
    request: &RunMissionGoal,
) -> (GoalEnd, RunMissionResult) {
    let started = Instant::now();
    let checked = (|| {
        let source = MissionSource::of(&request.mission, &st.args.missions)?;
        let parameters = Parameters::parse(&request.parameters)?;
        let map = serve_goal::map_path(&request.map)?;
        let dir = source.journal_dir(&st.journal_dir);
        if request.resume {
            serve_goal::check_resumable(&dir)?;
        }
        Ok::<_, serve_goal::GoalProblem>((source, parameters, map, dir))
    })();
    let (source, parameters, map, dir) = match checked {
        Ok(c) => c,
        Err(p) => return ended(REJECTED, p.to_string()),
    };
    let mission_file = match source.file_in(&dir) {
        Ok(f) => f,
        Err(e) => return ended(FAILED, e),
    };
    // The mission is checked (offline) before the robot is waited for.
    let include = vec![st.args.missions.clone()];
    let needs = match Needs::of_file(&mission_file, &include) {
        Ok(n) => n,
        Err(d) => {
            let lines: Vec<String> = d.iter().map(ToString::to_string).collect();
            return ended(REJECTED, lines.join("\n"));
        }
    };
    let file_map = match &map {
        Some(path) => match load_map(path, &LoadOptions::default()) {
            Ok(m) => Some(m),
            Err(e) => return ended(REJECTED, format!("goal field `map`: {e}")),
        },
        None => None,
    };
    let connection = tokio::select! {
        c = run_ros2::ready(&st.ros, &st.config, &needs, file_map) => c,
        _ = active.stop.cancelled() => return ended(PREEMPTED, "stopped before the mission started"),
    };
    let connection = match connection {
        Ok(c) => c,
        Err(e) => return ended(FAILED, e.to_string()),
    };
    let args = run::Args {
        mission: mission_file,
        include_path: include,
        map,
        world: None,
        dirt: None,
        nav: Nav::Ros2,
        seed: parameters.seed,
        camera: parameters.camera.or(st.args.camera),
        scenario: None,
        speed: None,
        nav_failure_rate: None,
        report: None,
        trace: None,
        picture: None,
        journal: Some(dir.clone()),
        resume: request.resume,
        quiet: true,
        robots: None,
        rooms: parameters.rooms,
        map_checksum: parameters.map_checksum,
        viewer: super::view::RunViewerArgs::default(),
        ros2: st.args.ros2.clone(),
    };
    let mut session = match run::prepare_with(&args, Some(connection)) {
        Ok(s) => s,
        Err(CliError::Input(m)) => return ended(REJECTED, m),
        Err(CliError::Failed(m)) => return ended(FAILED, m),
    };
    if let Some(r) = &session.recovered {
        eprintln!(
            "roomtour serve: resuming from {} journal entries in {}",
            r.entries,
            dir.display()
        );
    }
    if let Err(e) = serve_goal::mark_finished(&dir, None) {
        return ended(FAILED, format!("journal {}: {e}", dir.display()));
    }
    let (handle, mut receivers) = match session.spawn_with_events(1) {
        Ok(h) => h,
        Err(e) => return ended(FAILED, e.to_string()),
    };
    let (Backend::Ros2(backend), Some(events)) = (&session.backend, receivers.pop()) else {
        handle.preempt();
        return ended(FAILED, "the run is not on the ROS 2 robot");
    };
    let (tap, documents) = watch::channel(String::new());
    let status = run_ros2::publish_status(backend, events, Some(tap));
    let feedback = tokio::spawn(send_feedback(
        st.server.clone(),
        active.goal.clone(),
        documents,
    ));
    let stopper = tokio::spawn(stop_on(active.stop.clone(), handle.controller()));
    let finished = handle.await;
    stopper.abort();
    status.finish().await;
    let _ = tokio::time::timeout(FEEDBACK_PERIOD * 2, feedback).await;
    let finished = match finished {
        Ok(f) => f,
        Err(e) => return ended(FAILED, format!("mission aborted: {e}")),
    };
    let report = session.final_report(&finished, started.elapsed().as_secs_f64());
    if report.outcome != "succeeded" {
        backend.explain_failure();
    }
    if let Err(e) = serve_goal::mark_finished(&dir, Some(&report.outcome)) {
        eprintln!("roomtour serve: journal {}: {e}", dir.display());
    }
    let end = match report.outcome.as_str() {
        "succeeded" => GoalEnd::Succeeded,
        _ => GoalEnd::Aborted,
    };
    let json = serde_json::to_string(&report)
        .unwrap_or_else(|e| serde_json::json!({ "error": e.to_string() }).to_string());
    (
        end,
        RunMissionResult {
            outcome: report.outcome.clone(),
            outcome_reason: report.outcome_reason.clone().unwrap_or_default(),
            report: json,
        },
    )
}

/// Stops the mission `controller` controls when `stop` is cancelled.
async fn stop_on(stop: CancellationToken, controller: Controller) {
    stop.cancelled().await;
    controller.preempt();
}

/// Sends each new status document as feedback, and the latest again when nothing changed for
/// [`FEEDBACK_PERIOD`], until the run's status ends.
async fn send_feedback(
    server: Arc<MissionServer>,
    goal: RunningGoal,
    mut documents: watch::Receiver<String>,
) {
    loop {
        if let Ok(Err(_)) = tokio::time::timeout(FEEDBACK_PERIOD, documents.changed()).await {
            break;
        }
        let doc = documents.borrow_and_update().clone();
        if doc.is_empty() {
            continue;
        }
        // A goal being canceled takes no more feedback; that is not worth a word.
        let _ = server.feedback(&goal, doc).await;
    }
}
