//! Wall-clock time of each phase of a segmentation, for benchmarks and profiling (a handful of
//! clock reads per segmentation, so it is always on).

use std::time::{Duration, Instant};

/// How long each phase of one segmentation took, in the order the phases ran.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PhaseTimes {
    /// (phase name, wall-clock time) per phase.
    pub phases: Vec<(&'static str, Duration)>,
}

impl PhaseTimes {
    /// The sum of all phases.
    pub fn total(&self) -> Duration {
        self.phases.iter().map(|(_, d)| *d).sum()
    }
}

/// A stopwatch that records one lap per phase.
pub(crate) struct Laps {
    last: Instant,
    times: PhaseTimes,
}

impl Laps {
    /// Starts the first phase now.
    pub(crate) fn start() -> Self {
        Self {
            last: Instant::now(),
            times: PhaseTimes::default(),
        }
    }

    /// Ends the current phase, naming it, and starts the next one.
    pub(crate) fn lap(&mut self, name: &'static str) {
        let now = Instant::now();
        self.times.phases.push((name, now - self.last));
        self.last = now;
    }

    /// The recorded phases.
    pub(crate) fn finish(self) -> PhaseTimes {
        self.times
    }
}
