//! The trace file `roomtour run --trace OUT.jsonl` writes, and `roomtour view` replays.
//!
//! One JSON object per line. The first line is a [`TraceHeader`]: the mission's name and
//! structure and the occupancy grid of its map (run-length encoded, as the page draws it), so
//! that a trace replays on its own (the rooms, their labels and the plan come with the
//! mission's own events). Every further line is one executor event (core's `Event` in its JSON
//! form) plus, when the robot's clock is known, `sim_time`: the robot's (simulated) time when
//! the line was written.
//!
//! Traces written before the header existed (events only, or a `{"structure": ...}` line)
//! still replay; `roomtour view --mission M.yaml --map MAP.yaml` then fills in what they lack.

use std::cmp::Ordering;
use std::collections::BTreeMap;
use std::io::Write;
use std::sync::Arc;

use roomtour_core::{Event, EventKind, WrittenValue};
use roomtour_robot::grid::OccupancyGrid;
use serde::{Deserialize, Serialize};
use serde_json::Value;

use super::labels::LabelRows;

/// The trace format this build writes (readers accept any; unknown fields are ignored).
pub const TRACE_FORMAT: u32 = 1;

/// The first line of a trace.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TraceHeader {
    /// The trace format ([`TRACE_FORMAT`]); marks the line as a header.
    pub roomtour_trace: u32,
    /// The mission's name.
    #[serde(default)]
    pub mission: String,
    /// The mission file the run was started with, as given on the command line.
    #[serde(default)]
    pub mission_file: Option<String>,
    /// The map file, as given on the command line (none: the built-in default building).
    #[serde(default)]
    pub map_file: Option<String>,
    /// The machine's structure (the JSON form of core's `StructureNode`).
    #[serde(default)]
    pub structure: Option<Value>,
    /// The map's occupancy grid (0 free, 1 occupied, 2 unknown per cell).
    #[serde(default)]
    pub grid: Option<LabelRows>,
}

impl TraceHeader {
    /// The header of a run of the mission `name` with `structure`, on `map`.
    pub fn new(name: &str, structure: Value, map: Option<&OccupancyGrid>) -> Self {
        TraceHeader {
            roomtour_trace: TRACE_FORMAT,
            mission: name.to_string(),
            mission_file: None,
            map_file: None,
            structure: Some(structure),
            grid: map.map(LabelRows::from_grid),
        }
    }
}

/// A userdata value larger than this (bytes of JSON) is a big value: the trace writes it at
/// most once per [`BIG_VALUE_PERIOD_S`] for its key.
pub const BIG_VALUE_BYTES: usize = 64 * 1024;
/// Robot seconds (run seconds without the robot's clock) between two big values of one key
/// written whole.
pub const BIG_VALUE_PERIOD_S: f64 = 30.0;

/// Writes a trace: the header, then one line per event.
///
/// The trace's growth is bounded: robot poses come decimated already (one per 0.2 m or 0.3 rad
/// of motion, by the behaviours), and a `write` event whose value is a big value
/// ([`BIG_VALUE_BYTES`], e.g. a dirt ledger of thousands of spots written after every room) is
/// written whole at most once per [`BIG_VALUE_PERIOD_S`] per key. The others keep their line,
/// with `{"omitted_bytes": N}` as the value, and the last value of each key is always written
/// whole before the run's `finished` event (or at [`TraceWriter::finish`]), so a replay ends
/// on the run's real final state. Which writes are shortened depends only on the events' robot
/// time, so two runs of one seed write the same trace.
pub struct TraceWriter<W: Write> {
    out: W,
    written: u64,
    /// Per key: the robot time its last big value was written whole.
    big_written: BTreeMap<String, f64>,
    /// Per key: the last big value that was shortened, when no whole one came after it.
    big_pending: BTreeMap<String, Arc<Event>>,
}

/// How many bytes a value's JSON takes.
fn json_len(value: &Value) -> usize {
    struct Count(usize);
    impl Write for Count {
        fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
            self.0 += buf.len();
            Ok(buf.len())
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }
    let mut count = Count(0);
    // Writing plain JSON into a counter cannot fail.
    let _ = serde_json::to_writer(&mut count, value);
    count.0
}

impl<W: Write> TraceWriter<W> {
    /// Writes `header` as the first line of `out`.
    pub fn new(mut out: W, header: &TraceHeader) -> std::io::Result<Self> {
        serde_json::to_writer(&mut out, header)?;
        out.write_all(b"\n")?;
        Ok(TraceWriter {
            out,
            written: 0,
            big_written: BTreeMap::new(),
            big_pending: BTreeMap::new(),
        })
    }

    /// Writes one event; an event without its own `sim_time` (a run without the robot's
    /// clock) gets `sim_time` when known (the clock read now, a little after the event).
    pub fn write(&mut self, event: &Arc<Event>, sim_time: Option<f64>) -> std::io::Result<()> {
        let fill = sim_time.filter(|s| event.sim_time.is_none() && s.is_finite());
        // A live written value becomes JSON once, here: measured by `shortened`, then written
        // or kept for the end.
        let json = match &event.kind {
            EventKind::Write { value, .. } if value.value().is_some() => Some(value.to_json()),
            _ => None,
        };
        let event = if fill.is_some() || json.is_some() {
            let mut e = Event::clone(event);
            if fill.is_some() {
                e.sim_time = fill;
            }
            if let (Some(json), EventKind::Write { value, .. }) = (json, &mut e.kind) {
                *value = WrittenValue::json(json);
            }
            Arc::new(e)
        } else {
            Arc::clone(event)
        };
        if matches!(event.kind, EventKind::Finished { .. }) {
            self.write_pending()?;
        }
        match self.shortened(&event) {
            Some(short) => self.line(&short),
            None => self.line(&event),
        }
    }

    /// The event to write instead of `event` when it is a big value written too soon after
    /// the last whole one of its key (it is kept to be written at the end).
    fn shortened(&mut self, event: &Arc<Event>) -> Option<Event> {
        let EventKind::Write {
            key,
            type_name,
            value,
        } = &event.kind
        else {
            return None;
        };
        let bytes = json_len(&value.as_json());
        if bytes <= BIG_VALUE_BYTES {
            self.big_pending.remove(key);
            return None;
        }
        let now = event.sim_time.unwrap_or(event.t);
        let due = self
            .big_written
            .get(key)
            // A time that is not a number never holds a value back.
            .is_none_or(|&last| {
                (now - last).partial_cmp(&BIG_VALUE_PERIOD_S) != Some(Ordering::Less)
            });
        if due {
            self.big_written.insert(key.clone(), now);
            self.big_pending.remove(key);
            return None;
        }
        self.big_pending.insert(key.clone(), Arc::clone(event));
        Some(Event {
            seq: event.seq,
            t: event.t,
            wall_ms: event.wall_ms,
            sim_time: event.sim_time,
            path: event.path.clone(),
            kind: EventKind::Write {
                key: key.clone(),
                type_name: type_name.clone(),
                value: WrittenValue::json(serde_json::json!({ "omitted_bytes": bytes })),
            },
        })
    }

    /// Writes the big values that were shortened and not followed by a whole one.
    fn write_pending(&mut self) -> std::io::Result<()> {
        for (_, event) in std::mem::take(&mut self.big_pending) {
            self.line(&event)?;
        }
        Ok(())
    }

    fn line(&mut self, event: &Event) -> std::io::Result<()> {
        serde_json::to_writer(&mut self.out, event)?;
        self.out.write_all(b"\n")?;
        self.written += 1;
        Ok(())
    }

    /// Events written so far.
    pub fn written(&self) -> u64 {
        self.written
    }

    /// Writes the big values still pending, flushes and returns the inner writer.
    pub fn finish(mut self) -> std::io::Result<W> {
        self.write_pending()?;
        self.out.flush()?;
        Ok(self.out)
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;
    use crate::viewer::Replay;
    use roomtour_core::{FnState, Outcome, StateMachine};
    use roomtour_robot::Pose2D;
    use roomtour_robot::grid::Cell;
    use std::path::Path;

    fn machine() -> StateMachine {
        StateMachine::builder("M")
            .outcomes(["done"])
            .add(
                "A",
                FnState::new(["next"], |_| Ok(Outcome::from("next"))),
                [("next", "done")],
            )
            .build()
            .unwrap()
    }

    #[tokio::test]
    async fn a_written_trace_replays_with_structure_map_and_sim_time() {
        let grid = OccupancyGrid::from_cells(
            2,
            1,
            vec![Cell::Free, Cell::Occupied],
            0.05,
            Pose2D::default(),
        )
        .unwrap();
        let executor = roomtour_core::Executor::new(machine()).with_name("M");
        let mut events = executor.events();
        let handle = executor.spawn().unwrap();
        let structure = serde_json::to_value(handle.structure()).unwrap();
        let header = TraceHeader::new("M", structure.clone(), Some(&grid));
        let mut writer = TraceWriter::new(Vec::new(), &header).unwrap();
        handle.await.unwrap();
        let mut sim = 10.0;
        while let Some(ev) = events.recv().await {
            writer.write(&ev, Some(sim)).unwrap();
            sim += 1.0;
        }
        assert!(writer.written() >= 4);
        let bytes = writer.finish().unwrap();
        let first = bytes.split(|&b| b == b'\n').next().unwrap();
        let parsed: TraceHeader = serde_json::from_slice(first).unwrap();
        assert_eq!(parsed, header);

        let replay = Replay::read(&bytes[..], Path::new("t.jsonl")).unwrap();
        assert_eq!(replay.structure(), Some(&structure));
        assert_eq!(replay.name(), Some("M"));
        assert_eq!(replay.grid(), Some(&LabelRows::from_grid(&grid)));
        let end: Value = serde_json::from_str(&replay.frame_json(usize::MAX, 0)).unwrap();
        assert_eq!(end["status"]["outcome"], "done");
        assert!(end["status"]["sim_time"].as_f64().unwrap() >= 13.0);
        assert_eq!(end["count"].as_u64().unwrap(), writer_count(&bytes));
    }

    fn writer_count(bytes: &[u8]) -> u64 {
        bytes
            .split(|&b| b == b'\n')
            .filter(|l| !l.is_empty())
            .count() as u64
            - 1
    }

    fn write_event(
        seq: u64,
        sim_time: f64,
        key: &str,
        value: impl Into<WrittenValue>,
    ) -> Arc<Event> {
        Arc::new(Event {
            seq,
            t: seq as f64,
            wall_ms: 0,
            sim_time: Some(sim_time),
            path: "M/S".into(),
            kind: EventKind::Write {
                key: key.into(),
                type_name: "T".into(),
                value: value.into(),
            },
        })
    }

    #[test]
    fn big_values_are_written_whole_once_per_period_and_at_the_end() {
        let big = |n: usize| serde_json::json!({"spots": vec![n; BIG_VALUE_BYTES / 2]});
        let header = TraceHeader::new("M", serde_json::json!({}), None);
        let mut writer = TraceWriter::new(Vec::new(), &header).unwrap();
        let times = [
            0.0,
            1.0,
            2.0,
            BIG_VALUE_PERIOD_S + 0.5,
            BIG_VALUE_PERIOD_S + 1.0,
        ];
        for (seq, t) in times.iter().enumerate() {
            writer
                .write(&write_event(seq as u64, *t, "dirt", big(seq)), None)
                .unwrap();
        }
        writer
            .write(
                &write_event(9, 40.0, "small", serde_json::json!([1, 2])),
                None,
            )
            .unwrap();
        let finished = Arc::new(Event {
            seq: 10,
            t: 10.0,
            wall_ms: 0,
            sim_time: Some(41.0),
            path: "M".into(),
            kind: EventKind::Finished { outcome: None },
        });
        writer.write(&finished, None).unwrap();
        let bytes = writer.finish().unwrap();
        let lines: Vec<Value> = bytes
            .split(|&b| b == b'\n')
            .filter(|l| !l.is_empty())
            .skip(1)
            .map(|l| serde_json::from_slice(l).unwrap())
            .collect();
        let whole = |v: &Value| v["value"].get("spots").is_some();
        let kinds: Vec<(u64, bool)> = lines
            .iter()
            .filter(|l| l["key"] == "dirt")
            .map(|l| (l["seq"].as_u64().unwrap(), whole(l)))
            .collect();
        // Whole at 0 and after the period; shortened in between; the last shortened one is
        // written whole again before `finished`.
        assert_eq!(
            kinds,
            [
                (0, true),
                (1, false),
                (2, false),
                (3, true),
                (4, false),
                (4, true)
            ]
        );
        assert!(lines[1]["value"]["omitted_bytes"].as_u64().unwrap() > BIG_VALUE_BYTES as u64);
        assert_eq!(lines.last().unwrap()["event"], "finished");
        assert_eq!(lines[lines.len() - 2]["seq"], 4);
        let small = lines.iter().find(|l| l["key"] == "small").unwrap();
        assert_eq!(small["value"], serde_json::json!([1, 2]));
    }

    /// Written values carried live (as the executor sends them) give the same trace bytes as
    /// their JSON forms, shortened and pending ones included.
    #[test]
    fn live_written_values_trace_as_their_json() {
        let spots = |n: u32| {
            std::collections::BTreeMap::from([
                ("spots".to_string(), vec![n; BIG_VALUE_BYTES / 2]),
                ("a".to_string(), vec![n]),
            ])
        };
        let trace = |live: bool| {
            let header = TraceHeader::new("M", serde_json::json!({}), None);
            let mut writer = TraceWriter::new(Vec::new(), &header).unwrap();
            for (seq, t) in [0.0, 1.0, 2.0].into_iter().enumerate() {
                let value = spots(seq as u32);
                let value: WrittenValue = if live {
                    roomtour_core::AnyValue::new(value).into()
                } else {
                    serde_json::to_value(value).unwrap().into()
                };
                writer
                    .write(&write_event(seq as u64, t, "dirt", value), None)
                    .unwrap();
            }
            writer.finish().unwrap()
        };
        let live = trace(true);
        assert_eq!(live, trace(false));
        let text = String::from_utf8(live).unwrap();
        // The first whole, the next two shortened and the last written whole at the end.
        assert_eq!(text.matches("omitted_bytes").count(), 2);
        assert_eq!(text.matches(r#"{"a":[2],"spots":[2,"#).count(), 1);
    }
}
