//! `ltc-bench bench <WHAT>`: benchmarks printing one JSON line per case. Peers (Stable-Baselines3, PyTorch,
//! MuJoCo) run in the same invocation when asked, so ratios compare numbers measured side by side.

use std::path::PathBuf;
use std::process::Command;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use serde_json::json;

use crate::config;
use crate::run::make_vec_env;

/// Arguments of `ltc-bench bench ppo-pendulum` (and `sac-`, `ddpg-`, `trpo-pendulum`).
#[derive(Debug, clap::Args)]
pub struct PendulumBenchArgs {
    /// The experiment file whose settings are timed (default: `configs/pendulum_<algo>.toml`).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Environment steps to train for (default: the peer script's, 50,000 for PPO and TRPO, 10,000 for SAC and
    /// DDPG).
    #[arg(long)]
    pub steps: Option<u64>,
    /// Also run Stable-Baselines3 (`shared/peers/sb3_pendulum.py`) with this Python (the peers' venv).
    #[arg(long)]
    pub peer_python: Option<PathBuf>,
    /// Override a key of `--config` (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
}

/// The algorithms `ltc-bench bench <algo>-pendulum` times.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PendulumAlgo {
    /// PPO (`sb3_pendulum.py ppo` or `ppo_256`).
    Ppo,
    /// SAC.
    Sac,
    /// DDPG.
    Ddpg,
    /// TRPO (sb3-contrib).
    Trpo,
}

impl PendulumAlgo {
    fn name(self) -> &'static str {
        match self {
            Self::Ppo => "ppo",
            Self::Sac => "sac",
            Self::Ddpg => "ddpg",
            Self::Trpo => "trpo",
        }
    }

    /// The peer script's default step count.
    fn default_steps(self) -> u64 {
        match self {
            Self::Ppo | Self::Trpo => 50_000,
            Self::Sac | Self::Ddpg => 10_000,
        }
    }

    /// Settings that make our run do the work the peer's defaults do: SB3's DDPG starts learning after 100 steps
    /// (rl-zoo's Pendulum config, which `pendulum_ddpg.toml` follows, after 10,000), so a timed DDPG run starts
    /// at 100 too.
    fn peer_matching_sets(self) -> &'static [&'static str] {
        match self {
            Self::Ddpg => &["algo.ddpg.learning_starts=100"],
            _ => &[],
        }
    }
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

/// `ltc-bench bench <algo>-pendulum`: training throughput on Pendulum-v1 (env steps/s, acting and updates
/// included), optionally beside Stable-Baselines3 in the same invocation.
pub fn pendulum(args: &PendulumBenchArgs, algo: PendulumAlgo) -> Result<()> {
    let name = algo.name();
    let bench = format!("{name}-pendulum");
    let config = args
        .config
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("configs/pendulum_{name}.toml")));
    let steps = args.steps.unwrap_or_else(|| algo.default_steps());
    let mut sets: Vec<String> = algo
        .peer_matching_sets()
        .iter()
        .map(|s| (*s).to_owned())
        .collect();
    sets.extend(args.sets.iter().cloned());
    sets.push(format!("train.total_env_steps={steps}"));
    let cfg = config::load(&config, &sets)?;
    if cfg.algo.name != name {
        return Err(config::InputError::new(
            "algo.name",
            format!(
                "{}: `{}`; `bench {bench}` times `{name}`",
                config.display(),
                cfg.algo.name
            ),
        )
        .into());
    }
    let mut env = make_vec_env(&cfg, 0, cfg.train.num_envs)?;
    let mut agent = ltc_algos::build_agent(&cfg.algo, env.spec(), env.num_envs(), 0)?;
    let mut rec = ltc_core::MemoryRecorder::default();
    let mut eval_env = make_vec_env(&cfg, 0, 1)?;
    let settings = ltc_algos::RunSettings {
        total_env_steps: steps,
        eval_every_steps: 0,
        checkpoint_every_steps: 0,
        log_every_steps: u64::MAX,
        eval_episodes: 1,
        eval_deterministic: true,
        reset_at_checkpoints: false,
        keep_checkpoints: 1,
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
    let ours = steps as f64 / wall;
    emit(
        &json!({"bench": bench, "system": "ltc", "config": config, "steps": steps,
        "num_envs": cfg.train.num_envs, "threads": cfg.train.threads, "wall_s": wall, "env_steps_per_s": ours}),
    )?;
    if let Some(py) = &args.peer_python {
        let variant = match algo {
            PendulumAlgo::Ppo if cfg.algo.ppo.actor_hidden != [64, 64] => "ppo_256",
            _ => name,
        };
        let mut p = peer(
            py,
            "sb3_pendulum.py",
            &[variant, "--steps", &steps.to_string()],
        )?;
        let theirs = p["env_steps_per_s"].as_f64().unwrap_or(f64::NAN);
        p["bench"] = json!(bench);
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
