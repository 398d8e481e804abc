//! The paper's disturbance test (appendix, "Challenge 2") in the catch env: `[env.objects.disturbance]`.
//!
//! - Hand pose (physical, once per episode at reset): each hand's base orientation is turned about its actor origin
//!   by a world-frame rotation whose rotation vector has components `U(-5°, 5°)`, and the distance between the two
//!   actor origins changes by `U(-5 cm, 5 cm)`, each hand moving half of it along the line joining them.
//! - Observation noise (every observation, observed values only): object and goal position `+ U(-5 cm, 5 cm)` per
//!   axis; object and goal orientation composed (world frame, on the left) with a rotation whose rotation vector has
//!   components `U(-20°, 20°)`; object linear and angular velocity `× (1 + U(-0.2, 0.2))` per axis, drawn apart.
//!   The object-to-goal rotation of the observation is computed from the noisy orientations. Physics, reset rules
//!   and reward read the true state.
//! - The hand-drift reset rules keep their nominal references (the authors' code hard-codes them, e.g. Overarm's
//!   thrower root within 0.1 m of (0, 0, 0.5), bidexhands-facts §7.3), so a disturbed hand starts part of the way
//!   into its drift budget: up to 2.5 cm for the root rules, more for Abreast's palm rule (the ±5° turn about the
//!   actor origin also moves the palm). The paper does not say how its disturbed runs treated this; ours is a choice.
//!
//! Draws come from the env's own stream `ltc_core::rng_for(seed, "disturbance", 0)` (`seed`: the env's reset seed,
//! already distinct per env), reseeded with the env's stream and continued across episodes like it. Disabled, the
//! env holds no [`Disturbance`]: nothing is drawn and the env runs exactly as without the section.

use ltc_core::{SeedStream, rng_for};
use rapier3d::math::{Rotation, Vector};

use super::error::{CatchError, CatchResult};
use super::obs::ObsState;
use super::task::HandPose;
use crate::objects::{DisturbanceConfig, ObservationDisturbance, sample_disturbance};

/// Name of the disturbance stream (see the module doc).
const STREAM: &str = "disturbance";

/// The world-frame rotation with rotation vector `v` (radians).
fn rotation(v: [f32; 3]) -> Rotation {
    Rotation::from_scaled_axis(Vector::from_array(v))
}

/// The start poses `[thrower, catcher]` moved by the hand terms of `d`: each base turned by its rotation vector
/// about its actor origin, and the origins moved apart by `d.hand_distance` (half each, along the line joining
/// them). Errors when the two origins coincide or the change would make the distance negative.
pub fn disturb_hand_poses(
    poses: [HandPose; 2],
    d: &ObservationDisturbance,
) -> CatchResult<[HandPose; 2]> {
    let between = poses[1].pos - poses[0].pos;
    let dist = between.length();
    if !(dist > 0.0 && dist + d.hand_distance > 0.0) {
        return Err(CatchError::Input(format!(
            "objects.disturbance: hand distance {dist} m cannot change by {} m",
            d.hand_distance
        )));
    }
    let shift = between * (0.5 * d.hand_distance / dist);
    let moved = |i: usize, pos: Vector| HandPose {
        pos,
        rot: rotation(d.hand_rotation[i]) * poses[i].rot,
    };
    Ok([
        moved(0, poses[0].pos - shift),
        moved(1, poses[1].pos + shift),
    ])
}

fn add(x: &mut [f32; 3], n: [f32; 3]) {
    for (v, n) in x.iter_mut().zip(n) {
        *v += n;
    }
}

fn scale(x: &mut [f32; 3], s: [f32; 3]) {
    for (v, s) in x.iter_mut().zip(s) {
        *v *= s;
    }
}

/// `s` as observed under the object and goal terms of `d` (module doc); the hand terms and everything else are
/// left alone.
pub fn disturb_observation(s: &mut ObsState, d: &ObservationDisturbance) {
    let turn = |v: [f32; 3], q: [f32; 4]| (rotation(v) * Rotation::from_array(q)).to_array();
    add(&mut s.object_pos, d.object_position);
    s.object_quat = turn(d.object_rotation, s.object_quat);
    scale(&mut s.object_linvel, d.object_velocity_scale);
    scale(&mut s.object_angvel, d.object_angvel_scale);
    add(&mut s.goal_pos, d.goal_position);
    s.goal_quat = turn(d.goal_rotation, s.goal_quat);
}

/// The disturbance state of one env: its config, its stream and the current draws.
pub(super) struct Disturbance {
    cfg: DisturbanceConfig,
    rng: SeedStream,
    /// The draw at the last reset; its hand terms set this episode's hand poses.
    pub(super) episode: ObservationDisturbance,
    /// The draw of the last observation; its object and goal terms are in it.
    pub(super) observed: ObservationDisturbance,
}

impl Disturbance {
    /// The disturbance of `cfg` seeded with the env seed `seed`, or `None` when `cfg` is disabled.
    pub(super) fn new(cfg: &DisturbanceConfig, seed: u64) -> Option<Self> {
        cfg.enabled.then(|| Self {
            cfg: cfg.clone(),
            rng: rng_for(seed, STREAM, 0),
            episode: ObservationDisturbance::NONE,
            observed: ObservationDisturbance::NONE,
        })
    }

    /// Restarts the stream from the env seed `seed` (with the env's own stream).
    pub(super) fn reseed(&mut self, seed: u64) {
        self.rng = rng_for(seed, STREAM, 0);
    }

    /// Draws this episode's disturbance and returns `poses` moved by its hand terms.
    pub(super) fn draw_hand_poses(&mut self, poses: [HandPose; 2]) -> CatchResult<[HandPose; 2]> {
        self.episode = sample_disturbance(&self.cfg, &mut self.rng);
        disturb_hand_poses(poses, &self.episode)
    }

    /// Draws the noise of the next observation.
    pub(super) fn draw_observation(&mut self) {
        self.observed = sample_disturbance(&self.cfg, &mut self.rng);
    }

    /// Applies the last observation draw to `s`.
    pub(super) fn observe(&self, s: &mut ObsState) {
        disturb_observation(s, &self.observed);
    }
}

#[cfg(test)]
mod tests;
