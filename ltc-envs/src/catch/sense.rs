//! Reading a hand in the rapier world into the plain [`HandObs`] the observation is computed from, and finding the
//! palm body. Knows the world and the hand, not the env.

use rapier3d::dynamics::{RigidBodyHandle, RigidBodySet};
use rapier3d::math::Vector;
use rapier3d::pipeline::PhysicsWorld;

use super::error::{CatchError, CatchResult};
use super::obs::{HandObs, TipObs};
use crate::hand::{Hand, NUM_JOINTS};

/// The hand body whose origin is nearest to `palm` (the palm body at insertion, joints at 0). Errors when none is
/// within 5 mm (the hand file is not the Shadow-style hand the task poses assume).
pub(super) fn palm_body(
    hand: &Hand,
    bodies: &RigidBodySet,
    palm: Vector,
) -> CatchResult<RigidBodyHandle> {
    let best = hand
        .bodies()
        .iter()
        .filter_map(|&h| bodies.get(h).map(|b| (h, b.translation().distance(palm))))
        .min_by(|a, b| a.1.total_cmp(&b.1));
    match best {
        Some((h, d)) if d < 5e-3 => Ok(h),
        Some((_, d)) => Err(CatchError::Input(format!(
            "no hand body at the palm position (nearest {d:.4} m away)"
        ))),
        None => Err(CatchError::Input("the hand has no bodies".into())),
    }
}

/// The observation values of `hand`: joints (with their limits), fingertips, base pose and its last actions
/// (fingertip wrenches zero when `fresh`: right after a reset the contact graph still holds the previous episode's
/// contacts).
pub(super) fn hand_obs(
    hand: &Hand,
    w: &PhysicsWorld,
    dof_limits: [[f32; 2]; NUM_JOINTS],
    last_actions: &[f32],
    fresh: bool,
) -> CatchResult<HandObs> {
    let mbj = &w.multibody_joints;
    let mut h = HandObs {
        dof_pos: hand.joint_positions(mbj)?,
        dof_limits,
        dof_vel: hand.joint_velocities(mbj)?,
        dof_force: hand.joint_efforts(mbj)?,
        ..HandObs::default()
    };
    for (t, s) in h.tips.iter_mut().zip(hand.fingertip_states(&w.bodies)?) {
        *t = TipObs {
            pos: s.pos.to_array(),
            quat: s.quat.to_array(),
            linvel: s.linvel.to_array(),
            angvel: s.angvel.to_array(),
        };
    }
    if !fresh {
        let dt = w.integration_parameters.dt;
        h.tip_wrench = hand.fingertip_wrenches(&w.narrow_phase, &w.bodies, &w.colliders, dt)?;
    }
    let base = hand.base_pose(&w.bodies)?;
    h.root_pos = base.translation.to_array();
    h.root_quat = base.rotation.to_array();
    h.last_actions.copy_from_slice(last_actions);
    Ok(h)
}
