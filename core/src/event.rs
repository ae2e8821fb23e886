//! Introspection events: every enter, outcome, exit, userdata write, preempt and pause of a run
//! is an [`Event`] on a bounded broadcast channel (slow receivers lose events, counted, and the
//! machine never waits for them) and a `tracing` event (target `roomtour::events`).
//!
//! Events are built only while someone listens (a receiver exists, or tracing was enabled at
//! `DEBUG` for that target when the run started), so an unobserved machine pays nothing for
//! them. States run inside `state` spans (field `path`) under the same condition.

use std::fmt;
#[cfg(feature = "serde")]
use std::io::Write;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Mutex, OnceLock};

use tokio::sync::broadcast;
use tokio::time::Instant;

use crate::clock::Clock;
use crate::outcome::Outcome;
use crate::written::WrittenValue;

/// One thing that happened during a run.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct Event {
    /// Sequence number within the run, from 0, without gaps (a receiver that sees a gap lost
    /// events).
    pub seq: u64,
    /// Seconds since the run started, on tokio's monotonic clock (so paused-time tests are
    /// deterministic).
    pub t: f64,
    /// Milliseconds since the Unix epoch (wall clock).
    pub wall_ms: u64,
    /// The robot's time in seconds (simulated time in a simulator) when the event happened,
    /// when the run has the robot's clock ([`crate::Executor::with_clock`]). Unlike `t` and
    /// `wall_ms` it does not depend on the host's speed: two runs of a deterministic robot
    /// stamp the same events with the same times.
    #[cfg_attr(
        feature = "serde",
        serde(default, skip_serializing_if = "Option::is_none")
    )]
    pub sim_time: Option<f64>,
    /// The full path of the state it concerns, e.g. `CLEAN_BUILDING/INSPECT_ROOM`.
    pub path: String,
    /// What happened.
    #[cfg_attr(feature = "serde", serde(flatten))]
    pub kind: EventKind,
}

/// What happened, as the `event` field of the JSON form.
#[derive(Debug, Clone, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
#[cfg_attr(feature = "serde", serde(tag = "event", rename_all = "snake_case"))]
pub enum EventKind {
    /// The run started (path: the root).
    Started,
    /// A state became active.
    Enter,
    /// A state returned an outcome.
    Outcome {
        /// The outcome.
        outcome: Outcome,
        /// Why, when the state said ([`crate::Context::explain`]).
        #[cfg_attr(
            feature = "serde",
            serde(default, skip_serializing_if = "Option::is_none")
        )]
        reason: Option<String>,
    },
    /// A state is no longer active (after its outcome or error, or after being dropped).
    Exit {
        /// The state's future was dropped (it did not return by the preempt deadline).
        dropped: bool,
    },
    /// A state wrote a userdata key.
    Write {
        /// The key, as the top level names it (after remapping).
        key: String,
        /// The Rust type name of the value.
        type_name: String,
        /// The value written (shared with userdata: nothing is copied or serialised until a
        /// consumer asks for JSON). Its JSON form is `null` when it cannot be serialised.
        value: WrittenValue,
    },
    /// Preemption was requested for this state (and everything below it).
    PreemptRequested,
    /// The preempted state ended.
    PreemptDone {
        /// Whether it had to be dropped because it did not return by the deadline.
        dropped: bool,
    },
    /// The run was paused (states stop at their next pause point).
    Paused,
    /// The run was resumed.
    Resumed,
    /// A soft cancel was asked for (path: the root): the active leaf states get a preempt
    /// request of their own (`preempt_requested` on their paths) and their machines follow
    /// their `preempted` transitions.
    CancelRequested,
    /// An action state's goal changed status (accepted, executing, canceling, succeeded,
    /// aborted, canceled).
    GoalStatus {
        /// The new status.
        status: String,
    },
    /// A state failed.
    Error {
        /// The error message.
        message: String,
    },
    /// A domain event: something a state reports about the world it works on (for roomtour's
    /// behaviours: robot pose, goals, rooms, inspection poses, dirt, markers), so that logs,
    /// traces, journals and viewers follow the mission from the same stream.
    Domain {
        /// What happened, e.g. `robot_pose` or `room_inspected`.
        name: String,
        /// The details, as JSON.
        data: serde_json::Value,
    },
    /// The run ended (path: the root). No outcome when it failed.
    Finished {
        /// The final outcome.
        outcome: Option<Outcome>,
    },
}

/// The sending side, one per run. The channel is made when the first receiver subscribes
/// (an unobserved run allocates nothing for events) and closed when the run ends.
pub(crate) struct EventBus {
    shared: Arc<BusShared>,
    /// Whether `tracing` wanted these events when the run started (asked once: asking on
    /// every event costs more than the rest of a transition).
    trace: bool,
}

struct BusShared {
    capacity: usize,
    listeners: AtomicUsize,
    seq: AtomicU64,
    start: OnceLock<Instant>,
    /// The robot's clock, stamping `sim_time`.
    clock: OnceLock<Arc<dyn Clock>>,
    channel: Mutex<Channel>,
}

enum Channel {
    /// Nobody subscribed yet.
    None,
    Open(broadcast::Sender<Arc<Event>>),
    /// The run has ended.
    Closed,
}

impl BusShared {
    #[inline]
    fn listened(&self) -> bool {
        self.listeners.load(Ordering::Relaxed) > 0
    }

    fn build(&self, path: String, kind: EventKind) -> Event {
        let wall_ms = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.as_millis() as u64)
            .unwrap_or(0);
        Event {
            seq: self.seq.fetch_add(1, Ordering::Relaxed),
            t: self
                .start
                .get()
                .map(|s| s.elapsed().as_secs_f64())
                .unwrap_or(0.0),
            wall_ms,
            sim_time: self.clock.get().map(|c| c.now()).filter(|t| t.is_finite()),
            path,
            kind,
        }
    }

    fn channel(&self) -> std::sync::MutexGuard<'_, Channel> {
        // A panic while holding this lock cannot leave the channel half-changed.
        self.channel.lock().unwrap_or_else(|e| e.into_inner())
    }

    fn subscribe(self: &Arc<Self>) -> EventReceiver {
        let rx = {
            let mut channel = self.channel();
            match &*channel {
                Channel::Open(tx) => tx.subscribe(),
                Channel::None => {
                    let (tx, rx) = broadcast::channel(self.capacity);
                    *channel = Channel::Open(tx);
                    rx
                }
                Channel::Closed => {
                    let (tx, rx) = broadcast::channel(1);
                    drop(tx);
                    rx
                }
            }
        };
        EventReceiver::new(rx, self.clone())
    }

    fn send(&self, path: String, kind: EventKind) {
        if !self.listened() {
            return;
        }
        let event = Arc::new(self.build(path, kind));
        if let Channel::Open(tx) = &*self.channel() {
            // Sending fails only when no receiver exists, which is fine.
            let _ = tx.send(event);
        }
    }
}

impl EventBus {
    pub(crate) fn new(capacity: usize) -> Self {
        EventBus {
            trace: false,
            shared: Arc::new(BusShared {
                capacity: capacity.max(1),
                listeners: AtomicUsize::new(0),
                seq: AtomicU64::new(0),
                start: OnceLock::new(),
                clock: OnceLock::new(),
                channel: Mutex::new(Channel::None),
            }),
        }
    }

    /// Stamps every event with `clock`'s time from now on (the first call wins).
    pub(crate) fn set_clock(&self, clock: Arc<dyn Clock>) {
        let _ = self.shared.clock.set(clock);
    }

    /// Starts the run's clock (the first call wins) and asks `tracing` whether it wants the
    /// events.
    pub(crate) fn start(&mut self) {
        let _ = self.shared.start.set(Instant::now());
        self.trace = tracing::enabled!(target: "roomtour::events", tracing::Level::DEBUG);
    }

    /// Whether `tracing` wants events and spans.
    #[inline]
    pub(crate) fn tracing(&self) -> bool {
        self.trace
    }

    pub(crate) fn subscribe(&self) -> EventReceiver {
        self.shared.subscribe()
    }

    pub(crate) fn weak(&self) -> WeakEventBus {
        WeakEventBus {
            shared: self.shared.clone(),
        }
    }

    /// Whether anybody would see an event.
    #[inline]
    pub(crate) fn observed(&self) -> bool {
        self.trace || self.shared.listened()
    }

    /// Emits an event; `kind` is only called when somebody listens.
    #[inline]
    pub(crate) fn emit(&self, path: &dyn fmt::Display, kind: impl FnOnce() -> EventKind) {
        if !self.observed() {
            return;
        }
        self.emit_now(path.to_string(), kind());
    }

    pub(crate) fn emit_now(&self, path: String, kind: EventKind) {
        if self.trace {
            tracing::debug!(target: "roomtour::events", path = %path, event = ?kind);
        }
        self.shared.send(path, kind);
    }
}

impl Drop for EventBus {
    /// The run has ended: receivers get what is left, then `None`.
    fn drop(&mut self) {
        *self.shared.channel() = Channel::Closed;
    }
}

/// A run's event stream as controllers see it: subscribing works while the run lasts, and
/// holding it does not keep the stream open.
#[derive(Clone)]
pub(crate) struct WeakEventBus {
    shared: Arc<BusShared>,
}

impl WeakEventBus {
    /// A receiver; if the run has ended it yields nothing.
    pub(crate) fn subscribe(&self) -> EventReceiver {
        self.shared.subscribe()
    }

    /// Emits an event while the run lasts.
    pub(crate) fn emit_now(&self, path: String, kind: EventKind) {
        tracing::debug!(target: "roomtour::events", path = %path, event = ?kind);
        self.shared.send(path, kind);
    }
}

/// Receives a run's events. Events that arrive while this receiver is too far behind are lost
/// (the machine never waits); [`EventReceiver::lost`] counts them.
pub struct EventReceiver {
    rx: broadcast::Receiver<Arc<Event>>,
    lost: u64,
    shared: Arc<BusShared>,
}

impl EventReceiver {
    fn new(rx: broadcast::Receiver<Arc<Event>>, shared: Arc<BusShared>) -> Self {
        shared.listeners.fetch_add(1, Ordering::Relaxed);
        EventReceiver {
            rx,
            lost: 0,
            shared,
        }
    }

    /// The next event; `None` once the run has ended and every event was received.
    pub async fn recv(&mut self) -> Option<Arc<Event>> {
        loop {
            match self.rx.recv().await {
                Ok(event) => return Some(event),
                Err(broadcast::error::RecvError::Lagged(n)) => self.lost += n,
                Err(broadcast::error::RecvError::Closed) => return None,
            }
        }
    }

    /// The next event if one is waiting.
    pub fn try_recv(&mut self) -> Option<Arc<Event>> {
        loop {
            match self.rx.try_recv() {
                Ok(event) => return Some(event),
                Err(broadcast::error::TryRecvError::Lagged(n)) => self.lost += n,
                Err(_) => return None,
            }
        }
    }

    /// Receives every remaining event until the run ends.
    pub async fn collect(mut self) -> Vec<Arc<Event>> {
        let mut all = Vec::new();
        while let Some(e) = self.recv().await {
            all.push(e);
        }
        all
    }

    /// How many events this receiver lost because it was too slow.
    pub fn lost(&self) -> u64 {
        self.lost
    }
}

impl Drop for EventReceiver {
    fn drop(&mut self) {
        self.shared.listeners.fetch_sub(1, Ordering::Relaxed);
    }
}

impl fmt::Debug for EventReceiver {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("EventReceiver")
            .field("lost", &self.lost)
            .finish_non_exhaustive()
    }
}

/// Writes events as JSON lines (one JSON object per line). With the `serde` feature.
#[cfg(feature = "serde")]
#[derive(Debug)]
pub struct JsonLinesWriter<W: Write> {
    out: W,
    written: u64,
}

#[cfg(feature = "serde")]
impl<W: Write> JsonLinesWriter<W> {
    /// A writer into `out`.
    pub fn new(out: W) -> Self {
        JsonLinesWriter { out, written: 0 }
    }

    /// Writes one event as one line.
    pub fn write(&mut self, event: &Event) -> std::io::Result<()> {
        serde_json::to_writer(&mut self.out, event)?;
        self.out.write_all(b"\n")?;
        self.written += 1;
        Ok(())
    }

    /// Writes every event of `events` until the run ends, then flushes. Returns how many
    /// events were written; the receiver's [`EventReceiver::lost`] says how many were missed.
    pub async fn write_all(&mut self, events: &mut EventReceiver) -> std::io::Result<u64> {
        let before = self.written;
        while let Some(event) = events.recv().await {
            self.write(&event)?;
        }
        self.out.flush()?;
        Ok(self.written - before)
    }

    /// Events written so far.
    pub fn written(&self) -> u64 {
        self.written
    }

    /// The inner writer.
    pub fn into_inner(self) -> W {
        self.out
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;

    #[cfg(feature = "serde")]
    #[test]
    fn json_shape_is_flat_and_round_trips() {
        let event = Event {
            seq: 3,
            t: 0.5,
            wall_ms: 1,
            sim_time: None,
            path: "A/B".into(),
            kind: EventKind::Outcome {
                outcome: Outcome::SUCCEEDED,
                reason: None,
            },
        };
        let json = serde_json::to_value(&event).unwrap();
        assert_eq!(json["event"], "outcome");
        assert_eq!(json["outcome"], "succeeded");
        assert_eq!(json["path"], "A/B");
        let back: Event = serde_json::from_value(json).unwrap();
        assert_eq!(back, event);
    }

    #[tokio::test]
    async fn slow_receiver_loses_counted_events_and_sender_never_blocks() {
        let bus = EventBus::new(4);
        let mut rx = bus.subscribe();
        for _ in 0..10 {
            bus.emit(&"X", || EventKind::Enter);
        }
        drop(bus);
        let mut got = 0;
        while rx.recv().await.is_some() {
            got += 1;
        }
        assert_eq!(got, 4);
        assert_eq!(rx.lost(), 6);
    }

    #[tokio::test]
    async fn no_listener_no_sequence_numbers_spent() {
        let bus = EventBus::new(4);
        bus.emit(&"X", || EventKind::Enter);
        let mut rx = bus.subscribe();
        bus.emit(&"X", || EventKind::Enter);
        assert_eq!(rx.recv().await.unwrap().seq, 0);
    }
}
