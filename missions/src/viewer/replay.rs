//! Replaying a recorded trace (`roomtour run --trace OUT.jsonl`): the events are read once, and
//! the status at any point of the run is folded on demand (forward from the last point asked
//! for, so playing the trace costs one fold in all).

use std::io::BufRead;
use std::path::{Path, PathBuf};
use std::sync::{Mutex, MutexGuard};

use serde::{Deserialize, Serialize};
use serde_json::Value;
use thiserror::Error;

use super::labels::LabelRows;
use super::status::{LogEntry, MissionStatus, StatusFold};
use super::trace::TraceHeader;

/// Largest trace file read, bytes: the events are held in memory as JSON values (a few times
/// their text size); a whole simulated building is about 2.5 MB.
pub const MAX_TRACE_BYTES: u64 = 512 * 1024 * 1024;
/// Longest trace line read, bytes.
pub const MAX_LINE_BYTES: usize = 64 * 1024 * 1024;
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
    log: std::collections::VecDeque<LogEntry>,
}

impl Cursor {
    fn new() -> Self {
        Cursor {
            next: 0,
            fold: StatusFold::new(),
            log: std::collections::VecDeque::with_capacity(LOG_TAIL),
        }
    }
}

/// Where the replay stands, and snapshots to seek back from without folding from the start.
struct Seeker {
    cur: Cursor,
    /// `marks[k]` is the fold after `(k + 1) * stride` events; taken on the way forward.
    marks: Vec<Cursor>,
    stride: usize,
}

/// A recorded run.
pub struct Replay {
    events: Vec<Value>,
    /// The time of each event on the replay's timeline (never decreasing).
    times: Vec<f64>,
    /// Which clock the timeline is.
    clock: Clock,
    /// The label grid at the end of the run (rooms are drawn from the start of the replay).
    labels: Option<LabelRows>,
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

/// The replay's timeline: the robot's time when every event has it, else the run's own time;
/// made non-decreasing so that seeking by time is a binary search.
fn timeline(events: &[Value]) -> (Vec<f64>, Clock) {
    let field = |name: &str| -> Option<Vec<f64>> {
        events
            .iter()
            .map(|e| {
                e.get(name)
                    .and_then(Value::as_f64)
                    .filter(|x| x.is_finite())
            })
            .collect()
    };
    let (mut times, clock) = match field("sim_time") {
        Some(sim) => (sim, Clock::Sim),
        None => (
            events
                .iter()
                .map(|e| e.get("t").and_then(Value::as_f64).unwrap_or(0.0))
                .collect(),
            Clock::Run,
        ),
    };
    let mut latest = 0.0f64;
    for t in &mut times {
        latest = if t.is_finite() {
            latest.max(*t)
        } else {
            latest
        };
        *t = latest;
    }
    (times, clock)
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

impl Replay {
    /// Reads a trace file: a [`TraceHeader`] line, then one JSON event per line; blank lines
    /// are skipped. Traces without a header replay too (an old `{"structure": {...}}` line
    /// gives the structure).
    pub fn load(path: &Path) -> Result<Self, TraceError> {
        let io = |source| TraceError::Io {
            path: path.to_path_buf(),
            source,
        };
        let file = std::fs::File::open(path).map_err(io)?;
        let size = file.metadata().map_err(io)?.len();
        if size > MAX_TRACE_BYTES {
            return Err(TraceError::TooLarge {
                path: path.to_path_buf(),
                size,
            });
        }
        Self::read(std::io::BufReader::new(file), path)
    }

    /// Reads a trace from `reader` (`path` names it in errors).
    pub fn read(mut reader: impl BufRead, path: &Path) -> Result<Self, TraceError> {
        let mut events = Vec::new();
        let mut structure = None;
        let mut header: Option<TraceHeader> = None;
        let mut line = Vec::new();
        let mut number = 0;
        let mut torn_line = None;
        loop {
            line.clear();
            number += 1;
            let n = std::io::Read::take(&mut reader, MAX_LINE_BYTES as u64 + 1)
                .read_until(b'\n', &mut line)
                .map_err(|source| TraceError::Io {
                    path: path.to_path_buf(),
                    source,
                })?;
            if n == 0 {
                break;
            }
            if line.len() > MAX_LINE_BYTES {
                return Err(TraceError::BadLine {
                    path: path.to_path_buf(),
                    line: number,
                    message: format!("line longer than {MAX_LINE_BYTES} bytes"),
                });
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
                Err(e) => {
                    return Err(TraceError::BadLine {
                        path: path.to_path_buf(),
                        line: number,
                        message: not_json(&e),
                    });
                }
            };
            let bad = |message: String| TraceError::BadLine {
                path: path.to_path_buf(),
                line: number,
                message,
            };
            if value.get("event").is_none() && value.get("roomtour_trace").is_some() {
                if header.is_some() {
                    return Err(bad("a second trace header (two traces joined?)".into()));
                }
                let h = TraceHeader::deserialize(value)
                    .map_err(|e| bad(format!("bad trace header: {e}")))?;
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
                return Err(TraceError::BadLine {
                    path: path.to_path_buf(),
                    line: number,
                    message: "expected an event object with an \"event\" field".into(),
                });
            }
            events.push(value);
        }
        if events.is_empty() {
            if let Some(line) = torn_line {
                return Err(TraceError::BadLine {
                    path: path.to_path_buf(),
                    line,
                    message: "the file ends inside this line (cut off?) and no complete event \
                              comes before it"
                        .into(),
                });
            }
            return Err(TraceError::Empty {
                path: path.to_path_buf(),
            });
        }
        let (times, clock) = timeline(&events);
        let count = events.len();
        let mut whole = StatusFold::new();
        for e in &events {
            whole.apply(e);
        }
        Ok(Replay {
            events,
            times,
            clock,
            labels: whole.labels,
            structure,
            name: header
                .as_ref()
                .map(|h| h.mission.clone())
                .filter(|n| !n.is_empty()),
            grid: header.and_then(|h| h.grid),
            torn_line,
            cursor: Mutex::new(Seeker {
                cur: Cursor::new(),
                marks: Vec::new(),
                stride: (count / MAX_MARKS + 1).max(MIN_MARK_STRIDE),
            }),
        })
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
        self.events.len()
    }

    /// Whether the trace holds no events (never true for a loaded trace).
    pub fn is_empty(&self) -> bool {
        self.events.is_empty()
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
        super::hub::map_json(self.grid.as_ref(), self.labels.as_ref())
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

    /// The status after event `index` (clamped), as JSON; path points from `path_from` on
    /// (all of them if `path_from` is past the path at that point).
    pub fn frame_json(&self, index: usize, path_from: usize) -> String {
        let index = index.min(self.events.len().saturating_sub(1));
        let mut seeker = self.lock();
        let Seeker { cur, marks, stride } = &mut *seeker;
        let stride = *stride;
        if cur.next > index + 1 {
            // Back: from the last snapshot at or before the point asked for.
            *cur = match ((index + 1) / stride).checked_sub(1) {
                Some(k) if k < marks.len() => marks[k].clone(),
                _ => marks
                    .last()
                    .filter(|m| m.next <= index + 1)
                    .cloned()
                    .unwrap_or_else(Cursor::new),
            };
        }
        while cur.next <= index {
            let next = cur.next;
            let line = cur.fold.apply(&self.events[next]);
            if let Some(line) = line {
                if cur.log.len() == LOG_TAIL {
                    cur.log.pop_front();
                }
                cur.log.push_back(line);
            }
            cur.next += 1;
            if cur.next % stride == 0 && marks.len() + 1 == cur.next / stride {
                marks.push(cur.clone());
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
            count: self.events.len(),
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
}
