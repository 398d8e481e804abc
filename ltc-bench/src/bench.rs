//! `ltc-bench bench <WHAT>`: benchmarks printing one JSON line per case. Peers (Stable-Baselines3, PyTorch,
//! MuJoCo) run in the same invocation when asked, so ratios compare numbers measured side by side.

use std::path::PathBuf;
use std::process::Command;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use serde_json::json;

use crate::config;
use crate::run::make_vec_env;

/// Arguments of `ltc-bench bench ppo-pendulum`.
#[derive(Debug, clap::Args)]
pub struct PpoBenchArgs {
    /// The experiment file whose PPO settings are timed.
    #[arg(long, default_value = "configs/pendulum_ppo.toml")]
    pub config: PathBuf,
    /// Environment steps to train for.
    #[arg(long, default_value_t = 50_000)]
    pub steps: u64,
    /// Also run Stable-Baselines3 (`shared/peers/sb3_pendulum.py`) with this Python (the peers' venv).
    #[arg(long)]
    pub peer_python: Option<PathBuf>,
    /// Override a key of `--config` (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
}

/// Arguments of `ltc-bench bench nn`.
#[derive(Debug, clap::Args)]
pub struct NnBenchArgs {
    /// Layer sizes.
    #[arg(long, default_value = "424,256,256,128,52")]
    pub dims: String,
    /// Batch size.
    #[arg(long, default_value_t = 4096)]
    pub batch: usize,
    /// Worker threads for burn's CPU backend (the peer runs with the same number of torch threads).
    #[arg(long, default_value_t = 1)]
    pub threads: usize,
    /// Also run PyTorch (`shared/peers/torch_mlp.py`, one thread) with this Python (the peers' venv).
    #[arg(long)]
    pub peer_python: Option<PathBuf>,
    /// Time the LTC network instead (Linear → BatchNorm1d → ELU blocks, the penultimate L2 normalisation, a Linear
    /// output) on the dense engine only, beside `torch_mlp.py --ltc`.
    #[arg(long)]
    pub ltc: bool,
}

fn emit(v: &serde_json::Value) -> Result<()> {
    use std::io::Write;
    writeln!(std::io::stdout().lock(), "{v}")?;
    Ok(())
}

fn peer(python: &PathBuf, script: &str, args: &[&str]) -> Result<serde_json::Value> {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../../shared/peers")
        .join(script);
    let out = Command::new(python)
        .arg(&path)
        .args(args)
        .output()
        .with_context(|| format!("running {}", path.display()))?;
    if !out.status.success() {
        bail!(
            "{} failed: {}",
            path.display(),
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let text = String::from_utf8_lossy(&out.stdout);
    let line = text
        .lines()
        .rev()
        .find(|l| l.trim_start().starts_with('{'))
        .unwrap_or("{}");
    Ok(serde_json::from_str(line)?)
}

/// `ltc-bench bench ppo-pendulum`: PPO training throughput on Pendulum-v1.
pub fn ppo_pendulum(args: &PpoBenchArgs) -> Result<()> {
    let mut sets = args.sets.clone();
    sets.push(format!("train.total_env_steps={}", args.steps));
    let cfg = config::load(&args.config, &sets)?;
    let mut env = make_vec_env(&cfg, cfg.train.num_envs)?;
    let mut agent = ltc_algos::build_agent(&cfg.algo, env.spec(), env.num_envs(), 0)?;
    let mut rec = ltc_core::MemoryRecorder::default();
    let mut eval_env = make_vec_env(&cfg, 1)?;
    let settings = ltc_algos::RunSettings {
        total_env_steps: args.steps,
        eval_every_steps: 0,
        checkpoint_every_steps: 0,
        log_every_steps: u64::MAX,
        eval_episodes: 1,
        eval_deterministic: true,
    };
    let t = Instant::now();
    let hooks = ltc_algos::RunHooks {
        recorder: &mut rec,
        checkpoint_dir: None,
        progress: &mut |_| {},
    };
    ltc_algos::train(
        agent.as_mut(),
        &mut env,
        &mut eval_env,
        &settings,
        0,
        Default::default(),
        hooks,
    )?;
    let wall = t.elapsed().as_secs_f64();
    let ours = args.steps as f64 / wall;
    emit(
        &json!({"bench": "ppo-pendulum", "system": "ltc", "config": args.config, "steps": args.steps,
        "hidden": cfg.algo.ppo.actor_hidden, "num_envs": cfg.train.num_envs, "wall_s": wall, "env_steps_per_s": ours}),
    )?;
    if let Some(py) = &args.peer_python {
        let variant = if cfg.algo.ppo.actor_hidden == [64, 64] {
            "ppo"
        } else {
            "ppo_256"
        };
        let mut p = peer(
            py,
            "sb3_pendulum.py",
            &[variant, "--steps", &args.steps.to_string()],
        )?;
        let theirs = p["env_steps_per_s"].as_f64().unwrap_or(f64::NAN);
        p["bench"] = json!("ppo-pendulum");
        p["ratio_ltc_over_peer"] = json!(ours / theirs);
        emit(&p)?;
    }
    Ok(())
}

/// `ltc-bench bench nn`: one MLP update, forward + backward + Adam, with burn and with the dense engine.
pub fn nn(args: &NnBenchArgs) -> Result<()> {
    let dims: Vec<usize> = args
        .dims
        .split(',')
        .map(|d| d.trim().parse::<usize>())
        .collect::<Result<_, _>>()
        .map_err(|e| {
            config::InputError::new(
                "--dims",
                format!("`{}`: {e}; allowed: comma-separated sizes", args.dims),
            )
        })?;
    if dims.len() < 2 || args.batch == 0 {
        return Err(config::InputError::new(
            "--dims",
            "need at least two sizes and a positive batch",
        )
        .into());
    }
    if args.ltc {
        return nn_ltc(args, &dims);
    }
    let _ = rayon::ThreadPoolBuilder::new()
        .num_threads(args.threads.max(1))
        .build_global();
    let t = ltc_algos::nn::time_mlp(&dims, args.batch, 10);
    emit(
        &json!({"bench": "nn", "system": "ltc (burn 0.22 flex)", "dims": dims, "batch": args.batch,
        "threads": rayon::current_num_threads(), "train_step_ms": t.train_step_ms, "forward_ms": t.forward_ms}),
    )?;
    // The dense engine is single-threaded whatever `--threads` says (gemm runs with `Parallelism::None`).
    let dense = ltc_algos::nn::time_dense_mlp(&dims, args.batch, 10);
    emit(
        &json!({"bench": "nn", "system": "ltc (dense, gemm)", "dims": dims, "batch": args.batch,
        "threads": 1, "train_step_ms": dense.train_step_ms, "forward_ms": dense.forward_ms,
        "ratio_dense_over_burn": dense.train_step_ms / t.train_step_ms}),
    )?;
    if let Some(py) = &args.peer_python {
        let mut p = peer(
            py,
            "torch_mlp.py",
            &[
                "--threads",
                "1",
                "--dims",
                &args.dims,
                "--batch",
                &args.batch.to_string(),
            ],
        )?;
        let theirs = p["train_step_ms"].as_f64().unwrap_or(f64::NAN);
        p["bench"] = json!("nn");
        p["ratio_ltc_over_peer"] = json!(t.train_step_ms / theirs);
        p["ratio_dense_over_peer"] = json!(dense.train_step_ms / theirs);
        emit(&p)?;
    }
    Ok(())
}

/// `ltc-bench bench nn --ltc`: one update of the LTC network (training mode) on the dense engine, one thread.
fn nn_ltc(args: &NnBenchArgs, dims: &[usize]) -> Result<()> {
    let t = ltc_algos::nn::time_dense_ltc(dims, args.batch, 10);
    emit(
        &json!({"bench": "nn", "system": "ltc (dense, gemm)", "network": "ltc", "dims": dims,
        "batch": args.batch, "threads": 1, "train_step_ms": t.train_step_ms, "forward_ms": t.forward_ms}),
    )?;
    if let Some(py) = &args.peer_python {
        let batch = args.batch.to_string();
        let peer_args = [
            "--threads",
            "1",
            "--dims",
            &args.dims,
            "--batch",
            &batch,
            "--ltc",
        ];
        let mut p = peer(py, "torch_mlp.py", &peer_args)?;
        let theirs = p["train_step_ms"].as_f64().unwrap_or(f64::NAN);
        p["bench"] = json!("nn");
        p["ratio_dense_over_peer"] = json!(t.train_step_ms / theirs);
        emit(&p)?;
    }
    Ok(())
}
