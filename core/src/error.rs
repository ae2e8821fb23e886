//! Errors: [`StateError`] when a state fails while running, [`BuildError`] when a machine is
//! wrong before it runs, [`ExecError`] for a whole run.

use thiserror::Error;

use crate::userdata::UserdataError;

/// A state failed while running. The executor adds the state's path on the way up.
#[derive(Debug, Error)]
pub enum StateError {
    /// A userdata access failed.
    #[error(transparent)]
    Userdata(Box<UserdataError>),
    /// The state returned an outcome it does not declare.
    #[error(transparent)]
    UndeclaredOutcome(Box<UndeclaredOutcome>),
    /// The state failed for its own reason.
    #[error("{0}")]
    Failed(String),
    /// Any other error.
    #[error(transparent)]
    Other(Box<dyn std::error::Error + Send + Sync>),
    /// An error of the state at `path`.
    #[error("state {path}: {source}")]
    At {
        /// The full state path, e.g. `CLEAN_BUILDING/INSPECT_ROOM`.
        path: String,
        /// What went wrong.
        source: Box<StateError>,
    },
}

// The large variants are boxed: a `Result<Outcome, StateError>` stays four words, which
// matters because one is moved up through every activation.
impl From<UserdataError> for StateError {
    fn from(e: UserdataError) -> Self {
        StateError::Userdata(Box::new(e))
    }
}

/// A state returned an outcome it does not declare.
#[derive(Debug, Error)]
#[error("returned outcome '{outcome}', which it does not declare (declared: {declared})")]
pub struct UndeclaredOutcome {
    /// The outcome returned.
    pub outcome: String,
    /// The declared outcomes, comma separated.
    pub declared: String,
}

impl StateError {
    /// A failure with a message.
    pub fn failed(message: impl Into<String>) -> Self {
        StateError::Failed(message.into())
    }

    /// Wraps any error.
    pub fn other(error: impl std::error::Error + Send + Sync + 'static) -> Self {
        StateError::Other(Box::new(error))
    }

    /// The path of the state that failed, if known.
    pub fn path(&self) -> Option<&str> {
        match self {
            StateError::At { path, .. } => Some(path),
            _ => None,
        }
    }

    /// The error without its path.
    pub fn root_cause(&self) -> &StateError {
        match self {
            StateError::At { source, .. } => source.root_cause(),
            other => other,
        }
    }
}

/// A machine (or any container) is inconsistent; found when it is built, before it runs.
/// Every variant names the container and, where it applies, the state, outcome or key.
#[derive(Debug, Clone, Error, PartialEq)]
pub enum BuildError {
    /// A container has no children.
    #[error("container '{container}' has no states")]
    Empty {
        /// The container.
        container: String,
    },
    /// Two children have the same name.
    #[error("container '{container}' has two states named '{state}'")]
    DuplicateState {
        /// The container.
        container: String,
        /// The name used twice.
        state: String,
    },
    /// The initial state does not exist.
    #[error("container '{container}': initial state '{state}' does not exist")]
    UnknownInitial {
        /// The container.
        container: String,
        /// The missing state.
        state: String,
    },
    /// A declared outcome has no transition.
    #[error(
        "container '{container}': state '{state}' has no transition for its outcome '{outcome}'"
    )]
    MissingTransition {
        /// The container.
        container: String,
        /// The state.
        state: String,
        /// The outcome without transition.
        outcome: String,
    },
    /// A transition is given for an outcome the state does not declare.
    #[error(
        "container '{container}': state '{state}' has a transition for outcome '{outcome}', which it does not declare (declared: {declared})"
    )]
    UndeclaredOutcome {
        /// The container.
        container: String,
        /// The state.
        state: String,
        /// The outcome.
        outcome: String,
        /// The declared outcomes, comma separated.
        declared: String,
    },
    /// A transition leads nowhere.
    #[error(
        "container '{container}': state '{state}', outcome '{outcome}' goes to '{target}', which is neither a state nor an outcome of the container"
    )]
    UnknownTarget {
        /// The container.
        container: String,
        /// The state.
        state: String,
        /// The outcome.
        outcome: String,
        /// The unknown target.
        target: String,
    },
    /// A name is both a state and an outcome of the container.
    #[error("container '{container}': '{name}' is both a state and an outcome of the container")]
    AmbiguousTarget {
        /// The container.
        container: String,
        /// The name.
        name: String,
    },
    /// A state can never run.
    #[error("container '{container}': state '{state}' is not reachable from the initial state")]
    Unreachable {
        /// The container.
        container: String,
        /// The state.
        state: String,
    },
    /// A key is used with two types.
    #[error("{0}")]
    KeyTypeMismatch(Box<KeyTypeConflict>),
    /// A remapping names a key the state does not declare.
    #[error(
        "container '{container}': state '{state}' remaps key '{key}', which it does not declare"
    )]
    RemapUnknownKey {
        /// The container.
        container: String,
        /// The state.
        state: String,
        /// The key.
        key: String,
    },
    /// A state says it writes a key on an outcome that is not one of its output keys.
    #[error(
        "container '{container}': state '{state}' says it writes key '{key}' on outcome '{outcome}', but '{key}' is not one of its output keys"
    )]
    WrittenKeyNotOutput {
        /// The container.
        container: String,
        /// The state.
        state: String,
        /// The outcome.
        outcome: String,
        /// The key.
        key: String,
    },
    /// A remapping was given before any state was added.
    #[error("container '{container}': remap('{key}') given before any state was added")]
    RemapWithoutState {
        /// The container.
        container: String,
        /// The key.
        key: String,
    },
    /// A key is read before anything writes it and it is not given initially.
    #[error(
        "key '{key}' ({type_name}) is read by '{state}' but nothing writes it before and it is not in the initial userdata"
    )]
    KeyNotWritten {
        /// The key (top-level name).
        key: String,
        /// Its type.
        type_name: &'static str,
        /// The path of the state that reads it.
        state: String,
    },
    /// Two concurrent children write the same key, or one reads what a sibling writes.
    #[error(
        "concurrence '{container}': key '{key}' is {conflict} by both '{first}' and '{second}'"
    )]
    ConcurrentKey {
        /// The concurrence.
        container: String,
        /// The key.
        key: String,
        /// "written" or "written/read".
        conflict: &'static str,
        /// One child.
        first: String,
        /// The other child.
        second: String,
    },
    /// A container was configured wrongly (for example a retry with zero attempts).
    #[error("container '{container}': {message}")]
    Invalid {
        /// The container.
        container: String,
        /// What is wrong.
        message: String,
    },
}

/// A key used with two types (boxed in [`BuildError::KeyTypeMismatch`]).
#[derive(Debug, Clone, Error, PartialEq)]
#[error(
    "container '{container}': key '{key}' is a {first_type} for '{first}' but a {second_type} for '{second}'"
)]
pub struct KeyTypeConflict {
    /// The container.
    pub container: String,
    /// The key (in the container's names).
    pub key: String,
    /// Who uses it first (a state name, or `inputs` / `initial userdata`).
    pub first: String,
    /// Its type there.
    pub first_type: &'static str,
    /// Who uses it with the other type.
    pub second: String,
    /// That type.
    pub second_type: &'static str,
}

/// The executor task itself failed (a state panicked, or the runtime shut down). A state's
/// error is not this: it is the run's outcome.
#[derive(Debug, Error)]
pub enum ExecError {
    /// The executor task panicked or was aborted.
    #[error("the executor task ended abnormally: {0}")]
    Join(String),
}
