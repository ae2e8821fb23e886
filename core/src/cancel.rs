//! A run's cancellation bookkeeping: the count the hot path looks at, and the activations
//! running right now, so that a soft cancel
//! ([`Controller::cancel_state`](crate::Controller::cancel_state)) reaches the innermost of
//! them only and leaves the containers around them running.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};

use tokio_util::sync::CancellationToken;

/// Bumped before any token of a run is cancelled, so the hot path can skip the token's mutex
/// while nothing was ever cancelled.
#[derive(Default)]
pub(crate) struct CancelCount(AtomicU64);

impl CancelCount {
    /// Whether any cancel was ever asked for in this run.
    #[inline]
    pub(crate) fn any(&self) -> bool {
        self.0.load(Ordering::Acquire) != 0
    }

    pub(crate) fn cancel(&self, token: &CancellationToken) {
        self.bump();
        token.cancel();
    }

    /// Makes the hot path look closer (a cancel of some kind was asked for).
    pub(crate) fn bump(&self) {
        self.0.fetch_add(1, Ordering::AcqRel);
    }
}

/// One awaiting activation: its own token (a child of its container's) and whether it has
/// run a child, which makes it a container rather than a leaf.
pub(crate) struct Node {
    pub(crate) token: CancellationToken,
    container: AtomicBool,
}

impl Node {
    /// Notes that this activation runs a child (called for every child activation, so a
    /// plain load first keeps the hot path free of writes to a shared line).
    #[inline]
    pub(crate) fn mark_container(&self) {
        if !self.container.load(Ordering::Relaxed) {
            self.container.store(true, Ordering::Relaxed);
        }
    }
}

/// The registry of a run's awaiting activations.
#[derive(Default)]
pub(crate) struct ActiveStates {
    nodes: Mutex<Vec<Arc<Node>>>,
    /// A soft cancel came while no leaf was awaiting (the machine was between states): the
    /// next state to start is cancelled instead.
    pending: AtomicBool,
}

/// Removes its node from the registry when the activation ends or is dropped.
pub(crate) struct Registered<'a> {
    active: &'a ActiveStates,
    pub(crate) node: Arc<Node>,
}

impl Drop for Registered<'_> {
    fn drop(&mut self) {
        if let Ok(mut nodes) = self.active.nodes.lock()
            && let Some(i) = nodes.iter().position(|n| Arc::ptr_eq(n, &self.node))
        {
            nodes.swap_remove(i);
        }
    }
}

impl ActiveStates {
    /// Registers an activation that is about to await, with a fresh token under `parent`.
    pub(crate) fn register(&self, parent: &CancellationToken) -> Registered<'_> {
        let node = Arc::new(Node {
            token: parent.child_token(),
            container: AtomicBool::new(false),
        });
        if let Ok(mut nodes) = self.nodes.lock() {
            nodes.push(node.clone());
        }
        Registered { active: self, node }
    }

    /// Cancels every awaiting leaf (every branch of a concurrence has one); with none, the
    /// next state to start is cancelled. Returns how many leaves were cancelled.
    pub(crate) fn cancel_leaves(&self, cancels: &CancelCount) -> usize {
        let leaves: Vec<Arc<Node>> = match self.nodes.lock() {
            Ok(nodes) => nodes
                .iter()
                .filter(|n| !n.container.load(Ordering::Relaxed))
                .cloned()
                .collect(),
            Err(_) => Vec::new(),
        };
        if leaves.is_empty() {
            self.pending.store(true, Ordering::Release);
            // The count makes the boundaries look at `pending` (see `Run::stops_at_boundary`).
            cancels.bump();
        }
        for leaf in &leaves {
            cancels.cancel(&leaf.token);
        }
        leaves.len()
    }

    /// Takes a pending soft cancel, if there is one.
    pub(crate) fn take_pending(&self) -> bool {
        self.pending.load(Ordering::Acquire) && self.pending.swap(false, Ordering::AcqRel)
    }
}
