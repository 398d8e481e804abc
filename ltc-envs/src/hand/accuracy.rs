//! Accuracy of a step configuration against a reference configuration, for choosing the speed levers.
//!
//! Two facing hands with the 100 g box resting on the first (the bench's `rest` scene) are driven by the same
//! sequence of random joint targets, each held for 30 control steps, once with the configuration under test and once
//! with the reference (rapier's 4 solver iterations at 2 × 1/120 s). Reported: the largest joint difference at the end
//! of each hold (settled tracking), the largest difference at any step, the wrist sag under the box with mid targets,
//! and the largest joint separation (distance between a joint's anchor seen from parent and child).

use rapier3d::math::Real;
use serde::Serialize;

use super::config::{HandConfig, SolverConfig};
use super::error::HandResult;
use super::model::{HandModel, NUM_ACTUATORS};
use super::scene::{HandScene, SceneKind};

/// Result of [`compare_to_reference`] (angles in rad, lengths in m).
#[derive(Clone, Debug, Serialize)]
pub struct AccuracyReport {
    /// The configuration measured.
    pub solver: SolverConfig,
    /// The reference configuration.
    pub reference: SolverConfig,
    /// Largest |q − q_ref| over all 48 joints at the end of each 30-step hold.
    pub settled_max_abs_diff: Real,
    /// Largest |q − q_ref| at any control step.
    pub any_step_max_abs_diff: Real,
    /// Wrist (WRJ1, WRJ0) deviation from its target on the loaded hand with mid targets, this configuration.
    pub wrist_sag: [Real; 2],
    /// The same for the reference.
    pub wrist_sag_reference: [Real; 2],
    /// Largest joint separation seen in either run.
    pub max_joint_separation: Real,
    /// Whether every value stayed finite.
    pub finite: bool,
}

/// The reference step: 2 × 1/120 s, 4 solver iterations, 1 internal PGS iteration (rapier's defaults).
pub fn reference_solver() -> SolverConfig {
    SolverConfig { substeps: 2, num_solver_iterations: 4, num_internal_pgs_iterations: 1, ..SolverConfig::default() }
}

/// Runs the comparison described in the module doc (`holds` random holds of 30 control steps, seeded by `seed`).
pub fn compare_to_reference(model: &HandModel, cfg: &HandConfig, holds: usize, seed: u64) -> HandResult<AccuracyReport> {
    let reference = HandConfig { solver: reference_solver(), ..cfg.clone() };
    let (traj, sep_a, fin_a) = track(model, cfg, holds, seed)?;
    let (traj_ref, sep_b, fin_b) = track(model, &reference, holds, seed)?;
    let (mut settled, mut any) = (0.0_f32, 0.0_f32);
    for (step, (a, b)) in traj.iter().zip(&traj_ref).enumerate() {
        let d = a.iter().zip(b).fold(0.0_f32, |m, (x, y)| m.max((x - y).abs()));
        any = any.max(d);
        if (step + 1) % 30 == 0 {
            settled = settled.max(d);
        }
    }
    Ok(AccuracyReport {
        solver: cfg.solver.clone(),
        reference: reference.solver.clone(),
        settled_max_abs_diff: settled,
        any_step_max_abs_diff: any,
        wrist_sag: wrist_sag(model, cfg)?,
        wrist_sag_reference: wrist_sag(model, &reference)?,
        max_joint_separation: sep_a.max(sep_b),
        finite: fin_a && fin_b,
    })
}

type Track = (Vec<Vec<Real>>, Real, bool);

fn track(model: &HandModel, cfg: &HandConfig, holds: usize, seed: u64) -> HandResult<Track> {
    let mut scene = HandScene::new(model, cfg, SceneKind::TwoHandsRest)?;
    let mut rng = HandScene::rng(seed);
    let mut traj = Vec::with_capacity(holds * 30);
    let mut sep = 0.0_f32;
    for _ in 0..holds {
        scene.random_targets(&mut rng)?;
        for _ in 0..30 {
            scene.step();
            traj.push(scene.joint_positions()?);
            sep = sep.max(joint_separation(&scene));
        }
    }
    Ok((traj, sep, scene.is_finite()))
}

fn wrist_sag(model: &HandModel, cfg: &HandConfig) -> HandResult<[Real; 2]> {
    let mut scene = HandScene::new(model, cfg, SceneKind::TwoHandsRest)?;
    for h in &mut scene.hands {
        h.set_actions(&[0.0; NUM_ACTUATORS], &mut scene.world.bodies, &mut scene.world.multibody_joints)?;
    }
    for _ in 0..120 {
        scene.step();
    }
    let q = scene.hands[0].joint_positions(&scene.world.multibody_joints)?;
    let t = scene.hands[0].joint_targets();
    Ok([q[0] - t[0], q[1] - t[1]])
}

/// Largest distance between each joint's anchor as placed by the parent link and by the child link.
pub fn joint_separation(scene: &HandScene) -> Real {
    let w = &scene.world;
    let mut worst = 0.0_f32;
    for mb in w.multibody_joints.multibodies() {
        for link in mb.links().skip(1) {
            let Some(parent) = link.parent_id().and_then(|p| mb.link(p)) else { continue };
            let (Some(rp), Some(rc)) = (w.bodies.get(parent.rigid_body_handle()), w.bodies.get(link.rigid_body_handle())) else {
                continue;
            };
            let data = &link.joint().data;
            let a = rp.position() * data.local_frame1.translation;
            let b = rc.position() * data.local_frame2.translation;
            worst = worst.max((a - b).length());
        }
    }
    worst
}
