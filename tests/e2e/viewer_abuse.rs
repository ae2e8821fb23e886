//! The live viewer under hostile clients: thousands of connections that stay idle, send their
//! request a byte at a time (slow loris), or ask for the event stream and never read it,
//! against a running mission. The process's memory and open files stay bounded, the attackers
//! are dropped by the server's timeouts, an ordinary client is served afterwards, and the
//! mission's report is the one a run without the viewer writes.
//!
//! Loopback only; every loop is bounded and the test stops by itself (about 35 s). More
//! clients: `ROOMTOUR_ABUSE_CLIENTS=5000 cargo test --test e2e viewer_abuse` (per kind).

use std::io::{ErrorKind, Read, Write};
use std::net::{SocketAddr, TcpListener, TcpStream};
use std::path::Path;
use std::process::{Child, Stdio};
use std::time::{Duration, Instant};

use serde_json::Value;

use super::{quiet_run, roomtour, scratch};

/// The viewer's limits this test holds it to (see `roomtour_missions::viewer::listen`).
use roomtour_missions::viewer::listen::{HEADER_TIMEOUT, MAX_CONNECTIONS};

/// Peak resident memory allowed to the mission process, bytes. A mission alone peaks near
/// 45 MB; before the limits, 2000 non-reading clients took it to 1.31 GB.
const MAX_RSS_BYTES: u64 = 160 * 1024 * 1024;

fn status_field(pid: u32, field: &str) -> Option<u64> {
    let text = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let line = text.lines().find(|l| l.starts_with(field))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

fn open_files(pid: u32) -> Option<usize> {
    Some(std::fs::read_dir(format!("/proc/{pid}/fd")).ok()?.count())
}

fn free_port() -> u16 {
    let l = TcpListener::bind("127.0.0.1:0").unwrap();
    l.local_addr().unwrap().port()
}

fn read_report(path: &Path) -> Value {
    let mut r: Value = serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    r.as_object_mut().unwrap().remove("wall_time_s");
    r
}

/// One `GET` with a short deadline; the status code, if a response came.
fn get_status(addr: SocketAddr, path: &str) -> Option<u16> {
    let mut s = TcpStream::connect_timeout(&addr, Duration::from_secs(2)).ok()?;
    s.set_read_timeout(Some(Duration::from_secs(3))).ok()?;
    write!(
        s,
        "GET {path} HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n"
    )
    .ok()?;
    let mut head = [0u8; 12];
    s.read_exact(&mut head).ok()?;
    std::str::from_utf8(&head[9..12]).ok()?.parse().ok()
}

/// Whether the server has closed `s` (end of file or reset), waiting at most `wait`.
fn closed_by_server(s: &mut TcpStream, wait: Duration) -> bool {
    let deadline = Instant::now() + wait;
    let mut buf = [0u8; 4096];
    while Instant::now() < deadline {
        let _ = s.set_read_timeout(Some(Duration::from_millis(200)));
        match s.read(&mut buf) {
            Ok(0) => return true,
            Ok(_) => {}
            Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut) => {}
            Err(_) => return true,
        }
    }
    false
}

struct Mission(Child);

impl Drop for Mission {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

#[test]
fn hostile_clients_neither_exhaust_the_viewer_nor_change_the_mission() {
    let per_kind: usize = std::env::var("ROOMTOUR_ABUSE_CLIENTS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(1000)
        .min(6000);
    let dir = scratch("viewer-abuse");
    let mission = [
        "run",
        "missions/inspect-rooms.yaml",
        "--quiet",
        "--seed",
        "5",
    ];

    // The report of the same mission without a viewer.
    let reference = dir.join("reference.json");
    let out = roomtour()
        .args(mission)
        .arg("--report")
        .arg(&reference)
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "reference run failed");

    let port = free_port();
    let addr: SocketAddr = format!("127.0.0.1:{port}").parse().unwrap();
    let live = dir.join("live.json");
    let mut child = Mission(
        roomtour()
            .args(mission)
            .args(["--speed", "75", "--viewer"])
            .arg(addr.to_string())
            .arg("--report")
            .arg(&live)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap(),
    );
    let pid = child.0.id();
    let started = Instant::now();
    while get_status(addr, "/api/info") != Some(200) {
        assert!(
            started.elapsed() < Duration::from_secs(30),
            "the viewer did not come up"
        );
        std::thread::sleep(Duration::from_millis(100));
    }
    let files_before = open_files(pid).unwrap();

    // The flood. Connections the server refuses at once are fine: what it must not do is
    // keep them, or their buffers.
    let connect = || TcpStream::connect_timeout(&addr, Duration::from_secs(2)).ok();
    let mut idle = Vec::new();
    let mut slow = Vec::new();
    let mut deaf = Vec::new();
    for _ in 0..per_kind {
        if let Some(s) = connect() {
            idle.push(s);
        }
        if let Some(mut s) = connect() {
            let _ = s.write_all(b"GET /api/status HTTP/1.1\r\nHost: 127.0.0.1\r\nX-Slow: ");
            let _ = s.set_nonblocking(true);
            slow.push(s);
        }
        if let Some(mut s) = connect() {
            let _ = s.write_all(b"GET /api/events HTTP/1.1\r\nHost: 127.0.0.1\r\n\r\n");
            deaf.push(s);
        }
    }
    assert!(
        idle.len() + slow.len() + deaf.len() >= per_kind,
        "could not even connect"
    );

    // Watch the process while the slow clients drip a byte a second, for longer than the
    // header timeout.
    let mut peak_files = 0;
    let mut hwm = 0;
    let watch_until = Instant::now() + HEADER_TIMEOUT + Duration::from_secs(4);
    let mut last_drip = Instant::now();
    while Instant::now() < watch_until {
        peak_files = peak_files.max(open_files(pid).unwrap_or(0));
        hwm = hwm.max(status_field(pid, "VmHWM:").unwrap_or(0));
        if last_drip.elapsed() >= Duration::from_secs(1) {
            for s in &mut slow {
                let _ = s.write(b"x");
            }
            last_drip = Instant::now();
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    eprintln!(
        "viewer abuse: {} idle, {} slow, {} deaf clients: peak RSS {:.1} MB, open files {files_before} -> peak {peak_files}",
        idle.len(),
        slow.len(),
        deaf.len(),
        hwm as f64 / 1048576.0
    );
    assert!(hwm > 0, "the mission ended before it could be watched");
    assert!(
        hwm < MAX_RSS_BYTES,
        "peak RSS {} MB under {} hostile clients",
        hwm >> 20,
        3 * per_kind
    );
    assert!(
        peak_files <= files_before + MAX_CONNECTIONS + 32,
        "{peak_files} open files (before the flood {files_before}, cap {MAX_CONNECTIONS})"
    );
    // Idle and slow clients past the header timeout have been dropped by the server.
    for s in idle.iter_mut().take(20).chain(slow.iter_mut().take(20)) {
        let _ = s.set_nonblocking(false);
        assert!(
            closed_by_server(s, Duration::from_secs(5)),
            "an idle or slow client is still connected after {HEADER_TIMEOUT:?}"
        );
    }
    // An ordinary client is served while the deaf ones still hang on.
    let served = (0..50).any(|_| {
        let ok = get_status(addr, "/api/status") == Some(200);
        if !ok {
            std::thread::sleep(Duration::from_millis(200));
        }
        ok
    });
    assert!(served, "an ordinary client is not served after the flood");
    drop((idle, slow, deaf));

    // The mission ends by itself, with the report of the run without a viewer.
    let deadline = Instant::now() + Duration::from_secs(120);
    let status = loop {
        if let Some(status) = child.0.try_wait().unwrap() {
            break status;
        }
        assert!(Instant::now() < deadline, "the mission did not end");
        std::thread::sleep(Duration::from_millis(200));
    };
    assert_eq!(status.code(), Some(0));
    assert_eq!(
        read_report(&live),
        read_report(&reference),
        "the viewer's clients changed the mission"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_live_viewer_off_loopback_without_a_strong_token_is_refused() {
    for token in [None, Some("too-short")] {
        let mut cmd = quiet_run("missions/inspect-rooms.yaml");
        cmd.args(["--viewer", "0.0.0.0:0"]);
        if let Some(t) = token {
            cmd.args(["--viewer-token", t]);
        }
        let out = cmd.output().unwrap();
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{stderr}");
        assert!(
            stderr.contains("--viewer-token with at least 16 characters"),
            "{stderr}"
        );
        assert!(
            String::from_utf8_lossy(&out.stdout).is_empty(),
            "nothing ran"
        );
    }
}
