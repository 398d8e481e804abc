//! `ltc-bench run`: one training run per seed, each in `<out>/<experiment>/seed_<seed>/` with the resolved config,
//! `metrics.csv`, `manifest.json`, `learning_curve.png`, a checkpoint to resume from (`checkpoint/`, git-ignored) and
//! the final policy (`policy/`: weights and observation normaliser, what `ltc-bench eval <RUN_DIR>` loads) and, for
//! the catch tasks, `eval.csv` (the `[protocol]` evaluation; a finished run that lacks rows gets them when the
//! command is run again).

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use ltc_algos::{
    RunHooks, RunSettings, RunState, build_agent, recover_checkpoint, resume_from, train,
};
use ltc_core::{CsvRecorder, VecEnv, write_atomic};

use crate::config::{self, ExperimentConfig, InputError};
use crate::{manifest, plot, protocol};

/// Arguments of `ltc-bench run`.
#[derive(Debug, clap::Args)]
pub struct RunArgs {
    /// The experiment file (TOML).
    pub config: PathBuf,
    /// Results folder (`runs/` is git-ignored; committed results are made with `--out results`).
    #[arg(long, default_value = "runs")]
    pub out: PathBuf,
    /// Run only this seed (instead of `experiment.seeds`).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Override a key before validation, e.g. `--set algo.ppo.clip_eps=0.1` (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
    /// Continue from each run's checkpoint (the same as `--set train.resume=true`, the default).
    #[arg(long)]
    pub resume: bool,
    /// Allow resuming a run whose checkpoint was written under a different `train.total_env_steps` (any other
    /// changed key is still refused).
    #[arg(long)]
    pub allow_budget_change: bool,
    /// Grid files: run only cell K (`--list-cells` shows them; a Slurm array task's `$SLURM_ARRAY_TASK_ID`).
    #[arg(long, value_name = "K")]
    pub cell: Option<usize>,
    /// Grid files: run the cells in N processes at once (each uses its config's `train.threads`).
    #[arg(long, value_name = "N", default_value_t = 1)]
    pub jobs: usize,
    /// Grid files: the budget scale, a key of `[grid.scales]` (default `grid.scale`; `""`: the variants' own).
    #[arg(long)]
    pub scale: Option<String>,
    /// Grid files: print the cells (index, task, variant, seed, folder) and exit.
    #[arg(long)]
    pub list_cells: bool,
}

impl RunArgs {
    /// The `--set` list with `--resume` folded in.
    pub fn all_sets(&self) -> Vec<String> {
        let mut s = self.sets.clone();
        if self.resume {
            s.push("train.resume=true".into());
        }
        s
    }
}

/// What `run_one` needs besides the config.
pub struct RunOptions<'a> {
    /// The command line, for the manifest.
    pub command: &'a str,
    /// `--allow-budget-change`.
    pub allow_budget_change: bool,
}

/// Refuses to resume (or report as finished) `dir`'s run under a config that differs from the one it was written
/// with (`config.resolved.toml`, a key added since at its legacy value: [`config::LEGACY_VALUES`]), listing the
/// keys; `train.total_env_steps` may differ with `allow_budget`.
fn check_same_config(dir: &Path, cfg: &ExperimentConfig, allow_budget: bool) -> Result<()> {
    let p = dir.join(RESOLVED_CONFIG);
    let Ok(text) = std::fs::read_to_string(&p) else {
        return Ok(());
    };
    let old = config::parse_resolved(&text).map_err(|e| {
        InputError::new(
            p.display().to_string(),
            format!("cannot compare it with the config to resume under: {e}"),
        )
    })?;
    let allowed: &[&str] = if allow_budget {
        &["train.total_env_steps"]
    } else {
        &[]
    };
    let changed = config::changed_keys(&old, cfg, allowed);
    if changed.is_empty() {
        return Ok(());
    }
    Err(InputError::new(
        p.display().to_string(),
        format!(
            "the run in {} was written under a different config; changed keys: {}. Resume with the \
             config that made it, start afresh with --set train.resume=false (its metrics.csv is rewritten), \
             or pass --allow-budget-change if only train.total_env_steps differs",
            dir.display(),
            changed.join("; ")
        ),
    )
    .into())
}

/// The task constants `cfg` resolves to, as the manifest records them.
fn task_constants(cfg: &ExperimentConfig) -> Option<std::collections::BTreeMap<String, String>> {
    cfg.env
        .task_constants()
        .map(|c| c.into_iter().map(|(k, v)| (k.to_owned(), v)).collect())
}

/// The task constants recorded in `old` (a run's manifest) that differ from the ones `cfg` resolves to under this
/// binary (empty when the manifest has no record).
fn changed_constants(old: &manifest::Manifest, cfg: &ExperimentConfig) -> Vec<String> {
    manifest::constant_changes(old.task_constants.as_ref(), task_constants(cfg).as_ref())
}

/// A finished run's config (`<dir>/config.resolved.toml` with `sets` applied, `config::load_resolved`), for
/// `eval` and `replay`. Warns (it does not refuse) when the run trained under task constants other than the ones
/// this binary resolves: the episodes, rewards and success flags are this binary's.
pub fn load_run_config(dir: &Path, sets: &[String]) -> Result<ExperimentConfig> {
    let cfg = config::load_resolved(&dir.join(RESOLVED_CONFIG), sets)?;
    let changes = manifest::read(&dir.join("manifest.json"))
        .map_or_else(Vec::new, |old| changed_constants(&old, &cfg));
    if !changes.is_empty() {
        tracing::warn!(
            dir = %dir.display(),
            changes = %changes.join("; "),
            "this run trained under other task constants than this binary resolves; it is evaluated under this \
             binary's"
        );
    }
    Ok(cfg)
}

/// Refuses to resume `dir`'s checkpoint when the catch task's resolved constants recorded in its manifest differ
/// from the ones `cfg` resolves to under this binary (a constant the config leaves unset changed between builds),
/// naming each. A manifest without the record (written before it existed) is not checked.
fn check_same_constants(dir: &Path, cfg: &ExperimentConfig) -> Result<()> {
    let p = dir.join("manifest.json");
    let Some(old) = manifest::read(&p) else {
        return Ok(());
    };
    let changes = changed_constants(&old, cfg);
    if changes.is_empty() {
        return Ok(());
    }
    Err(InputError::new(
        p.display().to_string(),
        format!(
            "the run in {} was written under other task constants than this binary resolves: {}. Resume \
             it with a binary of the revision that wrote it ({}), or start afresh with --set train.resume=false",
            dir.display(),
            changes.join("; "),
            old.git_revision
        ),
    )
    .into())
}

/// Compares the build and machine of `dir`'s manifest with this process's ([`manifest::bit_changes`]). With
/// `experiment.deterministic` a difference refuses the resume (exit 2): the continuation could not be bit-identical.
/// Without it the run continues with a warning naming the difference.
fn check_same_bits(dir: &Path, cfg: &ExperimentConfig) -> Result<()> {
    let p = dir.join("manifest.json");
    let Some(old) = manifest::read(&p) else {
        return Ok(());
    };
    let changes = manifest::bit_changes(
        (&old.build, &old.host),
        (
            &manifest::BuildInfo::embedded(),
            &manifest::HostInfo::detect(),
        ),
    );
    if changes.is_empty() {
        return Ok(());
    }
    if cfg.experiment.deterministic {
        return Err(InputError::new(
            p.display().to_string(),
            format!(
                "experiment.deterministic = true, but the checkpoint in {} was written by a different build or \
                 machine: {}. Resume it where it was written (with the same cargo features), or set \
                 experiment.deterministic = false to continue without bit-identity",
                dir.display(),
                changes.join("; ")
            ),
        )
        .into());
    }
    tracing::warn!(
        dir = %dir.display(),
        changes = %changes.join("; "),
        "resuming on a different build or machine: the continuation is not bit-identical to an uninterrupted run"
    );
    Ok(())
}

/// The run's latest checkpoint, inside its folder (`ltc-bench eval --checkpoint` evaluates it).
pub const CHECKPOINT_DIR: &str = "checkpoint";
/// The folder of a run that holds its final policy.
pub const POLICY_DIR: &str = "policy";
/// The file of a run folder that holds the config it ran with, every default filled in.
pub const RESOLVED_CONFIG: &str = "config.resolved.toml";

/// Builds `count` environments from the config for the run seeded with `run_seed` (a catch env's per-env object
/// mass derives from it, `env.objects.randomization.mass_distribution`).
pub fn make_vec_env(cfg: &ExperimentConfig, run_seed: u64, count: usize) -> Result<VecEnv> {
    let envs = (0..count)
        .map(|i| {
            cfg.env
                .build(run_seed, i, count)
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
    opts: &RunOptions<'_>,
) -> Result<manifest::Manifest> {
    let dir = config::run_dir(out, cfg, seed);
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    let ckpt = dir.join(CHECKPOINT_DIR);
    check_resumable(&dir, &ckpt, cfg, opts.allow_budget_change)?;
    let mut env = make_vec_env(cfg, seed, cfg.train.num_envs)?;
    let mut eval_env = make_vec_env(cfg, seed, cfg.eval.num_envs)?;
    let mut agent = build_agent(&cfg.algo, env.spec(), env.num_envs(), seed)
        .map_err(|e| InputError::new("config", e.to_string()))?;
    let resumed = if cfg.train.resume {
        resume_from(agent.as_mut(), &ckpt)?
    } else {
        None
    };
    let finished = match &resumed {
        Some(s) => s.env_steps >= cfg.train.total_env_steps && s.final_eval.is_some(),
        None => {
            cfg.train.resume && finished_without_checkpoint(&dir, cfg, opts.allow_budget_change)?
        }
    };
    if finished && let Some(m) = manifest::read(&dir.join("manifest.json")) {
        tracing::info!(dir = %dir.display(), "run already finished (train.resume=false trains it again)");
        complete_finished(cfg, agent.as_mut(), &dir, seed)?;
        return Ok(m);
    }
    if let Some(s) = &resumed
        && s.final_eval.is_some()
    {
        set_aside_final_products(&dir, s.env_steps)?;
    }
    write_atomic(&dir.join(RESOLVED_CONFIG), config::to_toml(cfg).as_bytes())?;
    let (state, mut recorder) = open_metrics(&dir, resumed)?;
    let mut m = manifest::Manifest::start(
        seed,
        opts.command.into(),
        cfg.train.threads,
        state.env_steps,
    );
    m.task_constants = task_constants(cfg);
    manifest::write(&dir.join("manifest.json"), &m)?;
    let settings = run_settings(cfg);
    let pb = progress_bar(cfg.train.total_env_steps, seed);
    pb.set_position(state.env_steps);
    let mut on_progress = show_progress(&pb);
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
    m.end_utc = manifest::now_utc();
    m.wall_s = t0.elapsed().as_secs_f64();
    let eval = match outcome {
        Ok(o) => o.final_eval,
        Err(e) => {
            m.error = Some(e.to_string());
            if let Err(w) = manifest::write(&dir.join("manifest.json"), &m) {
                tracing::warn!(error = %w, "could not record the failure in manifest.json");
            }
            return Err(e.into());
        }
    };
    m.env_steps = cfg.train.total_env_steps.max(m.env_steps);
    m.final_eval_return_mean = Some(eval.return_mean);
    m.final_eval_return_std = Some(eval.return_std);
    m.final_eval_success_rate = eval.success_rate;
    write_final_products(cfg, agent.as_mut(), &dir, seed, &m)?;
    Ok(m)
}

/// After training: the policy, the manifest with the final evaluation, the protocol's `eval.csv`, the replay and
/// the learning curve.
fn write_final_products(
    cfg: &ExperimentConfig,
    agent: &mut dyn ltc_core::Agent,
    dir: &Path,
    seed: u64,
    m: &manifest::Manifest,
) -> Result<()> {
    agent.save_policy(&dir.join(POLICY_DIR))?;
    manifest::write(&dir.join("manifest.json"), m)?;
    if protocol::applies(cfg) && cfg.protocol.enabled {
        protocol::run(cfg, &protocol::cells(cfg), agent, seed, dir)?;
    }
    write_replay(cfg, dir, seed)?;
    let series = plot::read_series(&dir.join("metrics.csv"), &format!("seed {seed}"))?;
    plot::learning_curve(
        &[series],
        &format!("{} — seed {seed}", cfg.experiment.name),
        &dir.join("learning_curve.png"),
    )
}

/// With `train.resume`: completes an interrupted checkpoint write and refuses a checkpoint made under another
/// config, other task constants or another numeric build.
fn check_resumable(
    dir: &Path,
    ckpt: &Path,
    cfg: &ExperimentConfig,
    allow_budget: bool,
) -> Result<()> {
    if cfg.train.resume {
        recover_checkpoint(ckpt)?;
        if ckpt.is_dir() {
            check_same_config(dir, cfg, allow_budget)?;
            check_same_constants(dir, cfg)?;
            check_same_bits(dir, cfg)?;
        }
    }
    Ok(())
}

/// The state to start from and `metrics.csv`'s recorder: truncated after the checkpoint's step when resuming.
fn open_metrics(dir: &Path, resumed: Option<RunState>) -> Result<(RunState, CsvRecorder)> {
    let metrics = dir.join("metrics.csv");
    Ok(match resumed {
        Some(state) => {
            tracing::info!(step = state.env_steps, dir = %dir.display(), "resuming from checkpoint");
            let rec = CsvRecorder::resume(&metrics, "step", state.env_steps as f64)?;
            (state, rec)
        }
        None => (RunState::default(), CsvRecorder::create(&metrics)),
    })
}

/// The progress bar's update for each runner report.
fn show_progress(pb: &ProgressBar) -> impl FnMut(&ltc_algos::Progress) + '_ {
    move |p| {
        pb.set_position(p.env_steps);
        let r = p.return_mean.map_or("-".into(), |r| format!("{r:.1}"));
        pb.set_message(format!("return {r}, {:.0} steps/s", p.env_steps_per_s));
    }
}

/// The runner's settings from the config's `[train]` and `[eval]` tables.
fn run_settings(cfg: &ExperimentConfig) -> RunSettings {
    RunSettings {
        total_env_steps: cfg.train.total_env_steps,
        eval_every_steps: cfg.train.eval_every_steps,
        checkpoint_every_steps: cfg.train.checkpoint_every_steps,
        log_every_steps: cfg.train.log_every_steps,
        eval_episodes: cfg.eval.episodes,
        eval_deterministic: cfg.eval.deterministic,
        reset_at_checkpoints: cfg.experiment.deterministic,
        keep_checkpoints: cfg.train.keep_checkpoints,
    }
}

/// A finished run run again: evaluates the protocol rows its `eval.csv` lacks and writes a missing replay.
fn complete_finished(
    cfg: &ExperimentConfig,
    agent: &mut dyn ltc_core::Agent,
    dir: &Path,
    seed: u64,
) -> Result<()> {
    if protocol::applies(cfg) && cfg.protocol.enabled {
        let cells = protocol::missing(cfg, dir)?;
        if !cells.is_empty() {
            tracing::info!(
                cells = cells.len(),
                "evaluating the protocol rows eval.csv lacks"
            );
            agent
                .load_policy(&dir.join(POLICY_DIR))
                .with_context(|| format!("loading {}", dir.join(POLICY_DIR).display()))?;
            protocol::run(cfg, &cells, agent, seed, dir)?;
        }
    }
    write_replay(cfg, dir, seed)
}

/// Whether `dir` holds a finished run without its `checkpoint/` (a committed run folder keeps `policy/` and drops
/// the checkpoint): its manifest has the final evaluation and `policy/` is there. Such a run is reported, never
/// trained again over its files; it is checked against `cfg` as a resume is, and a budget past the one it finished
/// cannot be reached without the checkpoint, which is an input error.
fn finished_without_checkpoint(
    dir: &Path,
    cfg: &ExperimentConfig,
    allow_budget: bool,
) -> Result<bool> {
    let Some(m) = manifest::read(&dir.join("manifest.json")) else {
        return Ok(false);
    };
    if m.final_eval_return_mean.is_none() || !dir.join(POLICY_DIR).is_dir() {
        return Ok(false);
    }
    check_same_config(dir, cfg, allow_budget)?;
    check_same_constants(dir, cfg)?;
    if m.env_steps < cfg.train.total_env_steps {
        return Err(InputError::new(
            "train.total_env_steps",
            format!(
                "{} holds a run finished at {} env steps without its checkpoint/, so it cannot continue to {}: \
                 restore the checkpoint, or train afresh in another --out (or with --set train.resume=false, which \
                 rewrites its files)",
                dir.display(),
                m.env_steps,
                cfg.train.total_env_steps
            ),
        )
        .into());
    }
    Ok(true)
}

/// A finished run continued under a larger budget (`--allow-budget-change`): its `eval.csv` and `replay.gif` show
/// the old final policy, so they are renamed to `eval.<steps>.csv` and `replay.<steps>.gif` (`steps` where it
/// finished) and made anew for the new final policy, instead of standing beside it as if they were its own.
fn set_aside_final_products(dir: &Path, steps: u64) -> Result<()> {
    for name in [protocol::EVAL_CSV, crate::replay::RUN_GIF] {
        let from = dir.join(name);
        if from.is_file()
            && let Some((stem, ext)) = name.rsplit_once('.')
        {
            let to = dir.join(format!("{stem}.{steps}.{ext}"));
            std::fs::rename(&from, &to)
                .with_context(|| format!("renaming {} to {}", from.display(), to.display()))?;
            tracing::info!(from = %from.display(), to = %to.display(),
                "the finished run continues: its final products are kept under their step");
        }
    }
    Ok(())
}

/// `protocol.replay`: the run's `replay.gif`, unless it is there already.
fn write_replay(cfg: &ExperimentConfig, dir: &Path, seed: u64) -> Result<()> {
    if cfg.protocol.replay && protocol::applies(cfg) && !dir.join(crate::replay::RUN_GIF).is_file()
    {
        let gif = crate::replay::write_run_gif(dir, seed)?;
        tracing::info!(gif = %gif.display(), "replay written");
    }
    Ok(())
}

/// `ltc-bench run`: a grid file runs its cells (`crate::grid_run`), an experiment file its seeds.
pub fn run(args: &RunArgs) -> Result<()> {
    if crate::grid::is_grid(&args.config) {
        return crate::grid_run::run(args);
    }
    for (flag, given) in [
        ("--cell", args.cell.is_some()),
        ("--jobs", args.jobs != 1),
        ("--scale", args.scale.is_some()),
        ("--list-cells", args.list_cells),
    ] {
        if given {
            return Err(InputError::new(
                flag,
                format!(
                    "{} is not a grid file (no [grid] table); {flag} applies to grid files only",
                    args.config.display()
                ),
            )
            .into());
        }
    }
    let cfg = config::load(&args.config, &args.all_sets())?;
    set_threads(cfg.train.threads);
    let seeds = args
        .seed
        .map_or_else(|| cfg.experiment.seeds.clone(), |s| vec![s]);
    let command = manifest::command_line(std::env::args());
    let opts = RunOptions {
        command: &command,
        allow_budget_change: args.allow_budget_change,
    };
    let exp_dir = args.out.join(&cfg.experiment.name);
    for &seed in &seeds {
        let m = run_one(&cfg, seed, &args.out, &opts)?;
        tracing::info!(seed, eval_return = ?m.final_eval_return_mean, wall_s = m.wall_s, "run finished");
    }
    let rows = crate::summary::write(&exp_dir)?;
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
    print_rows(&rows)
}

/// Sizes the global rayon pool and the update's products for `threads` (the first call wins for the pool).
pub fn set_threads(threads: usize) {
    let _ = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build_global();
    ltc_algos::nn::dense::set_matmul_threads(threads);
}

/// Prints summary rows: run, final evaluation return and success, wall time, revision.
pub fn print_rows(rows: &[crate::summary::RunRow]) -> Result<()> {
    use std::io::Write;
    let mut stdout = std::io::stdout().lock();
    writeln!(
        stdout,
        "run,status,env_steps,final_eval_return_mean,final_eval_success_rate,wall_s,git_revision"
    )?;
    let f = |x: Option<f64>| x.map_or(String::new(), |v| format!("{v}"));
    for r in rows {
        writeln!(
            stdout,
            "{},{},{},{},{},{:.1},{}",
            r.run,
            r.status,
            r.env_steps,
            f(r.final_eval_return_mean),
            f(r.final_eval_success_rate),
            r.wall_s,
            r.git_revision
        )?;
    }
    Ok(())
}
