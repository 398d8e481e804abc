//! Forward kinematics of the fingertip sites, computed by rapier on the loaded multibody.

use rapier3d::math::{Pose, Real, Vector};
use rapier3d::pipeline::PhysicsWorld;

use super::config::{BaseMode, HandConfig};
use super::error::HandResult;
use super::hand::{Hand, RapierSets};
use super::model::{HandModel, NUM_FINGERTIPS};

/// Fingertip site positions (ff, mf, rf, lf, th; m) in the forearm frame for 24 joint angles (rad, model order).
/// Angles are clamped to the joint ranges; the distal joints are taken as given (no tendon coupling), so any
/// configuration of the MuJoCo model can be checked.
pub fn fingertip_sites_forearm(
    model: &HandModel,
    q: &[Real],
) -> HandResult<[Vector; NUM_FINGERTIPS]> {
    let mut world = PhysicsWorld::new();
    let cfg = HandConfig {
        base: BaseMode::Fixed,
        ..HandConfig::default()
    };
    let hand = Hand::insert(
        model,
        &cfg,
        Pose::IDENTITY,
        rapier3d::geometry::InteractionGroups::all(),
        RapierSets::of(&mut world),
    )?;
    hand.place(
        q,
        Pose::IDENTITY,
        false,
        &mut world.bodies,
        &mut world.multibody_joints,
    )?;
    let forearm = world
        .bodies
        .get(hand.root_body())
        .map(|rb| *rb.position())
        .unwrap_or(Pose::IDENTITY);
    let sites = hand.fingertip_sites(&world.bodies)?;
    Ok(sites.map(|p| forearm.inverse() * p))
}
