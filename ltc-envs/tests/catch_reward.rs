//! The reward on hand-made states: pose term, rotation distance, action penalty, success bonus, fall penalty.

use ltc_envs::catch::{
    RewardInputs, RewardParams, Task, action_penalty, pose_reward, reward_terms, rot_dist,
};
use rapier3d::math::{Rotation, Vector};

fn params(k: f32, dist_scale: f32) -> RewardParams {
    RewardParams {
        k,
        dist_scale,
        action_penalty: 0.0,
        success_bonus: 250.0,
        bonus_tolerance: None,
        fall_penalty: 0.0,
    }
}

fn inputs<'a>(obj: Vector, rot: Rotation, actions: &'a [f32], failed: bool) -> RewardInputs<'a> {
    RewardInputs {
        object_pos: obj,
        object_rot: rot,
        goal_pos: Vector::new(0.0, -0.79, 0.5),
        goal_rot: Rotation::IDENTITY,
        actions,
        failed,
    }
}

#[test]
fn at_the_goal_the_pose_reward_is_one() {
    let t = reward_terms(
        &inputs(
            Vector::new(0.0, -0.79, 0.5),
            Rotation::IDENTITY,
            &[0.0; 52],
            false,
        ),
        &params(0.2, 50.0),
    );
    assert_eq!(
        (t.goal_dist, t.rot_dist, t.pose, t.total),
        (0.0, 0.0, 1.0, 1.0)
    );
}

#[test]
fn distance_and_rotation_enter_the_exponent_as_in_the_authors_code() {
    // 10 cm away and turned 90° about z: exp(−0.2·(50·0.1 + π/2)).
    let obj = Vector::new(0.0, -0.69, 0.5);
    let rot = Rotation::from_rotation_z(std::f32::consts::FRAC_PI_2);
    let t = reward_terms(&inputs(obj, rot, &[0.0; 52], false), &params(0.2, 50.0));
    assert!((t.goal_dist - 0.1).abs() < 1e-6);
    assert!((t.rot_dist - std::f32::consts::FRAC_PI_2).abs() < 1e-5);
    let expected = (-0.2f32 * (5.0 + std::f32::consts::FRAC_PI_2)).exp();
    assert!((t.pose - expected).abs() < 1e-6, "{} vs {expected}", t.pose);
    // k = 0.1 (Overarm) halves the exponent.
    let t1 = reward_terms(&inputs(obj, rot, &[0.0; 52], false), &params(0.1, 50.0));
    assert!((t1.pose - expected.sqrt()).abs() < 1e-6);
    assert!((pose_reward(0.1, 0.0, 0.1, 20.0) - (-0.2f32).exp()).abs() < 1e-7);
}

#[test]
fn rotation_distance_is_symmetric_and_bounded() {
    let a = Rotation::from_rotation_x(2.5);
    let b = Rotation::from_rotation_y(-1.0);
    assert!((rot_dist(a, b) - rot_dist(b, a)).abs() < 1e-5);
    assert!((rot_dist(a, a)).abs() < 1e-3);
    assert!(
        (rot_dist(
            Rotation::from_rotation_x(std::f32::consts::PI),
            Rotation::IDENTITY
        ) - std::f32::consts::PI)
            .abs()
            < 1e-3
    );
    // q and −q are the same rotation.
    assert!((rot_dist(a, -a)).abs() < 1e-3);
}

#[test]
fn action_penalty_bonus_and_fall_penalty() {
    let acts = [0.5f32; 52];
    assert!((action_penalty(&acts, 0.01) - 0.01 * 52.0 * 0.25).abs() < 1e-6);
    let mut p = params(0.2, 50.0);
    p.action_penalty = 0.01;
    p.bonus_tolerance = Some(0.01);
    p.fall_penalty = 3.0;
    let near = Vector::new(0.0, -0.795, 0.5);
    let t = reward_terms(&inputs(near, Rotation::IDENTITY, &acts, false), &p);
    assert_eq!(t.success_bonus, 250.0);
    assert!((t.total - (t.pose - 0.13 + 250.0)).abs() < 1e-4);
    let far = Vector::new(0.0, -0.7, 0.5);
    let t = reward_terms(&inputs(far, Rotation::IDENTITY, &acts, true), &p);
    assert_eq!((t.success_bonus, t.fall_penalty), (0.0, 3.0));
    assert!((t.total - (t.pose - 0.13 - 3.0)).abs() < 1e-5);
}

#[test]
fn the_default_bonus_never_fires_except_on_overarmout45() {
    for task in Task::ALL {
        let tp = task.params();
        let mut p = params(tp.reward_k, tp.dist_scale);
        p.bonus_tolerance = tp.bonus_tolerance;
        let x = RewardInputs {
            object_pos: tp.goal,
            goal_pos: tp.goal,
            ..inputs(tp.goal, Rotation::IDENTITY, &[0.0; 52], false)
        };
        let t = reward_terms(&x, &p);
        assert_eq!(
            t.success_bonus > 0.0,
            task == Task::Overarmout45,
            "{}",
            task.id()
        );
    }
}
