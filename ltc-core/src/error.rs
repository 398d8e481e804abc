//! Errors of the core crate.

use std::path::PathBuf;

use crate::env::EnvError;

/// Errors raised by core utilities (recorders, file writes, estimator registry, environment checks).
#[derive(Debug, thiserror::Error)]
pub enum CoreError {
    /// An I/O operation on `path` failed.
    #[error("{path}: {source}")]
    Io {
        /// The file or folder involved.
        path: PathBuf,
        /// The underlying error.
        source: std::io::Error,
    },
    /// A CSV file could not be read or written.
    #[error("{path}: {source}")]
    Csv {
        /// The CSV file.
        path: PathBuf,
        /// The underlying error.
        source: csv::Error,
    },
    /// A name did not match any registered item.
    #[error("unknown {kind} `{name}`; allowed values: {allowed}")]
    UnknownName {
        /// What kind of thing was looked up (for example "advantage estimator").
        kind: &'static str,
        /// The name that was asked for.
        name: String,
        /// The allowed names, comma separated.
        allowed: String,
    },
    /// Arrays passed together had inconsistent lengths.
    #[error("shape mismatch: {0}")]
    Shape(String),
    /// An environment failed a conformance check.
    #[error("environment check failed: {0}")]
    EnvCheck(String),
    /// A checkpoint or model file could not be written or read.
    #[error("{path}: {message}")]
    Checkpoint {
        /// The file involved.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// An agent failed while acting or updating.
    #[error("agent: {0}")]
    Agent(String),
    /// Environment `env_index` of a [`crate::VecEnv`] failed; the vector must be reset before it is stepped again.
    #[error("env {env_index} ({env}): {during} failed at its step {env_step}: {source}")]
    Env {
        /// Index of the environment in its vector.
        env_index: usize,
        /// Steps that environment had taken since the vector's reset, the failing one included (0: the reset).
        env_step: u64,
        /// `step`, or `reset` (the initial reset or the automatic one after an episode ended).
        during: &'static str,
        /// The environment's id, with its variant where it names one (`overarm/apple`).
        env: String,
        /// What the environment reported.
        source: EnvError,
    },
    /// A recorder was asked to write a row whose columns do not match its header.
    #[error("{path}: row has columns {got:?}, but the file's header is {expected:?}")]
    Columns {
        /// The CSV file.
        path: PathBuf,
        /// The header of the existing file.
        expected: Vec<String>,
        /// The columns of the rejected row.
        got: Vec<String>,
    },
}

/// Result alias for [`CoreError`].
pub type CoreResult<T> = Result<T, CoreError>;

impl CoreError {
    /// Wraps an I/O error with the path it concerns.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Self::Io {
            path: path.into(),
            source,
        }
    }
}
