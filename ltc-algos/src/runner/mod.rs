//! The one training loop, shared by on- and off-policy agents: act, step, observe, update when ready, evaluate,
//! record, checkpoint. Algorithms only implement [`Agent`].
//!
//! Periodic evaluations and checkpoints happen after the first update at or past each multiple of their interval.
//! The final evaluation runs after the budget is spent (after the last update and any steps that followed it) and
//! is the last row of the metrics, marked `eval_final`. An error (an env's, the agent's) stops the run at once:
//! rows already recorded and the last periodic checkpoint stay as they were, nothing is written after it.
//! Rows due during an agent's warm-up ([`Agent::warming_up`]: an off-policy replay below `learning_starts`) are
//! written when the next update has run, with blank update statistics.

mod eval;
mod metrics;

use std::collections::VecDeque;
use std::path::{Path, PathBuf};
use std::time::Instant;

use serde::{Deserialize, Serialize};

use ltc_core::{ActMode, Agent, CoreError, CoreResult, Recorder, Transition, VecEnv, derive_seed};

use crate::checkpoint::{load_json, save_json};
use eval::mean_std;
pub use eval::{EvalResult, VariantEval, episode_quota, evaluate, evaluate_episodes, summarize};
use metrics::metrics_row;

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
    /// Reset every training env (seeded from the run seed and the step) at each checkpoint boundary, as a run
    /// resumed from that checkpoint does, so that a run killed at any moment and resumed ends identical to an
    /// uninterrupted one (`experiment.deterministic`). Episodes in progress there are cut short, unrecorded.
    pub reset_at_checkpoints: bool,
    /// Checkpoints kept: the newest in the checkpoint folder, the older ones as `<folder>.<env steps>` beside it
    /// (1: only the newest).
    pub keep_checkpoints: usize,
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
    /// The statistics of the latest update (the final row repeats them, so every row has the same columns).
    #[serde(default)]
    pub last_stats: Vec<(String, f64)>,
    /// The step of the latest metrics row (`None` in checkpoints written before it was kept: taken as the
    /// checkpoint's step).
    #[serde(default)]
    pub last_row_step: Option<u64>,
    /// The final evaluation, once the run has finished (a finished run that is started again returns it instead
    /// of training on).
    #[serde(default)]
    pub final_eval: Option<EvalResult>,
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

/// Seconds spent in each phase of the training loop in this process.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct PhaseTimes {
    /// Stepping the environments ([`VecEnv::step`], automatic resets included).
    pub env_s: f64,
    /// Choosing actions and storing transitions ([`Agent::act`] and [`Agent::observe`]).
    pub act_s: f64,
    /// Updates ([`Agent::update`]).
    pub update_s: f64,
    /// Periodic evaluations.
    pub eval_s: f64,
    /// The whole loop (the phases above, recording and checkpoints), without the final evaluation.
    pub loop_s: f64,
}

/// What [`train`] returns.
#[derive(Debug, Clone, PartialEq)]
pub struct TrainOutcome {
    /// The final evaluation.
    pub final_eval: EvalResult,
    /// Time per phase in this process (zero for a run that had already finished).
    pub times: PhaseTimes,
    /// Environment steps taken in this process.
    pub env_steps: u64,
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

fn push_window<T>(q: &mut VecDeque<T>, v: T) {
    if q.len() == 100 {
        q.pop_front();
    }
    q.push_back(v);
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

/// Loads `agent` and the runner state from checkpoint folder `dir` to continue a run; `None` (the agent untouched)
/// when `dir` holds no checkpoint.
pub fn resume_from(agent: &mut dyn Agent, dir: &Path) -> CoreResult<Option<RunState>> {
    recover_checkpoint(dir)?;
    let Some(state) = load_run_state(dir)? else {
        return Ok(None);
    };
    agent.load(dir)?;
    Ok(Some(state))
}

/// Whether a multiple of `every` lies in `(prev, now]`.
fn crossed(prev: u64, now: u64, every: u64) -> bool {
    every > 0 && now / every > prev / every
}

fn seconds_since(t: Instant) -> f64 {
    t.elapsed().as_secs_f64()
}

/// Steps `env` with the exploring policy, feeding `agent`, until the agent is ready to update or `state.env_steps`
/// reaches `budget`. Adds the time spent to `times`.
pub fn collect_rollout(
    agent: &mut dyn Agent,
    env: &mut VecEnv,
    state: &mut RunState,
    budget: u64,
    times: &mut PhaseTimes,
) -> CoreResult<()> {
    let n = env.num_envs() as u64;
    while state.env_steps < budget && !agent.ready() {
        let t = Instant::now();
        let obs = env.obs().to_vec();
        let actions = agent.act(&obs, ActMode::Explore)?;
        let t_env = Instant::now();
        times.act_s += (t_env - t).as_secs_f64();
        env.step(&actions)?;
        times.env_s += seconds_since(t_env);
        let t = Instant::now();
        let step = env.last_step();
        for ep in &step.episodes {
            state.episodes += 1;
            push_window(&mut state.recent_returns, ep.episode_return);
            push_window(&mut state.recent_lengths, ep.length);
            if let Some(s) = ep.success {
                push_window(&mut state.recent_success, s);
            }
        }
        agent.observe(&Transition {
            obs: &obs,
            actions: &actions,
            rewards: &step.rewards,
            terminated: &step.terminated,
            truncated: &step.truncated,
            final_obs: &step.final_obs,
            next_obs: env.obs(),
        })?;
        state.env_steps += n;
        times.act_s += seconds_since(t);
    }
    Ok(())
}

/// Runs one update, recording its statistics in `state` and its time in `times`.
pub fn timed_update(
    agent: &mut dyn Agent,
    state: &mut RunState,
    times: &mut PhaseTimes,
) -> CoreResult<()> {
    let t = Instant::now();
    let stats = agent.update()?;
    times.update_s += seconds_since(t);
    state.updates += 1;
    state.last_stats = stats.into_iter().map(|(k, v)| (k.to_owned(), v)).collect();
    Ok(())
}

/// The loop's bookkeeping between updates.
struct Clock {
    start: Instant,
    start_steps: u64,
    last_row_step: u64,
    last_update_step: u64,
    times: PhaseTimes,
}

impl Clock {
    fn wall(&self, state: &RunState) -> f64 {
        state.wall_s + seconds_since(self.start)
    }

    fn steps_per_s(&self, state: &RunState) -> f64 {
        (state.env_steps - self.start_steps) as f64 / seconds_since(self.start).max(1e-9)
    }
}

/// What follows an update before the budget is spent: the periodic evaluation, the metrics row, the periodic
/// checkpoint and the progress report.
fn after_update(
    agent: &mut dyn Agent,
    eval_env: &mut VecEnv,
    settings: &RunSettings,
    seed: u64,
    state: &RunState,
    clock: &mut Clock,
    hooks: &mut RunHooks<'_>,
) -> CoreResult<()> {
    let (prev, now) = (clock.last_update_step, state.env_steps);
    clock.last_update_step = now;
    let eval = if crossed(prev, now, settings.eval_every_steps) {
        let t = Instant::now();
        let e = evaluate(
            agent,
            eval_env,
            settings.eval_episodes,
            eval_mode(settings),
            derive_seed(seed, "eval", now),
        )?;
        clock.times.eval_s += seconds_since(t);
        Some(e)
    } else {
        None
    };
    let sps = clock.steps_per_s(state);
    if eval.is_some() || now - clock.last_row_step >= settings.log_every_steps {
        let row = metrics_row(
            state,
            clock.wall(state),
            sps,
            eval.as_ref(),
            false,
            &state.last_stats,
        );
        hooks.recorder.record(&row)?;
        clock.last_row_step = now;
    }
    let mut state = state.clone();
    state.last_row_step = Some(clock.last_row_step);
    let state = &state;
    if let Some(dir) = &hooks.checkpoint_dir
        && crossed(prev, now, settings.checkpoint_every_steps)
    {
        save_checkpoint(
            agent,
            dir,
            state,
            clock.wall(state),
            settings.keep_checkpoints,
        )?;
    }
    let return_mean = (!state.recent_returns.is_empty())
        .then(|| mean_std(&state.recent_returns.iter().copied().collect::<Vec<_>>()).0);
    (hooks.progress)(&Progress {
        env_steps: now,
        total_env_steps: settings.total_env_steps,
        return_mean,
        env_steps_per_s: sps,
    });
    Ok(())
}

fn eval_mode(settings: &RunSettings) -> ActMode {
    if settings.eval_deterministic {
        ActMode::Deterministic
    } else {
        ActMode::Explore
    }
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
    mut hooks: RunHooks<'_>,
) -> CoreResult<TrainOutcome> {
    if state.env_steps >= settings.total_env_steps
        && let Some(done) = state.final_eval.clone()
    {
        return Ok(TrainOutcome {
            final_eval: done,
            times: PhaseTimes::default(),
            env_steps: 0,
        });
    }
    state.final_eval = None;
    let mut clock = Clock {
        start: Instant::now(),
        start_steps: state.env_steps,
        last_row_step: state.last_row_step.unwrap_or(state.env_steps),
        last_update_step: state.env_steps,
        times: PhaseTimes::default(),
    };
    env.reset(derive_seed(seed, "train", state.env_steps))?;
    let mut warmup: Vec<WarmupRow> = Vec::new();
    while state.env_steps < settings.total_env_steps {
        // During a warm-up (an off-policy agent's learning_starts), stop collecting at each row boundary, so a
        // warm-up longer than the log interval still gets its rows.
        let stop = if agent.warming_up() && settings.log_every_steps > 0 {
            (clock.last_row_step + settings.log_every_steps).min(settings.total_env_steps)
        } else {
            settings.total_env_steps
        };
        collect_rollout(agent, env, &mut state, stop, &mut clock.times)?;
        if !agent.ready() {
            if state.env_steps >= settings.total_env_steps {
                break;
            }
            warmup.push(WarmupRow {
                state: state.clone(),
                wall: clock.wall(&state),
                sps: clock.steps_per_s(&state),
            });
            clock.last_row_step = state.env_steps;
            continue;
        }
        agent.set_progress(state.env_steps, settings.total_env_steps);
        timed_update(agent, &mut state, &mut clock.times)?;
        record_warmup(&mut warmup, &state.last_stats, &mut hooks)?;
        if state.env_steps < settings.total_env_steps {
            let prev = clock.last_update_step;
            after_update(
                agent, eval_env, settings, seed, &state, &mut clock, &mut hooks,
            )?;
            if settings.reset_at_checkpoints
                && crossed(prev, state.env_steps, settings.checkpoint_every_steps)
            {
                env.reset(derive_seed(seed, "train", state.env_steps))?;
            }
        }
    }
    record_warmup(&mut warmup, &state.last_stats, &mut hooks)?;
    clock.times.loop_s = seconds_since(clock.start);
    finish(agent, eval_env, settings, seed, state, &clock, &mut hooks)
}

/// A metrics row due during a warm-up, kept until the next update has run: the update statistics' names are known
/// then (every row of `metrics.csv` has the same columns).
struct WarmupRow {
    state: RunState,
    wall: f64,
    sps: f64,
}

/// Records the kept warm-up rows with blank update statistics (the columns of `stats`), then forgets them.
fn record_warmup(
    rows: &mut Vec<WarmupRow>,
    stats: &[(String, f64)],
    hooks: &mut RunHooks<'_>,
) -> CoreResult<()> {
    if rows.is_empty() {
        return Ok(());
    }
    let blank: Vec<(String, f64)> = stats.iter().map(|(k, _)| (k.clone(), f64::NAN)).collect();
    for r in rows.drain(..) {
        let row = metrics_row(&r.state, r.wall, r.sps, None, false, &blank);
        hooks.recorder.record(&row)?;
    }
    Ok(())
}

/// The final evaluation, its metrics row and the final checkpoint (with the evaluation, so starting the finished
/// run again changes nothing).
fn finish(
    agent: &mut dyn Agent,
    eval_env: &mut VecEnv,
    settings: &RunSettings,
    seed: u64,
    mut state: RunState,
    clock: &Clock,
    hooks: &mut RunHooks<'_>,
) -> CoreResult<TrainOutcome> {
    let sps = clock.steps_per_s(&state);
    let final_eval = evaluate(
        agent,
        eval_env,
        settings.eval_episodes,
        eval_mode(settings),
        derive_seed(seed, "eval", state.env_steps),
    )?;
    let wall = clock.wall(&state);
    let row = metrics_row(
        &state,
        wall,
        sps,
        Some(&final_eval),
        true,
        &state.last_stats,
    );
    hooks.recorder.record(&row)?;
    if let Some(dir) = &hooks.checkpoint_dir {
        state.final_eval = Some(final_eval.clone());
        save_checkpoint(agent, dir, &state, wall, settings.keep_checkpoints)?;
    }
    Ok(TrainOutcome {
        final_eval,
        times: clock.times,
        env_steps: state.env_steps - clock.start_steps,
    })
}

fn io_at(path: &Path) -> impl FnOnce(std::io::Error) -> CoreError + '_ {
    move |source| CoreError::Io {
        path: path.to_path_buf(),
        source,
    }
}

fn remove_dir(d: &Path) -> CoreResult<()> {
    if d.exists() {
        std::fs::remove_dir_all(d).map_err(io_at(d))?;
    }
    Ok(())
}

/// `<dir>` with `suffix` appended to its last component (`checkpoint.new`, `checkpoint.old`).
fn sibling(dir: &Path, suffix: &str) -> PathBuf {
    let mut name = dir.file_name().unwrap_or_default().to_os_string();
    name.push(suffix);
    dir.with_file_name(name)
}

/// Writes the checkpoint whole or not at all: everything goes to `<dir>.new` (the runner state last), then
/// `<dir>` is swapped for it by two renames. [`recover_checkpoint`] finishes a swap a kill interrupted. With
/// `keep` > 1 the replaced checkpoint becomes `<dir>.<its env steps>` and only the newest `keep - 1` of those stay.
fn save_checkpoint(
    agent: &dyn Agent,
    dir: &Path,
    state: &RunState,
    wall_s: f64,
    keep: usize,
) -> CoreResult<()> {
    let (new, old) = (sibling(dir, ".new"), sibling(dir, ".old"));
    remove_dir(&new)?;
    remove_dir(&old)?;
    std::fs::create_dir_all(&new).map_err(io_at(&new))?;
    agent.save(&new)?;
    let saved = RunState {
        wall_s,
        ..state.clone()
    };
    save_json(&new.join(STATE_FILE), &saved)?;
    if dir.exists() {
        std::fs::rename(dir, &old).map_err(io_at(dir))?;
    }
    std::fs::rename(&new, dir).map_err(io_at(dir))?;
    if keep > 1 && old.join(STATE_FILE).is_file() {
        let steps = load_json::<RunState>(&old.join(STATE_FILE))?.env_steps;
        if steps < state.env_steps {
            let kept = sibling(dir, &format!(".{steps}"));
            remove_dir(&kept)?;
            std::fs::rename(&old, &kept).map_err(io_at(&kept))?;
        }
    }
    remove_dir(&old)?;
    prune_history(dir, keep.saturating_sub(1))
}

/// The older checkpoints beside `dir` (`<dir>.<env steps>`), oldest first.
pub fn checkpoint_history(dir: &Path) -> CoreResult<Vec<(u64, PathBuf)>> {
    let (Some(parent), Some(name)) = (dir.parent(), dir.file_name().and_then(|n| n.to_str()))
    else {
        return Ok(Vec::new());
    };
    if !parent.is_dir() {
        return Ok(Vec::new());
    }
    let mut out: Vec<(u64, PathBuf)> = std::fs::read_dir(parent)
        .map_err(io_at(parent))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter_map(|p| {
            let n = p.file_name()?.to_str()?;
            let steps = n
                .strip_prefix(name)?
                .strip_prefix('.')?
                .parse::<u64>()
                .ok()?;
            Some((steps, p))
        })
        .collect();
    out.sort();
    Ok(out)
}

fn prune_history(dir: &Path, keep: usize) -> CoreResult<()> {
    let history = checkpoint_history(dir)?;
    let drop = history.len().saturating_sub(keep);
    for (_, p) in &history[..drop] {
        remove_dir(p)?;
    }
    Ok(())
}

/// Brings `dir` back to one whole checkpoint after a kill inside [`save_checkpoint`]: a complete `<dir>` wins;
/// without one, a complete `<dir>.new` (the newer), else `<dir>.old`; leftovers are removed.
pub fn recover_checkpoint(dir: &Path) -> CoreResult<()> {
    let (new, old) = (sibling(dir, ".new"), sibling(dir, ".old"));
    let whole = |d: &Path| d.join(STATE_FILE).is_file();
    if !whole(dir) {
        for cand in [&new, &old] {
            if whole(cand) {
                remove_dir(dir)?;
                std::fs::rename(cand, dir).map_err(io_at(dir))?;
                break;
            }
        }
    }
    remove_dir(&new)?;
    remove_dir(&old)
}

#[cfg(test)]
mod tests;
