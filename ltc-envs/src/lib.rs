//! Environments for ltc: the Shadow-style hand and the two-hand throw-catch tasks in rapier3d, the everyday-object
//! catalog, and small reference environments (Gymnasium's Pendulum-v1). [`EnvConfig`] selects one by id.

pub mod catch;
pub mod hand;
pub mod objects;
pub mod pendulum;
mod registry;

/// Whether this build's physics uses rapier's `enhanced-determinism` feature (IEEE-strict maths: the same bits on
/// every machine, slower). Enable it with the `enhanced-determinism` feature of this crate or of `ltc-bench`.
pub const ENHANCED_DETERMINISM: bool = cfg!(feature = "enhanced-determinism");

pub use pendulum::{Pendulum, PendulumConfig};
pub use registry::{EnvConfig, EnvEntry, env_entries};
