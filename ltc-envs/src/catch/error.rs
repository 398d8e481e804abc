//! Errors of the catch tasks.

use ltc_core::ConfigError;

use crate::hand::HandError;
use crate::objects::ObjectError;

/// Everything that can go wrong while building or running a catch env.
#[derive(Debug, thiserror::Error)]
pub enum CatchError {
    /// A configuration value is invalid.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// The hand could not be loaded or driven.
    #[error("hand: {0}")]
    Hand(#[from] HandError),
    /// The object catalog could not be built.
    #[error("objects: {0}")]
    Objects(#[from] ObjectError),
    /// A value passed in has the wrong shape.
    #[error("invalid input: {0}")]
    Input(String),
}

/// Result alias of the catch module.
pub type CatchResult<T> = Result<T, CatchError>;
