//! A state wrapper that appends the journaled keys a state wrote to the journal, synced to
//! disk, before the mission moves on. Because it runs inside the state's activation, no
//! change is lost however fast the mission runs (an event-stream listener could lag).

use roomtour_core::{Context, KeySpec, Outcome, State, StateError, StructureNode, async_trait};

use crate::mission::registry::BoxedState;
use crate::output::journal::JournalSink;

/// `inner`, journaling its keys after every activation.
pub struct Journaled {
    inner: BoxedState,
    /// (the state's own key name, the top-level name the journal uses).
    keys: Vec<(String, String)>,
    sink: JournalSink,
}

impl Journaled {
    /// Wraps `inner`; `keys` are (own name, top-level name) pairs.
    pub fn new(inner: BoxedState, keys: Vec<(String, String)>, sink: JournalSink) -> Self {
        Self { inner, keys, sink }
    }
}

#[async_trait]
impl State for Journaled {
    fn outcomes(&self) -> Vec<Outcome> {
        self.inner.outcomes()
    }
    fn input_keys(&self) -> Vec<KeySpec> {
        self.inner.input_keys()
    }
    fn output_keys(&self) -> Vec<KeySpec> {
        self.inner.output_keys()
    }
    fn describe(&self, name: &str) -> StructureNode {
        self.inner.describe(name)
    }
    async fn execute(&mut self, ctx: &mut Context<'_>) -> Result<Outcome, StateError> {
        let result = self.inner.execute(ctx).await;
        // Journal even after a failure: what the state finished before failing is done.
        for (own, top) in &self.keys {
            let Ok(true) = ctx.contains(own) else {
                continue;
            };
            let value = ctx.value(own)?;
            let json = value
                .to_json()
                .map_err(|e| StateError::failed(format!("journal: key {top}: {e}")))?;
            let mut journal = self
                .sink
                .lock()
                .map_err(|_| StateError::failed("journal: lock poisoned"))?;
            journal
                .record(top, &json)
                .map_err(|e| StateError::failed(e.to_string()))?;
        }
        result
    }
}
