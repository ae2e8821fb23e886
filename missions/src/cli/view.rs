//! `roomtour view TRACE.jsonl [--viewer ADDR]`: replay a recorded trace (`roomtour run
//! --trace`) in the viewer's page, with a time slider, until Ctrl-C.
//!
//! Also home of the `--viewer [ADDR]` / `--viewer-token` options that `roomtour run` takes.

use std::net::SocketAddr;
use std::path::PathBuf;

use super::CliError;
use crate::viewer::{
    self, LiveMission, LiveViewer, Replay, TraceHeader, TraceWriter, Viewer, ViewerOptions,
};

/// Arguments of `roomtour view`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The trace (JSON lines, as written by `roomtour run --trace`).
    pub trace: PathBuf,
    /// Address to serve the page on (loopback unless you give another).
    #[arg(long, value_name = "ADDR", default_value = "127.0.0.1:8080", value_parser = viewer::parse_addr)]
    pub viewer: SocketAddr,
    /// The mission file the trace was recorded from, to draw its structure (traces written by
    /// `roomtour run --trace` carry it; older ones do not).
    #[arg(long)]
    pub mission: Option<PathBuf>,
    /// The map the trace was recorded on, to draw its walls (traces written by `roomtour run
    /// --trace` carry it; older ones do not).
    #[arg(long)]
    pub map: Option<PathBuf>,
}

/// The viewer options of `roomtour run`.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct RunViewerArgs {
    /// Serve the live viewer while the mission runs, on ADDR (default 127.0.0.1:8080;
    /// loopback unless you give another address).
    #[arg(long, value_name = "ADDR", num_args = 0..=1, default_missing_value = "127.0.0.1:8080", value_parser = viewer::parse_addr)]
    pub viewer: Option<SocketAddr>,
    /// The token the viewer's pause / resume / preempt buttons need (default: a random one,
    /// printed at start).
    #[arg(long, value_name = "TOKEN", requires = "viewer")]
    pub viewer_token: Option<String>,
}

impl RunViewerArgs {
    /// The viewer's options, when `--viewer` was given.
    pub fn options(&self) -> Option<ViewerOptions> {
        self.viewer.map(|addr| ViewerOptions {
            addr,
            token: self.viewer_token.clone(),
        })
    }
}

/// Starts the live viewer of a run that `roomtour run` just spawned: `events` must have been
/// subscribed before the run started.
pub async fn start_live(
    options: ViewerOptions,
    handle: &roomtour_core::ExecutionHandle<roomtour_core::StateMachine>,
    events: roomtour_core::EventReceiver,
    map: &roomtour_robot::grid::OccupancyGrid,
    clock: Option<std::sync::Arc<dyn roomtour_robot::Clock>>,
) -> Result<LiveViewer, CliError> {
    let structure = handle.structure();
    let mission = LiveMission {
        name: structure.name.clone(),
        structure: serde_json::to_value(structure)
            .map_err(|e| CliError::Failed(format!("cannot serialise the structure: {e}")))?,
        grid: Some(map.clone()),
        control: Some(std::sync::Arc::new(handle.controller())),
    };
    LiveViewer::start(options, mission, events, clock)
        .await
        .map_err(|e| CliError::Input(e.to_string()))
}

/// Creates the trace file of `roomtour run --trace PATH` and writes its header: the mission's
/// name and structure and the map, so that `roomtour view PATH` needs nothing else.
pub fn create_trace(
    path: &std::path::Path,
    handle: &roomtour_core::ExecutionHandle<roomtour_core::StateMachine>,
    inputs: &super::common::RunInputs<'_>,
    map: &roomtour_robot::grid::OccupancyGrid,
) -> Result<TraceWriter<std::io::BufWriter<std::fs::File>>, CliError> {
    let failed = |e: &dyn std::fmt::Display| {
        CliError::Failed(format!("cannot write trace {}: {e}", path.display()))
    };
    let structure = handle.structure();
    let mut header = TraceHeader::new(
        &structure.name,
        serde_json::to_value(structure).map_err(|e| failed(&e))?,
        Some(map),
    );
    header.mission_file = Some(inputs.mission.display().to_string());
    header.map_file = inputs.map.map(|p| p.display().to_string());
    let file = std::fs::File::create(path).map_err(|e| failed(&e))?;
    TraceWriter::new(std::io::BufWriter::new(file), &header).map_err(|e| failed(&e))
}

/// Runs `roomtour view`.
pub fn run(args: &Args) -> Result<(), CliError> {
    let replay = Replay::load(&args.trace).map_err(|e| CliError::Input(e.to_string()))?;
    if let Some(line) = replay.torn_line() {
        eprintln!(
            "note: {}:{line}: the last line is cut off (the run was killed?); replaying the {} events before it",
            args.trace.display(),
            replay.len()
        );
    }
    let grid = match &args.map {
        Some(path) => Some(
            roomtour_behaviors::map::load_map(
                path,
                &roomtour_behaviors::map::LoadOptions::default(),
            )
            .map_err(|e| CliError::Input(e.to_string()))?,
        ),
        None => {
            if replay.grid().is_none() {
                eprintln!(
                    "note: {} carries no map; give --map MAP.yaml to draw the walls",
                    args.trace.display()
                );
            }
            None
        }
    };
    let structure = match (replay.structure(), &args.mission) {
        (_, Some(mission)) => Some(mission_structure(mission)?),
        (Some(_), None) => None,
        (None, None) => {
            eprintln!(
                "note: {} carries no structure; give --mission MISSION.yaml to draw the mission graph",
                args.trace.display()
            );
            None
        }
    };
    let replay = match structure {
        Some(s) => replay.with_structure(s),
        None => replay,
    };
    let name = match replay.name() {
        Some(n) => n.to_string(),
        None => args
            .trace
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default(),
    };
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .map_err(|e| CliError::Failed(format!("cannot start the runtime: {e}")))?;
    runtime.block_on(async {
        let events = replay.len();
        let options = ViewerOptions {
            addr: args.viewer,
            token: None,
        };
        let viewer = Viewer::start_replay(options, &name, replay, grid.as_ref())
            .await
            .map_err(|e| CliError::Input(e.to_string()))?;
        println!(
            "replaying {events} events of {} at {} (Ctrl-C to stop)",
            args.trace.display(),
            viewer.url()
        );
        tokio::signal::ctrl_c()
            .await
            .map_err(|e| CliError::Failed(format!("cannot wait for Ctrl-C: {e}")))?;
        viewer.shutdown().await;
        Ok(())
    })
}

/// The structure of a mission file, as JSON.
fn mission_structure(path: &std::path::Path) -> Result<serde_json::Value, CliError> {
    let registry = crate::mission::catalog::standard();
    let env = crate::mission::catalog::offline_env();
    let (_, built) = crate::mission::load::load(path, &registry, &env, None)
        .map_err(|d| super::invalid_mission(path, &d))?;
    let structure = roomtour_core::State::describe(&built.root, &built.name);
    serde_json::to_value(&structure)
        .map_err(|e| CliError::Failed(format!("cannot serialise the structure: {e}")))
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;
    use clap::Parser;

    #[derive(Debug, Parser)]
    struct Run {
        #[command(flatten)]
        viewer: RunViewerArgs,
    }

    #[derive(Debug, Parser)]
    struct View {
        #[command(flatten)]
        args: Args,
    }

    fn run(argv: &[&str]) -> Result<Option<ViewerOptions>, clap::Error> {
        Run::try_parse_from(std::iter::once("run").chain(argv.iter().copied()))
            .map(|r| r.viewer.options())
    }

    #[test]
    fn the_viewer_listens_on_loopback_unless_told_otherwise() {
        assert!(run(&[]).unwrap().is_none(), "no viewer without --viewer");
        let bare = run(&["--viewer"]).unwrap().unwrap();
        assert_eq!(bare.addr, viewer::DEFAULT_ADDR);
        assert!(bare.addr.ip().is_loopback() && bare.token.is_none());
        let port = run(&["--viewer", "9001"]).unwrap().unwrap();
        assert_eq!(port.addr, "127.0.0.1:9001".parse().unwrap());
        let open = run(&["--viewer", "0.0.0.0:9001"]).unwrap().unwrap();
        assert!(
            !open.addr.ip().is_loopback(),
            "an explicit address is taken as given"
        );
        let token = run(&["--viewer", "--viewer-token", "abc"])
            .unwrap()
            .unwrap();
        assert_eq!(token.token.as_deref(), Some("abc"));
        assert!(
            run(&["--viewer-token", "abc"]).is_err(),
            "a token without a viewer is a mistake"
        );
        let view = View::try_parse_from(["view", "t.jsonl"]).unwrap();
        assert_eq!(view.args.viewer, viewer::DEFAULT_ADDR);
    }
}
