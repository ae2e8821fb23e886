//! What the binary tests against rclpy peers share (`run_binary.rs`, `serve_binary.rs`): the
//! environment tests/ros2/run.sh sets, scratch folders, and peers and roomtour processes that
//! are killed when a test ends.

#![allow(dead_code, clippy::unwrap_used, clippy::expect_used)]

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

use serde_json::Value;

/// How long a peer may take to print its READY line.
const READY_WITHIN: Duration = Duration::from_secs(30);

/// An environment variable tests/ros2/run.sh sets.
pub fn env(name: &str) -> String {
    std::env::var(name).unwrap_or_else(|_| panic!("{name} is not set: run tests/ros2/run.sh"))
}

/// The repository's root.
pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// A fresh scratch folder for test `name`.
pub fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("roomtour-ros2run-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// An rclpy peer, killed when dropped.
pub struct Peer {
    pub child: Child,
    pub log: PathBuf,
}

impl Peer {
    /// Starts `script ARGS --ros-args -r __ns:=NS` and waits for its READY line.
    pub fn start(dir: &Path, name: &str, script: &str, args: &[&str], ns: &str) -> Peer {
        let mut peer = Peer::spawn(dir, name, script, args, ns);
        peer.wait_for(&["READY"], READY_WITHIN);
        peer
    }

    /// Starts `script ARGS --ros-args -r __ns:=NS` (stdin piped, output to `dir/name.log`)
    /// without waiting.
    pub fn spawn(dir: &Path, name: &str, script: &str, args: &[&str], ns: &str) -> Peer {
        let log = dir.join(format!("{name}.log"));
        let out = std::fs::File::create(&log).unwrap();
        let child = Command::new(env("ROOMTOUR_ROS_PY"))
            .arg(Path::new(&env("ROOMTOUR_ROS_PEERS")).join(script))
            .args(args)
            .args(["--ros-args", "-r", &format!("__ns:={ns}")])
            .env("ROS_DOMAIN_ID", env("ROOMTOUR_ROS_DOMAIN"))
            .current_dir(repo())
            .stdin(Stdio::piped())
            .stdout(out.try_clone().unwrap())
            .stderr(out)
            .spawn()
            .unwrap();
        Peer { child, log }
    }

    /// Waits until a line of the log starts with one of `prefixes` (the peer must stay alive
    /// until then, unless it printed the line), and returns that line.
    pub fn wait_for(&mut self, prefixes: &[&str], within: Duration) -> String {
        let start = Instant::now();
        loop {
            let exited = self.child.try_wait().unwrap();
            let text = self.text();
            if let Some(l) = text
                .lines()
                .find(|l| prefixes.iter().any(|p| l.starts_with(p)))
            {
                return l.to_string();
            }
            assert!(
                exited.is_none(),
                "{} ended ({exited:?}) without a {prefixes:?} line: {}",
                self.log.display(),
                self.text()
            );
            assert!(
                start.elapsed() < within,
                "no {prefixes:?} line from {} within {within:?}: {}",
                self.log.display(),
                self.text()
            );
            std::thread::sleep(Duration::from_millis(100));
        }
    }

    /// Writes `line` to the peer's stdin.
    pub fn send(&mut self, line: &str) {
        let stdin = self.child.stdin.as_mut().unwrap();
        writeln!(stdin, "{line}").unwrap();
        stdin.flush().unwrap();
    }

    /// The peer's output so far.
    pub fn text(&self) -> String {
        std::fs::read_to_string(&self.log).unwrap_or_default()
    }
}

impl Drop for Peer {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// A started roomtour, killed if the test fails before it ends.
pub struct Running(pub Child);

impl Drop for Running {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// The rclpy Nav2 robot on the shipped three-room map in namespace `ns`, with `extra` options.
pub fn nav2_robot(dir: &Path, ns: &str, extra: &[&str]) -> Peer {
    let map = repo().join("tests/ros2/maps/three-rooms.yaml");
    let mut args = vec![map.to_str().unwrap()];
    args.extend_from_slice(extra);
    Peer::start(dir, "robot", "nav2_robot.py", &args, ns)
}

/// A finished process's status and output, for assertion messages.
pub fn text(o: &Output) -> String {
    format!(
        "status {:?}\n--- stdout\n{}\n--- stderr\n{}",
        o.status.code(),
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// The JSON file at `path`.
pub fn json(path: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}
