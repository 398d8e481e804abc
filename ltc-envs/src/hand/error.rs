//! Errors of the hand module.

use std::path::PathBuf;

/// Everything that can go wrong while loading or inserting a hand.
#[derive(Debug, thiserror::Error)]
pub enum HandError {
    /// The hand description file could not be read.
    #[error("cannot read hand file {path}: {source}")]
    Read {
        /// The file that was asked for.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The MJCF loader rejected the hand description.
    #[error("cannot load hand file {path}: {message}")]
    Load {
        /// The file (or `<embedded shadow_hand.xml>`).
        path: PathBuf,
        /// The loader's message.
        message: String,
    },
    /// The description loaded but is not a Shadow-style hand (wrong joint count, missing fingertip, ...).
    #[error("hand file {path} is not a Shadow-style hand: {message}")]
    Structure {
        /// The file (or `<embedded shadow_hand.xml>`).
        path: PathBuf,
        /// What is missing or wrong.
        message: String,
    },
    /// A value given by the caller has the wrong length or is not finite.
    #[error("invalid input: {0}")]
    Input(String),
    /// A handle stored in a [`Hand`](super::Hand) no longer resolves in the rapier sets it was inserted into.
    #[error("hand is no longer in these rapier sets: {0}")]
    Stale(&'static str),
}

/// Result alias of the hand module.
pub type HandResult<T> = Result<T, HandError>;

/// `Option` → [`HandResult`] for the handles a hand keeps into the physics sets: `None` means the set no longer
/// holds them ([`HandError::Stale`]). Unlike `ok_or(HandError::Stale(..))` the error is only built on failure: the
/// per-joint lookups run ~200 times a control step, and each `ok_or` also called the unused error's drop glue
/// (1.2 % of a catch-env step).
pub(crate) trait OrStale<T> {
    /// `Some(v)` → `Ok(v)`, `None` → `Err(HandError::Stale(what))`.
    fn or_stale(self, what: &'static str) -> HandResult<T>;
}

impl<T> OrStale<T> for Option<T> {
    #[inline]
    fn or_stale(self, what: &'static str) -> HandResult<T> {
        match self {
            Some(v) => Ok(v),
            None => Err(HandError::Stale(what)),
        }
    }
}
