//! Server tests: tokens, static files, live frames, slow browsers.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::sync::Mutex;
use std::time::{Duration, Instant};

use axum::body::Body;
use axum::http::{Request, StatusCode};
use http_body_util::BodyExt;
use serde_json::json;
use tokio::io::{AsyncReadExt, AsyncWriteExt};
use tower::ServiceExt;

use super::*;

/// Records the commands it gets.
#[derive(Default)]
struct Recorder(Mutex<Vec<&'static str>>);

impl MissionControl for Recorder {
    fn pause(&self) {
        self.0.lock().unwrap().push("pause");
    }
    fn resume(&self) {
        self.0.lock().unwrap().push("resume");
    }
    fn cancel_state(&self) {
        self.0.lock().unwrap().push("cancel");
    }
    fn preempt(&self) {
        self.0.lock().unwrap().push("preempt");
    }
}

fn app(control: Option<Arc<dyn MissionControl>>) -> (axum::Router, Arc<Hub>, watch::Sender<bool>) {
    let hub = Hub::new(None);
    let (closing, closing_rx) = watch::channel(false);
    let app = Arc::new(server::App::new(
        json!({"mode": "live"}).to_string(),
        server::Source::Live(hub.clone()),
        Token::given("s3cret").unwrap(),
        control,
        closing_rx,
    ));
    (server::router(app, true), hub, closing)
}

async fn call(router: &axum::Router, req: Request<Body>) -> (StatusCode, String) {
    let resp = router.clone().oneshot(req).await.unwrap();
    let status = resp.status();
    let body = resp.into_body().collect().await.unwrap().to_bytes();
    (status, String::from_utf8_lossy(&body).into_owned())
}

fn post(uri: &str, token: Option<&str>) -> Request<Body> {
    let mut b = Request::post(uri).header("host", "localhost:8080");
    if let Some(t) = token {
        b = b.header("authorization", format!("Bearer {t}"));
    }
    b.body(Body::empty()).unwrap()
}

fn get(uri: &str) -> Request<Body> {
    Request::get(uri)
        .header("host", "127.0.0.1:8080")
        .body(Body::empty())
        .unwrap()
}

#[tokio::test]
async fn only_loopback_host_names_are_answered() {
    let (router, _hub, _closing) = app(None);
    for host in [
        "evil.example:8080",
        "192.168.1.2:8080",
        "localhost.evil.example",
    ] {
        let req = Request::get("/api/status")
            .header("host", host)
            .body(Body::empty())
            .unwrap();
        assert_eq!(
            call(&router, req).await.0,
            StatusCode::MISDIRECTED_REQUEST,
            "{host}"
        );
    }
    for host in [
        "127.0.0.1:8080",
        "localhost:8080",
        "[::1]:8080",
        "localhost",
    ] {
        let req = Request::get("/api/status")
            .header("host", host)
            .body(Body::empty())
            .unwrap();
        assert_eq!(call(&router, req).await.0, StatusCode::OK, "{host}");
    }
}

#[tokio::test]
async fn controls_need_the_token() {
    let recorder = Arc::new(Recorder::default());
    let (router, _hub, _closing) = app(Some(recorder.clone()));
    assert_eq!(
        call(&router, post("/api/control/preempt", None)).await.0,
        StatusCode::UNAUTHORIZED
    );
    assert_eq!(
        call(&router, post("/api/control/preempt", Some("guess")))
            .await
            .0,
        StatusCode::FORBIDDEN
    );
    assert!(
        recorder.0.lock().unwrap().is_empty(),
        "refused requests reach nothing"
    );
    for cmd in ["pause", "resume", "cancel", "preempt"] {
        let (status, _) = call(
            &router,
            post(&format!("/api/control/{cmd}"), Some("s3cret")),
        )
        .await;
        assert_eq!(status, StatusCode::NO_CONTENT);
    }
    assert_eq!(
        *recorder.0.lock().unwrap(),
        vec!["pause", "resume", "cancel", "preempt"]
    );
    assert_eq!(
        call(&router, post("/api/control/reboot", Some("s3cret")))
            .await
            .0,
        StatusCode::NOT_FOUND
    );
    // Controls are POST only.
    assert_eq!(
        call(&router, get("/api/control/preempt")).await.0,
        StatusCode::METHOD_NOT_ALLOWED
    );
}

#[tokio::test]
async fn without_a_mission_to_control_the_answer_is_conflict() {
    let (router, _hub, _closing) = app(None);
    assert_eq!(
        call(&router, post("/api/control/pause", Some("s3cret")))
            .await
            .0,
        StatusCode::CONFLICT
    );
    assert_eq!(
        call(&router, post("/api/control/pause", None)).await.0,
        StatusCode::UNAUTHORIZED
    );
}

#[tokio::test]
async fn only_built_in_files_are_served() {
    let (router, _hub, _closing) = app(None);
    let (status, body) = call(&router, get("/")).await;
    assert_eq!(status, StatusCode::OK);
    assert_eq!(body.as_bytes(), assets::get("index.html").unwrap().body);
    for name in assets::names() {
        let (status, body) = call(&router, get(&format!("/assets/{name}"))).await;
        assert_eq!(status, StatusCode::OK, "{name}");
        assert_eq!(body.as_bytes(), assets::get(name).unwrap().body);
    }
    for uri in [
        "/assets/../Cargo.toml",
        "/assets/..%2F..%2FCargo.toml",
        "/assets/%2Fetc%2Fpasswd",
        "/../../etc/passwd",
        "/etc/passwd",
        "/assets/",
        "/assets/app.js/x",
        "/missions/src/lib.rs",
    ] {
        let (status, body) = call(&router, get(uri)).await;
        assert_eq!(status, StatusCode::NOT_FOUND, "{uri}");
        assert!(!body.contains("root:"), "{uri}");
    }
}

#[tokio::test]
async fn status_and_map_reflect_the_events() {
    let (router, hub, _closing) = app(None);
    hub.apply(&json!({"seq": 0, "t": 0.0, "path": "M", "event": "enter"}));
    hub.apply(&json!({"seq": 1, "t": 0.1, "path": "M/A", "event": "enter"}));
    let (status, body) = call(&router, get("/api/status")).await;
    assert_eq!(status, StatusCode::OK);
    let v: Value = serde_json::from_str(&body).unwrap();
    assert_eq!(v["active_leaf"], "M/A");
    let (_, map) = call(&router, get("/api/map")).await;
    assert_eq!(
        serde_json::from_str::<Value>(&map).unwrap(),
        json!({"grid": null, "labels": null})
    );
    assert_eq!(
        call(&router, get("/api/replay")).await.0,
        StatusCode::NOT_FOUND
    );
}

#[test]
fn addresses_default_to_loopback() {
    assert_eq!(
        parse_addr("9000").unwrap(),
        "127.0.0.1:9000".parse().unwrap()
    );
    assert_eq!(
        parse_addr("localhost:81").unwrap(),
        "127.0.0.1:81".parse().unwrap()
    );
    assert_eq!(
        parse_addr("0.0.0.0:80").unwrap(),
        "0.0.0.0:80".parse().unwrap()
    );
    assert_eq!(parse_addr("[::1]:80").unwrap(), "[::1]:80".parse().unwrap());
    assert!(parse_addr("example.org:80").is_err());
    assert!(parse_addr("nonsense").is_err());
    assert!(DEFAULT_ADDR.ip().is_loopback());
}

/// Reads one SSE frame's data from a raw HTTP response stream.
async fn read_frame(stream: &mut tokio::net::TcpStream, buf: &mut Vec<u8>) -> Value {
    // Frames can be megabytes, read in many chunks: every byte is looked at once.
    let mut scanned: usize = 0;
    let mut start: Option<usize> = None;
    loop {
        if start.is_none() {
            start = buf[scanned.saturating_sub(5)..]
                .windows(6)
                .position(|w| w == b"data: ")
                .map(|p| p + scanned.saturating_sub(5));
            if start.is_none() {
                scanned = buf.len();
            } else {
                scanned = start.unwrap_or(0) + 6;
            }
        }
        if let Some(s) = start {
            if let Some(nl) = buf[scanned..].iter().position(|&b| b == b'\n') {
                let end = scanned + nl;
                let value = serde_json::from_slice(&buf[s + 6..end]).unwrap();
                buf.drain(..end);
                return value;
            }
            scanned = buf.len();
        }
        let mut chunk = [0u8; 65536];
        let n = stream.read(&mut chunk).await.unwrap();
        assert!(n > 0, "stream closed");
        buf.extend_from_slice(&chunk[..n]);
    }
}

/// A live viewer on a free loopback port for a mission named `m` of this `structure`, with
/// no map and no controls.
async fn start_live(token: Option<&str>, structure: Value) -> (Viewer, Arc<Hub>) {
    let options = ViewerOptions {
        addr: "127.0.0.1:0".parse().unwrap(),
        token: token.map(String::from),
    };
    let mission = LiveMission {
        name: "m".into(),
        structure,
        grid: None,
        control: None,
    };
    Viewer::start_live(options, mission).await.unwrap()
}

async fn open_events(addr: SocketAddr) -> tokio::net::TcpStream {
    let mut s = tokio::net::TcpStream::connect(addr).await.unwrap();
    s.write_all(
        b"GET /api/events HTTP/1.1\r\nHost: 127.0.0.1\r\nAccept: text/event-stream\r\n\r\n",
    )
    .await
    .unwrap();
    s
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_browser_that_never_reads_does_not_slow_the_mission() {
    let (viewer, hub) = start_live(None, json!({})).await;
    assert!(viewer.addr().ip().is_loopback());
    assert_eq!(viewer.token().len(), 32);

    // A browser that connects and then never reads its socket.
    let _stalled = open_events(viewer.addr()).await;
    tokio::time::sleep(Duration::from_millis(200)).await;

    // Large events (long log lines, big userdata previews) to fill socket buffers fast.
    let big = "x".repeat(4000);
    let start = Instant::now();
    let n = 10_000u64;
    for seq in 0..n {
        hub.apply(&json!({"seq": seq, "t": seq as f64, "path": format!("M/{big}"), "event": "outcome", "outcome": "next"}));
        if seq % 1000 == 0 {
            tokio::task::yield_now().await;
        }
    }
    let fed = start.elapsed();
    assert!(fed < Duration::from_secs(10), "feeding took {fed:?}");

    // A fresh browser still gets the latest status straight away.
    let mut fresh = open_events(viewer.addr()).await;
    let mut buf = Vec::new();
    let frame = tokio::time::timeout(Duration::from_secs(5), read_frame(&mut fresh, &mut buf))
        .await
        .unwrap();
    assert_eq!(frame["status"]["seq"], n - 1);
    assert_eq!(frame["viewer"]["clients"], 2);
    tokio::time::timeout(Duration::from_secs(5), viewer.shutdown())
        .await
        .unwrap();
}

#[tokio::test]
async fn live_frames_follow_the_mission_and_end_on_shutdown() {
    let (viewer, hub) = start_live(Some("tok"), json!({"name": "M"})).await;
    assert_eq!(viewer.token(), "tok");
    let mut s = open_events(viewer.addr()).await;
    let mut buf = Vec::new();
    let first = read_frame(&mut s, &mut buf).await;
    assert_eq!(first["status"]["phase"], "waiting");
    hub.apply(&json!({"seq": 0, "t": 0.0, "path": "M", "event": "started"}));
    hub.apply(&json!({"seq": 1, "t": 0.0, "path": "M/A", "event": "enter"}));
    let second = read_frame(&mut s, &mut buf).await;
    assert_eq!(second["status"]["active_leaf"], "M/A");
    assert_eq!(second["log"].as_array().unwrap().len(), 2, "{second}");
    let end = tokio::spawn(viewer.shutdown());
    let last = read_frame(&mut s, &mut buf).await;
    assert!(last["log"].as_array().unwrap().is_empty());
    tokio::time::timeout(Duration::from_secs(5), end)
        .await
        .unwrap()
        .unwrap();
}

#[test]
fn bad_tokens_are_refused() {
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .unwrap();
    let options = ViewerOptions {
        addr: "127.0.0.1:0".parse().unwrap(),
        token: Some("two words".into()),
    };
    let mission = LiveMission {
        name: "m".into(),
        structure: json!({}),
        grid: None,
        control: None,
    };
    let err = rt
        .block_on(Viewer::start_live(options, mission))
        .err()
        .unwrap();
    assert!(matches!(err, ViewerError::BadToken));
}

/// A state that reports the robot moving until it is preempted.
struct Patrol;

#[roomtour_core::async_trait]
impl roomtour_core::State for Patrol {
    fn outcomes(&self) -> Vec<roomtour_core::Outcome> {
        vec![roomtour_core::Outcome::SUCCEEDED]
    }

    async fn execute(
        &mut self,
        ctx: &mut roomtour_core::Context<'_>,
    ) -> Result<roomtour_core::Outcome, roomtour_core::StateError> {
        for i in 0..10_000 {
            ctx.emit(|| roomtour_core::EventKind::Domain {
                name: "robot_pose".into(),
                data: json!({"kind": "robot_pose", "pose": {"x": f64::from(i) * 0.1, "y": 1.0, "yaw": 0.0}}),
            });
            tokio::select! {
                _ = ctx.preempted() => return Ok(roomtour_core::Outcome::PREEMPTED),
                _ = tokio::time::sleep(Duration::from_millis(5)) => {}
            }
        }
        Ok(roomtour_core::Outcome::SUCCEEDED)
    }
}

fn patrol_machine() -> roomtour_core::StateMachine {
    use roomtour_core::{FnState, Outcome, StateMachine};
    StateMachine::builder("MISSION")
        .outcomes(["done"])
        .add(
            "START",
            FnState::new(["go"], |_| Ok(Outcome::from("go"))),
            [("go", "PATROL")],
        )
        .add("PATROL", Patrol, [("succeeded", "done")])
        .build()
        .unwrap()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn the_page_preempts_a_real_run_with_the_token_only() {
    let executor = roomtour_core::Executor::new(patrol_machine()).with_name("MISSION");
    let events = executor.events();
    let handle = executor.spawn().unwrap();
    let mission = LiveMission {
        name: "MISSION".into(),
        structure: serde_json::to_value(handle.structure()).unwrap(),
        grid: None,
        control: Some(Arc::new(handle.controller())),
    };
    let options = ViewerOptions {
        addr: "127.0.0.1:0".parse().unwrap(),
        token: Some("let-me".into()),
    };
    let live = LiveViewer::start(options, mission, events, None)
        .await
        .unwrap();
    let addr = live.viewer().addr();

    // Wait until the patrol runs and the robot has moved.
    let start = Instant::now();
    loop {
        let s = live.hub().status();
        if s.active_leaf.as_deref() == Some("MISSION/PATROL") && s.path_len > 3 {
            break;
        }
        assert!(
            start.elapsed() < Duration::from_secs(10),
            "patrol never showed: {s:?}"
        );
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
    assert_eq!(live.hub().status().last_outcomes["MISSION/START"], "go");

    let post = |token: Option<&'static str>| async move {
        let mut s = tokio::net::TcpStream::connect(addr).await.unwrap();
        let auth = token
            .map(|t| format!("Authorization: Bearer {t}\r\n"))
            .unwrap_or_default();
        let req = format!(
            "POST /api/control/preempt HTTP/1.1\r\nHost: 127.0.0.1\r\n{auth}Content-Length: 0\r\nConnection: close\r\n\r\n"
        );
        s.write_all(req.as_bytes()).await.unwrap();
        let mut out = String::new();
        s.read_to_string(&mut out).await.unwrap();
        out.split(' ').nth(1).unwrap().to_string()
    };
    assert_eq!(post(None).await, "401");
    assert_eq!(post(Some("nope")).await, "403");
    tokio::time::sleep(Duration::from_millis(100)).await;
    assert!(
        !handle.is_finished(),
        "refused requests must not stop the run"
    );
    assert_eq!(post(Some("let-me")).await, "204");

    let finished = tokio::time::timeout(Duration::from_secs(10), handle)
        .await
        .unwrap()
        .unwrap();
    assert_eq!(finished.outcome.unwrap(), roomtour_core::Outcome::PREEMPTED);
    let hub = live.hub().clone();
    live.finish().await;
    let s = hub.status();
    assert_eq!(s.phase, status::RunPhase::Finished);
    assert_eq!(s.outcome.as_deref(), Some("preempted"));
    assert!(s.active.is_empty());
    assert_eq!(
        hub.counters
            .events_lost
            .load(std::sync::atomic::Ordering::Relaxed),
        0
    );
}

#[test]
fn a_live_viewer_off_loopback_needs_a_strong_token() {
    let at = |addr: &str, token: Option<&str>| ViewerOptions {
        addr: addr.parse().unwrap(),
        token: token.map(String::from),
    };
    let strong = "0123456789abcdef";
    assert!(at("127.0.0.1:80", None).check(true).is_ok());
    assert!(at("127.0.0.1:80", Some("short")).check(true).is_ok());
    assert!(at("[::1]:80", None).check(true).is_ok());
    for weak in [None, Some("short"), Some("0123456789abcde")] {
        let err = at("0.0.0.0:80", weak).check(true).unwrap_err();
        assert!(matches!(err, ViewerError::WeakToken { .. }), "{weak:?}");
        assert!(err.to_string().contains("--viewer-token"), "{err}");
    }
    assert!(at("0.0.0.0:80", Some(strong)).check(true).is_ok());
    // A replay has no controls: nothing to guard but read-only pages.
    assert!(at("0.0.0.0:80", None).check(false).is_ok());
    assert!(matches!(
        at("0.0.0.0:80", Some("two words")).check(true),
        Err(ViewerError::BadToken)
    ));
}

/// The start of what a raw request gets back, within `wait` (empty when nothing came).
async fn answer(stream: &mut tokio::net::TcpStream, wait: Duration) -> String {
    let mut buf = vec![0u8; 512];
    match tokio::time::timeout(wait, stream.read(&mut buf)).await {
        Ok(Ok(n)) => String::from_utf8_lossy(&buf[..n]).into_owned(),
        _ => String::new(),
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn connections_and_event_streams_are_capped() {
    let (viewer, hub) = start_live(None, json!({})).await;
    hub.apply(&json!({"seq": 0, "t": 0.0, "path": "M", "event": "started"}));
    let mut streams = Vec::new();
    for _ in 0..listen::MAX_EVENT_STREAMS {
        let mut s = open_events(viewer.addr()).await;
        assert!(
            answer(&mut s, Duration::from_secs(5))
                .await
                .starts_with("HTTP/1.1 200")
        );
        streams.push(s);
    }
    let mut one_more = open_events(viewer.addr()).await;
    let text = answer(&mut one_more, Duration::from_secs(5)).await;
    assert!(text.starts_with("HTTP/1.1 503"), "{text}");
    // Fill the remaining connections with idle ones: the next is refused at once.
    let mut idle = Vec::new();
    for _ in streams.len() + 1..listen::MAX_CONNECTIONS {
        idle.push(tokio::net::TcpStream::connect(viewer.addr()).await.unwrap());
    }
    tokio::time::sleep(Duration::from_millis(300)).await;
    let mut refused = tokio::net::TcpStream::connect(viewer.addr()).await.unwrap();
    let text = answer(&mut refused, Duration::from_secs(5)).await;
    assert!(text.starts_with("HTTP/1.1 503"), "{text}");
    // A stream that ends gives its slot back.
    drop(streams.pop());
    drop(one_more);
    drop(idle);
    tokio::time::sleep(Duration::from_millis(300)).await;
    let mut again = open_events(viewer.addr()).await;
    let text = answer(&mut again, Duration::from_secs(5)).await;
    assert!(text.starts_with("HTTP/1.1 200"), "{text}");
    tokio::time::timeout(Duration::from_secs(5), viewer.shutdown())
        .await
        .unwrap();
}

#[tokio::test]
async fn a_request_head_too_large_is_refused() {
    let (viewer, _hub) = start_live(None, json!({})).await;
    let mut s = tokio::net::TcpStream::connect(viewer.addr()).await.unwrap();
    let junk = "a".repeat(listen::MAX_HEAD_BYTES + 10);
    let request = format!("GET /api/info HTTP/1.1\r\nHost: 127.0.0.1\r\nX-Junk: {junk}\r\n\r\n");
    let _ = s.write_all(request.as_bytes()).await;
    let text = answer(&mut s, Duration::from_secs(5)).await;
    assert!(text.starts_with("HTTP/1.1 431"), "{text}");
    tokio::time::timeout(Duration::from_secs(5), viewer.shutdown())
        .await
        .unwrap();
}
