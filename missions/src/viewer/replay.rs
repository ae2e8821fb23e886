//! Replaying a recorded trace (`roomtour run --trace OUT.jsonl`).
//!
//! The trace is read once to index it: where each event's line is, and its time. The events
//! stay in the file (or in the caller's bytes); the status at any point of the run is folded
//! on demand from the lines, forward from the last point asked for (so playing the trace costs
//! one fold in all) or from a snapshot taken on the way (seeking back).
//!
//! Memory: [`BYTES_PER_EVENT`] per event (at most [`MAX_EVENTS`]), the robot's path (at most
//! [`MAX_PATH_POINTS`](super::status::MAX_PATH_POINTS) points), the map grids, the status at
//! the point shown, snapshots within [`SNAPSHOT_BUDGET_BYTES`], and while indexing one line of
//! at most [`MAX_LINE_BYTES`] as a JSON tree. None of it grows with the size of the trace's
//! lines.

use std::collections::{BTreeMap, VecDeque};
use std::io::{BufRead, Read};
use std::os::unix::fs::FileExt;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex, MutexGuard};

use serde::{Deserialize, Serialize};
use serde_json::Value;
use thiserror::Error;

use super::labels::LabelRows;
use super::status::{LogEntry, MissionStatus, StatusFold};
use super::trace::TraceHeader;

/// Largest trace file read, bytes (the events stay in the file; see the module's memory bound).
pub const MAX_TRACE_BYTES: u64 = 16 * 1024 * 1024 * 1024;
/// Longest trace line read, bytes (it is parsed whole while the trace is indexed).
pub const MAX_LINE_BYTES: usize = 16 * 1024 * 1024;
/// Most events in a trace.
pub const MAX_EVENTS: usize = 8_000_000;
/// What the index holds per event, bytes: the line's offset (8) and length (4), and its time
/// (8; while indexing, the other clock's time too, 8 more).
pub const BYTES_PER_EVENT: usize = 28;
/// Memory for snapshots of the fold taken on the way forward (to seek back from), bytes, as
/// estimated by [`snapshot_bytes`].
pub const SNAPSHOT_BUDGET_BYTES: usize = 64 * 1024 * 1024;
/// Log lines sent with a replayed status.
const LOG_TAIL: usize = 400;

/// Why a trace could not be read.
#[derive(Debug, Error)]
pub enum TraceError {
    /// The file could not be opened or read.
    #[error("{path}: {source}")]
    Io {
        /// The trace file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// Not a regular file (a FIFO, a device, a directory).
    #[error("{path}: not a regular file (a trace is a file written by `roomtour run --trace`)")]
    NotAFile {
        /// The trace file.
        path: PathBuf,
    },
    /// The file is larger than [`MAX_TRACE_BYTES`].
    #[error("{path}: trace is {size} bytes, more than the {MAX_TRACE_BYTES} the viewer reads")]
    TooLarge {
        /// The trace file.
        path: PathBuf,
        /// Its size.
        size: u64,
    },
    /// A line is not a JSON event.
    #[error("{path}:{line}: {message}")]
    BadLine {
        /// The trace file.
        path: PathBuf,
        /// 1-based line number.
        line: usize,
        /// What is wrong.
        message: String,
    },
    /// The file holds no events.
    #[error("{path}: no events in the trace (expected one JSON event per line)")]
    Empty {
        /// The trace file.
        path: PathBuf,
    },
}

/// Snapshots of the fold kept for seeking back (besides the start): at most this many.
const MAX_MARKS: usize = 32;
/// Fewest events between two snapshots.
const MIN_MARK_STRIDE: usize = 2_000;

#[derive(Clone)]
struct Cursor {
    /// Events folded so far.
    next: usize,
    fold: StatusFold,
    log: VecDeque<LogEntry>,
}

impl Cursor {
    fn new() -> Self {
        Cursor {
            next: 0,
            fold: StatusFold::new(),
            log: VecDeque::with_capacity(LOG_TAIL),
        }
    }

    /// Folds one event in.
    fn apply(&mut self, event: &Value) {
        if let Some(line) = self.fold.apply(event) {
            if self.log.len() == LOG_TAIL {
                self.log.pop_front();
            }
            self.log.push_back(line);
        }
        self.next += 1;
    }
}

/// A rough upper estimate of a snapshot's heap, bytes: what [`SNAPSHOT_BUDGET_BYTES`] counts.
/// The path is not counted: snapshots do not hold it (it is append-only; a snapshot takes
/// its prefix from the whole run's path when restored).
fn snapshot_bytes(c: &Cursor) -> usize {
    /// A generous size of one room, pose, dirt spot, marker, outcome, key or log line.
    const ITEM: usize = 128;
    let s = &c.fold.status;
    let items = s.rooms.len()
        + s.rooms.iter().map(|r| r.poses.len()).sum::<usize>()
        + s.dirt.len()
        + s.markers.len()
        + s.last_outcomes.len()
        + s.userdata.len()
        + s.active.len()
        + s.preempting.len()
        + c.log.len();
    let text = s
        .userdata
        .iter()
        .map(|(k, v)| k.len() + v.preview.len() + v.type_name.len() + v.by.len())
        .sum::<usize>()
        + s.last_outcomes
            .iter()
            .map(|(k, v)| k.len() + v.len())
            .sum::<usize>()
        + c.log
            .iter()
            .map(|l| l.text.len() + l.path.len() + l.kind.len())
            .sum::<usize>()
        + s.error.as_ref().map_or(0, String::len);
    let unseen = s
        .unseen
        .as_ref()
        .map_or(0, |u| u.runs.len() * std::mem::size_of::<[u32; 3]>());
    items * ITEM + text + unseen
}

/// Where the replay stands, and snapshots to seek back from without folding from the start.
struct Seeker {
    cur: Cursor,
    /// Snapshots by the number of events folded into them (a multiple of `stride`), without
    /// their path; taken on the way forward while their estimated size fits the budget.
    marks: BTreeMap<usize, Cursor>,
    stride: usize,
    /// Estimated bytes of the snapshots kept.
    marks_bytes: usize,
    /// Reused line buffer.
    line: Vec<u8>,
}

/// Where the event lines are: the trace file, or bytes in memory.
enum Store {
    File(std::fs::File),
    Memory(Vec<u8>),
}

impl Store {
    /// Reads the `len` bytes at `offset` into `buf`.
    fn read(&self, offset: u64, len: usize, buf: &mut Vec<u8>) -> std::io::Result<()> {
        buf.clear();
        buf.resize(len, 0);
        match self {
            Store::File(file) => file.read_exact_at(buf, offset),
            Store::Memory(bytes) => {
                let part = usize::try_from(offset)
                    .ok()
                    .and_then(|start| bytes.get(start..start.checked_add(len)?));
                match part {
                    Some(part) => {
                        buf.copy_from_slice(part);
                        Ok(())
                    }
                    None => Err(std::io::ErrorKind::UnexpectedEof.into()),
                }
            }
        }
    }
}

/// Where the event lines are in the store: offsets and lengths in two arrays (12 bytes an
/// event, where a struct of the two would be padded to 16).
#[derive(Default)]
struct Lines {
    offsets: Vec<u64>,
    lens: Vec<u32>,
}

impl Lines {
    fn len(&self) -> usize {
        self.offsets.len()
    }

    fn push(&mut self, offset: u64, len: u32) {
        self.offsets.push(offset);
        self.lens.push(len);
    }

    fn shrink_to_fit(&mut self) {
        self.offsets.shrink_to_fit();
        self.lens.shrink_to_fit();
    }
}

/// A recorded run.
pub struct Replay {
    store: Store,
    /// Where each event's line is.
    lines: Lines,
    /// The time of each event on the replay's timeline (never decreasing).
    times: Vec<f64>,
    /// Which clock the timeline is.
    clock: Clock,
    /// The label grid at the end of the run (rooms are drawn from the start of the replay).
    labels: Option<Arc<LabelRows>>,
    /// The robot's path over the whole run (a fold's path at any point is a prefix of it).
    path: Vec<(f64, f64)>,
    /// The structure, when the trace carries one (its header, or an old `structure` line).
    structure: Option<Value>,
    /// The mission's name, from the header.
    name: Option<String>,
    /// The occupancy grid, from the header.
    grid: Option<LabelRows>,
    /// The number of the last line, when it was cut off (and left out).
    torn_line: Option<usize>,
    cursor: Mutex<Seeker>,
}

/// What is wrong with a line that is not JSON, located by column (serde's own text says
/// "line 1", which is the line's own first line, not the file's).
fn not_json(e: &serde_json::Error) -> String {
    let text = e.to_string();
    let what = text
        .rsplit_once(" at line ")
        .map_or(text.as_str(), |(w, _)| w);
    format!("not JSON at column {}: {what}", e.column())
}

/// The clock a replay's time slider runs on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Clock {
    /// The robot's (simulated) time: every event of the trace carries `sim_time`.
    Sim,
    /// Seconds since the run started (the events' `t`), for traces without `sim_time`.
    Run,
}

/// Times of the events on both clocks, gathered while indexing: the robot's time while every
/// event so far has it, and the run's own time.
#[derive(Default)]
struct Times {
    sim: Option<Vec<f64>>,
    run: Vec<f64>,
}

impl Times {
    fn new() -> Self {
        Times {
            sim: Some(Vec::new()),
            run: Vec::new(),
        }
    }

    fn push(&mut self, event: &Value) {
        let finite = |name: &str| {
            event
                .get(name)
                .and_then(Value::as_f64)
                .filter(|x| x.is_finite())
        };
        match (&mut self.sim, finite("sim_time")) {
            (Some(sim), Some(t)) => sim.push(t),
            (sim @ Some(_), None) => *sim = None,
            (None, _) => {}
        }
        self.run.push(finite("t").unwrap_or(0.0));
    }

    /// The replay's timeline: the robot's time when every event has it, else the run's own
    /// time; made non-decreasing so that seeking by time is a binary search.
    fn timeline(self) -> (Vec<f64>, Clock) {
        let (mut times, clock) = match self.sim {
            Some(sim) => (sim, Clock::Sim),
            None => (self.run, Clock::Run),
        };
        let mut latest = 0.0f64;
        for t in &mut times {
            latest = latest.max(*t);
            *t = latest;
        }
        times.shrink_to_fit();
        (times, clock)
    }
}

/// The status at one point of a replay.
#[derive(Serialize)]
struct ReplayFrame<'a> {
    index: usize,
    count: usize,
    clock: Clock,
    t: f64,
    t_end: f64,
    status: &'a MissionStatus,
    log: Vec<&'a LogEntry>,
    path_start: usize,
    path: &'a [(f64, f64)],
}

/// What indexing a trace found.
struct Index {
    lines: Lines,
    times: Times,
    whole: StatusFold,
    structure: Option<Value>,
    header: Option<TraceHeader>,
    torn_line: Option<usize>,
}

/// Reads a trace once: checks every line, notes where each event is and its time, and folds
/// the whole run (for the final room labels and the robot's path).
fn index(mut reader: impl BufRead, path: &Path) -> Result<Index, TraceError> {
    let mut lines = Lines::default();
    let mut times = Times::new();
    let mut whole = StatusFold::new();
    let mut structure = None;
    let mut header: Option<TraceHeader> = None;
    let mut line = Vec::new();
    let mut number = 0;
    let mut offset = 0u64;
    let mut torn_line = None;
    let bad_line = |line: usize, message: String| TraceError::BadLine {
        path: path.to_path_buf(),
        line,
        message,
    };
    loop {
        line.clear();
        number += 1;
        let n = (&mut reader)
            .take(MAX_LINE_BYTES as u64 + 1)
            .read_until(b'\n', &mut line)
            .map_err(|source| TraceError::Io {
                path: path.to_path_buf(),
                source,
            })?;
        if n == 0 {
            break;
        }
        let start = offset;
        offset += n as u64;
        if line.len() > MAX_LINE_BYTES {
            return Err(bad_line(
                number,
                format!("line longer than {MAX_LINE_BYTES} bytes"),
            ));
        }
        if line.iter().all(u8::is_ascii_whitespace) {
            continue;
        }
        let value: Value = match serde_json::from_slice(&line) {
            Ok(v) => v,
            // A last line without its newline was cut off (the run was killed while
            // writing): replay what came before it.
            Err(_) if !line.ends_with(b"\n") => {
                torn_line = Some(number);
                break;
            }
            Err(e) => return Err(bad_line(number, not_json(&e))),
        };
        if value.get("event").is_none() && value.get("roomtour_trace").is_some() {
            if header.is_some() {
                return Err(bad_line(
                    number,
                    "a second trace header (two traces joined?)".into(),
                ));
            }
            let h = TraceHeader::deserialize(value)
                .map_err(|e| bad_line(number, format!("bad trace header: {e}")))?;
            structure = h.structure.clone().or(structure);
            header = Some(h);
            continue;
        }
        if value.get("event").is_none()
            && let Some(s) = value.get("structure")
        {
            structure = Some(s.clone());
            continue;
        }
        if value.get("event").and_then(Value::as_str).is_none() {
            return Err(bad_line(
                number,
                "expected an event object with an \"event\" field".into(),
            ));
        }
        if lines.len() == MAX_EVENTS {
            return Err(bad_line(
                number,
                format!("more than {MAX_EVENTS} events in one trace"),
            ));
        }
        // The line fits in u32: it is at most MAX_LINE_BYTES long.
        let len = u32::try_from(line.len()).unwrap_or(u32::MAX);
        lines.push(start, len);
        times.push(&value);
        whole.apply(&value);
    }
    if lines.len() == 0 {
        if let Some(line) = torn_line {
            return Err(bad_line(
                line,
                "the file ends inside this line (cut off?) and no complete event comes before it"
                    .into(),
            ));
        }
        return Err(TraceError::Empty {
            path: path.to_path_buf(),
        });
    }
    lines.shrink_to_fit();
    Ok(Index {
        lines,
        times,
        whole,
        structure,
        header,
        torn_line,
    })
}

impl Replay {
    /// Reads a trace file: a [`TraceHeader`] line, then one JSON event per line; blank lines
    /// are skipped. Traces without a header replay too (an old `{"structure": {...}}` line
    /// gives the structure). The events stay in the file, which must not change while it is
    /// replayed (a line that no longer reads as an event is skipped).
    pub fn load(path: &Path) -> Result<Self, TraceError> {
        let io = |source| TraceError::Io {
            path: path.to_path_buf(),
            source,
        };
        let file = std::fs::File::open(path).map_err(io)?;
        let meta = file.metadata().map_err(io)?;
        if !meta.is_file() {
            return Err(TraceError::NotAFile {
                path: path.to_path_buf(),
            });
        }
        if meta.len() > MAX_TRACE_BYTES {
            return Err(TraceError::TooLarge {
                path: path.to_path_buf(),
                size: meta.len(),
            });
        }
        let found = index(
            std::io::BufReader::with_capacity(256 * 1024, (&file).take(MAX_TRACE_BYTES)),
            path,
        )?;
        Ok(Self::new(Store::File(file), found))
    }

    /// Reads a trace from `reader` (`path` names it in errors); its bytes are kept in memory.
    pub fn read(mut reader: impl Read, path: &Path) -> Result<Self, TraceError> {
        let mut bytes = Vec::new();
        (&mut reader)
            .take(MAX_TRACE_BYTES + 1)
            .read_to_end(&mut bytes)
            .map_err(|source| TraceError::Io {
                path: path.to_path_buf(),
                source,
            })?;
        if bytes.len() as u64 > MAX_TRACE_BYTES {
            return Err(TraceError::TooLarge {
                path: path.to_path_buf(),
                size: bytes.len() as u64,
            });
        }
        let found = index(&bytes[..], path)?;
        Ok(Self::new(Store::Memory(bytes), found))
    }

    fn new(store: Store, found: Index) -> Self {
        let Index {
            lines,
            times,
            whole,
            structure,
            header,
            torn_line,
        } = found;
        let (times, clock) = times.timeline();
        let stride = (lines.len() / MAX_MARKS + 1).max(MIN_MARK_STRIDE);
        Replay {
            store,
            lines,
            times,
            clock,
            labels: whole.labels,
            path: whole.path,
            structure,
            name: header
                .as_ref()
                .map(|h| h.mission.clone())
                .filter(|n| !n.is_empty()),
            grid: header.and_then(|h| h.grid),
            torn_line,
            cursor: Mutex::new(Seeker {
                cur: Cursor::new(),
                marks: BTreeMap::new(),
                stride,
                marks_bytes: 0,
                line: Vec::new(),
            }),
        }
    }

    /// Whether the trace's last line was cut off (the run was killed while writing it); the
    /// events before it replay.
    pub fn torn_tail(&self) -> bool {
        self.torn_line.is_some()
    }

    /// The number of the trace's last line when it was cut off (and left out).
    pub fn torn_line(&self) -> Option<usize> {
        self.torn_line
    }

    /// The mission's name, when the trace has a header.
    pub fn name(&self) -> Option<&str> {
        self.name.as_deref()
    }

    /// The map's occupancy grid, when the trace's header carries it.
    pub fn grid(&self) -> Option<&LabelRows> {
        self.grid.as_ref()
    }

    /// The replay with `grid` as the map's occupancy grid (instead of the trace's).
    pub fn with_grid(mut self, grid: LabelRows) -> Self {
        self.grid = Some(grid);
        self
    }

    /// Number of events.
    pub fn len(&self) -> usize {
        self.lines.len()
    }

    /// Whether the trace holds no events (never true for a loaded trace).
    pub fn is_empty(&self) -> bool {
        self.lines.len() == 0
    }

    /// The replay with `structure` as the machine's structure (instead of the trace's).
    pub fn with_structure(mut self, structure: Value) -> Self {
        self.structure = Some(structure);
        self
    }

    /// The structure recorded in the trace, if any.
    pub fn structure(&self) -> Option<&Value> {
        self.structure.as_ref()
    }

    /// The map document: the occupancy grid (from the header) and the room labels of the
    /// run's last room plan.
    pub fn map_json(&self) -> String {
        super::hub::map_json(self.grid.as_ref(), self.labels.as_deref())
    }

    /// The clock of the time slider.
    pub fn clock(&self) -> Clock {
        self.clock
    }

    /// The index of the last event at or before `t` seconds (on the [`Replay::clock`]).
    /// Times within a billionth of `t` count as reached: a browser's slider hands back its
    /// value with fewer digits than the trace's times have, and the slider's end must still
    /// reach the last event.
    pub fn index_at(&self, t: f64) -> usize {
        let t = t + t.abs().max(1.0) * 1e-9;
        self.times.partition_point(|&x| x <= t).saturating_sub(1)
    }

    fn lock(&self) -> MutexGuard<'_, Seeker> {
        self.cursor
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    }

    /// Reads event `i` from the store; `None` when its line no longer reads as JSON (the file
    /// changed since it was indexed).
    fn event(&self, i: usize, buf: &mut Vec<u8>) -> Option<Value> {
        let (offset, len) = (self.lines.offsets[i], self.lines.lens[i]);
        if let Err(e) = self.store.read(offset, len as usize, buf) {
            tracing::warn!("trace event {i} cannot be read again: {e}");
            return None;
        }
        serde_json::from_slice(buf).ok()
    }

    /// A snapshot restored: with its prefix of the run's path.
    fn restore(&self, mark: &Cursor) -> Cursor {
        let mut c = mark.clone();
        let len = c.fold.status.path_len.min(self.path.len());
        c.fold.path = self.path[..len].to_vec();
        c
    }

    /// The status after event `index` (clamped), as JSON; path points from `path_from` on
    /// (all of them if `path_from` is past the path at that point).
    pub fn frame_json(&self, index: usize, path_from: usize) -> String {
        let index = index.min(self.lines.len().saturating_sub(1));
        let mut seeker = self.lock();
        let Seeker {
            cur,
            marks,
            stride,
            marks_bytes,
            line,
        } = &mut *seeker;
        let stride = *stride;
        if cur.next > index + 1 {
            // Back: from the last snapshot at or before the point asked for.
            *cur = match marks.range(..=index + 1).next_back() {
                Some((_, mark)) => self.restore(mark),
                None => Cursor::new(),
            };
        }
        while cur.next <= index {
            match self.event(cur.next, line) {
                Some(event) => cur.apply(&event),
                None => cur.next += 1,
            }
            if cur.next % stride == 0 && !marks.contains_key(&cur.next) {
                let size = snapshot_bytes(cur);
                if *marks_bytes + size <= SNAPSHOT_BUDGET_BYTES && marks.len() < MAX_MARKS {
                    let path = std::mem::take(&mut cur.fold.path);
                    marks.insert(cur.next, cur.clone());
                    cur.fold.path = path;
                    *marks_bytes += size;
                }
            }
        }
        let path = &cur.fold.path;
        let path_start = if path_from <= path.len() {
            path_from
        } else {
            0
        };
        let frame = ReplayFrame {
            index,
            count: self.lines.len(),
            clock: self.clock,
            t: self.times[index],
            t_end: self.times.last().copied().unwrap_or(0.0),
            status: &cur.fold.status,
            log: cur.log.iter().collect(),
            path_start,
            path: &path[path_start..],
        };
        serde_json::to_string(&frame).unwrap_or_else(|_| "{}".into())
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;

    const TRACE: &str = concat!(
        r#"{"structure": {"name": "M", "kind": "StateMachine", "outcomes": ["done"], "input_keys": [], "output_keys": []}}"#,
        "\n",
        r#"{"seq":0,"t":0.0,"path":"M","event":"started"}"#,
        "\n\n",
        r#"{"seq":1,"t":0.5,"path":"M/A","event":"enter"}"#,
        "\n",
        r#"{"seq":2,"t":1.0,"path":"M/A","event":"outcome","outcome":"next"}"#,
        "\n",
        r#"{"seq":3,"t":1.0,"path":"M/A","event":"exit","dropped":false}"#,
        "\n",
        r#"{"seq":4,"t":1.5,"path":"M/B","event":"enter"}"#,
        "\n",
    );

    fn replay() -> Replay {
        Replay::read(TRACE.as_bytes(), Path::new("t.jsonl")).unwrap()
    }

    #[test]
    fn seeks_forward_and_back() {
        let r = replay();
        assert_eq!(r.len(), 5);
        assert!(r.structure().is_some());
        let at = |i| -> Value { serde_json::from_str(&r.frame_json(i, 0)).unwrap() };
        assert_eq!(at(4)["status"]["active_leaf"], "M/B");
        assert_eq!(at(1)["status"]["active_leaf"], "M/A");
        assert_eq!(at(99)["index"], 4);
        assert_eq!(at(3)["status"]["last_outcomes"]["M/A"], "next");
        assert_eq!(r.index_at(1.2), 3);
        // Events at 1.0 are reached from a time that lost its last digits.
        assert_eq!(r.index_at(1.0 - 1e-12), 3);
        assert_eq!(r.index_at(-1.0), 0);
        assert_eq!(r.index_at(10.0), 4);
    }

    #[test]
    fn the_slider_runs_on_the_robot_clock_when_every_event_has_it() {
        let sim = concat!(
            r#"{"seq":0,"t":0.0,"sim_time":0.0,"path":"M","event":"started"}"#,
            "\n",
            r#"{"seq":1,"t":0.1,"sim_time":30.0,"path":"M/A","event":"enter"}"#,
            "\n",
            r#"{"seq":2,"t":0.2,"sim_time":29.0,"path":"M/B","event":"enter"}"#,
            "\n",
        );
        let r = Replay::read(sim.as_bytes(), Path::new("t")).unwrap();
        assert_eq!(r.clock(), Clock::Sim);
        assert_eq!(r.index_at(30.0), 2, "a clock going back is held");
        assert_eq!(r.index_at(29.5), 0);
        assert_eq!(r.index_at(10.0), 0);
        let end: Value = serde_json::from_str(&r.frame_json(9, 0)).unwrap();
        assert_eq!(
            (end["clock"].as_str(), end["t_end"].as_f64()),
            (Some("sim"), Some(30.0))
        );
        assert_eq!(end["status"]["sim_time"], 29.0);
        // One event without the robot's time: the run's own time.
        let mixed = sim.replace(r#","sim_time":30.0"#, "");
        let r = Replay::read(mixed.as_bytes(), Path::new("t")).unwrap();
        assert_eq!(r.clock(), Clock::Run);
        assert_eq!(r.index_at(0.15), 1);
    }

    #[test]
    fn seeking_back_from_snapshots_gives_what_a_fresh_fold_gives() {
        let mut text = String::from(r#"{"seq":0,"t":0,"path":"M","event":"started"}"#);
        text.push('\n');
        for i in 1..9_000u32 {
            let line = match i % 3 {
                0 => format!(
                    r#"{{"seq":{i},"t":{i},"path":"M/S{}","event":"enter"}}"#,
                    i % 7
                ),
                1 => format!(
                    r#"{{"seq":{i},"t":{i},"path":"M","event":"domain","data":{{"kind":"robot_pose","pose":{{"x":{},"y":0.0}}}}}}"#,
                    f64::from(i) * 0.1
                ),
                _ => format!(
                    r#"{{"seq":{i},"t":{i},"path":"M/S{}","event":"outcome","outcome":"o{i}"}}"#,
                    (i - 2) % 7
                ),
            };
            text.push_str(&line);
            text.push('\n');
        }
        let r = Replay::read(text.as_bytes(), Path::new("t")).unwrap();
        r.frame_json(8_999, 0);
        assert!(!r.lock().marks.is_empty(), "snapshots taken on the way");
        for (index, path_from) in [(4_500, 0), (8_000, 100), (1_999, 0), (2_000, 5), (10, 0)] {
            let fresh = Replay::read(text.as_bytes(), Path::new("t")).unwrap();
            assert_eq!(
                r.frame_json(index, path_from),
                fresh.frame_json(index, path_from),
                "{index}"
            );
        }
    }

    #[test]
    fn bad_lines_are_located() {
        let text = "{\"seq\":0,\"t\":0,\"path\":\"M\",\"event\":\"started\"}\n{oops\n";
        let err = Replay::read(text.as_bytes(), Path::new("t.jsonl"))
            .err()
            .unwrap();
        assert_eq!(
            err.to_string(),
            "t.jsonl:2: not JSON at column 2: key must be a string"
        );
        let torn = format!(
            "{}{}",
            text.lines().next().unwrap(),
            "\n{\"seq\":1,\"t\":0,\"pa"
        );
        let r = Replay::read(torn.as_bytes(), Path::new("t.jsonl")).unwrap();
        assert!(r.torn_tail());
        assert_eq!(r.len(), 1);
        let err = Replay::read("[1]\n".as_bytes(), Path::new("t.jsonl"))
            .err()
            .unwrap();
        assert!(
            err.to_string().contains("t.jsonl:1: expected an event"),
            "{err}"
        );
        let err = Replay::read("\n\n".as_bytes(), Path::new("t.jsonl"))
            .err()
            .unwrap();
        assert!(matches!(err, TraceError::Empty { .. }));
    }

    #[test]
    fn headers_are_checked_and_located() {
        let event = r#"{"seq":0,"t":0,"path":"M","event":"started"}"#;
        let header = r#"{"roomtour_trace":1,"mission":"M","structure":{"name":"M"},"grid":{"width":2,"height":1,"transform":null,"rows":[[[0,1],[1,1]]]}}"#;
        let r = Replay::read(format!("{header}\n{event}\n").as_bytes(), Path::new("t")).unwrap();
        assert_eq!(r.name(), Some("M"));
        assert_eq!(r.grid().unwrap().width, 2);
        assert_eq!(r.structure().unwrap()["name"], "M");
        let map: Value = serde_json::from_str(&r.map_json()).unwrap();
        assert_eq!(map["grid"]["rows"][0][1][0], 1);

        // A grid whose runs do not add up to its width: the header line is named.
        let bad = header.replace("[1,1]]]", "[1,5]]]");
        let err = Replay::read(format!("{bad}\n{event}\n").as_bytes(), Path::new("t"))
            .err()
            .unwrap();
        let text = err.to_string();
        assert!(
            text.starts_with("t:1: bad trace header") && text.contains("row 0"),
            "{text}"
        );
        // Two traces glued together.
        let twice = format!("{header}\n{event}\n{header}\n{event}\n");
        let err = Replay::read(twice.as_bytes(), Path::new("t"))
            .err()
            .unwrap();
        assert!(
            err.to_string().starts_with("t:3: a second trace header"),
            "{err}"
        );
        // Cut off inside the header: no event to replay, and the line is named.
        let err = Replay::read(&header.as_bytes()[..40], Path::new("t"))
            .err()
            .unwrap();
        assert!(
            err.to_string().starts_with("t:1: the file ends inside"),
            "{err}"
        );
        // Cut off after some events: they replay, the torn line is reported.
        let torn = format!("{header}\n{event}\n{}", &event[..20]);
        let r = Replay::read(torn.as_bytes(), Path::new("t")).unwrap();
        assert_eq!((r.len(), r.torn_line()), (1, Some(3)));
        // Garbage of any kind is an error, never a panic.
        for junk in [
            "\u{0}\u{1}\n",
            "{\"roomtour_trace\":\"x\"}\n",
            "null\n",
            "[[[[[[\n",
            "{\"event\":7}\n",
        ] {
            assert!(
                Replay::read(junk.as_bytes(), Path::new("t")).is_err(),
                "{junk:?}"
            );
        }
    }

    #[test]
    fn a_trace_file_is_indexed_and_read_back_from_disk() {
        let dir = std::env::temp_dir().join(format!("roomtour-replay-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let file = dir.join("t.jsonl");
        std::fs::write(&file, TRACE).unwrap();
        let from_disk = Replay::load(&file).unwrap();
        let in_memory = replay();
        assert_eq!(from_disk.len(), in_memory.len());
        for i in [4, 1, 3, 0, 99] {
            assert_eq!(
                from_disk.frame_json(i, 0),
                in_memory.frame_json(i, 0),
                "{i}"
            );
        }
        // A file that changes under the replay: lines that no longer read are skipped.
        std::fs::write(&file, "x".repeat(TRACE.len())).unwrap();
        let fresh = Replay::load(&dir.join("t.jsonl"));
        assert!(fresh.is_err());
        let frame: Value = serde_json::from_str(&from_disk.frame_json(0, 0)).unwrap();
        assert_eq!(frame["index"], 0);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn only_regular_files_are_read() {
        let err = Replay::load(Path::new("/dev/null")).err().unwrap();
        assert!(matches!(err, TraceError::NotAFile { .. }), "{err}");
        let err = Replay::load(Path::new("/")).err().unwrap();
        assert!(matches!(err, TraceError::NotAFile { .. }), "{err}");
    }
}
