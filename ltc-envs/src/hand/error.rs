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
