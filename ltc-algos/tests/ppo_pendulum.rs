//! PPO on Pendulum-v1: save/load round trip, same-seed determinism, and learning on a small budget.

use ltc_algos::{AlgoConfig, RunHooks, RunSettings, build_agent, evaluate, train};
use ltc_core::{ActMode, Agent, MemoryRecorder, Value, VecEnv};
use ltc_envs::EnvConfig;

fn vec_env(n: usize) -> VecEnv {
    let cfg = EnvConfig::default();
    VecEnv::new(
        (0..n).map(|i| cfg.build(i, n).expect("env")).collect(),
        false,
    )
    .expect("vec env")
}

fn ppo(num_steps: usize, hidden: usize) -> AlgoConfig {
    let mut a = AlgoConfig::default();
    a.ppo.num_steps = num_steps;
    a.ppo.num_epochs = 10;
    a.ppo.num_minibatches = 16;
    a.ppo.gamma = 0.9;
    a.ppo.learning_rate = 1e-3;
    a.ppo.lr_schedule = ltc_algos::ppo::LrSchedule::Fixed;
    a.ppo.value_loss_coef = 0.5;
    a.ppo.max_grad_norm = 0.5;
    a.ppo.init_std = 1.0;
    a.ppo.actor_hidden = vec![hidden, hidden];
    a.ppo.critic_hidden = vec![hidden, hidden];
    a.ppo.activation = ltc_algos::nn::Activation::Tanh;
    a
}

fn settings(total: u64) -> RunSettings {
    RunSettings {
        total_env_steps: total,
        eval_every_steps: 0,
        checkpoint_every_steps: 0,
        log_every_steps: 1,
        eval_episodes: 4,
        eval_deterministic: true,
    }
}

fn train_rows(seed: u64, total: u64) -> (Vec<ltc_core::Record>, f64, Box<dyn Agent>) {
    let mut env = vec_env(4);
    let mut eval_env = vec_env(4);
    let mut agent = build_agent(&ppo(256, 32), env.spec(), 4, seed).expect("agent");
    let mut rec = MemoryRecorder::default();
    let hooks = RunHooks {
        recorder: &mut rec,
        checkpoint_dir: None,
        progress: &mut |_| {},
    };
    let eval = train(
        agent.as_mut(),
        &mut env,
        &mut eval_env,
        &settings(total),
        seed,
        Default::default(),
        hooks,
    )
    .expect("train");
    (rec.rows, eval.return_mean, agent)
}

fn without_wall_clock(rows: &[ltc_core::Record]) -> Vec<Vec<(String, Value)>> {
    rows.iter()
        .map(|r| {
            r.iter()
                .filter(|(k, _)| k != "wall_s" && k != "env_steps_per_s")
                .cloned()
                .collect()
        })
        .collect()
}

#[test]
fn same_seed_gives_identical_metrics() {
    let (a, ra, _) = train_rows(5, 2048);
    let (b, rb, _) = train_rows(5, 2048);
    assert_eq!(a.len(), 2);
    assert_eq!(without_wall_clock(&a), without_wall_clock(&b));
    assert_eq!(ra, rb);
    let (c, _, _) = train_rows(6, 2048);
    assert_ne!(
        without_wall_clock(&a),
        without_wall_clock(&c),
        "another seed should differ"
    );
}

#[test]
fn save_then_load_gives_identical_deterministic_actions() {
    let (_, _, agent) = train_rows(1, 1024);
    let dir = std::env::temp_dir().join(format!("ltc-ppo-save-{}", std::process::id()));
    agent.save(&dir).expect("save");
    agent.save(&dir).expect("overwrite existing checkpoint");
    let env = vec_env(4);
    let mut fresh = build_agent(&ppo(256, 32), env.spec(), 4, 99).expect("agent");
    let mut agent = agent;
    let obs: Vec<f32> = (0..12).map(|i| ((i as f32) * 0.7).sin()).collect();
    let before = fresh.act(&obs, ActMode::Deterministic).expect("act");
    fresh.load(&dir).expect("load");
    let a = agent.act(&obs, ActMode::Deterministic).expect("act");
    let b = fresh.act(&obs, ActMode::Deterministic).expect("act");
    assert_eq!(a, b);
    assert_ne!(
        before, b,
        "loading should change an agent built from another seed"
    );
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn ppo_improves_pendulum_on_two_of_three_seeds() {
    let mut improved = 0;
    let mut report = Vec::new();
    for seed in 0..3u64 {
        let mut env = vec_env(4);
        let mut eval_env = vec_env(4);
        let mut agent = build_agent(&ppo(1024, 64), env.spec(), 4, seed).expect("agent");
        let before = evaluate(
            agent.as_mut(),
            &mut eval_env,
            8,
            ActMode::Deterministic,
            1000 + seed,
        )
        .expect("eval");
        let mut rec = MemoryRecorder::default();
        let hooks = RunHooks {
            recorder: &mut rec,
            checkpoint_dir: None,
            progress: &mut |_| {},
        };
        let mut s = settings(40_960);
        s.eval_episodes = 8;
        train(
            agent.as_mut(),
            &mut env,
            &mut eval_env,
            &s,
            seed,
            Default::default(),
            hooks,
        )
        .expect("train");
        let after = evaluate(
            agent.as_mut(),
            &mut eval_env,
            8,
            ActMode::Deterministic,
            1000 + seed,
        )
        .expect("eval");
        report.push((seed, before.return_mean, after.return_mean));
        if after.return_mean > before.return_mean + 300.0 {
            improved += 1;
        }
    }
    assert!(
        improved >= 2,
        "PPO should raise the evaluation return by more than 300 on 2 of 3 seeds: {report:?}"
    );
}
