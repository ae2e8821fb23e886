//! The mission status for other consumers than the page: with `--nav ros2` the same status
//! goes out on `/roomtour/status` (`std_msgs/String`, JSON) so ROS tools can follow.
//!
//! [`spawn_status_sink`] hands the status JSON to any sink (a ROS 2 publisher, a file, a test)
//! at most once per period and only when it changed. It runs on its own task: a slow sink
//! delays only the next status document, never the mission.

use std::sync::Arc;
use std::time::Duration;

use serde::Serialize;
use tokio::task::JoinHandle;

use super::hub::Hub;
use super::status::MissionStatus;

/// The status document published for ROS tools: what the page's header shows, without the
/// map-sized parts (rooms keep their status but not their inspection poses).
#[derive(Debug, Serialize)]
pub struct StatusDocument<'a> {
    /// `waiting`, `running`, `paused`, `finished` or `failed`.
    pub phase: &'a super::status::RunPhase,
    /// The final outcome, once finished.
    pub outcome: Option<&'a str>,
    /// The innermost active state's path.
    pub active_state: Option<&'a str>,
    /// All active states.
    pub active: &'a [String],
    /// Progress figures.
    pub progress: &'a super::status::Progress,
    /// `[id, status]` per room, in plan order.
    pub rooms: Vec<(u32, &'a str)>,
    /// The room being visited.
    pub current_room: Option<u32>,
    /// The robot's pose.
    pub robot: Option<&'a super::status::PoseView>,
    /// The navigation goal in flight.
    pub goal: Option<&'a super::status::GoalView>,
    /// Simulated (or robot) time, seconds.
    pub sim_time: Option<f64>,
    /// Seconds since the run started.
    pub t: f64,
    /// Sequence number of the last event.
    pub seq: u64,
}

impl<'a> StatusDocument<'a> {
    /// The document of `status`.
    pub fn of(status: &'a MissionStatus) -> Self {
        StatusDocument {
            phase: &status.phase,
            outcome: status.outcome.as_deref(),
            active_state: status.active_leaf.as_deref(),
            active: &status.active,
            progress: &status.progress,
            rooms: status
                .rooms
                .iter()
                .map(|r| (r.id, r.status.as_str()))
                .collect(),
            current_room: status.current_room,
            robot: status.robot.as_ref(),
            goal: status.goal.as_ref(),
            sim_time: status.sim_time,
            t: status.t,
            seq: status.seq,
        }
    }

    /// As JSON.
    pub fn to_json(&self) -> String {
        // Plain data: serialising into a String cannot fail.
        serde_json::to_string(self).unwrap_or_else(|_| "{}".into())
    }
}

/// Follows a run without a page: folds `events` (subscribed before the run started) into a
/// hub of its own and sends the status JSON to `sink` (e.g. the ROS 2 `/roomtour/status`
/// publisher) at most once per `period`. Ends after the run's last status was sent.
pub fn follow_run<F>(
    events: roomtour_core::EventReceiver,
    clock: Option<Arc<dyn roomtour_robot::Clock>>,
    period: Duration,
    sink: F,
) -> JoinHandle<()>
where
    F: FnMut(String) + Send + 'static,
{
    let hub = Hub::new(None);
    let feed = super::spawn_feed(hub.clone(), events, clock);
    let publish = spawn_status_sink(hub, period, sink);
    tokio::spawn(async move {
        let _ = feed.await;
        // The sink ends by itself on the final status; if the run's end was lost, give it two
        // periods to send what is there.
        let mut publish = publish;
        if tokio::time::timeout(period * 2, &mut publish)
            .await
            .is_err()
        {
            publish.abort();
        }
    })
}

/// Sends the status JSON to `sink` whenever it changed, at most once per `period`, until the
/// hub is dropped; the last status is always sent.
pub fn spawn_status_sink<F>(hub: Arc<Hub>, period: Duration, mut sink: F) -> JoinHandle<()>
where
    F: FnMut(String) + Send + 'static,
{
    // Subscribed here, and marked changed, so the first document is today's status.
    let mut changes = hub.subscribe();
    changes.mark_changed();
    tokio::spawn(async move {
        let mut last = String::new();
        loop {
            let ended = changes.changed().await.is_err();
            let json = StatusDocument::of(&hub.status()).to_json();
            if json != last {
                sink(json.clone());
                last = json;
            }
            let status = hub.status();
            let finished = matches!(
                status.phase,
                super::status::RunPhase::Finished | super::status::RunPhase::Failed
            );
            if ended || finished {
                break;
            }
            tokio::time::sleep(period).await;
        }
    })
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;
    use serde_json::{Value, json};
    use std::sync::Mutex;

    #[tokio::test]
    async fn status_documents_follow_the_run_and_end_with_it() {
        let hub = Hub::new(None);
        let sent = Arc::new(Mutex::new(Vec::<String>::new()));
        let sink = sent.clone();
        let task = spawn_status_sink(hub.clone(), Duration::from_millis(20), move |j| {
            sink.lock().unwrap().push(j)
        });
        hub.apply(&json!({"seq": 0, "t": 0.0, "path": "M", "event": "started"}));
        hub.apply(&json!({"seq": 1, "t": 0.1, "path": "M/A", "event": "enter"}));
        tokio::time::sleep(Duration::from_millis(60)).await;
        hub.apply(
            &json!({"seq": 2, "t": 0.2, "path": "M", "event": "finished", "outcome": "done"}),
        );
        tokio::time::timeout(Duration::from_secs(2), task)
            .await
            .unwrap()
            .unwrap();
        let sent = sent.lock().unwrap();
        let first: Value = serde_json::from_str(&sent[0]).unwrap();
        assert_eq!(first["active_state"], "M/A");
        let last: Value = serde_json::from_str(sent.last().unwrap()).unwrap();
        assert_eq!(last["phase"], "finished");
        assert_eq!(last["outcome"], "done");
        assert!(sent.len() <= 3, "changes coalesce: {}", sent.len());
    }
}
