//! Evaluation: a fixed number of episodes per evaluation env, and the statistics of the finished episodes.
//!
//! Protocol: `episodes` are split over the `n` evaluation envs before any episode runs (env `i` runs
//! `episodes / n` episodes, one more when `i < episodes % n`), and each env's first episodes after the reset are the
//! ones counted. Counting the first `episodes` to finish across envs instead would over-count short episodes (in
//! the catch tasks, the failed ones: the object falls and the episode ends early).

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use ltc_core::{
    ActMode, Agent, CoreError, CoreResult, EpisodeRecord, VecEnv, derive_seed, info_keys,
};

/// The statistics of one variant's (the catch tasks: one object's) episodes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct VariantEval {
    /// The variant's name ([`ltc_core::Env::variant`]).
    pub variant: String,
    /// Episodes it ran.
    pub episodes: usize,
    /// Success by return threshold where reported, else by the task's success flag.
    pub success_rate: Option<f64>,
    /// Mean return.
    pub return_mean: f64,
    /// Mean final goal distance (m), where reported.
    pub goal_dist_mean: Option<f64>,
}

/// The result of an evaluation. `None` fields: the environment does not report that quantity.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EvalResult {
    /// Mean return.
    pub return_mean: f64,
    /// Standard deviation of the returns.
    pub return_std: f64,
    /// Fraction of successful episodes by the task's own success flag (its configured metric).
    pub success_rate: Option<f64>,
    /// Fraction of episodes whose return reached the success threshold (the paper's metric).
    #[serde(default)]
    pub success_return_rate: Option<f64>,
    /// Fraction of episodes that ended with the object within the success distance of the goal.
    #[serde(default)]
    pub success_distance_rate: Option<f64>,
    /// Fraction of episodes that reached the return threshold and ended, at the time limit, with the object held
    /// by the catcher alone after a flight free of both hands (the catch tasks' `success_caught`).
    #[serde(default)]
    pub success_caught_rate: Option<f64>,
    /// Mean goal distance at the episodes' final steps (m).
    #[serde(default)]
    pub goal_dist_mean: Option<f64>,
    /// Mean episode length (steps).
    #[serde(default)]
    pub episode_length_mean: f64,
    /// Episodes per reset-cause code (`0..RESET_CAUSE_CODES`, 0: not reset early), where reported.
    #[serde(default)]
    pub reset_causes: Option<Vec<usize>>,
    /// One row per variant, in name order (empty when the environment names none).
    #[serde(default)]
    pub per_variant: Vec<VariantEval>,
    /// Episode returns, env by env and in order within each env.
    pub returns: Vec<f64>,
}

/// Mean and population standard deviation (NaN for no values).
pub(crate) fn mean_std(x: &[f64]) -> (f64, f64) {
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

/// Mean of `f` over the episodes, if every episode has a value.
fn mean_of(eps: &[&EpisodeRecord], f: impl Fn(&EpisodeRecord) -> Option<f64>) -> Option<f64> {
    let v: Option<Vec<f64>> = eps.iter().map(|&e| f(e)).collect();
    v.filter(|v| !v.is_empty()).map(|v| mean_std(&v).0)
}

fn flag(b: bool) -> f64 {
    if b { 1.0 } else { 0.0 }
}

fn reset_causes(eps: &[&EpisodeRecord]) -> CoreResult<Option<Vec<usize>>> {
    let mut counts = vec![0; info_keys::RESET_CAUSE_CODES];
    for e in eps {
        let Some(code) = e.scalar(info_keys::RESET_CAUSE) else {
            return Ok(None);
        };
        let slot = counts
            .get_mut(code as usize)
            .filter(|_| code >= 0.0 && code.fract() == 0.0)
            .ok_or_else(|| {
                CoreError::Shape(format!(
                    "env {}: reset_cause {code} is not an integer code in 0..{}",
                    e.env_index,
                    info_keys::RESET_CAUSE_CODES
                ))
            })?;
        *slot += 1;
    }
    Ok((!eps.is_empty()).then_some(counts))
}

/// The statistics of `episodes` (an empty set gives NaN means and `None` rates).
pub fn summarize(episodes: &[EpisodeRecord]) -> CoreResult<EvalResult> {
    let all: Vec<&EpisodeRecord> = episodes.iter().collect();
    let returns: Vec<f64> = episodes.iter().map(|e| e.episode_return).collect();
    let (return_mean, return_std) = mean_std(&returns);
    let by_return = |e: &EpisodeRecord| e.scalar(info_keys::SUCCESS_RETURN);
    let mut names: BTreeMap<&str, Vec<&EpisodeRecord>> = BTreeMap::new();
    for e in episodes {
        if let Some(v) = &e.variant {
            names.entry(v.as_str()).or_default().push(e);
        }
    }
    let per_variant = names
        .into_iter()
        .map(|(variant, eps)| VariantEval {
            variant: variant.to_owned(),
            episodes: eps.len(),
            success_rate: mean_of(&eps, by_return)
                .or_else(|| mean_of(&eps, |e| e.success.map(flag))),
            return_mean: mean_of(&eps, |e| Some(e.episode_return)).unwrap_or(f64::NAN),
            goal_dist_mean: mean_of(&eps, |e| e.scalar(info_keys::GOAL_DIST)),
        })
        .collect();
    Ok(EvalResult {
        return_mean,
        return_std,
        success_rate: mean_of(&all, |e| e.success.map(flag)),
        success_return_rate: mean_of(&all, by_return),
        success_distance_rate: mean_of(&all, |e| e.scalar(info_keys::SUCCESS_DISTANCE)),
        success_caught_rate: mean_of(&all, |e| e.scalar(info_keys::SUCCESS_CAUGHT)),
        goal_dist_mean: mean_of(&all, |e| e.scalar(info_keys::GOAL_DIST)),
        episode_length_mean: mean_of(&all, |e| Some(e.length as f64)).unwrap_or(f64::NAN),
        reset_causes: reset_causes(&all)?,
        per_variant,
        returns,
    })
}

/// How many of `episodes` evaluation env `i` of `n` runs.
pub fn episode_quota(episodes: usize, n: usize, i: usize) -> usize {
    episodes / n + usize::from(i < episodes % n)
}

/// Runs `episodes` evaluation episodes on `env` (reset with a seed derived from `seed`), split over its envs as the
/// module documents, and returns their statistics. An env that does not finish its episodes within
/// `max_episode_steps` each is an error.
pub fn evaluate(
    agent: &mut dyn Agent,
    env: &mut VecEnv,
    episodes: usize,
    mode: ActMode,
    seed: u64,
) -> CoreResult<EvalResult> {
    summarize(&evaluate_episodes(agent, env, episodes, mode, seed)?)
}

/// The episodes [`evaluate`] summarizes, env by env and in order within each env.
pub fn evaluate_episodes(
    agent: &mut dyn Agent,
    env: &mut VecEnv,
    episodes: usize,
    mode: ActMode,
    seed: u64,
) -> CoreResult<Vec<EpisodeRecord>> {
    let n = env.num_envs();
    let quota: Vec<usize> = (0..n).map(|i| episode_quota(episodes, n, i)).collect();
    let mut done: Vec<Vec<EpisodeRecord>> = vec![Vec::new(); n];
    let horizon = env.spec().max_episode_steps;
    let budget = quota.iter().max().copied().unwrap_or(0) * horizon;
    env.reset(derive_seed(seed, "eval", 0))?;
    let mut steps = 0;
    while steps < budget && done.iter().zip(&quota).any(|(d, &q)| d.len() < q) {
        let actions = agent.act(env.obs(), mode)?;
        for ep in &env.step(&actions)?.episodes {
            if done[ep.env_index].len() < quota[ep.env_index] {
                done[ep.env_index].push(ep.clone());
            }
        }
        steps += 1;
    }
    if let Some(i) = (0..n).find(|&i| done[i].len() < quota[i]) {
        return Err(CoreError::EnvCheck(format!(
            "evaluation env {i} finished {} of its {} episodes in {steps} steps (max_episode_steps {horizon})",
            done[i].len(),
            quota[i]
        )));
    }
    Ok(done.concat())
}
