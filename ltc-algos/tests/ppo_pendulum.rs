//! PPO on Pendulum-v1: save/load round trip, same-seed determinism, and learning on a small budget.

use std::path::Path;

use ltc_algos::{
    AlgoConfig, RunHooks, RunSettings, RunState, build_agent, evaluate, resume_from, train,
};
use ltc_core::{
    ActMode, Agent, CoreError, Env, EnvError, EnvSpec, MemoryRecorder, StepOutcome, Value, VecEnv,
};
use ltc_envs::EnvConfig;

fn vec_env(n: usize) -> VecEnv {
    let cfg = EnvConfig::default();
    VecEnv::new(
        (0..n).map(|i| cfg.build(0, i, n).expect("env")).collect(),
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
        reset_at_checkpoints: false,
        keep_checkpoints: 1,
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
    (rec.rows, eval.final_eval.return_mean, agent)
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

/// Pendulum that fails at its step `fail_at`.
struct FailAt {
    inner: Box<dyn Env>,
    steps: u64,
    fail_at: Option<u64>,
}

impl Env for FailAt {
    fn spec(&self) -> &EnvSpec {
        self.inner.spec()
    }
    fn reset(&mut self, seed: Option<u64>, obs: &mut [f32]) -> Result<(), EnvError> {
        self.inner.reset(seed, obs)
    }
    fn step(&mut self, action: &[f32], obs: &mut [f32]) -> Result<StepOutcome, EnvError> {
        self.steps += 1;
        if self.fail_at == Some(self.steps) {
            return Err(EnvError::new("injected failure"));
        }
        self.inner.step(action, obs)
    }
}

/// Four pendulums; env 2 fails at its step `fail_at`.
fn failing_env(fail_at: Option<u64>) -> VecEnv {
    let cfg = EnvConfig::default();
    let envs = (0..4)
        .map(|i| {
            Box::new(FailAt {
                inner: cfg.build(0, i, 4).expect("env"),
                steps: 0,
                fail_at: fail_at.filter(|_| i == 2),
            }) as Box<dyn Env>
        })
        .collect();
    VecEnv::new(envs, false).expect("vec env")
}

/// Trains PPO (4 envs × 64 steps per update) to `total` env steps from `state`, checkpointing every 512 steps into
/// `ckpt`.
fn train_to(
    agent: &mut dyn Agent,
    total: u64,
    fail_at: Option<u64>,
    state: RunState,
    ckpt: Option<&Path>,
) -> Result<(), CoreError> {
    let mut rec = MemoryRecorder::default();
    let hooks = RunHooks {
        recorder: &mut rec,
        checkpoint_dir: ckpt.map(Path::to_owned),
        progress: &mut |_| {},
    };
    let mut s = settings(total);
    s.checkpoint_every_steps = 512;
    train(
        agent,
        &mut failing_env(fail_at),
        &mut vec_env(2),
        &s,
        3,
        state,
        hooks,
    )
    .map(|_| ())
}

#[test]
fn a_run_resumed_after_a_failure_continues_from_the_saved_weights() {
    let ckpt = std::env::temp_dir().join(format!("ltc-ppo-resume-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&ckpt);
    let obs: Vec<f32> = (0..12).map(|i| ((i as f32) * 0.7).sin()).collect();
    let spec = vec_env(1).spec().clone();
    let new_agent = |seed| build_agent(&ppo(64, 16), &spec, 4, seed).expect("agent");
    // Env 2 fails at its step 200 (env steps 796..800): after the updates at 256, 512 and 768, the checkpoint at 512.
    let mut interrupted = new_agent(3);
    let err = train_to(
        interrupted.as_mut(),
        2048,
        Some(200),
        RunState::default(),
        Some(&ckpt),
    )
    .expect_err("the injected failure stops the run");
    assert!(err.to_string().contains("env 2 (pendulum)"), "{err}");
    // The same run stopped at 512 steps is the state the checkpoint must hold.
    let mut reference = new_agent(3);
    train_to(reference.as_mut(), 512, None, RunState::default(), None).expect("reference");
    let mut resumed = new_agent(99);
    let fresh_actions = resumed.act(&obs, ActMode::Deterministic).expect("act");
    let state = resume_from(resumed.as_mut(), &ckpt)
        .expect("resume")
        .expect("a checkpoint");
    assert_eq!((state.env_steps, state.updates), (512, 2));
    let expected = reference.act(&obs, ActMode::Deterministic).expect("act");
    let actions = resumed.act(&obs, ActMode::Deterministic).expect("act");
    assert_eq!(
        actions, expected,
        "the resumed agent acts as the run did at its checkpoint"
    );
    assert_ne!(
        actions, fresh_actions,
        "loading replaced the new agent's weights"
    );
    // Continuing trains on from there to the budget; skipping the load would end elsewhere.
    train_to(resumed.as_mut(), 2048, None, state.clone(), Some(&ckpt)).expect("resumed run");
    let done = ltc_algos::load_run_state(&ckpt)
        .expect("state")
        .expect("final");
    assert_eq!((done.env_steps, done.updates), (2048, 8));
    let mut unloaded = new_agent(99);
    train_to(unloaded.as_mut(), 2048, None, state, None).expect("run without loading");
    assert_ne!(
        resumed.act(&obs, ActMode::Deterministic).expect("act"),
        unloaded.act(&obs, ActMode::Deterministic).expect("act")
    );
    let _ = std::fs::remove_dir_all(ckpt);
}
