//! The replayed episode: the run's config with the task and object chosen, one env, the run's policy, and one
//! deterministic episode recorded as scenes.

use std::path::Path;

use anyhow::{Context, Result};
use ltc_core::{ActMode, Agent, Env};
use ltc_envs::catch::{CatchConfig, CatchEnv, SceneOutline, Task, build_catch_env, scene_outline};
use ltc_envs::objects::SplitSelection;

use crate::cmd_eval::SplitArg;
use crate::config::{ExperimentConfig, InputError};

/// What `replay` draws: the run's config with the chosen task and object, and that task.
pub struct Setup {
    /// The run's resolved config, `env.id` and `env.objects` (split, only) overridden.
    pub cfg: ExperimentConfig,
    /// The task replayed.
    pub task: Task,
    /// The object replayed.
    pub object: String,
}

/// Loads `<run>/config.resolved.toml` and applies `--task`, `--split` and `--object` (default: the run's task, the
/// run's split, the split's first object).
pub fn setup(
    run: &Path,
    task: Option<&str>,
    split: Option<SplitArg>,
    object: Option<&str>,
) -> Result<Setup> {
    if !run.is_dir() {
        return Err(InputError::new(run.display().to_string(), "no such run folder").into());
    }
    let mut cfg = crate::run::load_run_config(run, &[])?;
    let Some(run_task) = Task::from_id(&cfg.env.id) else {
        return Err(InputError::new(
            run.display().to_string(),
            format!(
                "replay draws the catch tasks; this run's env is `{}`",
                cfg.env.id
            ),
        )
        .into());
    };
    let task = match task {
        None => run_task,
        Some(id) => Task::from_id(id).ok_or_else(|| {
            InputError::new(
                "--task",
                format!("unknown task `{id}`; allowed: {}", Task::allowed_ids()),
            )
        })?,
    };
    cfg.env.id = task.id().to_owned();
    if let Some(s) = split {
        cfg.env.objects.split = match s {
            SplitArg::Train => SplitSelection::Train,
            SplitArg::Test => SplitSelection::Test,
        };
    }
    let names = cfg.env.objects.split_names();
    let object = match object {
        Some(o) if names.iter().any(|n| n == o) => o.to_owned(),
        Some(o) => {
            let msg = format!(
                "unknown object `{o}` in this split; allowed: {}",
                names.join(", ")
            );
            return Err(InputError::new("--object", msg).into());
        }
        None => names
            .first()
            .cloned()
            .ok_or_else(|| InputError::new("--split", "the run's split has no objects"))?,
    };
    cfg.env.objects.only = vec![object.clone()];
    cfg.env
        .validate()
        .map_err(|e| InputError::new("--task/--split/--object", e.to_string()))?;
    Ok(Setup { cfg, task, object })
}

/// The one env of `setup` (env 0 of 1 of the run seeded with `seed`).
pub fn build_env(setup: &Setup, seed: u64) -> Result<CatchEnv> {
    let env = &setup.cfg.env;
    let catch = CatchConfig {
        task: setup.task,
        ..env.catch.clone()
    };
    build_catch_env(&catch, &env.hand, &env.objects, seed, 0, 1).context("building the env")
}

/// The run's agent for one env of `spec`, with its final policy (`<run>/policy/`) loaded.
pub fn load_agent(
    run: &Path,
    cfg: &ExperimentConfig,
    spec: &ltc_core::EnvSpec,
    seed: u64,
) -> Result<Box<dyn Agent>> {
    crate::cmd_eval::load_run_agent(run, cfg, spec, 1, seed)
}

/// One recorded moment: the scene after `step` control steps and the return summed so far.
pub struct Moment {
    /// The scene.
    pub scene: SceneOutline,
    /// Control steps taken (0: after the reset).
    pub step: usize,
    /// Sum of rewards so far.
    pub ret: f64,
    /// The env's success flag at this step, where it reports one.
    pub success: Option<bool>,
}

/// One deterministic episode from `env.reset(seed)`: the scene after the reset and after each step, until the
/// episode ends or `max_steps` (if given) are done.
pub fn record(
    env: &mut CatchEnv,
    agent: &mut dyn Agent,
    seed: u64,
    max_steps: Option<usize>,
) -> Result<Vec<Moment>> {
    let mut obs = vec![0.0; env.spec().obs_dim];
    env.reset(Some(seed), &mut obs)
        .context("resetting the env")?;
    let mut out = vec![Moment {
        scene: scene_outline(env),
        step: 0,
        ret: 0.0,
        success: None,
    }];
    let mut ret = 0.0;
    for step in 1..=max_steps.unwrap_or(usize::MAX) {
        let action = agent.act(&obs, ActMode::Deterministic)?;
        let o = env
            .step(&action, &mut obs)
            .with_context(|| format!("stepping the env (step {step})"))?;
        ret += f64::from(o.reward);
        out.push(Moment {
            scene: scene_outline(env),
            step,
            ret,
            success: o.info.success,
        });
        if o.terminated || o.truncated {
            break;
        }
    }
    Ok(out)
}
