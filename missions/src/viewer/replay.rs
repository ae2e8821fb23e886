//! Replaying a recorded trace (`roomtour run --trace OUT.jsonl`): the events are read once, and
//! the status at any point of the run is folded on demand (forward from the last point asked
//! for, so playing the trace costs one fold in all).

use std::io::BufRead;
use std::path::{Path, PathBuf};
use std::sync::{Mutex, MutexGuard};

use serde::Serialize;
use serde_json::Value;
use thiserror::Error;

use super::labels::LabelRows;
use super::status::{LogEntry, MissionStatus, StatusFold};

/// Largest trace file read, bytes.
pub const MAX_TRACE_BYTES: u64 = 2 * 1024 * 1024 * 1024;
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

/// A recorded run.
pub struct Replay {
    events: Vec<Value>,
    times: Vec<f64>,
    /// The label grid at the end of the run (rooms are drawn from the start of the replay).
    labels: Option<LabelRows>,
    /// The structure, when the trace carries one (a `structure` line).
    structure: Option<Value>,
    cursor: Mutex<Cursor>,
}

/// The status at one point of a replay.
#[derive(Serialize)]
struct ReplayFrame<'a> {
    index: usize,
    count: usize,
    t: f64,
    t_end: f64,
    status: &'a MissionStatus,
    log: Vec<&'a LogEntry>,
    path_start: usize,
    path: &'a [(f64, f64)],
}

impl Replay {
    /// Reads a trace file: one JSON event per line; blank lines are skipped; a line holding
    /// `{"structure": {...}}` gives the machine's structure.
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
        let mut line = Vec::new();
        let mut number = 0;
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
            let value: Value = serde_json::from_slice(&line).map_err(|e| TraceError::BadLine {
                path: path.to_path_buf(),
                line: number,
                message: format!("not JSON: {e}"),
            })?;
            if let Some(s) = value.get("structure") {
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
            return Err(TraceError::Empty {
                path: path.to_path_buf(),
            });
        }
        let times = events
            .iter()
            .map(|e| e.get("t").and_then(Value::as_f64).unwrap_or(0.0))
            .collect();
        let mut whole = StatusFold::new();
        for e in &events {
            whole.apply(e);
        }
        Ok(Replay {
            events,
            times,
            labels: whole.labels,
            structure,
            cursor: Mutex::new(Cursor::new()),
        })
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

    /// The map document (room labels only: a trace holds no occupancy grid).
    pub fn map_json(&self, grid: Option<&LabelRows>) -> String {
        super::hub::map_json(grid, self.labels.as_ref())
    }

    /// The index of the last event at or before `t` seconds.
    pub fn index_at(&self, t: f64) -> usize {
        self.times.partition_point(|&x| x <= t).saturating_sub(1)
    }

    fn lock(&self) -> MutexGuard<'_, Cursor> {
        self.cursor
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
    }

    /// The status after event `index` (clamped), as JSON; path points from `path_from` on
    /// (all of them if `path_from` is past the path at that point).
    pub fn frame_json(&self, index: usize, path_from: usize) -> String {
        let index = index.min(self.events.len().saturating_sub(1));
        let mut cur = self.lock();
        if cur.next > index + 1 {
            *cur = Cursor::new();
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
        assert_eq!(r.index_at(-1.0), 0);
        assert_eq!(r.index_at(10.0), 4);
    }

    #[test]
    fn bad_lines_are_located() {
        let text = "{\"seq\":0,\"t\":0,\"path\":\"M\",\"event\":\"started\"}\n{oops\n";
        let err = Replay::read(text.as_bytes(), Path::new("t.jsonl"))
            .err()
            .unwrap();
        assert!(err.to_string().starts_with("t.jsonl:2: not JSON"), "{err}");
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
}
