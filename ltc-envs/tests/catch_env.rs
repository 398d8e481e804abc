//! The catch env through the `Env` interface: `check_env` on every task, no NaN and no panic under random actions,
//! same seed → identical trajectories (instances, `VecEnv` sequential vs parallel), truncation at the horizon, the
//! registry, and the object mass per env (`authors`) or per reset (`uniform`).
//!
//! The random-action soak runs `LTC_CATCH_SOAK_STEPS` steps per task (default 2,500, so the suite stays short in a
//! debug build; CI runs it with 20000; the 1M-step benchmark soak is `LTC_CATCH_SOAK_STEPS=1000000 cargo test
//! --release -p ltc-envs --test catch_env random_actions`, optionally split with `LTC_CATCH_SOAK_TASKS`). It checks
//! raw values: the step's result (an error on any non-finite action, state, reward or observation), the reward, the
//! observation before its ±5 clip, and the object's speed; `the_soak_check_fires_on_bad_raw_values` shows each check
//! failing on a bad value.

use ltc_core::StepOutcome;
use ltc_core::{Env, VecEnv, check_env, rng_for};
use ltc_envs::EnvConfig;
use ltc_envs::catch::{
    ACT_DIM, CatchConfig, CatchEnv, CatchError, CatchResult, OBS_DIM, Task, build_catch_env,
};
use ltc_envs::hand::HandConfig;
use ltc_envs::objects::{MassDistribution, ObjectsConfig, RandomizationConfig, env_mass_inertia};
use rand::RngExt;
use rapier3d::math::{Rotation, Vector};

fn env_cfg(cfg: &CatchConfig, index: usize) -> CatchEnv {
    build_catch_env(
        cfg,
        &HandConfig::default(),
        &ObjectsConfig::default(),
        0,
        index,
        9,
    )
    .expect("build catch env")
}

fn env(task: Task, index: usize) -> CatchEnv {
    env_cfg(&CatchConfig::for_task(task), index)
}

#[test]
fn check_env_passes_on_every_task() {
    for task in Task::ALL {
        let mut e = env(task, 0);
        assert_eq!(
            (
                e.spec().obs_dim,
                e.spec().act_dim,
                e.spec().max_episode_steps
            ),
            (OBS_DIM, ACT_DIM, 100)
        );
        assert_eq!(e.spec().id, task.id());
        let r = check_env(&mut e, 3, 2).unwrap_or_else(|err| panic!("{}: {err}", task.id()));
        assert_eq!(r.episodes, 2);
    }
}

/// Largest magnitude a raw (unclipped) observation value may reach in the soak: far above anything a sound step
/// produces (contact force-torques × 10 are the largest values), far below an exploding simulation's.
const RAW_OBS_LIMIT: f32 = 1e6;
/// Largest object speed the soak accepts, m/s (a thrown object moves at a few m/s).
const OBJECT_SPEED_LIMIT: f32 = 100.0;

/// The soak's checks of one step, on raw values (before the ±5 clip): the step succeeded (the env fails on a
/// non-finite action, state, reward or observation), the reward is finite, every raw observation value is
/// finite and within ±[`RAW_OBS_LIMIT`], and the object is slower than [`OBJECT_SPEED_LIMIT`].
fn soak_check(
    out: &CatchResult<StepOutcome>,
    raw_obs: &CatchResult<()>,
    raw: &[f32],
    object_speed: f32,
) -> Result<(), String> {
    let out = out.as_ref().map_err(|e| format!("step failed: {e}"))?;
    if !out.reward.is_finite() {
        return Err(format!("reward {}", out.reward));
    }
    raw_obs
        .as_ref()
        .map_err(|e| format!("raw observation: {e}"))?;
    if let Some(i) = raw
        .iter()
        .position(|v| !v.is_finite() || v.abs() > RAW_OBS_LIMIT)
    {
        return Err(format!("raw observation value {i} = {}", raw[i]));
    }
    if let Some(s) = out.info.scalars.iter().find(|s| !s.1.is_finite()) {
        return Err(format!("info scalar {} = {}", s.0, s.1));
    }
    if object_speed.is_nan() || object_speed > OBJECT_SPEED_LIMIT {
        return Err(format!("object speed {object_speed} m/s"));
    }
    Ok(())
}

#[test]
fn random_actions_never_give_nan_or_panic() {
    let steps: usize = std::env::var("LTC_CATCH_SOAK_STEPS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(2_500);
    // `LTC_CATCH_SOAK_TASKS=overarm,abreast` limits the soak to those tasks (to split the 1M-step benchmark soak
    // over processes).
    let only = std::env::var("LTC_CATCH_SOAK_TASKS").ok();
    for (ti, task) in Task::ALL.into_iter().enumerate() {
        if only
            .as_deref()
            .is_some_and(|ids| !ids.split(',').any(|id| id == task.id()))
        {
            continue;
        }
        let mut e = env(task, ti);
        let mut rng = rng_for(11, "soak", ti as u64);
        let (mut obs, mut raw) = (vec![0.0; OBS_DIM], vec![0.0; OBS_DIM]);
        e.try_reset(Some(ti as u64), &mut obs).expect("reset");
        let (mut episodes, mut act) = (0, vec![0.0f32; ACT_DIM]);
        for t in 0..steps {
            // Mostly uniform actions, sometimes saturated ones (full force and torque on both bases).
            let sat = t % 50 < 5;
            act.iter_mut().for_each(|a| {
                *a = if sat {
                    rng.random_range(-1.0..1.0f32).signum()
                } else {
                    rng.random_range(-1.0..1.0)
                }
            });
            let out = e.try_step(&act, &mut obs);
            let raw_obs = e.raw_observation(&mut raw, false);
            let speed = e.object_state().map_or(f32::NAN, |s| s.2.length());
            if let Err(msg) = soak_check(&out, &raw_obs, &raw, speed) {
                panic!("{} step {t}: {msg}", task.id());
            }
            let out = out.expect("checked");
            if out.terminated || out.truncated {
                episodes += 1;
                e.try_reset(None, &mut obs).expect("reset");
            }
        }
        assert!(episodes > 0, "{}", task.id());
    }
}

#[test]
fn the_soak_check_fires_on_bad_raw_values() {
    let mut e = env(Task::Underarm, 0);
    let (mut obs, mut raw) = (vec![0.0; OBS_DIM], vec![0.0; OBS_DIM]);
    let out = e.try_step(&[0.0; ACT_DIM], &mut obs);
    let raw_obs = e.raw_observation(&mut raw, false);
    assert_eq!(soak_check(&out, &raw_obs, &raw, 0.0), Ok(()));
    let mut bad = raw.clone();
    bad[300] = 2.0 * RAW_OBS_LIMIT;
    assert!(
        soak_check(&out, &raw_obs, &bad, 0.0).is_err(),
        "huge raw value"
    );
    bad[300] = f32::NAN;
    assert!(
        soak_check(&out, &raw_obs, &bad, 0.0).is_err(),
        "NaN raw value"
    );
    assert!(
        soak_check(&out, &raw_obs, &raw, f32::NAN).is_err(),
        "NaN speed"
    );
    assert!(
        soak_check(&out, &raw_obs, &raw, 150.0).is_err(),
        "fast object"
    );
    let mut nan_reward = e.try_step(&[0.0; ACT_DIM], &mut obs);
    if let Ok(o) = nan_reward.as_mut() {
        o.reward = f32::NAN;
    }
    assert!(
        soak_check(&nan_reward, &raw_obs, &raw, 0.0).is_err(),
        "NaN reward"
    );
    // A non-finite physics state: the env's step fails, so the soak's check fires on it.
    e.place_object(
        Vector::new(0.0, f32::NAN, 1.0),
        Rotation::IDENTITY,
        Vector::ZERO,
        Vector::ZERO,
    );
    let out = e.try_step(&[0.0; ACT_DIM], &mut obs);
    let msg = soak_check(&out, &Ok(()), &raw, 0.0).expect_err("non-finite state");
    assert!(msg.contains("non-finite physics state"), "{msg}");
}

#[test]
fn errors_surface_with_task_object_and_step() {
    let mut e = env(Task::Overarm, 2);
    let mut obs = vec![0.0; OBS_DIM];
    e.try_reset(Some(3), &mut obs).expect("reset");
    e.try_step(&[0.0; ACT_DIM], &mut obs).expect("a zero step");
    let mut a = [0.0; ACT_DIM];
    a[7] = f32::NAN;
    let err = e.try_step(&a, &mut obs).expect_err("NaN action");
    let name = e.object().name.clone();
    match &err {
        CatchError::Episode {
            task,
            object,
            step,
            source,
        } => {
            assert_eq!(
                (*task, object.as_str(), *step),
                ("overarm", name.as_str(), 1)
            );
            assert!(
                matches!(**source, CatchError::NonFiniteAction { index: 7, .. }),
                "{source}"
            );
        }
        other => panic!("unexpected error {other}"),
    }
    let text = err.to_string();
    assert!(
        text.contains("overarm") && text.contains(&name) && text.contains("step 1"),
        "{text}"
    );
    a[7] = f32::INFINITY;
    assert!(e.try_step(&a, &mut obs).is_err(), "infinite action");
    assert!(e.try_step(&[0.0; 3], &mut obs).is_err(), "short action");
    // A NaN object state is an error of the step, not a fallen object.
    e.place_object(
        Vector::new(f32::NAN, 0.0, 1.0),
        Rotation::IDENTITY,
        Vector::ZERO,
        Vector::ZERO,
    );
    let err = e
        .try_step(&[0.0; ACT_DIM], &mut obs)
        .expect_err("NaN state");
    assert!(err.to_string().contains("non-finite"), "{err}");
    // The reset restores a sound state.
    e.try_reset(Some(3), &mut obs)
        .expect("reset after an error");
    e.try_step(&[0.0; ACT_DIM], &mut obs)
        .expect("a step after the reset");
}

fn trajectory(e: &mut dyn Env, seed: u64, steps: usize) -> Vec<f32> {
    let mut obs = vec![0.0; e.spec().obs_dim];
    e.reset(Some(seed), &mut obs).expect("reset");
    let mut rng = rng_for(seed, "actions", 0);
    let mut out = obs.clone();
    for _ in 0..steps {
        let a: Vec<f32> = (0..ACT_DIM).map(|_| rng.random_range(-1.0..1.0)).collect();
        let o = e.step(&a, &mut obs).expect("step");
        out.extend_from_slice(&obs);
        out.push(o.reward);
        if o.terminated || o.truncated {
            e.reset(None, &mut obs).expect("reset");
            out.extend_from_slice(&obs);
        }
    }
    out
}

#[test]
fn same_seed_gives_identical_trajectories() {
    for task in [Task::Underarm, Task::Overarm, Task::Abreastin45] {
        let (mut a, mut b) = (env(task, 0), env(task, 0));
        let first = trajectory(&mut a, 42, 150);
        assert_eq!(
            first,
            trajectory(&mut b, 42, 150),
            "{}: two instances",
            task.id()
        );
        assert_eq!(
            first,
            trajectory(&mut a, 42, 150),
            "{}: the same instance reseeded",
            task.id()
        );
        assert_ne!(
            first,
            trajectory(&mut b, 43, 150),
            "{}: another seed",
            task.id()
        );
    }
}

/// Observations of `steps` steps with actions from `rng`, after the observation `first`.
fn rollout(e: &mut dyn Env, first: Vec<f32>, actions_seed: u64, steps: usize) -> Vec<f32> {
    let mut obs = first.clone();
    let mut out = first;
    let mut rng = rng_for(actions_seed, "actions", 0);
    for _ in 0..steps {
        let a: Vec<f32> = (0..ACT_DIM).map(|_| rng.random_range(-1.0..1.0)).collect();
        e.step(&a, &mut obs).expect("step");
        out.extend_from_slice(&obs);
    }
    out
}

#[test]
fn an_automatic_reset_replays_whatever_the_history() {
    // Env `a` plays 60 steps before its automatic reset, env `b` none; both draw the same episode. Every reset
    // restores the construction-time snapshot (solver caches, contact-pair and island order), so the two episodes
    // are the same bit for bit.
    for task in [Task::Underarm, Task::Abreast, Task::Overarm] {
        let (mut a, mut b) = (env(task, 0), env(task, 0));
        let mut obs = vec![0.0; OBS_DIM];
        a.reset(Some(5), &mut obs).expect("reset");
        b.reset(Some(5), &mut obs).expect("reset");
        let history = rollout(&mut a, obs.clone(), 11, 60);
        assert!(history.iter().all(|x| x.is_finite()), "{}", task.id());
        let (mut oa, mut ob) = (vec![0.0; OBS_DIM], vec![0.0; OBS_DIM]);
        a.reset(None, &mut oa).expect("reset");
        b.reset(None, &mut ob).expect("reset");
        assert_eq!(
            rollout(&mut a, oa, 3, 20),
            rollout(&mut b, ob, 3, 20),
            "{}",
            task.id()
        );
    }
}

fn vec_env(parallel: bool) -> VecEnv {
    let cfg = EnvConfig {
        id: "underarm".into(),
        ..EnvConfig::default()
    };
    let envs = (0..9).map(|i| cfg.build(0, i, 9).expect("build")).collect();
    VecEnv::new(envs, parallel).expect("vec env")
}

#[test]
fn vec_env_is_the_same_sequential_and_on_two_threads() {
    let run = |parallel: bool| {
        let mut v = vec_env(parallel);
        let mut trace = v.reset(5).expect("reset").to_vec();
        let mut rng = rng_for(5, "actions", 0);
        let mut returns = Vec::new();
        for _ in 0..120 {
            let a: Vec<f32> = (0..9 * ACT_DIM)
                .map(|_| rng.random_range(-1.0..1.0))
                .collect();
            let s = v.step(&a).expect("step");
            trace.extend_from_slice(&s.final_obs);
            trace.extend_from_slice(&s.rewards);
            returns.extend(
                s.episodes
                    .iter()
                    .map(|e| (e.env_index, e.episode_return, e.length, e.terminated)),
            );
        }
        (trace, returns)
    };
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .expect("pool");
    let par = pool.install(|| run(true));
    let seq = run(false);
    assert_eq!(par.0, seq.0);
    assert_eq!(par.1, seq.1);
    assert!(!seq.1.is_empty(), "some episodes ended");
}

#[test]
fn episodes_truncate_at_the_horizon_and_report_success_both_ways() {
    let mut cfg = CatchConfig::for_task(Task::Abreast);
    cfg.reset.z_min = Some(-1.0); // the object may lie on the ground; only the time limit ends the episode
    let mut e = env_cfg(&cfg, 0);
    let mut obs = vec![0.0; OBS_DIM];
    e.reset(Some(1), &mut obs).expect("reset");
    let mut ret = 0.0f64;
    for t in 0..100 {
        let out = e.step(&[0.0; ACT_DIM], &mut obs).expect("step");
        ret += f64::from(out.reward);
        assert!(!out.terminated, "step {t}");
        assert_eq!(out.truncated, t == 99, "step {t}");
        let s = |n: &str| out.info.scalar(n).expect(n);
        assert!((s("episode_return") - ret).abs() < 1e-6);
        assert_eq!(out.info.success, Some(ret >= 15.0));
        assert_eq!(
            s("success_distance"),
            if s("goal_dist") < 0.03 { 1.0 } else { 0.0 }
        );
    }
}

#[test]
fn the_registry_builds_every_task_and_the_422_ablation() {
    for task in Task::ALL {
        let cfg = EnvConfig {
            id: task.id().into(),
            ..EnvConfig::default()
        };
        let e = cfg.build(0, 3, 9).expect("build");
        assert_eq!(e.spec().obs_dim, 424);
    }
    let mut cfg = EnvConfig {
        id: "overarm".into(),
        ..EnvConfig::default()
    };
    cfg.catch.shape_feature = false;
    cfg.objects.only = vec!["apple".into()];
    let mut e = cfg.build(0, 0, 1).expect("build");
    assert_eq!(e.spec().obs_dim, 422);
    assert!(check_env(e.as_mut(), 0, 1).is_ok());
    // Envs of one vector get the selected objects in contiguous blocks.
    let names: Vec<String> = (0..9)
        .map(|i| env(Task::Underarm, i).object().name.clone())
        .collect();
    let objects = ObjectsConfig::default();
    assert_eq!(names, objects.selected_names());
}

/// Env `index` of `count` of Underarm in the run seeded with `run_seed`, its mass chosen by `dist`.
fn mass_env(dist: MassDistribution, run_seed: u64, index: usize, count: usize) -> CatchEnv {
    let objects = ObjectsConfig {
        randomization: RandomizationConfig {
            mass_distribution: dist,
            ..RandomizationConfig::default()
        },
        ..ObjectsConfig::default()
    };
    let cfg = CatchConfig::for_task(Task::Underarm);
    build_catch_env(
        &cfg,
        &HandConfig::default(),
        &objects,
        run_seed,
        index,
        count,
    )
    .expect("build catch env")
}

/// The object's mass as its rapier body holds it after a reset with `seed` and one zero-action step.
fn body_mass(e: &mut CatchEnv, seed: u64) -> f32 {
    let mut obs = vec![0.0; OBS_DIM];
    e.reset(Some(seed), &mut obs).expect("reset");
    e.step(&[0.0; ACT_DIM], &mut obs).expect("step");
    e.world().bodies[e.object_body()].mass()
}

#[test]
fn authors_masses_are_fixed_per_env_by_the_run_seed_and_uniform_ones_change_per_reset() {
    let masses = |run_seed: u64| -> Vec<[f32; 3]> {
        (0..3)
            .map(|i| {
                let mut e = mass_env(MassDistribution::Authors, run_seed, i, 9);
                let m = [11, 12, 13].map(|s| body_mass(&mut e, s));
                let want = env_mass_inertia(&RandomizationConfig::default(), run_seed, i, 9)
                    .expect("authors")
                    .mass;
                assert!(
                    (m[0] - want).abs() < 1e-6,
                    "env {i}: body {m:?}, drawn {want}"
                );
                m
            })
            .collect()
    };
    let a = masses(5);
    for m in &a {
        assert!(m.iter().all(|x| x == &m[0]), "fixed across resets: {m:?}");
        assert!((0.01..=0.1).contains(&m[0]), "in range: {m:?}");
    }
    assert!(
        a[0][0] != a[1][0] || a[1][0] != a[2][0],
        "envs differ: {a:?}"
    );
    assert_eq!(a, masses(5), "same run seed, same masses");
    assert_ne!(a, masses(6), "another run seed, other masses");
    let mut u = mass_env(MassDistribution::Uniform, 5, 0, 9);
    let m = [11, 12, 13].map(|s| body_mass(&mut u, s));
    assert!(
        m[0] != m[1] && m[1] != m[2],
        "uniform: drawn per reset {m:?}"
    );
    assert!(m.iter().all(|x| (0.01..=0.1).contains(x)), "{m:?}");
}
