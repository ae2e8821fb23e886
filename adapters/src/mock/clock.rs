//! The mock robot's clock: tokio time, so tests on a paused runtime see scripted delays pass
//! instantly and still read consistent timestamps.

use roomtour_robot::Clock;
use tokio::time::Instant;

/// Seconds of tokio time since the clock was made.
#[derive(Debug, Clone)]
pub struct MockClock {
    start: Instant,
}

impl MockClock {
    /// A clock at zero now. Must be called inside a tokio runtime when that runtime's time is
    /// paused, so that both read the same (paused) time base.
    pub fn new() -> Self {
        Self {
            start: Instant::now(),
        }
    }
}

impl Default for MockClock {
    fn default() -> Self {
        Self::new()
    }
}

impl Clock for MockClock {
    fn now(&self) -> f64 {
        self.start.elapsed().as_secs_f64()
    }
}
