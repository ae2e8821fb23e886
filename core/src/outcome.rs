//! Outcomes: the labels a state ends with (`succeeded`, `aborted`, `done`, ...).

use std::borrow::Borrow;
use std::fmt;
use std::hash::{Hash, Hasher};
use std::sync::Arc;

use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// The label a state returns when it ends, such as `"succeeded"`.
///
/// Cheap to clone and compare: a static label costs nothing, a label made at run time (for
/// example from a mission file) is shared behind an `Arc`. Two outcomes are equal when their
/// text is equal, however they were made.
#[derive(Clone)]
pub struct Outcome(Repr);

#[derive(Clone)]
enum Repr {
    Static(&'static str),
    Shared(Arc<str>),
}

impl Outcome {
    /// The usual success outcome.
    pub const SUCCEEDED: Outcome = Outcome::from_static("succeeded");
    /// The usual failure outcome.
    pub const ABORTED: Outcome = Outcome::from_static("aborted");
    /// The outcome of a state that stopped because it was preempted. Every state may end with
    /// it without declaring it; a container that is preempted ends with it.
    pub const PREEMPTED: Outcome = Outcome::from_static("preempted");
    /// The outcome of a state that ran out of time (`Timeout`, `ActionState`).
    pub const TIMED_OUT: Outcome = Outcome::from_static("timed_out");

    /// An outcome from a static label (no allocation).
    pub const fn from_static(label: &'static str) -> Self {
        Outcome(Repr::Static(label))
    }

    /// An outcome from a label known only at run time.
    pub fn new(label: &str) -> Self {
        Outcome(Repr::Shared(Arc::from(label)))
    }

    /// The label.
    #[inline]
    pub fn as_str(&self) -> &str {
        match &self.0 {
            Repr::Static(s) => s,
            Repr::Shared(s) => s,
        }
    }

    /// Whether this is [`Outcome::PREEMPTED`].
    pub fn is_preempted(&self) -> bool {
        self.as_str() == Self::PREEMPTED.as_str()
    }
}

impl From<&'static str> for Outcome {
    fn from(label: &'static str) -> Self {
        Outcome::from_static(label)
    }
}

impl From<String> for Outcome {
    fn from(label: String) -> Self {
        Outcome(Repr::Shared(Arc::from(label)))
    }
}

impl From<&String> for Outcome {
    fn from(label: &String) -> Self {
        Outcome::new(label)
    }
}

impl From<Arc<str>> for Outcome {
    fn from(label: Arc<str>) -> Self {
        Outcome(Repr::Shared(label))
    }
}

impl PartialEq for Outcome {
    #[inline]
    fn eq(&self, other: &Self) -> bool {
        // Same static pointer is the common case on the hot path.
        if let (Repr::Static(a), Repr::Static(b)) = (&self.0, &other.0)
            && std::ptr::eq(*a, *b)
        {
            return true;
        }
        self.as_str() == other.as_str()
    }
}

impl Eq for Outcome {}

impl PartialEq<str> for Outcome {
    fn eq(&self, other: &str) -> bool {
        self.as_str() == other
    }
}

impl PartialEq<&str> for Outcome {
    fn eq(&self, other: &&str) -> bool {
        self.as_str() == *other
    }
}

impl Hash for Outcome {
    fn hash<H: Hasher>(&self, state: &mut H) {
        self.as_str().hash(state);
    }
}

impl PartialOrd for Outcome {
    fn partial_cmp(&self, other: &Self) -> Option<std::cmp::Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Outcome {
    fn cmp(&self, other: &Self) -> std::cmp::Ordering {
        self.as_str().cmp(other.as_str())
    }
}

impl Borrow<str> for Outcome {
    fn borrow(&self) -> &str {
        self.as_str()
    }
}

impl fmt::Display for Outcome {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl fmt::Debug for Outcome {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{:?}", self.as_str())
    }
}

impl Serialize for Outcome {
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        serializer.serialize_str(self.as_str())
    }
}

impl<'de> Deserialize<'de> for Outcome {
    fn deserialize<D: Deserializer<'de>>(deserializer: D) -> Result<Self, D::Error> {
        let label = String::deserialize(deserializer)?;
        Ok(Outcome::from(label))
    }
}

/// Appends the outcomes of `more` that `list` does not hold yet (a builder's `outcomes`).
pub(crate) fn add_new<I, O>(list: &mut Vec<Outcome>, more: I)
where
    I: IntoIterator<Item = O>,
    O: Into<Outcome>,
{
    for o in more {
        let o = o.into();
        if !list.contains(&o) {
            list.push(o);
        }
    }
}

/// Outcome lists, as states declare them: `outcomes(["succeeded", "aborted"])`.
pub fn outcomes<I, O>(labels: I) -> Vec<Outcome>
where
    I: IntoIterator<Item = O>,
    O: Into<Outcome>,
{
    labels.into_iter().map(Into::into).collect()
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;

    #[test]
    fn static_and_shared_compare_equal() {
        let a = Outcome::from("done");
        let b = Outcome::from(String::from("done"));
        assert_eq!(a, b);
        assert_eq!(a, "done");
        assert_ne!(a, Outcome::SUCCEEDED);
        assert!(Outcome::new("preempted").is_preempted());
    }

    #[test]
    fn serde_as_plain_string() {
        let json = serde_json::to_string(&Outcome::ABORTED).unwrap();
        assert_eq!(json, "\"aborted\"");
        let back: Outcome = serde_json::from_str(&json).unwrap();
        assert_eq!(back, Outcome::ABORTED);
    }
}
