//! The one training loop, shared by on- and off-policy agents: act, step, observe, update when ready, evaluate,
//! record, checkpoint. Algorithms only implement [`Agent`].

use std::collections::VecDeque;
use std::path::{Path, PathBuf};
use std::time::Instant;

use serde::{Deserialize, Serialize};

use ltc_core::{
    ActMode, Agent, CoreResult, Record, Recorder, Transition, Value, VecEnv, derive_seed,
};

use crate::checkpoint::{load_json, save_json};

/// Loop settings, taken from `[train]` and `[eval]`.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSettings {
    /// Stop after this many environment steps (summed over environments).
    pub total_env_steps: u64,
    /// Evaluate every this many steps (0: only at the end).
    pub eval_every_steps: u64,
    /// Checkpoint every this many steps (0: only at the end).
    pub checkpoint_every_steps: u64,
    /// Write a metrics row at most every this many steps (rows also follow every evaluation).
    pub log_every_steps: u64,
    /// Episodes per evaluation.
    pub eval_episodes: usize,
    /// Evaluate the deterministic policy.
    pub eval_deterministic: bool,
}

/// Counters saved with checkpoints, so a run can continue.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct RunState {
    /// Environment steps so far.
    pub env_steps: u64,
    /// Training episodes finished so far.
    pub episodes: u64,
    /// Updates so far.
    pub updates: u64,
    /// Wall seconds spent before this process (resumed runs).
    pub wall_s: f64,
    /// Returns of the last 100 training episodes.
    pub recent_returns: VecDeque<f64>,
    /// Success flags of the last 100 training episodes that report one.
    pub recent_success: VecDeque<bool>,
    /// Lengths of the last 100 training episodes.
    pub recent_lengths: VecDeque<usize>,
    /// The final evaluation, once the run has finished (a finished run that is started again returns it instead
    /// of training on).
    #[serde(default)]
    pub final_eval: Option<EvalResult>,
}

/// The result of an evaluation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EvalResult {
    /// Mean return.
    pub return_mean: f64,
    /// Standard deviation of the returns.
    pub return_std: f64,
    /// Fraction of successful episodes (where the task reports success).
    pub success_rate: Option<f64>,
    /// Episode returns in order of completion.
    pub returns: Vec<f64>,
}

/// A progress snapshot, for progress bars.
#[derive(Debug, Clone, PartialEq)]
pub struct Progress {
    /// Environment steps so far.
    pub env_steps: u64,
    /// The budget.
    pub total_env_steps: u64,
    /// Mean return of recent training episodes.
    pub return_mean: Option<f64>,
    /// Steps per second in this process.
    pub env_steps_per_s: f64,
}

/// Where the runner writes and how it reports.
pub struct RunHooks<'a> {
    /// Receives one metrics row per log interval.
    pub recorder: &'a mut dyn Recorder,
    /// Folder for checkpoints (`None`: no checkpoints).
    pub checkpoint_dir: Option<PathBuf>,
    /// Called after every update.
    pub progress: &'a mut dyn FnMut(&Progress),
}

fn mean_std(x: &[f64]) -> (f64, f64) {
    if x.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let n = x.len() as f64;
    let m = x.iter().sum::<f64>() / n;
    (
        m,
        (x.iter().map(|v| (v - m).powi(2)).sum::<f64>() / n).sqrt(),
    )
}

fn push_window<T>(q: &mut VecDeque<T>, v: T) {
    if q.len() == 100 {
        q.pop_front();
    }
    q.push_back(v);
}

/// Runs `episodes` evaluation episodes on `env` (reset with a seed derived from `seed`) and returns their statistics.
pub fn evaluate(
    agent: &mut dyn Agent,
    env: &mut VecEnv,
    episodes: usize,
    mode: ActMode,
    seed: u64,
) -> CoreResult<EvalResult> {
    env.reset(derive_seed(seed, "eval", 0));
    let mut returns = Vec::with_capacity(episodes);
    let mut successes = Vec::new();
    let budget = episodes.max(1) * env.spec().max_episode_steps * 2 + 10;
    for _ in 0..budget {
        if returns.len() >= episodes {
            break;
        }
        let actions = agent.act(env.obs(), mode)?;
        let step = env.step(&actions)?;
        for ep in &step.episodes {
            if returns.len() < episodes {
                returns.push(ep.episode_return);
                if let Some(s) = ep.success {
                    successes.push(s);
                }
            }
        }
    }
    let (return_mean, return_std) = mean_std(&returns);
    let success_rate = (!successes.is_empty())
        .then(|| successes.iter().filter(|&&s| s).count() as f64 / successes.len() as f64);
    Ok(EvalResult {
        return_mean,
        return_std,
        success_rate,
        returns,
    })
}

fn num(x: Option<f64>) -> Value {
    match x {
        Some(v) if v.is_finite() => Value::Float(v),
        _ => Value::Empty,
    }
}

fn metrics_row(
    state: &RunState,
    wall: f64,
    sps: f64,
    eval: Option<&EvalResult>,
    stats: &[(&'static str, f64)],
) -> Record {
    let returns: Vec<f64> = state.recent_returns.iter().copied().collect();
    let (rm, rs) = mean_std(&returns);
    let lens: Vec<f64> = state.recent_lengths.iter().map(|&l| l as f64).collect();
    let succ = (!state.recent_success.is_empty()).then(|| {
        state.recent_success.iter().filter(|&&s| s).count() as f64
            / state.recent_success.len() as f64
    });
    let mut row: Record = vec![
        ("step".into(), Value::Int(state.env_steps as i64)),
        ("wall_s".into(), Value::Float(wall)),
        ("episodes".into(), Value::Int(state.episodes as i64)),
        ("return_mean".into(), num(Some(rm))),
        ("return_std".into(), num(Some(rs))),
        ("episode_length".into(), num(Some(mean_std(&lens).0))),
        ("success_rate".into(), num(succ)),
        ("eval_return_mean".into(), num(eval.map(|e| e.return_mean))),
        ("eval_return_std".into(), num(eval.map(|e| e.return_std))),
        (
            "eval_success_rate".into(),
            num(eval.and_then(|e| e.success_rate)),
        ),
    ];
    row.extend(stats.iter().map(|(k, v)| ((*k).to_string(), num(Some(*v)))));
    row.push(("env_steps_per_s".into(), Value::Float(sps)));
    row
}

const STATE_FILE: &str = "runner.json";

/// Reads the runner state of a checkpoint folder, if one is there.
pub fn load_run_state(dir: &Path) -> CoreResult<Option<RunState>> {
    let p = dir.join(STATE_FILE);
    if p.exists() {
        load_json(&p).map(Some)
    } else {
        Ok(None)
    }
}

fn crossed(prev: u64, now: u64, every: u64) -> bool {
    every > 0 && now / every > prev / every
}

/// Trains `agent` on `env` until `settings.total_env_steps`, starting from `state` (a fresh [`RunState`] or one
/// loaded with [`load_run_state`] after loading the agent's checkpoint). Returns the final evaluation.
pub fn train(
    agent: &mut dyn Agent,
    env: &mut VecEnv,
    eval_env: &mut VecEnv,
    settings: &RunSettings,
    seed: u64,
    mut state: RunState,
    hooks: RunHooks<'_>,
) -> CoreResult<EvalResult> {
    if state.env_steps >= settings.total_env_steps
        && let Some(done) = state.final_eval.clone()
    {
        return Ok(done);
    }
    state.final_eval = None;
    let start = Instant::now();
    let start_steps = state.env_steps;
    let mode = if settings.eval_deterministic {
        ActMode::Deterministic
    } else {
        ActMode::Explore
    };
    env.reset(derive_seed(seed, "train", state.env_steps));
    let n = env.num_envs() as u64;
    let mut last_row_step = state.env_steps;
    let mut final_eval = None;
    while state.env_steps < settings.total_env_steps {
        let obs = env.obs().to_vec();
        let actions = agent.act(&obs, ActMode::Explore)?;
        env.step(&actions)?;
        let step = env.last_step();
        for ep in &step.episodes {
            state.episodes += 1;
            push_window(&mut state.recent_returns, ep.episode_return);
            push_window(&mut state.recent_lengths, ep.length);
            if let Some(s) = ep.success {
                push_window(&mut state.recent_success, s);
            }
        }
        let t = Transition {
            obs: &obs,
            actions: &actions,
            rewards: &step.rewards,
            terminated: &step.terminated,
            truncated: &step.truncated,
            final_obs: &step.final_obs,
            next_obs: env.obs(),
        };
        agent.observe(&t)?;
        let prev = state.env_steps;
        state.env_steps += n;
        if !agent.ready() {
            continue;
        }
        let stats = agent.update()?;
        state.updates += 1;
        let done = state.env_steps >= settings.total_env_steps;
        let eval = if done || crossed(prev, state.env_steps, settings.eval_every_steps) {
            Some(evaluate(
                agent,
                eval_env,
                settings.eval_episodes,
                mode,
                derive_seed(seed, "eval", state.env_steps),
            )?)
        } else {
            None
        };
        let wall = state.wall_s + start.elapsed().as_secs_f64();
        let sps = (state.env_steps - start_steps) as f64 / start.elapsed().as_secs_f64().max(1e-9);
        if eval.is_some() || state.env_steps - last_row_step >= settings.log_every_steps {
            hooks
                .recorder
                .record(&metrics_row(&state, wall, sps, eval.as_ref(), &stats))?;
            last_row_step = state.env_steps;
        }
        if let Some(dir) = &hooks.checkpoint_dir
            && crossed(prev, state.env_steps, settings.checkpoint_every_steps)
        {
            save_checkpoint(agent, dir, &state, wall)?;
        }
        let rm = (!state.recent_returns.is_empty())
            .then(|| mean_std(state.recent_returns.make_contiguous()).0);
        (hooks.progress)(&Progress {
            env_steps: state.env_steps,
            total_env_steps: settings.total_env_steps,
            return_mean: rm,
            env_steps_per_s: sps,
        });
        if eval.is_some() {
            final_eval = eval;
        }
    }
    let final_eval = match final_eval {
        Some(e) => e,
        None => evaluate(
            agent,
            eval_env,
            settings.eval_episodes,
            mode,
            derive_seed(seed, "eval", state.env_steps),
        )?,
    };
    // The finished run is checkpointed with its final evaluation, so starting it again changes nothing.
    if let Some(dir) = &hooks.checkpoint_dir {
        state.final_eval = Some(final_eval.clone());
        save_checkpoint(
            agent,
            dir,
            &state,
            state.wall_s + start.elapsed().as_secs_f64(),
        )?;
    }
    Ok(final_eval)
}

fn save_checkpoint(agent: &dyn Agent, dir: &Path, state: &RunState, wall_s: f64) -> CoreResult<()> {
    agent.save(dir)?;
    let saved = RunState {
        wall_s,
        ..state.clone()
    };
    save_json(&dir.join(STATE_FILE), &saved)
}
