//! The catch env through the `Env` interface: `check_env` on every task, no NaN and no panic under random actions,
//! same seed → identical trajectories (instances, `VecEnv` sequential vs parallel), truncation at the horizon, and
//! the registry.
//!
//! The random-action soak runs `LTC_CATCH_SOAK_STEPS` steps per task (default 2,500, so the suite stays short in a
//! debug build; CI runs it with 20000; the 1M-step benchmark soak is `LTC_CATCH_SOAK_STEPS=1000000 cargo test
//! --release -p ltc-envs --test catch_env random_actions`, optionally split with `LTC_CATCH_SOAK_TASKS`). Besides the
//! observation and reward, which mask non-finite values, it checks every body's pose and velocity.

use ltc_core::{Env, VecEnv, check_env, rng_for};
use ltc_envs::EnvConfig;
use ltc_envs::catch::{ACT_DIM, CatchConfig, CatchEnv, OBS_DIM, Task, build_catch_env};
use ltc_envs::hand::HandConfig;
use ltc_envs::objects::ObjectsConfig;
use rand::RngExt;

fn env_cfg(cfg: &CatchConfig, index: usize) -> CatchEnv {
    build_catch_env(
        cfg,
        &HandConfig::default(),
        &ObjectsConfig::default(),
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
        let mut obs = vec![0.0; OBS_DIM];
        e.reset(Some(ti as u64), &mut obs).expect("reset");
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
            let out = e.step(&act, &mut obs).expect("step");
            assert!(
                out.reward.is_finite(),
                "{} step {t}: reward {}",
                task.id(),
                out.reward
            );
            assert!(
                obs.iter().all(|v| v.is_finite() && v.abs() <= 5.0),
                "{} step {t}: bad observation",
                task.id()
            );
            assert!(out.info.scalars.iter().all(|s| s.1.is_finite()));
            assert!(
                e.state_is_finite(),
                "{} step {t}: a body's pose or velocity is not finite",
                task.id()
            );
            if out.terminated || out.truncated {
                episodes += 1;
                e.reset(None, &mut obs).expect("reset");
            }
        }
        assert!(episodes > 0, "{}", task.id());
    }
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
    let envs = (0..4).map(|i| cfg.build(i, 4).expect("build")).collect();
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
            let a: Vec<f32> = (0..4 * ACT_DIM)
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
        let s = |n: &str| {
            out.info
                .scalars
                .iter()
                .find(|x| x.0 == n)
                .map(|x| x.1)
                .expect(n)
        };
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
        let e = cfg.build(3, 8).expect("build");
        assert_eq!(e.spec().obs_dim, 424);
    }
    let mut cfg = EnvConfig {
        id: "overarm".into(),
        ..EnvConfig::default()
    };
    cfg.catch.shape_feature = false;
    let mut e = cfg.build(0, 1).expect("build");
    assert_eq!(e.spec().obs_dim, 422);
    assert!(check_env(e.as_mut(), 0, 1).is_ok());
    // Envs of one vector get the selected objects in contiguous blocks.
    let names: Vec<String> = (0..9)
        .map(|i| env(Task::Underarm, i).object().name.clone())
        .collect();
    let objects = ObjectsConfig::default();
    assert_eq!(names, objects.selected_names());
}
