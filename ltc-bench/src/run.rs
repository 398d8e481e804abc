//! `ltc-bench run`: one training run per seed, each in `<out>/<experiment>/seed_<seed>/` with the resolved config,
//! `metrics.csv`, `manifest.json`, `learning_curve.png`, a checkpoint to resume from (`checkpoint/`, git-ignored) and
//! the final policy (`policy/`: weights and observation normaliser, what `ltc-bench eval <RUN_DIR>` loads).

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use ltc_algos::{RunHooks, RunSettings, RunState, build_agent, resume_from, train};
use ltc_core::{CsvRecorder, VecEnv, write_atomic};

use crate::config::{self, ExperimentConfig, InputError};
use crate::{manifest, plot};

/// Arguments of `ltc-bench run`.
#[derive(Debug, clap::Args)]
pub struct RunArgs {
    /// The experiment file (TOML).
    pub config: PathBuf,
    /// Results folder.
    #[arg(long, default_value = "results")]
    pub out: PathBuf,
    /// Run only this seed (instead of `experiment.seeds`).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Override a key before validation, e.g. `--set algo.ppo.clip_eps=0.1` (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
}

/// The folder of a run that holds its final policy.
pub const POLICY_DIR: &str = "policy";

/// Builds `count` environments from the config.
pub fn make_vec_env(cfg: &ExperimentConfig, count: usize) -> Result<VecEnv> {
    let envs = (0..count)
        .map(|i| {
            cfg.env
                .build(i, count)
                .map_err(|e| InputError::new("config", e.to_string()))
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok(VecEnv::new(envs, cfg.train.threads > 1)?)
}

fn progress_bar(total: u64, seed: u64) -> ProgressBar {
    let pb = ProgressBar::new(total);
    if !std::io::stdout().is_terminal() {
        pb.set_draw_target(ProgressDrawTarget::hidden());
    }
    let style =
        ProgressStyle::with_template("seed {prefix} [{bar:30}] {pos}/{len} steps {msg} ({eta})")
            .unwrap_or_else(|_| ProgressStyle::default_bar());
    pb.set_style(style.progress_chars("=> "));
    pb.set_prefix(seed.to_string());
    pb
}

/// Trains one seed; returns the final manifest.
pub fn run_one(
    cfg: &ExperimentConfig,
    seed: u64,
    out: &Path,
    command: &str,
) -> Result<manifest::Manifest> {
    let dir = config::run_dir(out, cfg, seed);
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    let mut env = make_vec_env(cfg, cfg.train.num_envs)?;
    let mut eval_env = make_vec_env(cfg, cfg.eval.num_envs)?;
    let mut agent = build_agent(&cfg.algo, env.spec(), env.num_envs(), seed)
        .map_err(|e| InputError::new("config", e.to_string()))?;
    let ckpt = dir.join("checkpoint");
    let metrics = dir.join("metrics.csv");
    let resumed = if cfg.train.resume {
        resume_from(agent.as_mut(), &ckpt)?
    } else {
        None
    };
    if let Some(s) = &resumed
        && s.env_steps >= cfg.train.total_env_steps
        && s.final_eval.is_some()
        && let Some(m) = manifest::read(&dir.join("manifest.json"))
    {
        tracing::info!(dir = %dir.display(), "run already finished; nothing to do (remove its checkpoint/ to train it again)");
        return Ok(m);
    }
    write_atomic(
        &dir.join("config.resolved.toml"),
        config::to_toml(cfg).as_bytes(),
    )?;
    let (state, mut recorder) = match resumed {
        Some(state) => {
            tracing::info!(step = state.env_steps, dir = %dir.display(), "resuming from checkpoint");
            let rec = CsvRecorder::resume(&metrics, "step", state.env_steps as f64)?;
            (state, rec)
        }
        None => (RunState::default(), CsvRecorder::create(&metrics)),
    };
    let mut m = manifest::Manifest::start(seed, command.into(), cfg.train.threads, state.env_steps);
    manifest::write(&dir.join("manifest.json"), &m)?;
    let settings = RunSettings {
        total_env_steps: cfg.train.total_env_steps,
        eval_every_steps: cfg.train.eval_every_steps,
        checkpoint_every_steps: cfg.train.checkpoint_every_steps,
        log_every_steps: cfg.train.log_every_steps,
        eval_episodes: cfg.eval.episodes,
        eval_deterministic: cfg.eval.deterministic,
    };
    let pb = progress_bar(cfg.train.total_env_steps, seed);
    pb.set_position(state.env_steps);
    let mut on_progress = |p: &ltc_algos::Progress| {
        pb.set_position(p.env_steps);
        let r = p.return_mean.map_or("-".into(), |r| format!("{r:.1}"));
        pb.set_message(format!("return {r}, {:.0} steps/s", p.env_steps_per_s));
    };
    let t0 = Instant::now();
    let hooks = RunHooks {
        recorder: &mut recorder,
        checkpoint_dir: Some(ckpt),
        progress: &mut on_progress,
    };
    let outcome = train(
        agent.as_mut(),
        &mut env,
        &mut eval_env,
        &settings,
        seed,
        state,
        hooks,
    );
    pb.finish_and_clear();
    let eval = match outcome {
        Ok(o) => o.final_eval,
        Err(e) => {
            m.end_utc = manifest::now_utc();
            m.wall_s = t0.elapsed().as_secs_f64();
            m.error = Some(e.to_string());
            if let Err(w) = manifest::write(&dir.join("manifest.json"), &m) {
                tracing::warn!(error = %w, "could not record the failure in manifest.json");
            }
            return Err(e.into());
        }
    };
    agent.save_policy(&dir.join(POLICY_DIR))?;
    m.end_utc = manifest::now_utc();
    m.wall_s = t0.elapsed().as_secs_f64();
    m.env_steps = cfg.train.total_env_steps.max(m.env_steps);
    m.final_eval_return_mean = Some(eval.return_mean);
    m.final_eval_return_std = Some(eval.return_std);
    m.final_eval_success_rate = eval.success_rate;
    manifest::write(&dir.join("manifest.json"), &m)?;
    let series = plot::read_series(&metrics, &format!("seed {seed}"))?;
    plot::learning_curve(
        &[series],
        &format!("{} — seed {seed}", cfg.experiment.name),
        &dir.join("learning_curve.png"),
    )?;
    Ok(m)
}

/// `ltc-bench run`.
pub fn run(args: &RunArgs) -> Result<()> {
    let cfg = config::load(&args.config, &args.sets)?;
    let _ = rayon::ThreadPoolBuilder::new()
        .num_threads(cfg.train.threads)
        .build_global();
    ltc_algos::nn::dense::set_matmul_threads(cfg.train.threads);
    let seeds = args
        .seed
        .map_or_else(|| cfg.experiment.seeds.clone(), |s| vec![s]);
    let command = manifest::command_line(std::env::args());
    let exp_dir = args.out.join(&cfg.experiment.name);
    let mut lines = vec!["seed,final_eval_return_mean,final_eval_return_std,final_eval_success_rate,wall_s,git_revision".to_string()];
    for &seed in &seeds {
        let m = run_one(&cfg, seed, &args.out, &command)?;
        let f = |x: Option<f64>| x.map_or(String::new(), |v| format!("{v}"));
        lines.push(format!(
            "{seed},{},{},{},{:.1},{}",
            f(m.final_eval_return_mean),
            f(m.final_eval_return_std),
            f(m.final_eval_success_rate),
            m.wall_s,
            m.git_revision
        ));
        tracing::info!(seed, eval_return = ?m.final_eval_return_mean, wall_s = m.wall_s, "run finished");
    }
    write_atomic(
        &exp_dir.join("summary.csv"),
        (lines.join("\n") + "\n").as_bytes(),
    )?;
    let mut series = Vec::new();
    for &seed in &seeds {
        let p = config::run_dir(&args.out, &cfg, seed).join("metrics.csv");
        series.push(plot::read_series(&p, &format!("seed {seed}"))?);
    }
    plot::learning_curve(
        &series,
        &cfg.experiment.name,
        &exp_dir.join("learning_curve.png"),
    )?;
    let mut stdout = std::io::stdout().lock();
    use std::io::Write;
    for l in &lines {
        writeln!(stdout, "{l}")?;
    }
    Ok(())
}
