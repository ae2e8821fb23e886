//! The live hub: the one place where a running mission's events are folded into the status,
//! and where every browser picks up what it has not seen yet.
//!
//! The mission side only ever takes a short lock to fold an event in; browsers never hold it
//! while they write to their socket. Each browser keeps its own cursor into the log ring and the
//! path: a browser that stops reading just stops pulling frames (its status frames coalesce into
//! the latest one), and log lines it was too slow for are counted as dropped frames.

use std::collections::VecDeque;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};

use serde::Serialize;
use serde_json::Value;
use tokio::sync::watch;

use super::labels::LabelRows;
use super::status::{LogEntry, MissionStatus, StatusFold};

/// Log lines kept for browsers that connect late or read slowly.
pub const LOG_CAPACITY: usize = 2_000;
/// Most path points sent in one frame (the rest follow in the next frames).
const PATH_POINTS_PER_FRAME: usize = 20_000;

/// Counters of what the viewer could not deliver.
#[derive(Debug, Default)]
pub struct Counters {
    /// Events the viewer's receiver lost because it fell behind the executor.
    pub events_lost: AtomicU64,
    /// Log lines browsers missed because they read too slowly (dropped frames).
    pub frames_dropped: AtomicU64,
    /// Frames sent to browsers.
    pub frames_sent: AtomicU64,
    /// Browsers connected now.
    pub clients: AtomicUsize,
}

/// What the viewer tells about itself in every status.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct ViewerCounters {
    /// Events lost between the executor and the viewer.
    pub events_lost: u64,
    /// Log lines browsers missed.
    pub frames_dropped: u64,
    /// Frames sent to browsers.
    pub frames_sent: u64,
    /// Browsers connected.
    pub clients: usize,
}

impl Counters {
    fn snapshot(&self) -> ViewerCounters {
        ViewerCounters {
            events_lost: self.events_lost.load(Ordering::Relaxed),
            frames_dropped: self.frames_dropped.load(Ordering::Relaxed),
            frames_sent: self.frames_sent.load(Ordering::Relaxed),
            clients: self.clients.load(Ordering::Relaxed),
        }
    }
}

struct HubState {
    fold: StatusFold,
    /// Recent log lines; `log[0]` is line number `log_start` of the whole log.
    log: VecDeque<LogEntry>,
    log_start: u64,
    /// Bumped on every change.
    version: u64,
}

/// The live mission's status, shared by the event feed and every browser.
pub struct Hub {
    state: Mutex<HubState>,
    version_tx: watch::Sender<u64>,
    /// The occupancy grid, encoded once.
    grid: Option<LabelRows>,
    /// Delivery counters.
    pub counters: Counters,
}

/// Where one browser stands.
#[derive(Debug, Default, Clone)]
pub struct Cursor {
    /// Status version last sent (none yet: the first frame always carries the status).
    version: Option<u64>,
    /// Next log line number to send.
    log_next: u64,
    /// Next path point to send.
    path_next: usize,
    /// Whether the last frame left something unsent.
    pending: bool,
}

impl Cursor {
    /// Whether the last frame left path points unsent (send the next frame without waiting).
    pub fn has_pending(&self) -> bool {
        self.pending
    }
}

/// One frame for a browser.
#[derive(Serialize)]
struct Frame<'a> {
    status: Option<&'a MissionStatus>,
    viewer: ViewerCounters,
    log: Vec<&'a LogEntry>,
    path_start: usize,
    path: &'a [(f64, f64)],
}

impl Hub {
    /// A hub for a mission on the map `grid` (when known up front).
    pub fn new(grid: Option<LabelRows>) -> Arc<Self> {
        let (version_tx, _) = watch::channel(0);
        Arc::new(Hub {
            state: Mutex::new(HubState {
                fold: StatusFold::new(),
                log: VecDeque::with_capacity(LOG_CAPACITY),
                log_start: 0,
                version: 0,
            }),
            version_tx,
            grid,
            counters: Counters::default(),
        })
    }

    fn lock(&self) -> MutexGuard<'_, HubState> {
        // A panic while folding leaves a consistent-enough status; keep serving it.
        self.state
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    }

    /// Folds one event (its JSON form) in and wakes the browsers.
    pub fn apply(&self, event: &Value) {
        let version = {
            let mut st = self.lock();
            if let Some(line) = st.fold.apply(event) {
                if st.log.len() == LOG_CAPACITY {
                    st.log.pop_front();
                    st.log_start += 1;
                }
                st.log.push_back(line);
            }
            st.version += 1;
            st.version
        };
        self.version_tx.send_replace(version);
    }

    /// Sets the simulated time shown in the progress bar.
    pub fn set_sim_time(&self, seconds: f64) {
        let version = {
            let mut st = self.lock();
            if st.fold.status.sim_time == Some(seconds) {
                return;
            }
            st.fold.status.sim_time = Some(seconds);
            st.version += 1;
            st.version
        };
        self.version_tx.send_replace(version);
    }

    /// Wakes the browsers without a change (e.g. when counters moved).
    pub fn touch(&self) {
        let version = {
            let mut st = self.lock();
            st.version += 1;
            st.version
        };
        self.version_tx.send_replace(version);
    }

    /// A receiver that wakes on every change.
    pub fn subscribe(&self) -> watch::Receiver<u64> {
        self.version_tx.subscribe()
    }

    /// A copy of the current status.
    pub fn status(&self) -> MissionStatus {
        self.lock().fold.status.clone()
    }

    /// The next frame for the browser at `cursor`, as JSON, and moves the cursor.
    pub fn frame(&self, cursor: &mut Cursor) -> String {
        let st = self.lock();
        let status = (cursor.version != Some(st.version)).then_some(&st.fold.status);
        cursor.version = Some(st.version);

        let log_end = st.log_start + st.log.len() as u64;
        if cursor.log_next < st.log_start {
            let missed = st.log_start - cursor.log_next;
            // A browser that connects late starts from the ring; only count real losses.
            if cursor.log_next > 0 {
                self.counters
                    .frames_dropped
                    .fetch_add(missed, Ordering::Relaxed);
            }
            cursor.log_next = st.log_start;
        }
        let skip = (cursor.log_next - st.log_start) as usize;
        let log: Vec<&LogEntry> = st.log.iter().skip(skip).collect();
        cursor.log_next = log_end;

        let path_all = &st.fold.path;
        let path_start = cursor.path_next.min(path_all.len());
        let path_end = (path_start + PATH_POINTS_PER_FRAME).min(path_all.len());
        cursor.path_next = path_end;
        cursor.pending = path_end < path_all.len();

        self.counters.frames_sent.fetch_add(1, Ordering::Relaxed);
        let frame = Frame {
            status,
            viewer: self.counters.snapshot(),
            log,
            path_start,
            path: &path_all[path_start..path_end],
        };
        // Serialising plain data into a String cannot fail.
        serde_json::to_string(&frame).unwrap_or_else(|_| "{}".into())
    }

    /// The map as the page draws it: the occupancy grid and the room labels of the latest
    /// room plan, each when known.
    pub fn map_json(&self) -> String {
        let st = self.lock();
        map_json(self.grid.as_ref(), st.fold.labels.as_deref())
    }
}

/// The `/api/map` document.
pub fn map_json(grid: Option<&LabelRows>, labels: Option<&LabelRows>) -> String {
    #[derive(Serialize)]
    struct MapDoc<'a> {
        grid: Option<&'a LabelRows>,
        labels: Option<&'a LabelRows>,
    }
    serde_json::to_string(&MapDoc { grid, labels }).unwrap_or_else(|_| "{}".into())
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;
    use serde_json::json;

    fn enter(seq: u64, path: &str) -> Value {
        json!({"seq": seq, "t": 0.0, "path": path, "event": "enter"})
    }

    #[test]
    fn frames_carry_only_what_the_browser_lacks() {
        let hub = Hub::new(None);
        hub.apply(&enter(0, "M"));
        let mut cursor = Cursor::default();
        let first: Value = serde_json::from_str(&hub.frame(&mut cursor)).unwrap();
        assert_eq!(first["status"]["active_leaf"], "M");
        assert_eq!(first["log"].as_array().unwrap().len(), 1);
        let again: Value = serde_json::from_str(&hub.frame(&mut cursor)).unwrap();
        assert!(again["status"].is_null());
        assert!(again["log"].as_array().unwrap().is_empty());
        hub.apply(&enter(1, "M/A"));
        let next: Value = serde_json::from_str(&hub.frame(&mut cursor)).unwrap();
        assert_eq!(next["status"]["active_leaf"], "M/A");
        assert_eq!(next["log"][0]["seq"], 1);
    }

    #[test]
    fn a_browser_that_falls_behind_the_ring_counts_dropped_lines() {
        let hub = Hub::new(None);
        hub.apply(&enter(0, "M"));
        let mut slow = Cursor::default();
        hub.frame(&mut slow);
        for i in 1..=(LOG_CAPACITY as u64 + 10) {
            hub.apply(&enter(i, "M/A"));
        }
        let frame: Value = serde_json::from_str(&hub.frame(&mut slow)).unwrap();
        assert_eq!(frame["log"].as_array().unwrap().len(), LOG_CAPACITY);
        assert_eq!(hub.counters.frames_dropped.load(Ordering::Relaxed), 10);
        // A browser that connects now is not charged for lines before it came.
        let mut late = Cursor::default();
        hub.frame(&mut late);
        assert_eq!(hub.counters.frames_dropped.load(Ordering::Relaxed), 10);
    }
}
