//! `ltc-bench eval`: evaluates a finished run's policy (`<RUN_DIR>/policy/`; with `--checkpoint` its latest
//! checkpoint, for a stopped run) on the env rebuilt from its `config.resolved.toml`, or a reference policy
//! (`--policy zero|random --task T`, the floors of every learning curve), deterministically, and prints one JSON
//! line.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use clap::{Args, ValueEnum};
use ltc_algos::{EvalResult, build_agent, evaluate_episodes, summarize};
use ltc_core::{
    ActMode, Agent, CoreError, CoreResult, EnvSpec, EpisodeRecord, SeedStream, Transition,
    UpdateStats, rng_for, write_atomic,
};
use ltc_envs::objects::SplitSelection;
use rand::RngExt;
use serde_json::json;

use crate::action_stats::{self, ActionTally};
use crate::config::{ExperimentConfig, InputError};
use crate::protocol;
use crate::run::{CHECKPOINT_DIR, POLICY_DIR, RESOLVED_CONFIG, make_vec_env};

/// A reference policy.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum PolicyKind {
    /// Every action value 0.
    Zero,
    /// Uniform in the action bounds.
    Random,
}

/// Which objects to evaluate on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum SplitArg {
    /// The training objects.
    Train,
    /// The held-out objects.
    Test,
}

/// `ltc-bench eval <RUN_DIR> | --policy zero|random --task T`.
#[derive(Debug, Args)]
pub struct EvalArgs {
    /// A finished run's folder (holding `config.resolved.toml` and `policy/`).
    #[arg(required_unless_present = "policy", conflicts_with_all = ["policy", "task"])]
    pub run_dir: Option<PathBuf>,
    /// Evaluate a reference policy instead of a run.
    #[arg(long, value_enum, requires = "task")]
    pub policy: Option<PolicyKind>,
    /// The task (env id) of a reference policy; `ltc-bench list` shows the allowed values.
    #[arg(long, requires = "policy")]
    pub task: Option<String>,
    /// Episodes in total (split over the envs, each env a fixed number; default 20); with `--protocol`, episodes
    /// per object (default: the run's `protocol.episodes_per_object`).
    #[arg(long)]
    pub episodes: Option<usize>,
    /// Run the paper's evaluation protocol (the run's `[protocol]`: META and each object alone on every split)
    /// and merge its rows into `<RUN_DIR>/eval.csv`.
    #[arg(long, requires = "run_dir", conflicts_with_all = ["object", "envs"])]
    pub protocol: bool,
    /// Evaluate the policy of the run's latest checkpoint (`<RUN_DIR>/checkpoint/`) instead of its final
    /// `policy/`: an unfinished or stopped run at its checkpoint's step.
    #[arg(long, requires = "run_dir", conflicts_with = "protocol")]
    pub checkpoint: bool,
    /// With `--protocol`: also evaluate META with the observation disturbance (`env.objects.disturbance`).
    #[arg(long, requires = "protocol")]
    pub disturbance: bool,
    /// Evaluate on this object split (catch tasks; overrides `env.objects.split`).
    #[arg(long, value_enum)]
    pub split: Option<SplitArg>,
    /// Evaluate on this object alone (catch tasks; overrides `env.objects.only`).
    #[arg(long)]
    pub object: Option<String>,
    /// Parallel evaluation envs (default: the run's `eval.num_envs`, at most `--episodes`).
    #[arg(long)]
    pub envs: Option<usize>,
    /// Seed of the evaluation episodes (and of the random policy).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Also write every episode as a CSV row to this file: env, object, return, length, whether a reset rule
    /// ended it, then the scalars of its last step (the catch tasks: goal distance, reset cause, flight steps,
    /// contacts, the success flags).
    #[arg(long, conflicts_with = "protocol")]
    pub episodes_csv: Option<PathBuf>,
    /// Also tally the policy's actions before the env's clip, per action group (the catch tasks: each hand's base
    /// force, base torque and joint targets; hand 0 throws), over every control step of the evaluation, and add
    /// them to the JSON line as `actions`: mean, mean magnitude and the fraction outside the action bounds.
    #[arg(long, conflicts_with = "protocol")]
    pub action_stats: bool,
}

/// A policy that does not learn: zero or uniformly random actions.
struct Reference {
    kind: PolicyKind,
    obs_dim: usize,
    low: Vec<f32>,
    high: Vec<f32>,
    rng: SeedStream,
}

impl Agent for Reference {
    fn name(&self) -> &str {
        match self.kind {
            PolicyKind::Zero => "zero",
            PolicyKind::Random => "random",
        }
    }
    fn act(&mut self, obs: &[f32], _mode: ActMode) -> CoreResult<Vec<f32>> {
        let rows = obs.len() / self.obs_dim.max(1);
        let mut out = Vec::with_capacity(rows * self.low.len());
        for _ in 0..rows {
            for (&l, &h) in self.low.iter().zip(&self.high) {
                out.push(match self.kind {
                    PolicyKind::Zero => 0.0,
                    PolicyKind::Random => self.rng.random_range(l..=h),
                });
            }
        }
        Ok(out)
    }
    fn observe(&mut self, _: &Transition<'_>) -> CoreResult<()> {
        Ok(())
    }
    fn ready(&self) -> bool {
        false
    }
    fn update(&mut self) -> CoreResult<UpdateStats> {
        Err(CoreError::Agent("a reference policy does not learn".into()))
    }
    fn save(&self, _: &Path) -> CoreResult<()> {
        Err(CoreError::Agent(
            "a reference policy has nothing to save".into(),
        ))
    }
    fn load(&mut self, _: &Path) -> CoreResult<()> {
        Err(CoreError::Agent(
            "a reference policy has nothing to load".into(),
        ))
    }
}

/// The run's resolved config with `--split` / `--object` applied.
fn run_config(dir: &Path, args: &EvalArgs) -> Result<ExperimentConfig> {
    if !dir.is_dir() {
        return Err(InputError::new(dir.display().to_string(), "no such run folder").into());
    }
    let mut sets = Vec::new();
    if let Some(s) = args.split {
        sets.push(format!("env.objects.split={:?}", split_name(s)));
    }
    if let Some(o) = &args.object {
        sets.push(format!("env.objects.only=[{o:?}]"));
    }
    crate::run::load_run_config(dir, &sets)
}

fn split_name(s: SplitArg) -> &'static str {
    match s {
        SplitArg::Train => "train",
        SplitArg::Test => "test",
    }
}

/// The default experiment on `task`, with `--split` / `--object` applied.
fn task_config(task: &str, args: &EvalArgs) -> Result<ExperimentConfig> {
    let mut cfg = ExperimentConfig::default();
    cfg.env.id = task.to_owned();
    if let Some(s) = args.split {
        cfg.env.objects.split = match s {
            SplitArg::Train => SplitSelection::Train,
            SplitArg::Test => SplitSelection::Test,
        };
    }
    if let Some(o) = &args.object {
        cfg.env.objects.only = vec![o.clone()];
    }
    cfg.env
        .validate()
        .map_err(|e| InputError::new("--task/--split/--object", e.to_string()))?;
    Ok(cfg)
}

/// The JSON line of an evaluation.
fn report(
    e: &EvalResult,
    args: &EvalArgs,
    cfg: &ExperimentConfig,
    envs: usize,
) -> serde_json::Value {
    let per_object: Vec<_> = e
        .per_variant
        .iter()
        .map(|v| {
            json!({"object": v.variant, "episodes": v.episodes, "success_rate": v.success_rate,
                "return_mean": v.return_mean, "goal_dist_mean": v.goal_dist_mean})
        })
        .collect();
    let finite = |x: f64| x.is_finite().then_some(x);
    let policy = match (&args.run_dir, args.policy) {
        (Some(d), _) => d.join(policy_folder(args)).display().to_string(),
        (None, Some(k)) => format!("{k:?}").to_lowercase(),
        (None, None) => String::new(),
    };
    json!({
        "policy": policy, "task": cfg.env.id, "split": args.split.map(split_name), "object": args.object,
        "episodes": e.returns.len(), "envs": envs, "seed": args.seed, "deterministic": true,
        "success_rate": e.success_return_rate.or(e.success_rate),
        "success_distance_rate": e.success_distance_rate,
        "success_caught_rate": e.success_caught_rate,
        "return_mean": finite(e.return_mean), "return_std": finite(e.return_std),
        "goal_dist_mean": e.goal_dist_mean, "episode_length_mean": finite(e.episode_length_mean),
        "reset_causes": e.reset_causes, "per_object": per_object,
    })
}

/// `ltc-bench eval`.
pub fn run_eval(args: &EvalArgs) -> Result<()> {
    if args.episodes == Some(0) {
        return Err(InputError::new("--episodes", "must be at least 1").into());
    }
    if args.protocol {
        return run_protocol(args);
    }
    let episodes = args.episodes.unwrap_or(20);
    let cfg = match (&args.run_dir, &args.task) {
        (Some(dir), _) => run_config(dir, args)?,
        (None, Some(task)) => task_config(task, args)?,
        (None, None) => {
            return Err(InputError::new("eval", "give RUN_DIR or --policy and --task").into());
        }
    };
    if cfg.env.id == "pendulum" && (args.split.is_some() || args.object.is_some()) {
        return Err(InputError::new(
            "--split/--object",
            "apply to the catch tasks only; this env is pendulum",
        )
        .into());
    }
    let _ = rayon::ThreadPoolBuilder::new()
        .num_threads(cfg.train.threads)
        .build_global();
    ltc_algos::nn::dense::set_matmul_threads(cfg.train.threads);
    let envs = args.envs.unwrap_or(cfg.eval.num_envs).clamp(1, episodes);
    let mut env = make_vec_env(&cfg, args.seed, envs)?;
    let mut agent: Box<dyn Agent> = match &args.run_dir {
        Some(dir) => load_agent_from(dir, policy_folder(args), &cfg, env.spec(), envs, args.seed)?,
        None => Box::new(Reference {
            kind: args.policy.unwrap_or(PolicyKind::Zero),
            obs_dim: env.spec().obs_dim,
            low: env.spec().act_low.clone(),
            high: env.spec().act_high.clone(),
            rng: rng_for(args.seed, "reference-policy", 0),
        }),
    };
    let spec = env.spec().clone();
    let mut run = |a: &mut dyn Agent| {
        evaluate_episodes(a, &mut env, episodes, ActMode::Deterministic, args.seed)
    };
    let (records, actions) = if args.action_stats {
        let mut tally = ActionTally::new(agent.as_mut(), &spec);
        let records = run(&mut tally)?;
        (records, Some(tally.stats(&action_stats::groups(&spec))))
    } else {
        (run(agent.as_mut())?, None)
    };
    if let Some(path) = &args.episodes_csv {
        write_episodes(path, &records)?;
    }
    let e = summarize(&records)?;
    let mut line = report(&e, args, &cfg, envs);
    if let Some(a) = actions {
        line["actions"] = serde_json::to_value(a)?;
    }
    let line = serde_json::to_string(&line)?;
    use std::io::Write;
    writeln!(std::io::stdout().lock(), "{line}")?;
    Ok(())
}

/// Writes `records` to `path` as CSV (atomically): `env`, `object`, `return`, `length`, `terminated`, then the
/// last step's scalars by name (their names from the first episode; an episode without one of them is an error).
fn write_episodes(path: &Path, records: &[EpisodeRecord]) -> Result<()> {
    let names: Vec<&str> = records
        .first()
        .map(|r| r.scalars.iter().map(|s| s.0).collect())
        .unwrap_or_default();
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut header = vec!["env", "object", "return", "length", "terminated"];
    header.extend(&names);
    w.write_record(&header)?;
    for r in records {
        let mut row = vec![
            r.env_index.to_string(),
            r.variant.clone().unwrap_or_default(),
            r.episode_return.to_string(),
            r.length.to_string(),
            u8::from(r.terminated).to_string(),
        ];
        for n in &names {
            let v = r.scalar(n).ok_or_else(|| {
                CoreError::Shape(format!("episode of env {} has no scalar {n}", r.env_index))
            })?;
            row.push(v.to_string());
        }
        w.write_record(&row)?;
    }
    let bytes = w.into_inner().context("episodes CSV buffer")?;
    write_atomic(path, &bytes).with_context(|| format!("writing {}", path.display()))
}

/// The folder of the run that `eval` loads the policy from: `checkpoint/` with `--checkpoint`, else `policy/`.
fn policy_folder(args: &EvalArgs) -> &'static str {
    if args.checkpoint {
        CHECKPOINT_DIR
    } else {
        POLICY_DIR
    }
}

/// The run's trained agent (`cfg` its resolved config) with its final policy (`<dir>/policy/`) loaded, built for
/// `envs` parallel envs of `spec`. Used by `eval`, `replay` and `render --policy`.
pub fn load_run_agent(
    dir: &Path,
    cfg: &ExperimentConfig,
    spec: &EnvSpec,
    envs: usize,
    seed: u64,
) -> Result<Box<dyn Agent>> {
    load_agent_from(dir, POLICY_DIR, cfg, spec, envs, seed)
}

/// As [`load_run_agent`], from the run's policy or checkpoint folder `folder` (weights, normaliser; a checkpoint's
/// optimiser state is not read).
fn load_agent_from(
    dir: &Path,
    folder: &str,
    cfg: &ExperimentConfig,
    spec: &EnvSpec,
    envs: usize,
    seed: u64,
) -> Result<Box<dyn Agent>> {
    let mut a = build_agent(&cfg.algo, spec, envs, seed).map_err(|e| {
        InputError::new(
            dir.join(RESOLVED_CONFIG).display().to_string(),
            e.to_string(),
        )
    })?;
    let policy = dir.join(folder);
    if !policy.is_dir() {
        let why = if folder == CHECKPOINT_DIR {
            "no checkpoint folder (a run writes one every train.checkpoint_every_steps)"
        } else {
            "no policy folder (a run writes it when it finishes; --checkpoint evaluates the latest checkpoint)"
        };
        return Err(InputError::new(policy.display().to_string(), why).into());
    }
    a.load_policy(&policy)
        .with_context(|| format!("loading {}", policy.display()))?;
    Ok(a)
}

/// `ltc-bench eval RUN_DIR --protocol`: the `[protocol]` rows, merged into `eval.csv` and printed as JSON lines.
fn run_protocol(args: &EvalArgs) -> Result<()> {
    let dir = args.run_dir.as_deref().expect("clap requires RUN_DIR");
    let mut cfg = run_config(dir, args)?;
    if !protocol::applies(&cfg) {
        return Err(InputError::new(
            "--protocol",
            format!(
                "applies to the catch tasks only; this run's env is {}",
                cfg.env.id
            ),
        )
        .into());
    }
    if let Some(n) = args.episodes {
        cfg.protocol.episodes_per_object = n;
    }
    if let Some(s) = args.split {
        cfg.protocol.splits = vec![match s {
            SplitArg::Train => protocol::ProtocolSplit::Train,
            SplitArg::Test => protocol::ProtocolSplit::Test,
        }];
    }
    cfg.protocol.disturbance |= args.disturbance;
    crate::run::set_threads(cfg.train.threads);
    // One env of the eval vector gives the spec; the protocol builds its own vectors.
    let spec = cfg
        .env
        .build(args.seed, 0, cfg.eval.num_envs)
        .map_err(|e| {
            InputError::new(
                dir.join(RESOLVED_CONFIG).display().to_string(),
                e.to_string(),
            )
        })?
        .spec()
        .clone();
    let mut agent = load_run_agent(dir, &cfg, &spec, cfg.eval.num_envs, args.seed)?;
    let rows = protocol::run(&cfg, &protocol::cells(&cfg), agent.as_mut(), args.seed, dir)?;
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    for r in &rows {
        writeln!(out, "{}", serde_json::to_string(r)?)?;
    }
    Ok(())
}
