//! The simulated clock. Simulated time only moves when the simulator advances it: as fast as
//! the host can compute ([`SimSpeed::Max`], the default) or paced to `k ×` real time.

use std::str::FromStr;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::Duration;

use roomtour_core::limits;
use roomtour_robot::Clock;
use serde::{Deserialize, Serialize};
use thiserror::Error;
use tokio_util::sync::CancellationToken;

/// How fast simulated time runs against wall time.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub enum SimSpeed {
    /// As fast as possible.
    #[default]
    Max,
    /// `k` simulated seconds per wall second.
    Factor(f64),
}

/// A `--speed` value that is neither `max` nor a positive number.
#[derive(Debug, Clone, Error, PartialEq)]
#[error(
    "speed {0:?}: expected `max` or a factor of real time such as `1` or `10`, in {range}",
    range = limits::SPEED_FACTOR
)]
pub struct SpeedParseError(pub String);

impl FromStr for SimSpeed {
    type Err = SpeedParseError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        if s.eq_ignore_ascii_case("max") {
            return Ok(SimSpeed::Max);
        }
        match s.parse::<f64>() {
            Ok(k) if limits::SPEED_FACTOR.contains(k) => Ok(SimSpeed::Factor(k)),
            _ => Err(SpeedParseError(s.to_string())),
        }
    }
}

/// The interruption of a wait by cancellation.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Interrupted;

/// Simulated seconds since the start of the simulation, in nanoseconds so reads are lock-free.
#[derive(Debug)]
pub struct SimClock {
    nanos: AtomicU64,
    speed: SimSpeed,
    /// Woken whenever the time moves, for [`Clock::sleep_until`].
    moved: tokio::sync::Notify,
}

impl SimClock {
    /// A clock at time zero.
    pub fn new(speed: SimSpeed) -> Self {
        Self {
            nanos: AtomicU64::new(0),
            speed,
            moved: tokio::sync::Notify::new(),
        }
    }

    /// How fast it runs.
    pub fn speed(&self) -> SimSpeed {
        self.speed
    }

    /// Simulated nanoseconds now.
    pub(crate) fn now_ns(&self) -> u64 {
        self.nanos.load(Ordering::SeqCst)
    }

    /// Moves the time forward to `ns` (never back), for the fleet's event scheduler.
    pub(crate) fn set_ns(&self, ns: u64) {
        let _ = self.nanos.fetch_max(ns, Ordering::SeqCst);
        self.moved.notify_waiters();
    }

    fn add(&self, seconds: f64) {
        // Saturates (the cast and the sum): 2^64 ns is 584 years of simulated time.
        let ns = (seconds.max(0.0) * 1e9).round() as u64;
        let _ = self
            .nanos
            .fetch_update(Ordering::SeqCst, Ordering::SeqCst, |t| {
                Some(t.saturating_add(ns))
            });
        self.moved.notify_waiters();
    }

    /// Lets `seconds` of simulated time pass. At [`SimSpeed::Max`] this only yields to the
    /// runtime (the detection collector is waited for where detections are sent, not here); at
    /// a factor it sleeps the
    /// matching wall time. A cancellation ends the wait early (the time passed so far counts).
    pub async fn advance(
        &self,
        seconds: f64,
        cancel: &CancellationToken,
    ) -> Result<(), Interrupted> {
        if cancel.is_cancelled() {
            return Err(Interrupted);
        }
        match self.speed {
            SimSpeed::Max => {
                self.add(seconds);
                tokio::task::yield_now().await;
                if cancel.is_cancelled() {
                    return Err(Interrupted);
                }
                Ok(())
            }
            SimSpeed::Factor(k) => {
                let wall = wall_time(seconds, k);
                let start = tokio::time::Instant::now();
                tokio::select! {
                    biased;
                    () = cancel.cancelled() => {
                        self.add((start.elapsed().as_secs_f64() * k).min(seconds));
                        Err(Interrupted)
                    }
                    () = tokio::time::sleep(wall) => {
                        self.add(seconds);
                        Ok(())
                    }
                }
            }
        }
    }
}

/// The wall time `seconds` of simulated time take at `k` × real time: a checked conversion
/// (a huge or non-finite quotient waits "forever", [`Duration::MAX`], instead of panicking;
/// the input ranges keep real runs far from it).
pub(crate) fn wall_time(seconds: f64, k: f64) -> Duration {
    let s = seconds / k;
    if s.is_nan() || s <= 0.0 {
        return Duration::ZERO;
    }
    Duration::try_from_secs_f64(s).unwrap_or(Duration::MAX)
}

impl Clock for SimClock {
    fn now(&self) -> f64 {
        self.nanos.load(Ordering::SeqCst) as f64 * 1e-9
    }

    /// Wakes when simulated time passes `t`, at whatever speed it runs.
    fn sleep_until(&self, t: f64) -> futures::future::BoxFuture<'_, ()> {
        Box::pin(async move {
            loop {
                // Registered before reading the time, so an advance in between is not missed.
                let moved = self.moved.notified();
                tokio::pin!(moved);
                moved.as_mut().enable();
                if t.is_nan() || self.now() >= t {
                    return;
                }
                moved.await;
            }
        })
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    #[test]
    fn parses_speed() {
        assert_eq!("max".parse::<SimSpeed>().unwrap(), SimSpeed::Max);
        assert_eq!("10".parse::<SimSpeed>().unwrap(), SimSpeed::Factor(10.0));
        assert!("0".parse::<SimSpeed>().is_err());
        assert!("fast".parse::<SimSpeed>().is_err());
        assert!("-2".parse::<SimSpeed>().is_err());
        // Issue 12: 1e-25 used to reach the clock and panic converting to a Duration.
        let e = "1e-25".parse::<SimSpeed>().unwrap_err();
        assert!(e.to_string().contains("[0.001, 1000000]"), "{e}");
        assert!("1e300".parse::<SimSpeed>().is_err());
    }

    #[test]
    fn wall_time_conversion_never_panics() {
        assert_eq!(wall_time(1.0, 2.0), Duration::from_millis(500));
        assert_eq!(wall_time(1e300, 1e-25), Duration::MAX);
        assert_eq!(wall_time(f64::INFINITY, 1.0), Duration::MAX);
        assert_eq!(wall_time(f64::NAN, 1.0), Duration::ZERO);
        assert_eq!(wall_time(-3.0, 1.0), Duration::ZERO);
        let clock = SimClock::new(SimSpeed::Max);
        clock.add(1e300);
        clock.add(1e300);
        assert!(
            clock.now() > 1.8e10,
            "saturated, not wrapped: {}",
            clock.now()
        );
    }

    #[tokio::test(start_paused = true)]
    async fn an_endless_wait_is_cancelled_without_panicking() {
        let clock = SimClock::new(SimSpeed::Factor(1e-3));
        let cancel = CancellationToken::new();
        let c2 = cancel.clone();
        tokio::spawn(async move {
            tokio::time::sleep(Duration::from_secs(1)).await;
            c2.cancel();
        });
        assert_eq!(clock.advance(1e300, &cancel).await, Err(Interrupted));
    }

    #[tokio::test]
    async fn max_speed_advances_without_waiting() {
        let clock = SimClock::new(SimSpeed::Max);
        let cancel = CancellationToken::new();
        let wall = std::time::Instant::now();
        for _ in 0..1000 {
            clock.advance(3.6, &cancel).await.unwrap();
        }
        assert!((clock.now() - 3600.0).abs() < 1e-6);
        assert!(wall.elapsed() < Duration::from_secs(1));
        cancel.cancel();
        assert_eq!(clock.advance(1.0, &cancel).await, Err(Interrupted));
        assert!((clock.now() - 3600.0).abs() < 1e-6);
    }

    #[tokio::test]
    async fn sleep_until_wakes_when_simulated_time_passes() {
        let clock = std::sync::Arc::new(SimClock::new(SimSpeed::Max));
        let c = clock.clone();
        let sleeper = tokio::spawn(async move {
            c.sleep_until(10.0).await;
            c.now()
        });
        let cancel = CancellationToken::new();
        while !sleeper.is_finished() {
            clock.advance(0.5, &cancel).await.unwrap();
            assert!(clock.now() <= 1000.0, "the sleeper never woke");
        }
        let woke_at = sleeper.await.unwrap();
        assert!((10.0..=10.5 + 1e-9).contains(&woke_at), "woke at {woke_at}");
    }

    #[tokio::test(start_paused = true)]
    async fn factor_paces_on_wall_time_and_stops_on_cancel() {
        let clock = SimClock::new(SimSpeed::Factor(10.0));
        let cancel = CancellationToken::new();
        let start = tokio::time::Instant::now();
        clock.advance(5.0, &cancel).await.unwrap();
        assert!((start.elapsed().as_secs_f64() - 0.5).abs() < 1e-3);
        let c2 = cancel.clone();
        tokio::spawn(async move {
            tokio::time::sleep(Duration::from_millis(200)).await;
            c2.cancel();
        });
        assert_eq!(clock.advance(100.0, &cancel).await, Err(Interrupted));
        assert!((clock.now() - 7.0).abs() < 0.05, "now {}", clock.now());
    }
}
