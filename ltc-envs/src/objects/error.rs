//! Errors of the object catalog.

use std::path::PathBuf;

use ltc_core::ConfigError;

/// Anything that can go wrong while building or loading the object catalog.
#[derive(Debug, thiserror::Error)]
pub enum ObjectError {
    /// The `[objects]` configuration is invalid (names the key and the allowed values).
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// A file of the mesh collection is missing or cannot be read.
    #[error("object `{object}`: cannot read `{}`: {source}", path.display())]
    Io {
        /// Paper name of the object.
        object: String,
        /// The file that could not be read.
        path: PathBuf,
        /// The underlying I/O error.
        source: std::io::Error,
    },
    /// A file of the mesh collection exists but its content is unusable.
    #[error("object `{object}`: malformed `{}`: {message}", path.display())]
    Malformed {
        /// Paper name of the object.
        object: String,
        /// The offending file.
        path: PathBuf,
        /// What is wrong with it.
        message: String,
    },
    /// A convex hull could not be built (degenerate, e.g. coplanar, points).
    #[error(
        "object `{object}`: convex hull of piece {piece} failed ({points} points; degenerate geometry)"
    )]
    Hull {
        /// Paper name of the object.
        object: String,
        /// Index of the convex piece.
        piece: usize,
        /// Number of points of the piece.
        points: usize,
    },
    /// The shape-feature pipeline cannot run (for example fewer training objects than features need).
    #[error("shape features: {0}")]
    Features(String),
}

/// Result alias of the object catalog.
pub type ObjectResult<T> = Result<T, ObjectError>;
