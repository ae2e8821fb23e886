//! Pause, resume, cancel the active state and preempt from the page, guarded by a token.
//!
//! Everything else the viewer serves is read-only; these four need the token (as
//! `Authorization: Bearer TOKEN` or `X-Roomtour-Token: TOKEN`). The token is random unless the
//! user gives one, and it is compared in constant time.

use std::fmt;

use axum::http::HeaderMap;
use rand::RngCore;

/// What the page can ask of a running mission.
pub trait MissionControl: Send + Sync {
    /// Pauses the mission at its states' next pause points.
    fn pause(&self);
    /// Resumes a paused mission.
    fn resume(&self);
    /// Cancels the active state: the mission follows its `preempted` transition (the soft
    /// cancel, [`roomtour_core::Controller::cancel_state`]).
    fn cancel_state(&self);
    /// Preempts the mission (its active states cancel their work and it ends `preempted`).
    fn preempt(&self);
}

impl MissionControl for roomtour_core::Controller {
    fn pause(&self) {
        roomtour_core::Controller::pause(self);
    }
    fn resume(&self) {
        roomtour_core::Controller::resume(self);
    }
    fn cancel_state(&self) {
        roomtour_core::Controller::cancel_state(self);
    }
    fn preempt(&self) {
        roomtour_core::Controller::preempt(self);
    }
}

/// One control request.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Command {
    /// Pause.
    Pause,
    /// Resume.
    Resume,
    /// Cancel the active state (soft).
    Cancel,
    /// Preempt (hard).
    Preempt,
}

impl Command {
    /// The command names, as in the URL.
    pub const NAMES: &'static str = "pause, resume, cancel, preempt";

    /// The command named in the URL (one of [`Command::NAMES`]).
    pub fn parse(name: &str) -> Option<Self> {
        match name {
            "pause" => Some(Command::Pause),
            "resume" => Some(Command::Resume),
            "cancel" => Some(Command::Cancel),
            "preempt" => Some(Command::Preempt),
            _ => None,
        }
    }

    /// Sends the command.
    pub fn send(self, control: &dyn MissionControl) {
        match self {
            Command::Pause => control.pause(),
            Command::Resume => control.resume(),
            Command::Cancel => control.cancel_state(),
            Command::Preempt => control.preempt(),
        }
    }
}

/// The control token.
#[derive(Clone, PartialEq, Eq)]
pub struct Token(String);

impl fmt::Debug for Token {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("Token(..)")
    }
}

/// What a request's credentials amount to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Access {
    /// The right token.
    Granted,
    /// No token given (HTTP 401).
    Missing,
    /// A wrong token (HTTP 403).
    Wrong,
}

impl Token {
    /// A fresh random token (128 bits from the operating system, as hex).
    pub fn random() -> Self {
        let mut bytes = [0u8; 16];
        rand::rngs::OsRng.fill_bytes(&mut bytes);
        Token(bytes.iter().map(|b| format!("{b:02x}")).collect())
    }

    /// The user's own token; `None` when it is empty or holds characters that cannot travel
    /// in an HTTP header.
    pub fn given(text: &str) -> Option<Self> {
        let ok = !text.is_empty() && text.bytes().all(|b| b.is_ascii_graphic());
        ok.then(|| Token(text.to_string()))
    }

    /// The token's text (to print for the user).
    pub fn as_str(&self) -> &str {
        &self.0
    }

    /// Checks a request's headers.
    pub fn check(&self, headers: &HeaderMap) -> Access {
        let bearer = headers
            .get(axum::http::header::AUTHORIZATION)
            .and_then(|v| v.to_str().ok())
            .and_then(|v| v.strip_prefix("Bearer "));
        let custom = headers
            .get("x-roomtour-token")
            .and_then(|v| v.to_str().ok());
        match bearer.or(custom).map(str::trim) {
            None | Some("") => Access::Missing,
            Some(given) if constant_time_eq(given.as_bytes(), self.0.as_bytes()) => Access::Granted,
            Some(_) => Access::Wrong,
        }
    }
}

/// Compares without an early exit on the first differing byte.
fn constant_time_eq(a: &[u8], b: &[u8]) -> bool {
    if a.len() != b.len() {
        return false;
    }
    a.iter().zip(b).fold(0u8, |acc, (x, y)| acc | (x ^ y)) == 0
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;

    #[test]
    fn tokens_are_random_and_checked() {
        let a = Token::random();
        assert_eq!(a.as_str().len(), 32);
        assert_ne!(a, Token::random());
        let mut h = HeaderMap::new();
        assert_eq!(a.check(&h), Access::Missing);
        h.insert("authorization", "Bearer nope".parse().unwrap());
        assert_eq!(a.check(&h), Access::Wrong);
        h.insert(
            "authorization",
            format!("Bearer {}", a.as_str()).parse().unwrap(),
        );
        assert_eq!(a.check(&h), Access::Granted);
        let mut h = HeaderMap::new();
        h.insert("x-roomtour-token", a.as_str().parse().unwrap());
        assert_eq!(a.check(&h), Access::Granted);
        assert!(Token::given("").is_none());
        assert!(Token::given("has space").is_none());
        assert_eq!(Token::given("s3cret").unwrap().as_str(), "s3cret");
        assert!(
            format!("{a:?}").contains(".."),
            "never printed in debug output"
        );
    }
}
