//! Accuracy of a step configuration against a reference configuration, for choosing the speed levers.
//!
//! Tracking: one hand (no contacts, so the runs cannot diverge chaotically) is driven by the same sequence of random
//! joint targets and base wrenches, each held for 90 control steps (1.5 s), once with the configuration under test and once
//! with the reference. Load: two facing hands with mid targets and the 100 g box resting on the first (the bench's
//! `rest` scene) are stepped for 2 s and their joints compared. The reference is rapier's 4 solver iterations at 2 × 1/120 s, joint motors as servos and the MJCF
//! `frictionloss` kept (the most literal translation of the MJCF). Reported: the largest joint difference at the end
//! of each hold (settled tracking), the largest difference at any step, the wrist sag under the box with mid targets,
//! and the largest joint separation (distance between a joint's anchor seen from parent and child).

use rapier3d::math::{Real, Vector};
use serde::Serialize;

use super::config::{HandConfig, ServoModel, SolverConfig};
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
    /// Largest |q − q_ref| over the 24 joints at the end of each 90-step hold.
    pub settled_max_abs_diff: Real,
    /// Joint (0..24) where `settled_max_abs_diff` occurred.
    pub settled_worst_joint: usize,
    /// Largest |q − q_ref| at any control step.
    pub any_step_max_abs_diff: Real,
    /// Largest |q − q_ref| over all joints of both hands after 2 s holding the box with mid targets.
    pub loaded_max_abs_diff: Real,
    /// Joint (0..48, hand 1 from 24) where `loaded_max_abs_diff` occurred.
    pub loaded_worst_joint: usize,
    /// Wrist (WRJ1, WRJ0) deviation from its target on the loaded hand with mid targets, this configuration.
    pub wrist_sag: [Real; 2],
    /// The same for the reference.
    pub wrist_sag_reference: [Real; 2],
    /// Largest distance between the base origins of the two runs (m; free bases only, 0 when fixed).
    pub base_max_distance: Real,
    /// Largest joint separation seen in either run.
    pub max_joint_separation: Real,
    /// Whether every value stayed finite.
    pub finite: bool,
}

/// The reference step: 2 × 1/120 s, 4 solver iterations, 1 internal PGS iteration (rapier's defaults).
pub fn reference_solver() -> SolverConfig {
    SolverConfig {
        substeps: 2,
        num_solver_iterations: 4,
        num_internal_pgs_iterations: 1,
        num_internal_stabilization_iterations: 1,
        ..SolverConfig::default()
    }
}

/// Runs the comparison described in the module doc (`holds` random holds of 90 control steps, seeded by `seed`).
pub fn compare_to_reference(
    model: &HandModel,
    cfg: &HandConfig,
    holds: usize,
    seed: u64,
) -> HandResult<AccuracyReport> {
    let reference = HandConfig {
        solver: reference_solver(),
        servo: ServoModel::Motor,
        joint_frictionloss: true,
        ..cfg.clone()
    };
    let (traj, base, sep_a, fin_a) = track(model, cfg, holds, seed)?;
    let (traj_ref, base_ref, sep_b, fin_b) = track(model, &reference, holds, seed)?;
    let (loaded, mid) = loaded_pose(model, cfg)?;
    let (loaded_ref, _) = loaded_pose(model, &reference)?;
    let base_max_distance = base
        .iter()
        .zip(&base_ref)
        .fold(0.0_f32, |m, (a, b)| m.max((*a - *b).length()));
    let (mut settled, mut any, mut settled_worst_joint) = (0.0_f32, 0.0_f32, 0);
    for (step, (a, b)) in traj.iter().zip(&traj_ref).enumerate() {
        let (j, d) = worst(a, b);
        any = any.max(d);
        if (step + 1) % HOLD == 0 && d > settled {
            settled = d;
            settled_worst_joint = j;
        }
    }
    let (loaded_worst_joint, loaded_max_abs_diff) = worst(&loaded, &loaded_ref);
    Ok(AccuracyReport {
        solver: cfg.solver.clone(),
        reference: reference.solver.clone(),
        settled_max_abs_diff: settled,
        any_step_max_abs_diff: any,
        settled_worst_joint,
        loaded_max_abs_diff,
        loaded_worst_joint,
        wrist_sag: [loaded[0] - mid[0], loaded[1] - mid[1]],
        wrist_sag_reference: [loaded_ref[0] - mid[0], loaded_ref[1] - mid[1]],
        base_max_distance,
        max_joint_separation: sep_a.max(sep_b),
        finite: fin_a && fin_b,
    })
}

/// Control steps each random target is held for (long enough for the slowest servo to settle, see the motor test).
const HOLD: usize = 90;

fn worst(a: &[Real], b: &[Real]) -> (usize, Real) {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .enumerate()
        .fold((0, 0.0), |m, (i, d)| if d > m.1 { (i, d) } else { m })
}

type Track = (Vec<Vec<Real>>, Vec<Vector>, Real, bool);

fn track(model: &HandModel, cfg: &HandConfig, holds: usize, seed: u64) -> HandResult<Track> {
    let mut scene = HandScene::new(model, cfg, SceneKind::OneHand)?;
    let mut rng = HandScene::rng(seed);
    let mut traj = Vec::with_capacity(holds * HOLD);
    let mut base = Vec::with_capacity(holds * HOLD * 2);
    let mut sep = 0.0_f32;
    for hold in 0..holds {
        scene.random_targets(&mut rng)?;
        // A base wrench that changes with every hold (ignored by fixed bases).
        let f = Vector::new(20.0, -10.0, 5.0) * if hold % 2 == 0 { 1.0 } else { -1.0 };
        for _ in 0..HOLD {
            for h in &scene.hands {
                h.set_base_wrench(&mut scene.world.bodies, f, Vector::new(0.0, 0.0, 0.5))?;
            }
            scene.step();
            traj.push(scene.joint_positions()?);
            for h in &scene.hands {
                base.push(h.base_pose(&scene.world.bodies)?.translation);
            }
            sep = sep.max(joint_separation(&scene));
        }
    }
    Ok((traj, base, sep, scene.is_finite()))
}

/// Joint positions of both hands after 2 s with mid targets and the box resting on hand 0, and hand 0's targets.
fn loaded_pose(model: &HandModel, cfg: &HandConfig) -> HandResult<(Vec<Real>, Vec<Real>)> {
    let mut scene = HandScene::new(model, cfg, SceneKind::TwoHandsRest)?;
    for h in &mut scene.hands {
        h.set_actions(
            &[0.0; NUM_ACTUATORS],
            &mut scene.world.bodies,
            &mut scene.world.multibody_joints,
        )?;
    }
    for _ in 0..120 {
        scene.step();
    }
    let mut t = vec![0.0; 24];
    for (s, &x) in scene.hands[0]
        .actuators()
        .iter()
        .zip(scene.hands[0].joint_targets())
    {
        t[s.joint] = x;
    }
    Ok((scene.joint_positions()?, t))
}

/// Largest distance between each joint's anchor as placed by the parent link and by the child link.
pub fn joint_separation(scene: &HandScene) -> Real {
    let w = &scene.world;
    let mut worst = 0.0_f32;
    for mb in w.multibody_joints.multibodies() {
        for link in mb.links().skip(1) {
            let Some(parent) = link.parent_id().and_then(|p| mb.link(p)) else {
                continue;
            };
            let (Some(rp), Some(rc)) = (
                w.bodies.get(parent.rigid_body_handle()),
                w.bodies.get(link.rigid_body_handle()),
            ) else {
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
