//! The HTTP side: routes, the Server-Sent Events stream, the control endpoints.
//!
//! | route | what |
//! | --- | --- |
//! | `GET /` and `GET /assets/NAME` | the page, from the binary |
//! | `GET /api/info` | mode (`live`/`replay`), mission name, structure, whether controls work |
//! | `GET /api/map` | occupancy grid and room labels, run-length encoded |
//! | `GET /api/status` | the current status (live) or the status at the end (replay) |
//! | `GET /api/events` | live: Server-Sent Events, one `frame` event per change, ≤ 10 a second; at most [`MAX_EVENT_STREAMS`] at once (then `503`) |
//! | `GET /api/replay?i=N` or `?t=SECONDS` | replay: the status after event N / at time t |
//! | `POST /api/control/{pause,resume,cancel,preempt}` | needs the token: 401 without, 403 wrong |

use std::convert::Infallible;
use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::time::Duration;

use axum::Router;
use axum::extract::{Path, Query, State};
use axum::http::{HeaderMap, HeaderValue, StatusCode, header};
use axum::response::sse::{Event as SseEvent, KeepAlive, Sse};
use axum::response::{IntoResponse, Response};
use axum::routing::{get, post};
use futures::Stream;
use serde::Deserialize;
use tokio::sync::{OwnedSemaphorePermit, Semaphore, watch};

use super::assets;
use super::control::{Access, Command, MissionControl, Token};
use super::hub::{Cursor, Hub};
use super::listen::MAX_EVENT_STREAMS;
use super::replay::Replay;

/// Shortest time between two frames to one browser.
pub const FRAME_INTERVAL: Duration = Duration::from_millis(100);

/// Where the page's data comes from.
pub enum Source {
    /// A running mission.
    Live(Arc<Hub>),
    /// A recorded trace.
    Replay(Arc<Replay>),
}

/// The server's shared state.
pub struct App {
    /// The `/api/info` document.
    pub info: String,
    /// The data.
    pub source: Source,
    /// The control token.
    pub token: Token,
    /// The mission's controls (none when replaying).
    pub control: Option<Arc<dyn MissionControl>>,
    /// Flips to true when the server shuts down (streams then end).
    pub closing: watch::Receiver<bool>,
    /// One permit per live event stream ([`MAX_EVENT_STREAMS`]).
    pub streams: Arc<Semaphore>,
}

impl App {
    /// The state of a server for `source`.
    pub fn new(
        info: String,
        source: Source,
        token: Token,
        control: Option<Arc<dyn MissionControl>>,
        closing: watch::Receiver<bool>,
    ) -> Self {
        App {
            info,
            source,
            token,
            control,
            closing,
            streams: Arc::new(Semaphore::new(MAX_EVENT_STREAMS)),
        }
    }
}

/// The router over `app`. When `loopback_only` (the server listens on a loopback address),
/// requests must name a loopback host in their `Host` header, so that a web site cannot read
/// the status through DNS rebinding.
pub fn router(app: Arc<App>, loopback_only: bool) -> Router {
    let router = routes(app);
    if loopback_only {
        router.layer(axum::middleware::from_fn(loopback_host))
    } else {
        router
    }
}

/// Whether a `Host` header names this machine's loopback interface.
pub fn is_loopback_host(host: &str) -> bool {
    let name = match host.rsplit_once(':') {
        Some((name, port)) if port.bytes().all(|b| b.is_ascii_digit()) => name,
        _ => host,
    };
    let name = name.trim_start_matches('[').trim_end_matches(']');
    name.eq_ignore_ascii_case("localhost")
        || name
            .parse::<std::net::IpAddr>()
            .is_ok_and(|ip| ip.is_loopback())
}

async fn loopback_host(req: axum::extract::Request, next: axum::middleware::Next) -> Response {
    let ok = req
        .headers()
        .get(header::HOST)
        .and_then(|h| h.to_str().ok())
        .is_some_and(is_loopback_host);
    if ok {
        next.run(req).await
    } else {
        (
            StatusCode::MISDIRECTED_REQUEST,
            "this viewer answers only to a loopback host name\n",
        )
            .into_response()
    }
}

fn routes(app: Arc<App>) -> Router {
    Router::new()
        .route("/", get(index))
        .route("/assets/{name}", get(asset))
        .route("/api/info", get(info))
        .route("/api/map", get(map))
        .route("/api/status", get(status))
        .route("/api/events", get(events))
        .route("/api/replay", get(replay))
        .route("/api/control/{command}", post(control))
        .fallback(not_found)
        .with_state(app)
}

fn json(body: String) -> Response {
    (
        [
            (
                header::CONTENT_TYPE,
                HeaderValue::from_static("application/json"),
            ),
            (header::CACHE_CONTROL, HeaderValue::from_static("no-store")),
        ],
        body,
    )
        .into_response()
}

async fn not_found() -> Response {
    (StatusCode::NOT_FOUND, "not found\n").into_response()
}

async fn index() -> Response {
    asset_response("index.html")
}

async fn asset(Path(name): Path<String>) -> Response {
    asset_response(&name)
}

fn asset_response(name: &str) -> Response {
    match assets::get(name) {
        Some(a) => (
            [
                (header::CONTENT_TYPE, HeaderValue::from_static(a.content_type)),
                (header::CACHE_CONTROL, HeaderValue::from_static("no-cache")),
                (
                    header::HeaderName::from_static("x-content-type-options"),
                    HeaderValue::from_static("nosniff"),
                ),
                (
                    header::CONTENT_SECURITY_POLICY,
                    HeaderValue::from_static(
                        "default-src 'self'; img-src 'self' data: blob:; style-src 'self'; connect-src 'self'",
                    ),
                ),
            ],
            a.body,
        )
            .into_response(),
        None => (StatusCode::NOT_FOUND, "not found\n").into_response(),
    }
}

async fn info(State(app): State<Arc<App>>) -> Response {
    json(app.info.clone())
}

async fn map(State(app): State<Arc<App>>) -> Response {
    match &app.source {
        Source::Live(hub) => json(hub.map_json()),
        Source::Replay(replay) => json(replay.map_json()),
    }
}

async fn status(State(app): State<Arc<App>>) -> Response {
    match &app.source {
        Source::Live(hub) => {
            let mut status = serde_json::to_value(hub.status()).unwrap_or_default();
            if let Some(obj) = status.as_object_mut() {
                obj.insert(
                    "frames_dropped".into(),
                    hub.counters.frames_dropped.load(Ordering::Relaxed).into(),
                );
                obj.insert(
                    "events_lost".into(),
                    hub.counters.events_lost.load(Ordering::Relaxed).into(),
                );
            }
            json(status.to_string())
        }
        Source::Replay(replay) => json(replay.frame_json(usize::MAX, usize::MAX)),
    }
}

/// One browser's live stream.
struct Subscriber {
    hub: Arc<Hub>,
    changes: watch::Receiver<u64>,
    closing: watch::Receiver<bool>,
    cursor: Cursor,
    started: bool,
    ended: bool,
    /// The stream's slot, given back when the browser goes.
    _slot: OwnedSemaphorePermit,
}

impl Drop for Subscriber {
    fn drop(&mut self) {
        self.hub.counters.clients.fetch_sub(1, Ordering::Relaxed);
    }
}

fn live_stream(
    hub: Arc<Hub>,
    closing: watch::Receiver<bool>,
    slot: OwnedSemaphorePermit,
) -> impl Stream<Item = Result<SseEvent, Infallible>> {
    hub.counters.clients.fetch_add(1, Ordering::Relaxed);
    let sub = Subscriber {
        changes: hub.subscribe(),
        hub,
        closing,
        cursor: Cursor::default(),
        started: false,
        ended: false,
        _slot: slot,
    };
    futures::stream::unfold(sub, |mut sub| async move {
        if sub.ended {
            return None;
        }
        if sub.started && !sub.cursor.has_pending() {
            tokio::time::sleep(FRAME_INTERVAL).await;
            if !*sub.closing.borrow() {
                tokio::select! {
                    changed = sub.changes.changed() => if changed.is_err() { sub.ended = true },
                    _ = sub.closing.changed() => {},
                }
            }
            if *sub.closing.borrow() {
                // One last frame with the final status, then the stream ends.
                sub.ended = true;
            }
        }
        sub.started = true;
        let data = sub.hub.frame(&mut sub.cursor);
        let name = if sub.ended { "end" } else { "frame" };
        Some((Ok(SseEvent::default().event(name).data(data)), sub))
    })
}

async fn events(State(app): State<Arc<App>>) -> Response {
    match &app.source {
        Source::Live(hub) => match Arc::clone(&app.streams).try_acquire_owned() {
            Ok(slot) => Sse::new(live_stream(hub.clone(), app.closing.clone(), slot))
                .keep_alive(KeepAlive::new().interval(Duration::from_secs(10)))
                .into_response(),
            Err(_) => (
                StatusCode::SERVICE_UNAVAILABLE,
                [(header::RETRY_AFTER, "5")],
                format!("viewer busy: {MAX_EVENT_STREAMS} live streams open already\n"),
            )
                .into_response(),
        },
        Source::Replay(..) => (
            StatusCode::NOT_FOUND,
            "replaying a trace: use /api/replay\n",
        )
            .into_response(),
    }
}

/// Query of `/api/replay`.
#[derive(Debug, Deserialize)]
struct ReplayQuery {
    i: Option<usize>,
    t: Option<f64>,
    path_from: Option<usize>,
}

async fn replay(State(app): State<Arc<App>>, Query(q): Query<ReplayQuery>) -> Response {
    let Source::Replay(replay) = &app.source else {
        return (StatusCode::NOT_FOUND, "live mission: use /api/events\n").into_response();
    };
    let index = match (q.i, q.t) {
        (Some(i), _) => i,
        (None, Some(t)) if t.is_finite() => replay.index_at(t),
        _ => usize::MAX,
    };
    let replay = replay.clone();
    let path_from = q.path_from.unwrap_or(0);
    // Folding a long trace is CPU work: keep it off the async workers.
    match tokio::task::spawn_blocking(move || replay.frame_json(index, path_from)).await {
        Ok(body) => json(body),
        Err(_) => (StatusCode::INTERNAL_SERVER_ERROR, "replay failed\n").into_response(),
    }
}

async fn control(
    State(app): State<Arc<App>>,
    Path(command): Path<String>,
    headers: HeaderMap,
) -> Response {
    match app.token.check(&headers) {
        Access::Granted => {}
        Access::Missing => {
            return (
                StatusCode::UNAUTHORIZED,
                [(header::WWW_AUTHENTICATE, "Bearer")],
                "control needs the token printed at start (Authorization: Bearer TOKEN)\n",
            )
                .into_response();
        }
        Access::Wrong => return (StatusCode::FORBIDDEN, "wrong token\n").into_response(),
    }
    let Some(command) = Command::parse(&command) else {
        let message = format!("unknown command ({})\n", Command::NAMES);
        return (StatusCode::NOT_FOUND, message).into_response();
    };
    let Some(control) = &app.control else {
        return (
            StatusCode::CONFLICT,
            "nothing to control: replaying a trace\n",
        )
            .into_response();
    };
    command.send(control.as_ref());
    tracing::info!(?command, "viewer control");
    StatusCode::NO_CONTENT.into_response()
}
