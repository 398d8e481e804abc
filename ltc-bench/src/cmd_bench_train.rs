//! `ltc-bench bench train`: end-to-end PPO training throughput on one task (the runner's own rollout and update
//! functions, no evaluation or recording) and the share of time in env stepping, acting and updating.

use std::time::Instant;

use anyhow::Result;
use clap::Args;
use ltc_algos::{PhaseTimes, RunState, build_agent, collect_rollout, timed_update};
use serde_json::json;

use crate::config::{ExperimentConfig, InputError};
use crate::run::make_vec_env;

/// `ltc-bench bench train --task T`.
#[derive(Debug, Args)]
pub struct BenchTrainArgs {
    /// The task (env id); `ltc-bench list` shows the allowed values.
    #[arg(long)]
    pub task: String,
    /// Train for about this many seconds (whole updates; at least one).
    #[arg(long, default_value_t = 60.0)]
    pub seconds: f64,
    /// Parallel training envs.
    #[arg(long, default_value_t = 288)]
    pub envs: usize,
    /// Worker threads (env stepping and the update).
    #[arg(long, default_value_t = 2)]
    pub threads: usize,
    /// Hidden sizes of actor and critic, comma separated.
    #[arg(long, default_value = "256,256,128")]
    pub hidden: String,
    /// PPO rollout length per env.
    #[arg(long, default_value_t = 8)]
    pub num_steps: usize,
    /// PPO epochs per update.
    #[arg(long, default_value_t = 5)]
    pub epochs: usize,
    /// PPO minibatches per epoch.
    #[arg(long, default_value_t = 4)]
    pub minibatches: usize,
    /// Seed of envs and agent.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
}

fn config(args: &BenchTrainArgs) -> Result<ExperimentConfig> {
    let hidden: Vec<usize> = args
        .hidden
        .split(',')
        .map(|h| h.trim().parse::<usize>())
        .collect::<Result<_, _>>()
        .map_err(|e| {
            InputError::new(
                "--hidden",
                format!("`{}`: {e}; allowed: comma-separated sizes", args.hidden),
            )
        })?;
    if args.envs == 0 || args.threads == 0 || args.seconds.is_nan() || args.seconds <= 0.0 {
        return Err(InputError::new(
            "bench train",
            "--envs, --threads and --seconds must be positive",
        )
        .into());
    }
    let mut cfg = ExperimentConfig::default();
    cfg.env.id = args.task.clone();
    cfg.train.num_envs = args.envs;
    cfg.train.threads = args.threads;
    let ppo = &mut cfg.algo.ppo;
    ppo.actor_hidden = hidden.clone();
    ppo.critic_hidden = hidden;
    ppo.num_steps = args.num_steps;
    ppo.num_epochs = args.epochs;
    ppo.num_minibatches = args.minibatches;
    cfg.env
        .validate()
        .map_err(|e| InputError::new("--task", e.to_string()))?;
    cfg.algo
        .validate()
        .map_err(|e| InputError::new("bench train", e.to_string()))?;
    Ok(cfg)
}

/// `ltc-bench bench train`.
pub fn run_bench_train(args: &BenchTrainArgs) -> Result<()> {
    let cfg = config(args)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(args.threads)
        .build()?;
    let mut env = make_vec_env(&cfg, args.envs)?;
    let mut agent = build_agent(&cfg.algo, env.spec(), args.envs, args.seed)?;
    let mut state = RunState::default();
    let mut times = PhaseTimes::default();
    let t0 = Instant::now();
    pool.install(|| -> Result<()> {
        env.reset(ltc_core::derive_seed(args.seed, "train", 0))?;
        while state.updates == 0 || t0.elapsed().as_secs_f64() < args.seconds {
            collect_rollout(agent.as_mut(), &mut env, &mut state, u64::MAX, &mut times)?;
            timed_update(agent.as_mut(), &mut state, &mut times)?;
        }
        Ok(())
    })?;
    let wall = t0.elapsed().as_secs_f64();
    let line = json!({
        "bench": "train", "task": args.task, "algo": "ppo", "envs": args.envs, "threads": args.threads,
        "hidden": cfg.algo.ppo.actor_hidden, "num_steps": args.num_steps, "epochs": args.epochs,
        "minibatches": args.minibatches, "seconds": wall, "env_steps": state.env_steps, "updates": state.updates,
        "env_steps_per_s": state.env_steps as f64 / wall,
        "share_env": times.env_s / wall, "share_act": times.act_s / wall, "share_update": times.update_s / wall,
        "profile": if cfg!(debug_assertions) { "debug" } else { "release" },
    });
    use std::io::Write;
    writeln!(std::io::stdout().lock(), "{line}")?;
    Ok(())
}
