//! Environments for ltc: the Shadow-style hand and the two-hand throw-catch tasks in rapier3d, the everyday-object
//! catalog, and small reference environments (Gymnasium's Pendulum-v1). [`EnvConfig`] selects one by id.

pub mod catch;
pub mod hand;
pub mod objects;
pub mod pendulum;
mod registry;

pub use pendulum::{Pendulum, PendulumConfig};
pub use registry::{EnvConfig, EnvEntry, env_entries};
