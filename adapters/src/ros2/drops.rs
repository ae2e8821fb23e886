//! Counted, rate-limited warnings for things dropped on a hot path (detections that cannot be
//! placed, transforms refused): every drop is counted, but a warning is logged at most once
//! per [`WARN_EVERY`], so a 30 Hz camera with a missing transform does not flood the log.

use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

use tracing::warn;

/// The shortest time between two warnings of one counter.
pub const WARN_EVERY: Duration = Duration::from_secs(5);

/// How many items were dropped, and when the last warning was.
#[derive(Debug, Default)]
pub struct DropCounter {
    dropped: AtomicU64,
    last_warning: Mutex<Option<Instant>>,
}

impl DropCounter {
    /// Counts `n` dropped items (`what`, e.g. `detections`) from `topic` and warns with `why`
    /// unless a warning was logged less than [`WARN_EVERY`] ago.
    pub fn record(&self, what: &str, topic: &str, n: u64, why: &str) {
        let total = self.dropped.fetch_add(n, Ordering::Relaxed) + n;
        // A panic elsewhere while holding this lock leaves only a timestamp behind: keep going.
        let mut last = self
            .last_warning
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        let now = Instant::now();
        if last.is_none_or(|t| now.duration_since(t) >= WARN_EVERY) {
            *last = Some(now);
            warn!(%topic, %why, dropped_so_far = total, "{what} dropped");
        }
    }

    /// How many items were dropped so far.
    pub fn dropped(&self) -> u64 {
        self.dropped.load(Ordering::Relaxed)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_drop_counts_though_warnings_are_limited() {
        let c = DropCounter::default();
        c.record("detections", "t", 2, "a");
        c.record("detections", "t", 3, "b");
        assert_eq!(c.dropped(), 5);
        let first = *c
            .last_warning
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        c.record("detections", "t", 1, "c");
        let after = *c
            .last_warning
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner);
        // Within WARN_EVERY the warning time does not move: the later drops were not logged.
        assert!(first.is_some() && first == after);
    }
}
