//! `ltc-bench bench train`: end-to-end training throughput on one task (the runner's own rollout and update
//! functions, no evaluation or recording) and the share of time in env stepping, acting and updating, with the
//! update's matrix products on one thread and on all of them.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Result;
use clap::Args;
use ltc_algos::{PhaseTimes, RunState, build_agent, collect_rollout, timed_update};
use serde_json::json;

use crate::config::{ExperimentConfig, InputError};
use crate::run::make_vec_env;

/// `ltc-bench bench train --task T` or `--config FILE`.
#[derive(Debug, Args)]
pub struct BenchTrainArgs {
    /// The task (env id) for the built-in PPO setup; `ltc-bench list` shows the allowed values.
    #[arg(long, required_unless_present = "config")]
    pub task: Option<String>,
    /// An experiment file instead (its env, `train.num_envs`, `train.threads` and algorithm, e.g. configs/ltc.toml).
    #[arg(long, conflicts_with_all = ["task", "envs", "hidden", "num_steps", "epochs", "minibatches"])]
    pub config: Option<PathBuf>,
    /// Train for about this many seconds per case (whole updates; at least one).
    #[arg(long, default_value_t = 60.0)]
    pub seconds: f64,
    /// Parallel training envs.
    #[arg(long, default_value_t = 288)]
    pub envs: usize,
    /// Worker threads (env stepping and the update's matrix products); with --config, `train.threads` by default.
    #[arg(long)]
    pub threads: Option<usize>,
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
    if args.seconds.is_nan() || args.seconds <= 0.0 || args.threads == Some(0) {
        return Err(
            InputError::new("bench train", "--threads and --seconds must be positive").into(),
        );
    }
    if let Some(path) = &args.config {
        let mut cfg = crate::config::load(path, &[])?;
        if let Some(t) = args.threads {
            cfg.train.threads = t;
        }
        return Ok(cfg);
    }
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
    if args.envs == 0 {
        return Err(InputError::new("bench train", "--envs must be positive").into());
    }
    let mut cfg = ExperimentConfig::default();
    cfg.env.id = args.task.clone().unwrap_or_default();
    cfg.train.num_envs = args.envs;
    cfg.train.threads = args.threads.unwrap_or(2);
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

/// One timed case: fresh envs and agent from the seed, whole rollout + update cycles for `seconds`.
fn time_case(
    cfg: &ExperimentConfig,
    args: &BenchTrainArgs,
    pool: &rayon::ThreadPool,
) -> Result<(RunState, PhaseTimes, f64)> {
    let n = cfg.train.num_envs;
    let mut env = make_vec_env(cfg, args.seed, n)?;
    let mut agent = build_agent(&cfg.algo, env.spec(), n, args.seed)?;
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
    Ok((state, times, t0.elapsed().as_secs_f64()))
}

/// `ltc-bench bench train`: one JSON line with the update's matrix products on one thread (the baseline), then,
/// if `threads` > 1, one with them on `threads` threads and the ratio of the two end-to-end rates.
pub fn run_bench_train(args: &BenchTrainArgs) -> Result<()> {
    let cfg = config(args)?;
    let threads = cfg.train.threads;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()?;
    let mut cases = vec![1];
    if threads > 1 {
        cases.push(threads);
    }
    let mut baseline = None;
    for matmul_threads in cases {
        ltc_algos::nn::dense::set_matmul_threads(matmul_threads);
        let (state, times, wall) = time_case(&cfg, args, &pool)?;
        let rate = state.env_steps as f64 / wall;
        let base = *baseline.get_or_insert(rate);
        let setup = match &args.config {
            Some(path) => json!({ "config": path }),
            None => json!({ "hidden": cfg.algo.ppo.actor_hidden, "num_steps": args.num_steps,
                "epochs": args.epochs, "minibatches": args.minibatches }),
        };
        let mut line = json!({
            "bench": "train", "task": cfg.env.id, "algo": cfg.algo.name, "envs": cfg.train.num_envs,
            "threads": threads, "matmul_threads": matmul_threads, "seconds": wall, "env_steps": state.env_steps,
            "updates": state.updates, "env_steps_per_s": rate, "ratio_vs_one_thread_products": rate / base,
            "share_env": times.env_s / wall, "share_act": times.act_s / wall, "share_update": times.update_s / wall,
            "profile": if cfg!(debug_assertions) { "debug" } else { "release" },
        });
        if let (Some(line), Some(setup)) = (line.as_object_mut(), setup.as_object()) {
            line.extend(setup.clone());
        }
        use std::io::Write;
        writeln!(std::io::stdout().lock(), "{line}")?;
    }
    ltc_algos::nn::dense::set_matmul_threads(1);
    Ok(())
}
