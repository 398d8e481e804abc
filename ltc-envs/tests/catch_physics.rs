//! Physics of the catch env: free fall and a ballistic arc against the analytic solution, the base force/torque and
//! joint-target action mapping, and the substep choice.

use ltc_core::Env;
use ltc_envs::catch::{CONTROL_DT, CatchConfig, CatchEnv, Task, build_catch_env};
use ltc_envs::hand::HandConfig;
use ltc_envs::objects::ObjectsConfig;
use rapier3d::math::{Rotation, Vector};

const G: f32 = 9.81;

fn env_with(task: Task, substeps: usize, iterations: usize) -> CatchEnv {
    let mut cfg = CatchConfig::for_task(task);
    cfg.physics.substeps = substeps;
    cfg.physics.num_solver_iterations = iterations;
    build_catch_env(
        &cfg,
        &HandConfig::default(),
        &ObjectsConfig::default(),
        0,
        0,
        9,
    )
    .expect("build")
}

/// The default env of `task`.
fn default_env(task: Task) -> CatchEnv {
    let p = CatchConfig::default().physics;
    env_with(task, p.substeps, p.num_solver_iterations)
}

/// The default integration step: one physics step of two solver iterations, 1/120 s each.
fn default_h() -> f32 {
    let p = CatchConfig::default().physics;
    CONTROL_DT / (p.substeps * p.num_solver_iterations) as f32
}

/// Launches the object far from the hands and returns its positions after each of `steps` control steps.
fn flight(env: &mut CatchEnv, start: Vector, v0: Vector, steps: usize) -> Vec<Vector> {
    env.place_object(start, Rotation::IDENTITY, v0, Vector::ZERO);
    let mut obs = vec![0.0; env.spec().obs_dim];
    (0..steps)
        .map(|_| {
            env.step(&[0.0; 52], &mut obs).expect("step");
            env.object_state().expect("object").0
        })
        .collect()
}

#[test]
fn free_fall_matches_the_analytic_drop_within_one_percent() {
    // 1 s of free fall from 10 m, away from the hands (the env reports a reset but keeps stepping).
    let start = Vector::new(1.5, 1.5, 10.0);
    let t = 1.0;
    let exact = 0.5 * G * t * t;
    let default = CatchConfig::default().physics;
    assert_eq!(
        (default.substeps, default.num_solver_iterations),
        (1, 2),
        "the configurations below start with the default"
    );
    // (physics steps, solver iterations) per control step: the default, two literal 1/120 s steps, one 1/60 s.
    let mut errs = Vec::new();
    for (substeps, iterations) in [(1, 2), (2, 1), (1, 1)] {
        let mut env = env_with(Task::Underarm, substeps, iterations);
        let p = flight(&mut env, start, Vector::ZERO, 60);
        let drop = start.z - p[59].z;
        let rel = (drop - exact).abs() / exact;
        // Semi-implicit Euler: z_n = z0 − g·h²·n(n+1)/2, i.e. g·h·t/2 further than the exact fall.
        let h = CONTROL_DT / (substeps * iterations) as f32;
        let n = (60 * substeps * iterations) as f32;
        let euler = 0.5 * G * h * h * n * (n + 1.0);
        assert!(
            (drop - euler).abs() < 1e-3,
            "{substeps}×{iterations}: drop {drop} vs symplectic Euler {euler}"
        );
        assert!((p[59].x - start.x).abs() < 1e-5 && (p[59].y - start.y).abs() < 1e-5);
        eprintln!(
            "{substeps} step(s) × {iterations} iteration(s): drop after 1 s {drop:.4} m, exact {exact:.4} m, relative error {:.2} %",
            rel * 100.0
        );
        errs.push(rel);
    }
    assert!(errs[0] < 0.01, "the default is within 1 %: {}", errs[0]);
    assert!(
        errs[1] < 0.01,
        "two 1/120 s steps are within 1 %: {}",
        errs[1]
    );
    assert!(
        errs[2] > 0.01,
        "one 1/60 s step is not (1.7 %): {}",
        errs[2]
    );
}

#[test]
fn a_launched_object_follows_the_ballistic_arc_until_it_lands() {
    let mut env = default_env(Task::Underarm);
    let (start, v0) = (Vector::new(1.2, 1.2, 1.0), Vector::new(0.6, -0.4, 3.0));
    let p = flight(&mut env, start, v0, 90);
    let h = default_h();
    let radius = env.object().extents.iter().fold(0.0f32, |a, &b| a.max(b)) * 0.5;
    let mut landed = None;
    for (k, q) in p.iter().enumerate() {
        let t = (k + 1) as f32 * CONTROL_DT;
        let exact = start + v0 * t + Vector::new(0.0, 0.0, -0.5 * G * t * t);
        if exact.z < radius + 0.02 {
            landed = Some(k);
            break;
        }
        // Horizontal motion is exact; vertical within the integrator's g·h·t/2 (+ 1 mm).
        assert!(
            (q.x - exact.x).abs() < 1e-4 && (q.y - exact.y).abs() < 1e-4,
            "t={t}: {q:?} vs {exact:?}"
        );
        assert!(
            (q.z - exact.z).abs() < 0.5 * G * h * t + 1e-3,
            "t={t}: z {} vs {}",
            q.z,
            exact.z
        );
    }
    let k = landed.expect("the arc reaches the ground within 1.5 s");
    assert!(k > 30, "flight time {k} steps");
    let last = p[89];
    assert!(
        last.z > 0.0 && last.z < 2.0 * radius + 0.01,
        "rests on the ground: {last:?}"
    );
}

fn hand_mass(env: &CatchEnv, i: usize) -> f32 {
    env.hands()[i]
        .bodies()
        .iter()
        .filter_map(|&b| env.world().bodies.get(b))
        .map(|b| b.mass())
        .sum()
}

#[test]
fn base_force_actions_push_each_hand_along_world_axes() {
    let mut env = default_env(Task::Underarm);
    let mut obs = vec![0.0; env.spec().obs_dim];
    env.reset(Some(0), &mut obs).expect("reset");
    let before = [0, 1].map(|i| {
        env.hands()[i]
            .base_pose(&env.world().bodies)
            .expect("pose")
            .translation
    });
    let mut a = [0.0f32; 52];
    a[0] = 1.0; // hand 0: +x
    a[26 + 2] = -1.0; // hand 1: −z
    let steps = 6;
    for _ in 0..steps {
        env.step(&a, &mut obs).expect("step");
    }
    let after = [0, 1].map(|i| {
        env.hands()[i]
            .base_pose(&env.world().bodies)
            .expect("pose")
            .translation
    });
    let (d0, d1) = (after[0] - before[0], after[1] - before[1]);
    // F = a·dt·0.05·1e5 = 83.3 N (Underarm); with damping 100/s the base moves at F / (100·m).
    let f = CONTROL_DT * 0.05 * 1e5;
    for (i, d, axis) in [(0, d0, d0.x), (1, d1, -d1.z)] {
        let v = f / (100.0 * hand_mass(&env, i));
        let expect = v * steps as f32 * CONTROL_DT;
        assert!(
            axis > 0.0 && axis.abs() > 0.9 * d.length(),
            "hand {i} moved {d:?}"
        );
        assert!(
            (axis - expect).abs() < 0.25 * expect,
            "hand {i}: {axis} m vs terminal-velocity estimate {expect} m"
        );
    }
}

#[test]
fn base_torque_actions_turn_the_hand_about_world_axes() {
    let mut env = default_env(Task::Underarm);
    let mut obs = vec![0.0; env.spec().obs_dim];
    env.reset(Some(0), &mut obs).expect("reset");
    let r0 = env.hands()[0]
        .base_pose(&env.world().bodies)
        .expect("pose")
        .rotation;
    let mut a = [0.0f32; 52];
    a[5] = 1.0; // hand 0: +z torque
    for _ in 0..6 {
        env.step(&a, &mut obs).expect("step");
    }
    let r1 = env.hands()[0]
        .base_pose(&env.world().bodies)
        .expect("pose")
        .rotation;
    let (axis, angle) = (r1 * r0.inverse()).to_axis_angle();
    assert!(
        angle > 1e-3 && axis.z > 0.9,
        "turned {angle} rad about {axis:?}"
    );
}

#[test]
fn joint_target_actions_map_to_each_actuator_range() {
    let mut env = default_env(Task::Underarm);
    let mut obs = vec![0.0; env.spec().obs_dim];
    env.reset(Some(0), &mut obs).expect("reset");
    let mut a = [0.0f32; 52];
    for k in 0..20 {
        a[6 + k] = 1.0;
        a[32 + k] = if k % 2 == 0 { -1.0 } else { 0.5 };
    }
    env.step(&a, &mut obs).expect("step");
    for (i, hand) in env.hands().iter().enumerate() {
        for (k, (s, &t)) in hand
            .actuators()
            .iter()
            .zip(hand.joint_targets())
            .enumerate()
        {
            let act = a[6 + 26 * i + k];
            let want =
                (s.lower + 0.5 * (act + 1.0) * (s.upper - s.lower)).clamp(s.clamp[0], s.clamp[1]);
            assert!(
                (t - want).abs() < 1e-6,
                "hand {i} actuator {k}: {t} vs {want}"
            );
        }
    }
    // The observation echoes the clipped actions of each hand (§3: 173..199 and 372..398).
    assert_eq!(&obs[173..199], &a[..26]);
    assert_eq!(&obs[372..398], &a[26..]);
    let mut big = [3.0f32; 52];
    big[0] = -3.0;
    env.try_step(&big, &mut obs).expect("step");
    assert_eq!(obs[173], -1.0);
    assert!(
        obs[174..199].iter().all(|&x| x == 1.0),
        "actions are clipped to [−1, 1]"
    );
    big[0] = f32::NAN;
    assert!(
        env.try_step(&big, &mut obs).is_err(),
        "a NaN action is an error"
    );
}
