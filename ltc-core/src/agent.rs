//! The agent interface. One runner (in `ltc-algos`) owns the training loop for on- and off-policy agents; an agent
//! only acts, stores what it observes, says when it is ready and performs its update.

use std::path::Path;

use crate::error::CoreResult;

/// How an agent chooses actions.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ActMode {
    /// Sample from the behaviour policy (training).
    Explore,
    /// The deterministic policy (evaluation): the mean action.
    Deterministic,
}

/// One vectorised transition, as the runner hands it to [`Agent::observe`]. Arrays are row-major over environments.
#[derive(Debug, Clone, Copy)]
pub struct Transition<'a> {
    /// The observations acted on (`n × obs_dim`).
    pub obs: &'a [f32],
    /// The actions returned by the last [`Agent::act`] call (`n × act_dim`), before the environment clipped them.
    pub actions: &'a [f32],
    /// Rewards (`n`).
    pub rewards: &'a [f32],
    /// Terminal-state flags (`n`).
    pub terminated: &'a [bool],
    /// Time-limit flags (`n`).
    pub truncated: &'a [bool],
    /// True next observations, before any automatic reset (`n × obs_dim`): bootstrap from these.
    pub final_obs: &'a [f32],
    /// Observations the agent will act on next (after automatic resets) (`n × obs_dim`).
    pub next_obs: &'a [f32],
}

/// Named statistics of one update, in a fixed order (for example `policy_loss`, `value_loss`, `entropy`, `lr`).
pub type UpdateStats = Vec<(&'static str, f64)>;

/// A learning agent.
pub trait Agent: Send {
    /// The algorithm's name as in configs (`ppo`, `ltc`, ...).
    fn name(&self) -> &str;

    /// Chooses actions for `obs` (`n × obs_dim`); returns `n × act_dim` values.
    fn act(&mut self, obs: &[f32], mode: ActMode) -> CoreResult<Vec<f32>>;

    /// Stores one vectorised transition produced by the actions of the last `act(.., Explore)` call.
    fn observe(&mut self, transition: &Transition<'_>) -> CoreResult<()>;

    /// Whether enough data is stored for [`Agent::update`].
    fn ready(&self) -> bool;

    /// Whether the agent is in a warm-up: collecting before its updates may begin (an off-policy agent's replay
    /// below `learning_starts`). The runner writes metrics rows at the log interval during it. The default (an
    /// on-policy agent, whose every rollout ends in an update) is `false`.
    fn warming_up(&self) -> bool {
        false
    }

    /// Where the run stands in its budget: `env_steps` of `total_env_steps` so far. The runner calls it before every
    /// update, so schedules (LTC's Lyapunov coefficient k, warm-ups) follow the budget. The default ignores it.
    fn set_progress(&mut self, _env_steps: u64, _total_env_steps: u64) {}

    /// Performs one update (for PPO: all epochs over the rollout, then clears it) and returns its statistics.
    fn update(&mut self) -> CoreResult<UpdateStats>;

    /// Saves everything needed to act and to continue training into folder `dir` (atomically per file).
    fn save(&self, dir: &Path) -> CoreResult<()>;

    /// Loads what [`Agent::save`] wrote.
    fn load(&mut self, dir: &Path) -> CoreResult<()>;

    /// Saves only what acting needs (weights, observation normaliser; no optimiser state) into folder `dir`: the
    /// small policy a finished run keeps. The default saves everything.
    fn save_policy(&self, dir: &Path) -> CoreResult<()> {
        self.save(dir)
    }

    /// Loads what [`Agent::save_policy`] wrote, to act (not to continue training). The default is [`Agent::load`].
    fn load_policy(&mut self, dir: &Path) -> CoreResult<()> {
        self.load(dir)
    }
}
