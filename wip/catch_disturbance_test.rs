//! `[env.objects.disturbance]`: enabled, the observed object and goal position, orientation and object velocity
//! differ from the true ones within exactly the paper's bounds (and do differ), and each episode's hands are turned
//! by at most 5° per axis and their palms moved apart or together by at most 5 cm; disabled, an episode is bit for
//! bit the undisturbed env's.

use ltc_core::rng_for;
use ltc_envs::catch::{
    ACT_DIM, CatchConfig, CatchEnv, OBS_DIM, PALM_IN_ACTOR, Task, build_catch_env, layout,
};
use ltc_envs::hand::HandConfig;
use ltc_envs::objects::{DisturbanceConfig, ObjectsConfig};
use rand::RngExt;
use rapier3d::math::{EulerRot, Rotation, Vector};

fn env(task: Task, disturbance: DisturbanceConfig) -> CatchEnv {
    let objects = ObjectsConfig {
        disturbance,
        ..ObjectsConfig::default()
    };
    build_catch_env(&CatchConfig::for_task(task), &HandConfig::default(), &objects, 1, 9)
        .expect("build")
}

fn group(name: &str) -> std::ops::Range<usize> {
    layout(true)
        .into_iter()
        .find(|g| g.name == name)
        .map(|g| g.range)
        .expect(name)
}

/// FNV-1a over the bits of every observation and reward of three 40-step episodes with random actions.
fn fingerprint(e: &mut CatchEnv) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |x: f32| {
        for b in x.to_bits().to_le_bytes() {
            h = (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3);
        }
    };
    let mut obs = vec![0.0; OBS_DIM];
    let mut rng = rng_for(3, "actions", 0);
    for episode in 0..3 {
        e.try_reset(Some(20 + episode), &mut obs).expect("reset");
        obs.iter().for_each(|&x| eat(x));
        for _ in 0..40 {
            let a: Vec<f32> = (0..ACT_DIM).map(|_| rng.random_range(-1.0..1.0)).collect();
            let out = e.try_step(&a, &mut obs).expect("step");
            obs.iter().for_each(|&x| eat(x));
            eat(out.reward);
            if out.terminated {
                break;
            }
        }
    }
    h
}

/// Recorded on the code before the disturbance was wired (x86_64 Linux; the physics is deterministic for one
/// build target).
const UNDISTURBED: [(Task, u64); 2] = [(Task::Underarm, FP_UNDERARM), (Task::Overarm, FP_OVERARM)];

#[test]
fn disabled_the_env_is_bit_identical_to_the_undisturbed_one() {
    for (task, want) in UNDISTURBED {
        let off = DisturbanceConfig::default();
        assert_eq!(fingerprint(&mut env(task, off.clone())), want, "{}", task.id());
        // The magnitudes do not matter while it is off.
        let odd = DisturbanceConfig {
            hand_rotation_deg: 30.0,
            object_position_m: 0.5,
            ..off
        };
        assert_eq!(fingerprint(&mut env(task, odd)), want, "{}", task.id());
    }
}

fn quat(v: &[f32]) -> Rotation {
    Rotation::from_xyzw(v[0], v[1], v[2], v[3])
}

/// Largest per-axis angle of `noise = observed · true⁻¹` as `Rz(c)·Ry(b)·Rx(a)`.
fn axis_angles(observed: Rotation, truth: Rotation) -> [f32; 3] {
    let (c, b, a) = (observed * truth.inverse()).to_euler(EulerRot::ZYX);
    [a.abs(), b.abs(), c.abs()]
}

#[test]
fn enabled_the_observation_errors_stay_within_the_papers_bounds() {
    let on = DisturbanceConfig {
        enabled: true,
        ..DisturbanceConfig::default()
    };
    let (pose, goal, linvel, angvel) = (
        group("object_pose"),
        group("goal_pose"),
        group("object_linvel"),
        group("object_angvel"),
    );
    let eps = 1e-4;
    let mut seen = [0.0f32; 5]; // largest object-position, goal-position, object-angle, goal-angle, velocity error
    for task in [Task::Underarm, Task::Overarm, Task::Abreast] {
        let mut e = env(task, on.clone());
        let (mut obs, mut raw) = (vec![0.0; OBS_DIM], vec![0.0; OBS_DIM]);
        let mut rng = rng_for(5, "actions", 0);
        for episode in 0..4 {
            e.try_reset(Some(episode), &mut obs).expect("reset");
            for _ in 0..60 {
                let a: Vec<f32> = (0..ACT_DIM).map(|_| rng.random_range(-0.3..0.3)).collect();
                let out = e.try_step(&a, &mut obs).expect("step");
                e.raw_observation(&mut raw, false).expect("raw");
                let (p, r, v, w) = e.object_state().expect("object");
                let g = e.goal();
                let o = &raw[pose.clone()];
                for i in 0..3 {
                    let dp = (o[i] - p[i]).abs();
                    let dg = (raw[goal.start + i] - g.translation[i]).abs();
                    assert!(dp <= 0.05 + eps && dg <= 0.05 + eps, "{} position {dp} {dg}", task.id());
                    seen[0] = seen[0].max(dp);
                    seen[1] = seen[1].max(dg);
                    for (obs_v, true_v, scale) in [(raw[linvel.start + i], v[i], 1.0), (raw[angvel.start + i], w[i], 0.2)] {
                        let t = true_v * scale;
                        if t.abs() > 1e-2 {
                            let f = (obs_v / t - 1.0).abs();
                            assert!(f <= 0.2 + 1e-3, "{} velocity factor {f}", task.id());
                            seen[4] = seen[4].max(f);
                        }
                    }
                }
                let ao = axis_angles(quat(&o[3..7]), r);
                let ag = axis_angles(quat(&raw[goal.start + 3..goal.end]), g.rotation);
                for (a, b) in ao.iter().zip(&ag) {
                    assert!(*a <= 20f32.to_radians() + 1e-3 && *b <= 20f32.to_radians() + 1e-3, "{} angles {ao:?} {ag:?}", task.id());
                }
                seen[2] = seen[2].max(ao.iter().fold(0.0, |m, x| m.max(*x)));
                seen[3] = seen[3].max(ag.iter().fold(0.0, |m, x| m.max(*x)));
                if out.terminated || out.truncated {
                    break;
                }
            }
        }
    }
    // The errors do move: each reaches most of its bound over the draws.
    assert!(seen[0] > 0.04 && seen[1] > 0.04, "{seen:?}");
    assert!(seen[2] > 15f32.to_radians() && seen[3] > 15f32.to_radians(), "{seen:?}");
    assert!(seen[4] > 0.15, "{seen:?}");
}

#[test]
fn enabled_each_episode_turns_the_hands_and_changes_their_distance_within_bounds() {
    let on = DisturbanceConfig {
        enabled: true,
        ..DisturbanceConfig::default()
    };
    let mut e = env(Task::Underarm, on);
    let p = e.params().clone();
    let nominal = p.thrower.palm().distance(p.catcher.palm());
    let mut obs = vec![0.0; OBS_DIM];
    let (mut max_angle, mut max_dd) = (0.0f32, 0.0f32);
    for seed in 0..40 {
        e.try_reset(Some(seed), &mut obs).expect("reset");
        let w = e.world();
        let mut palms = [Vector::ZERO; 2];
        for (i, nominal_pose) in [p.thrower, p.catcher].iter().enumerate() {
            let base = e.hands()[i].base_pose(&w.bodies).expect("base");
            let a = axis_angles(base.rotation, nominal_pose.rot);
            assert!(a.iter().all(|x| *x <= 5f32.to_radians() + 1e-4), "hand {i}: {a:?}");
            max_angle = max_angle.max(a.iter().fold(0.0, |m, x| m.max(*x)));
            palms[i] = base.translation + base.rotation * Vector::from_array(PALM_IN_ACTOR);
        }
        let dd = (palms[0].distance(palms[1]) - nominal).abs();
        assert!(dd <= 0.05 + 1e-4, "palm distance change {dd}");
        max_dd = max_dd.max(dd);
        // The goal moved with the catcher: same place in the catcher's frame.
        let base = e.hands()[1].base_pose(&w.bodies).expect("base");
        let local = base.rotation.inverse() * (e.goal().translation - base.translation);
        let want = p.catcher.rot.inverse() * (p.goal - p.catcher.pos);
        assert!((local - want).length() < 1e-4, "{local:?} vs {want:?}");
    }
    assert!(max_angle > 4f32.to_radians() && max_dd > 0.04, "{max_angle} {max_dd}");
}
