//! The live mission viewer: a web page served by the `roomtour` binary itself.
//!
//! `roomtour run MISSION --viewer [ADDR]` serves it while the mission runs; `roomtour view
//! TRACE.jsonl` replays a recorded trace in the same page with a time slider. The page shows the
//! mission's structure as nested boxes with the active states lit, the map with rooms, robot,
//! path, goals, inspection poses and dirt, a live event log, progress, and pause / resume /
//! preempt buttons.
//!
//! * Loopback only (`127.0.0.1:8080`) unless an address is given; a live viewer on another
//!   address needs a `--viewer-token` of [`MIN_REMOTE_TOKEN_CHARS`] characters or more.
//! * Controls need the token printed at start (or given with `--viewer-token`); everything else
//!   is read-only.
//! * Connections, event streams, request heads, idle and stalled clients are bounded
//!   ([`listen`]).
//! * The page's files are compiled in ([`assets`]); no file-system path is served.
//! * A slow or closed browser never slows the mission: events are folded into the status under
//!   a short lock, each browser pulls frames at its own pace (status frames coalesce), and log
//!   lines a browser misses are counted as dropped frames ([`hub`]).
//!
//! ```no_run
//! # async fn demo(structure: serde_json::Value) -> Result<(), roomtour_missions::viewer::ViewerError> {
//! use roomtour_missions::viewer::{LiveMission, Viewer, ViewerOptions};
//! let (viewer, hub) = Viewer::start_live(
//!     ViewerOptions::default(),
//!     LiveMission { name: "demo".into(), structure, grid: None, control: None },
//! )
//! .await?;
//! println!("viewer at {} (token {})", viewer.url(), viewer.token());
//! hub.apply(&serde_json::json!({"seq": 0, "t": 0.0, "path": "demo", "event": "started"}));
//! viewer.shutdown().await;
//! # Ok(()) }
//! ```

pub mod assets;
pub mod control;
pub mod hub;
pub mod labels;
pub mod listen;
pub mod publish;
pub mod replay;
pub mod server;
pub mod status;
pub mod trace;

use std::net::{IpAddr, Ipv4Addr, SocketAddr};
use std::sync::Arc;
use std::time::Duration;

use std::sync::atomic::Ordering;

use roomtour_core::EventReceiver;
use roomtour_robot::Clock;
use roomtour_robot::grid::OccupancyGrid;
use serde_json::{Value, json};
use thiserror::Error;
use tokio::sync::watch;
use tokio::task::JoinHandle;

pub use control::{MissionControl, Token};
pub use hub::Hub;
pub use replay::{Replay, TraceError};
pub use trace::{TraceHeader, TraceWriter};

/// The default address: loopback, port 8080.
pub const DEFAULT_ADDR: SocketAddr = SocketAddr::new(IpAddr::V4(Ipv4Addr::LOCALHOST), 8080);

/// How long shutting down waits for browsers to take their last frame.
const SHUTDOWN_GRACE: Duration = Duration::from_secs(2);

/// Why the viewer could not start.
#[derive(Debug, Error)]
pub enum ViewerError {
    /// The address could not be bound.
    #[error("viewer: cannot listen on {addr}: {source}")]
    Bind {
        /// The address.
        addr: SocketAddr,
        /// The error.
        source: std::io::Error,
    },
    /// The token given is not usable.
    #[error("viewer: --viewer-token must be non-empty printable ASCII without spaces")]
    BadToken,
    /// A viewer with controls on an address other machines reach, without a strong token.
    #[error(
        "viewer: {addr} is reachable from other machines: give --viewer-token with at least \
         {MIN_REMOTE_TOKEN_CHARS} characters (or listen on 127.0.0.1)"
    )]
    WeakToken {
        /// The address.
        addr: SocketAddr,
    },
}

/// Where and how to serve.
#[derive(Debug, Clone)]
pub struct ViewerOptions {
    /// Address to listen on.
    pub addr: SocketAddr,
    /// The control token; a random one when `None`.
    pub token: Option<String>,
}

/// Shortest `--viewer-token` accepted for a live viewer on a non-loopback address.
pub const MIN_REMOTE_TOKEN_CHARS: usize = 16;

impl ViewerOptions {
    /// Checks the options before anything is bound: a viewer with controls (`controls`) on a
    /// non-loopback address needs a token of its own of at least [`MIN_REMOTE_TOKEN_CHARS`]
    /// characters (a random one would be printed where other people may read it, and the page
    /// and its read-only API are open to everyone who reaches the address anyway).
    pub fn check(&self, controls: bool) -> Result<(), ViewerError> {
        if let Some(text) = &self.token
            && Token::given(text).is_none()
        {
            return Err(ViewerError::BadToken);
        }
        let strong = self
            .token
            .as_ref()
            .is_some_and(|t| t.chars().count() >= MIN_REMOTE_TOKEN_CHARS);
        if controls && !self.addr.ip().is_loopback() && !strong {
            return Err(ViewerError::WeakToken { addr: self.addr });
        }
        Ok(())
    }
}

impl Default for ViewerOptions {
    fn default() -> Self {
        ViewerOptions {
            addr: DEFAULT_ADDR,
            token: None,
        }
    }
}

/// Reads a `--viewer` address: `HOST:PORT`, `[V6]:PORT`, or a bare `PORT` (on loopback).
pub fn parse_addr(text: &str) -> Result<SocketAddr, String> {
    if let Ok(port) = text.parse::<u16>() {
        return Ok(SocketAddr::new(IpAddr::V4(Ipv4Addr::LOCALHOST), port));
    }
    if let Some(port) = text.strip_prefix("localhost:") {
        return port
            .parse::<u16>()
            .map(|p| SocketAddr::new(IpAddr::V4(Ipv4Addr::LOCALHOST), p))
            .map_err(|_| format!("bad port in viewer address {text:?}"));
    }
    text.parse::<SocketAddr>().map_err(|_| {
        format!("viewer address {text:?} is not HOST:PORT (e.g. 127.0.0.1:8080) or a port number")
    })
}

/// What the viewer of a running mission needs.
pub struct LiveMission {
    /// The mission's name.
    pub name: String,
    /// The machine's structure (the JSON form of core's `StructureNode`).
    pub structure: Value,
    /// The static map, when known before the mission starts.
    pub grid: Option<OccupancyGrid>,
    /// Pause / resume / preempt (none: the buttons answer 409).
    pub control: Option<Arc<dyn MissionControl>>,
}

/// A running viewer server.
pub struct Viewer {
    addr: SocketAddr,
    token: Token,
    closing: watch::Sender<bool>,
    task: JoinHandle<()>,
}

impl Viewer {
    /// Serves the page of a running mission; events go in through the returned [`Hub`]
    /// (see [`spawn_feed`] for the executor's event stream).
    pub async fn start_live(
        options: ViewerOptions,
        mission: LiveMission,
    ) -> Result<(Viewer, Arc<Hub>), ViewerError> {
        let hub = Hub::new(mission.grid.as_ref().map(labels::LabelRows::from_grid));
        let info = json!({
            "mode": "live",
            "name": mission.name,
            "structure": mission.structure,
            "controls": mission.control.is_some(),
        });
        let viewer = Self::start(
            options,
            info,
            server::Source::Live(hub.clone()),
            mission.control,
        )
        .await?;
        Ok((viewer, hub))
    }

    /// Serves the replay of a recorded trace (with the map's occupancy grid `grid` when given,
    /// else the one the trace carries).
    pub async fn start_replay(
        options: ViewerOptions,
        name: &str,
        replay: Replay,
        grid: Option<&OccupancyGrid>,
    ) -> Result<Viewer, ViewerError> {
        let replay = match grid {
            Some(g) => replay.with_grid(labels::LabelRows::from_grid(g)),
            None => replay,
        };
        let info = json!({
            "mode": "replay",
            "name": name,
            "structure": replay.structure(),
            "controls": false,
            "events": replay.len(),
        });
        let source = server::Source::Replay(Arc::new(replay));
        Self::start(options, info, source, None).await
    }

    async fn start(
        options: ViewerOptions,
        info: Value,
        source: server::Source,
        control: Option<Arc<dyn MissionControl>>,
    ) -> Result<Viewer, ViewerError> {
        options.check(control.is_some())?;
        let token = match &options.token {
            Some(text) => Token::given(text).ok_or(ViewerError::BadToken)?,
            None => Token::random(),
        };
        let listener = tokio::net::TcpListener::bind(options.addr)
            .await
            .map_err(|source| ViewerError::Bind {
                addr: options.addr,
                source,
            })?;
        let addr = listener.local_addr().map_err(|source| ViewerError::Bind {
            addr: options.addr,
            source,
        })?;
        let (closing, closing_rx) = watch::channel(false);
        let app = Arc::new(server::App::new(
            info.to_string(),
            source,
            token.clone(),
            control,
            closing_rx.clone(),
        ));
        let router = server::router(app, addr.ip().is_loopback());
        let task = tokio::spawn(listen::serve(listener, router, closing_rx));
        Ok(Viewer {
            addr,
            token,
            closing,
            task,
        })
    }

    /// The address it listens on.
    pub fn addr(&self) -> SocketAddr {
        self.addr
    }

    /// The page's address.
    pub fn url(&self) -> String {
        format!("http://{}/", self.addr)
    }

    /// The control token.
    pub fn token(&self) -> &str {
        self.token.as_str()
    }

    /// Sends every browser its last frame, then stops (waiting at most two seconds).
    pub async fn shutdown(self) {
        let _ = self.closing.send(true);
        let mut task = self.task;
        if tokio::time::timeout(SHUTDOWN_GRACE, &mut task)
            .await
            .is_err()
        {
            task.abort();
        }
    }
}

/// How often the feed samples the robot's clock for the simulated time shown.
const CLOCK_SAMPLE: Duration = Duration::from_millis(200);

/// Folds the executor's event stream into `hub` until the run ends; samples `clock` (the
/// robot's clock, simulated in the simulator) for the progress bar. The receiver is the
/// viewer's own: when it falls behind, the executor does not wait, and the events it lost are
/// counted in the hub.
pub fn spawn_feed(
    hub: Arc<Hub>,
    mut events: EventReceiver,
    clock: Option<Arc<dyn Clock>>,
) -> JoinHandle<()> {
    tokio::spawn(async move {
        let mut tick = tokio::time::interval(CLOCK_SAMPLE);
        tick.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
        loop {
            tokio::select! {
                event = events.recv() => {
                    let Some(event) = event else { break };
                    match serde_json::to_value(&*event) {
                        Ok(json) => hub.apply(&json),
                        Err(e) => tracing::warn!("viewer: event not serialisable: {e}"),
                    }
                    let lost = events.lost();
                    if lost != hub.counters.events_lost.load(Ordering::Relaxed) {
                        hub.counters.events_lost.store(lost, Ordering::Relaxed);
                    }
                }
                _ = tick.tick() => {
                    if let Some(clock) = &clock {
                        hub.set_sim_time(clock.now());
                    }
                }
            }
        }
        if let Some(clock) = &clock {
            hub.set_sim_time(clock.now());
        }
        hub.counters
            .events_lost
            .store(events.lost(), Ordering::Relaxed);
        hub.touch();
    })
}

/// A viewer following one run of the executor: the server plus the task feeding it.
pub struct LiveViewer {
    viewer: Viewer,
    hub: Arc<Hub>,
    feed: JoinHandle<()>,
}

impl LiveViewer {
    /// Serves the page for a run whose events come from `events` (subscribe it before the run
    /// starts to see every event), with `control` for the buttons.
    pub async fn start(
        options: ViewerOptions,
        mission: LiveMission,
        events: EventReceiver,
        clock: Option<Arc<dyn Clock>>,
    ) -> Result<Self, ViewerError> {
        let (viewer, hub) = Viewer::start_live(options, mission).await?;
        let feed = spawn_feed(hub.clone(), events, clock);
        Ok(LiveViewer { viewer, hub, feed })
    }

    /// The server.
    pub fn viewer(&self) -> &Viewer {
        &self.viewer
    }

    /// The hub (current status).
    pub fn hub(&self) -> &Arc<Hub> {
        &self.hub
    }

    /// The line to print at start: where the page is and the control token.
    pub fn banner(&self) -> String {
        let url = self.viewer.url();
        let token = self.viewer.token();
        format!(
            "viewer: {url}  (control token {token}; {url}#token={token} opens it with controls)"
        )
    }

    /// After the run ended: lets the feed take the last events, sends every browser its last
    /// frame and stops the server.
    pub async fn finish(self) {
        let mut feed = self.feed;
        if tokio::time::timeout(SHUTDOWN_GRACE, &mut feed)
            .await
            .is_err()
        {
            feed.abort();
        }
        self.viewer.shutdown().await;
    }
}

#[cfg(test)]
mod tests;
#[cfg(test)]
mod trace_fuzz;
