//! A run's cancellation bookkeeping: the count the hot path looks at, and the soft cancel
//! ([`Controller::cancel_state`](crate::Controller::cancel_state)), which reaches the
//! innermost running states only and leaves the containers around them running.
//!
//! Nothing is registered per activation (an activation that never waits costs nothing more):
//! a soft cancel is a numbered request broadcast to the activations waiting in their guard
//! ([`Node`] lives on the activation's stack). Each that has not run a child (a leaf) cancels
//! its own token, made lazily from its container's; containers let it pass. A request no
//! leaf served (the machine was between states, e.g. paused) is served by the next state to
//! start.

use std::sync::OnceLock;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

use tokio::sync::Notify;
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

/// One activation that may wait: its own token (made from its container's the first time
/// anything asks for it) and whether it has run a child, which makes it a container.
pub(crate) struct Node<'a> {
    parent: &'a CancellationToken,
    own: OnceLock<CancellationToken>,
    container: AtomicBool,
}

impl<'a> Node<'a> {
    /// A node under `parent`'s token.
    pub(crate) fn new(parent: &'a CancellationToken) -> Self {
        Node {
            parent,
            own: OnceLock::new(),
            container: AtomicBool::new(false),
        }
    }

    /// Its container's token.
    pub(crate) fn parent(&self) -> &'a CancellationToken {
        self.parent
    }

    /// Its own token (cancelled with its container's, or alone by a soft cancel).
    #[inline]
    pub(crate) fn token(&self) -> &CancellationToken {
        self.own.get_or_init(|| self.parent.child_token())
    }

    /// The token that says whether it was asked to stop: its own if made, else its
    /// container's (which a token of its own would follow anyway).
    #[inline]
    pub(crate) fn current(&self) -> &CancellationToken {
        self.own.get().unwrap_or(self.parent)
    }

    /// Notes that this activation runs a child (called for every child activation, so a
    /// plain load first keeps the hot path free of writes).
    #[inline]
    pub(crate) fn mark_container(&self) {
        if !self.container.load(Ordering::Relaxed) {
            self.container.store(true, Ordering::Relaxed);
        }
    }

    /// Whether it is a leaf (ran no child).
    pub(crate) fn is_leaf(&self) -> bool {
        !self.container.load(Ordering::Relaxed)
    }
}

/// The soft cancel requests of a run.
#[derive(Default)]
pub(crate) struct SoftCancel {
    /// Requests made so far.
    requested: AtomicU64,
    /// The latest request some state has served.
    served: AtomicU64,
    /// Wakes the activations waiting in their guard.
    wake: Notify,
}

impl SoftCancel {
    /// A new request: wakes the waiting activations (the leaves among them serve it).
    pub(crate) fn request(&self, cancels: &CancelCount) {
        self.requested.fetch_add(1, Ordering::AcqRel);
        // The count makes the boundaries look (see `Run::stops_at_boundary`).
        cancels.bump();
        self.wake.notify_waiters();
    }

    /// Completes at the next request.
    pub(crate) fn requested(&self) -> tokio::sync::futures::Notified<'_> {
        self.wake.notified()
    }

    /// A leaf serves every request so far.
    pub(crate) fn serve(&self) {
        self.served
            .fetch_max(self.requested.load(Ordering::Acquire), Ordering::AcqRel);
    }

    /// Takes a request no state has served yet, if there is one.
    pub(crate) fn take_unserved(&self) -> bool {
        let requested = self.requested.load(Ordering::Acquire);
        let served = self.served.load(Ordering::Acquire);
        served < requested
            && self
                .served
                .compare_exchange(served, requested, Ordering::AcqRel, Ordering::Acquire)
                .is_ok()
    }
}
