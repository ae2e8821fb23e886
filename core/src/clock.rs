//! The executor's time source: what [`crate::Timeout`] measures and what stamps events. Wall
//! time on a robot, simulated time in a simulator, so the same mission replays exactly; the
//! robot domain (detections, tool work) uses the same trait.

use std::time::{Duration, Instant};

use futures_util::future::BoxFuture;

/// The longest single sleep of [`Clock::sleep_until`]'s default (then it reads the clock again).
const MAX_SLEEP: Duration = Duration::from_secs(3600);

/// A source of time in seconds.
pub trait Clock: Send + Sync {
    /// Seconds since the clock's epoch.
    fn now(&self) -> f64;

    /// Ends once [`Clock::now`] has reached `t`. The default sleeps on tokio time and reads
    /// the clock again, which is right for clocks that run at wall-clock (or tokio) speed; a
    /// clock that jumps (simulated time) overrides it to wake when it passes `t`.
    fn sleep_until(&self, t: f64) -> BoxFuture<'_, ()> {
        Box::pin(async move {
            loop {
                let left = t - self.now();
                // Also ends on NaN: a deadline that cannot be compared never comes otherwise.
                if left.is_nan() || left <= 0.0 {
                    return;
                }
                // Checked: a deadline 1e300 s away must not panic converting to a Duration.
                let wait =
                    Duration::try_from_secs_f64(left).map_or(MAX_SLEEP, |d| d.min(MAX_SLEEP));
                tokio::time::sleep(wait).await;
            }
        })
    }
}

/// Wall-clock time since the clock was made.
#[derive(Debug, Clone)]
pub struct WallClock {
    start: Instant,
}

impl WallClock {
    /// A clock starting at zero now.
    pub fn new() -> Self {
        Self {
            start: Instant::now(),
        }
    }
}

impl Default for WallClock {
    fn default() -> Self {
        Self::new()
    }
}

impl Clock for WallClock {
    fn now(&self) -> f64 {
        self.start.elapsed().as_secs_f64()
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    /// A clock that reads tokio time, so a paused runtime makes the test exact.
    struct TokioClock(tokio::time::Instant);

    impl Clock for TokioClock {
        fn now(&self) -> f64 {
            self.0.elapsed().as_secs_f64()
        }
    }

    #[tokio::test(start_paused = true)]
    async fn default_sleep_until_waits_for_the_clock() {
        let clock = TokioClock(tokio::time::Instant::now());
        clock.sleep_until(2.5).await;
        assert!((clock.now() - 2.5).abs() < 1e-3, "{}", clock.now());
        // A time already past ends at once.
        clock.sleep_until(1.0).await;
        assert!((clock.now() - 2.5).abs() < 1e-3);
    }
}
