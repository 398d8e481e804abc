//! The paper's success threshold (episode return ≥ 15; 20 for Under2Overarm) needs a catch, on every task: an
//! episode of zero actions, an episode where the thrower holds the object and one where the object is held halfway
//! to the goal for two thirds of it (a mid-air hand-over) stay below it, while an object resting at the goal for the
//! last third of the episode clears it. Returns are computed with the env's reward function
//! ([`reward_terms`], constants from [`CatchConfig::reward_params`]) on recorded or constructed trajectories,
//! bounded over the goal orientation: the zero-action, held and halfway episodes with a rotation distance of 0 (the
//! most they can earn), the resting object with a rotation distance of π (the least).

use ltc_envs::catch::{CatchConfig, CatchEnv, RewardInputs, Task, build_catch_env, reward_terms};
use ltc_envs::hand::HandConfig;
use ltc_envs::objects::ObjectsConfig;
use rapier3d::math::{Pose, Rotation, Vector};

const ZERO: [f32; 52] = [0.0; 52];

/// The return of an episode through `positions` (failed on `failed_at`) with rotation distance 0 or π.
fn episode_return(
    cfg: &CatchConfig,
    positions: &[Vector],
    failed_at: Option<usize>,
    worst_rotation: bool,
) -> f32 {
    let p = cfg.resolved();
    let reward = cfg.reward_params();
    // Rx(π) is π from the identity goal orientation.
    let rot = if worst_rotation {
        Rotation::from_rotation_x(std::f32::consts::PI)
    } else {
        Rotation::IDENTITY
    };
    positions
        .iter()
        .enumerate()
        .map(|(t, &pos)| {
            let inputs = RewardInputs {
                object_pos: pos,
                object_rot: rot,
                goal_pos: p.goal,
                goal_rot: Rotation::IDENTITY,
                actions: &ZERO,
                failed: failed_at == Some(t),
            };
            reward_terms(&inputs, &reward).total
        })
        .sum()
}

/// One zero-action episode of `task` (apple, seed 0): object positions until the episode ends, the step a reset
/// rule fired, the env's own return, and the thrower palm pose at every step of the full horizon.
fn zero_action_episode(cfg: &CatchConfig) -> (Vec<Vector>, Option<usize>, f64, Vec<Pose>, Pose) {
    let mut e: CatchEnv = build_catch_env(
        cfg,
        &HandConfig::default(),
        &ObjectsConfig::default(),
        0,
        0,
        9,
    )
    .expect("build");
    let mut obs = vec![0.0; 424];
    e.try_reset(Some(0), &mut obs).expect("reset");
    let palm = e.palm_bodies()[0];
    let palm_pose = |e: &CatchEnv| *e.world().bodies[palm].position();
    let (p0, r0, _, _) = e.object_state().expect("object");
    let object_in_palm = palm_pose(&e).inv_mul(&Pose::from_parts(p0, r0));
    let (mut positions, mut failed_at, mut env_return, mut palms) =
        (Vec::new(), None, 0.0, Vec::new());
    let mut ended = false;
    for t in 0..cfg.episode_length {
        let out = e.try_step(&ZERO, &mut obs).expect("step");
        palms.push(palm_pose(&e));
        if !ended {
            positions.push(e.object_state().expect("object").0);
            env_return += f64::from(out.reward);
            if out.terminated {
                failed_at = Some(t);
            }
            ended = out.terminated || out.truncated;
        }
    }
    (positions, failed_at, env_return, palms, object_in_palm)
}

#[test]
fn success_by_return_needs_a_catch_on_every_task() {
    let mut rows = Vec::new();
    let mut bad = Vec::new();
    for task in Task::ALL {
        let cfg = CatchConfig::for_task(task);
        let p = cfg.resolved();
        let threshold = p.return_threshold;
        let (positions, failed_at, env_return, palms, object_in_palm) = zero_action_episode(&cfg);
        let zero = episode_return(&cfg, &positions, failed_at, false);
        assert!(
            env_return <= f64::from(zero) + 1e-3,
            "{}: the env's return {env_return} exceeds its rotation-free bound {zero}",
            task.id()
        );
        // The thrower holds the object: pinned at its start pose relative to the moving thrower palm.
        let held: Vec<Vector> = palms
            .iter()
            .map(|palm| (*palm * object_in_palm).translation)
            .collect();
        let hold = episode_return(&cfg, &held, None, false);
        // Caught: the first two thirds earn nothing, then the object rests 1 cm from the goal.
        let n = cfg.episode_length;
        let mut caught = vec![p.goal + Vector::new(0.0, 0.0, 1.0e3); n - n / 3];
        caught.extend(vec![p.goal + Vector::new(0.01, 0.0, 0.0); n / 3]);
        let catch = episode_return(&cfg, &caught, None, true);
        // Handed over in mid-air: the first third earns nothing, then the object is held halfway to the goal.
        let mut handed = vec![p.goal + Vector::new(0.0, 0.0, 1.0e3); n / 3];
        handed.extend(vec![(p.object_start + p.goal) * 0.5; n - n / 3]);
        let halfway = episode_return(&cfg, &handed, None, false);
        rows.push(format!(
            "{:<19} dist_scale {:>4}  zero {zero:6.2}  hold {hold:6.2}  halfway {halfway:6.2}  caught {catch:6.2}  threshold {threshold}",
            task.id(),
            p.dist_scale
        ));
        if !(zero < threshold && hold < threshold && halfway < threshold && catch >= threshold) {
            bad.push(task.id());
        }
    }
    eprintln!("{}", rows.join("\n"));
    assert!(bad.is_empty(), "{bad:?}\n{}", rows.join("\n"));
}
