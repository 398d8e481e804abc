//! The Shadow-style hand in rapier3d: description file, loader, motors, tendon coupling, sensing, floating base.
//!
//! - [`HandModel`]: the MJCF hand (embedded `assets/shadow_hand.xml` or a file) loaded with `rapier3d-mjcf` and checked.
//! - [`Hand`]: one hand inserted into caller-owned rapier sets ([`RapierSets`]); actions, base wrench, sensing, reset.
//! - [`HandScene`]: a small world with one hand, or two facing hands and a free box (tests, bench).
//! - [`HandConfig`] / [`SolverConfig`]: serde configuration with defaults.
//!
//! Frames are documented on [`Hand`]'s module: the base pose is the Bi-DexHands actor pose, the forearm sits under
//! the §6.0 mount transform.

mod accuracy;
mod config;
mod error;
mod fk;
#[allow(clippy::module_inception)]
mod hand;
mod model;
mod reset;
mod scene;
mod sensing;

pub use accuracy::{AccuracyReport, compare_to_reference, joint_separation, reference_solver};
pub use config::{BaseMode, HandConfig, ServoModel, SolverConfig};
pub use error::{HandError, HandResult};
pub use fk::fingertip_sites_forearm;
pub use hand::{FingertipState, Hand, RapierSets};
pub use model::{
    ActuatorSpec, EMBEDDED_HAND_XML, FINGERTIP_BODIES, FINGERTIP_SITES, HandModel, NUM_ACTUATORS,
    NUM_FINGERTIPS, NUM_JOINTS, actions_to_targets,
};
pub use scene::{HandScene, SceneKind, hand_groups};
pub use sensing::{Wrench, contact_wrench};
