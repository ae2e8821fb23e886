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

use std::io::Write;

use roomtour_core::Event;
use roomtour_core::grid::OccupancyGrid;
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

/// Writes a trace: the header, then one line per event.
pub struct TraceWriter<W: Write> {
    out: W,
    written: u64,
}

impl<W: Write> TraceWriter<W> {
    /// Writes `header` as the first line of `out`.
    pub fn new(mut out: W, header: &TraceHeader) -> std::io::Result<Self> {
        serde_json::to_writer(&mut out, header)?;
        out.write_all(b"\n")?;
        Ok(TraceWriter { out, written: 0 })
    }

    /// Writes one event; an event without its own `sim_time` (a run without the robot's
    /// clock) gets `sim_time` when known (the clock read now, a little after the event).
    pub fn write(&mut self, event: &Event, sim_time: Option<f64>) -> std::io::Result<()> {
        let fill = sim_time.filter(|s| event.sim_time.is_none() && s.is_finite());
        match fill {
            Some(sim) => {
                let mut value = serde_json::to_value(event)?;
                if let Value::Object(map) = &mut value {
                    map.insert("sim_time".into(), sim.into());
                }
                serde_json::to_writer(&mut self.out, &value)?;
            }
            None => serde_json::to_writer(&mut self.out, event)?,
        }
        self.out.write_all(b"\n")?;
        self.written += 1;
        Ok(())
    }

    /// Events written so far.
    pub fn written(&self) -> u64 {
        self.written
    }

    /// Flushes and returns the inner writer.
    pub fn finish(mut self) -> std::io::Result<W> {
        self.out.flush()?;
        Ok(self.out)
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;
    use crate::viewer::Replay;
    use roomtour_core::grid::Cell;
    use roomtour_core::robot::Pose2D;
    use roomtour_core::{FnState, Outcome, StateMachine};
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
}
