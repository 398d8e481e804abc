//! Reading the rapier world into the plain [`ObsState`] the observation is computed from.

use rapier3d::dynamics::{RigidBodyHandle, RigidBodySet};
use rapier3d::math::Vector;

use super::env::CatchEnv;
use super::error::{CatchError, CatchResult};
use super::obs::{HAND_ACTIONS, HandObs, ObsState, TipObs, write_observation};
use crate::hand::Hand;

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

fn hand_obs(env: &CatchEnv, i: usize, fresh: bool) -> CatchResult<HandObs> {
    let (hand, w) = (&env.hands[i], &env.world);
    let mbj = &w.multibody_joints;
    let mut h = HandObs {
        dof_pos: hand.joint_positions(mbj)?,
        dof_limits: env.dof_limits,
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
    h.last_actions
        .copy_from_slice(&env.last_actions[i * HAND_ACTIONS..(i + 1) * HAND_ACTIONS]);
    Ok(h)
}

/// The plain observation state of `env` (fingertip wrenches zero when `fresh`: right after a reset the contact
/// graph still holds the previous episode's contacts).
pub(super) fn obs_state(env: &CatchEnv, fresh: bool) -> CatchResult<ObsState> {
    let (pos, rot, linvel, angvel) = env.object_state()?;
    Ok(ObsState {
        hands: [hand_obs(env, 0, fresh)?, hand_obs(env, 1, fresh)?],
        object_pos: pos.to_array(),
        object_quat: rot.to_array(),
        object_linvel: linvel.to_array(),
        object_angvel: angvel.to_array(),
        goal_pos: env.params().goal.to_array(),
        goal_quat: env.goal_rot.to_array(),
        shape_feature: env.shape_feature(),
    })
}

/// Writes `env`'s observation into `out`.
pub(super) fn observe(env: &CatchEnv, out: &mut [f32], fresh: bool) -> CatchResult<()> {
    let s = obs_state(env, fresh)?;
    write_observation(&s, out);
    Ok(())
}
