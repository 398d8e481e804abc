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
    /// The hand could not be loaded, driven or read.
    #[error("hand: {0}")]
    Hand(#[from] HandError),
    /// The object catalog could not be built.
    #[error("objects: {0}")]
    Objects(#[from] ObjectError),
    /// A value passed in has the wrong shape.
    #[error("invalid input: {0}")]
    Input(String),
    /// An action is NaN or infinite (an agent's output; never replaced by a number).
    #[error("action {index} is {value}; actions must be finite")]
    NonFiniteAction {
        /// Index in the 52 actions.
        index: usize,
        /// The value received.
        value: f32,
    },
    /// The simulation produced a NaN or infinite value (a body's pose or velocity, the reward, an observation).
    #[error("non-finite {what}")]
    NonFinite {
        /// What was not finite, e.g. `reward (NaN)` or `observation value 271 (object_pose)`.
        what: String,
    },
    /// A body the env owns is missing from the rapier world.
    #[error("the {0} body is missing from the world")]
    MissingBody(&'static str),
    /// An error of a reset or a step, with where it happened.
    #[error("task `{task}`, object `{object}`, step {step}: {source}")]
    Episode {
        /// Task id.
        task: &'static str,
        /// Object name.
        object: String,
        /// Control steps taken in the episode when it happened (0: during the reset).
        step: usize,
        /// What went wrong.
        source: Box<CatchError>,
    },
}

/// Result alias of the catch module.
pub type CatchResult<T> = Result<T, CatchError>;
