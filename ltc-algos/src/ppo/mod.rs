//! Proximal Policy Optimization (Schulman et al. 2017) with a clipped surrogate, GAE through the
//! [`ltc_core::AdvantageEstimator`] trait, running observation normalisation, global gradient-norm clipping and a
//! fixed or KL-adaptive learning rate. The runner owns the loop; this module owns the update.
//!
//! With `normalization` (the LTC paper's ablation c) actor and critic hold BatchNorm layers. Acting, evaluation,
//! the rollout and its bootstrap values use evaluation mode (running statistics); the update's forward and
//! backward passes use training mode (each minibatch's own statistics, running statistics moved, as PyTorch's
//! `net.train()`). The ratio π_θ(a|s) / π_old(a|s) must compare the same function of θ, so the log-probabilities
//! recorded while acting (evaluation mode) are not used as π_old: at the start of the update, before any step,
//! log π_old and V_old (for the value clipping) are recomputed in training mode with the pre-update weights for
//! every minibatch of every epoch (the minibatches are drawn up front), without moving the running statistics.
//! The first step's ratio is then exactly 1 and clipping and the KL measure only what the update changed, not the
//! gap between the two modes. Chosen over updating in evaluation mode (running statistics frozen), which would
//! leave the running statistics unlearned, or would need a second pass to move them. GAE keeps the rollout's
//! (evaluation-mode) values, as they are what the policy acted with.

mod config;
mod loss;
#[cfg(test)]
mod loss_tests;
mod policy;
mod update;

pub use config::{LrSchedule, PpoConfig};
pub use loss::{
    LossCoefs, LossGrads, LossInputs, LossStats, adapt_lr, approx_kl, clipped_surrogate_loss,
    gaussian_log_probs, ppo_loss, value_loss,
};
pub use policy::{ActorCritic, HALF_LN_2PI};
pub(crate) use update::{estimator_params, gather_into, mean_std, normalize};

use std::path::Path;

use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

use ltc_core::{
    ActMode, AdvantageEstimator, Agent, CoreError, CoreResult, EnvSpec, RngState, RolloutBuffer,
    RunningMeanStd, SeedStream, StepRows, Transition, UpdateStats, rng_for,
};

use crate::nn::dense::Adam;

/// What the last exploring `act` produced, kept until `observe`.
struct Pending {
    norm_obs: Vec<f32>,
    log_probs: Vec<f32>,
    values: Vec<f32>,
}

/// Training state saved beside the weights.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct AgentState {
    obs_rms: RunningMeanStd,
    lr: f64,
    updates: u64,
    /// The action-sampling and minibatch streams (absent in a policy-only save: acting deterministically needs
    /// neither, and a continued run restarts them from the seed).
    #[serde(default)]
    rngs: Option<[RngState; 2]>,
}

/// A PPO agent for `num_envs` parallel environments.
pub struct PpoAgent {
    cfg: PpoConfig,
    obs_dim: usize,
    pub(crate) act_dim: usize,
    act_low: Vec<f32>,
    act_high: Vec<f32>,
    pub(crate) model: ActorCritic,
    pub(crate) adam: Adam,
    pub(crate) lr: f64,
    updates: u64,
    pub(crate) estimator: Box<dyn AdvantageEstimator>,
    pub(crate) buffer: RolloutBuffer,
    obs_rms: RunningMeanStd,
    act_rng: SeedStream,
    pub(crate) shuffle_rng: SeedStream,
    pending: Option<Pending>,
    /// Named per-transition signals for the next update's estimator (set by LTC; empty for PPO).
    extras: Vec<(&'static str, Vec<f32>)>,
}

impl PpoAgent {
    /// A new agent; every random stream derives from `seed`.
    pub fn new(
        cfg: PpoConfig,
        spec: &EnvSpec,
        num_envs: usize,
        estimator: Box<dyn AdvantageEstimator>,
        seed: u64,
    ) -> Self {
        let mut init_rng = rng_for(seed, "init", 0);
        let model = ActorCritic::new(&cfg, spec.obs_dim, spec.act_dim, &mut init_rng);
        let adam = Adam::new(&model.group_lens());
        Self {
            lr: cfg.learning_rate,
            buffer: RolloutBuffer::new(cfg.num_steps, num_envs, spec.obs_dim, spec.act_dim),
            obs_rms: RunningMeanStd::new(spec.obs_dim),
            obs_dim: spec.obs_dim,
            act_dim: spec.act_dim,
            act_low: spec.act_low.clone(),
            act_high: spec.act_high.clone(),
            model,
            adam,
            updates: 0,
            estimator,
            act_rng: rng_for(seed, "policy", 0),
            shuffle_rng: rng_for(seed, "minibatch", 0),
            pending: None,
            extras: Vec::new(),
            cfg,
        }
    }

    /// Replaces the advantage estimator (LTC rebuilds its estimator before each update, as k follows the budget).
    pub(crate) fn set_estimator(&mut self, estimator: Box<dyn AdvantageEstimator>) {
        self.estimator = estimator;
    }

    /// The signals the next update's estimator sees in [`ltc_core::RolloutView::extras`] (time-major, one value
    /// per stored transition); cleared by the update.
    pub(crate) fn set_extras(&mut self, extras: Vec<(&'static str, Vec<f32>)>) {
        self.extras = extras;
    }

    /// The extra signals set for this update, as estimators read them.
    pub(crate) fn extras_view(&self) -> Vec<(&'static str, &[f32])> {
        self.extras
            .iter()
            .map(|(name, v)| (*name, v.as_slice()))
            .collect()
    }

    /// Ends an update: empties the rollout and the extras, counts the update.
    pub(crate) fn finish_update(&mut self) {
        self.buffer.clear();
        self.extras.clear();
        self.updates += 1;
    }

    /// The configuration.
    pub fn config(&self) -> &PpoConfig {
        &self.cfg
    }

    /// The current learning rate.
    pub fn lr(&self) -> f64 {
        self.lr
    }

    /// `obs` through the observation normaliser as it stands (unchanged when `normalize_obs` is off).
    pub(crate) fn normalized(&self, obs: &[f32]) -> Vec<f32> {
        if self.cfg.normalize_obs {
            let mut out = Vec::new();
            self.obs_rms
                .normalize_into(obs, self.cfg.obs_clip, &mut out);
            out
        } else {
            obs.to_vec()
        }
    }

    fn values_of(&mut self, norm_obs: &[f32]) -> Vec<f32> {
        self.model.critic.forward(norm_obs).to_vec()
    }

    /// The actor-critic (for inspection and tests).
    pub fn model(&self) -> &ActorCritic {
        &self.model
    }
}

impl Agent for PpoAgent {
    fn name(&self) -> &str {
        "ppo"
    }

    fn act(&mut self, obs: &[f32], mode: ActMode) -> CoreResult<Vec<f32>> {
        if self.obs_dim == 0 || !obs.len().is_multiple_of(self.obs_dim) {
            return Err(CoreError::Shape(format!(
                "observations of length {} are not rows of width {}",
                obs.len(),
                self.obs_dim
            )));
        }
        let n = obs.len() / self.obs_dim;
        let norm = self.normalized(obs);
        let mean = self.model.actor.forward(&norm).to_vec();
        if mode == ActMode::Deterministic {
            return Ok(mean);
        }
        let log_std = &self.model.log_std;
        let mut actions = Vec::with_capacity(mean.len());
        let mut log_probs = Vec::with_capacity(n);
        for row in mean.chunks(self.act_dim) {
            let mut lp = 0.0f32;
            for (&mu, &ls) in row.iter().zip(log_std) {
                let eps: f32 = StandardNormal.sample(&mut self.act_rng);
                actions.push(mu + ls.exp() * eps);
                lp += -0.5 * eps * eps - ls - HALF_LN_2PI;
            }
            log_probs.push(lp);
        }
        let values = self.values_of(&norm);
        self.pending = Some(Pending {
            norm_obs: norm,
            log_probs,
            values,
        });
        Ok(actions)
    }

    fn observe(&mut self, t: &Transition<'_>) -> CoreResult<()> {
        let p = self
            .pending
            .take()
            .ok_or_else(|| CoreError::Agent("observe() without a preceding act()".into()))?;
        self.buffer.push(StepRows {
            obs: &p.norm_obs,
            actions: t.actions,
            log_probs: &p.log_probs,
            values: &p.values,
            rewards: t.rewards,
            terminated: t.terminated,
            truncated: t.truncated,
        })?;
        let d = self.obs_dim;
        let full = self.buffer.is_full();
        // Bootstrap values: the true final observation of truncated episodes, and the next observation of every
        // still-running environment when the rollout is complete.
        // All of them go through the critic in one batch.
        let mut envs = Vec::new();
        let mut rows = Vec::new();
        for e in 0..self.buffer.num_envs {
            let row = if t.truncated[e] && !t.terminated[e] {
                &t.final_obs[e * d..(e + 1) * d]
            } else if full && !t.terminated[e] {
                &t.next_obs[e * d..(e + 1) * d]
            } else {
                continue;
            };
            envs.push(e);
            rows.extend_from_slice(row);
        }
        if !envs.is_empty() {
            let norm = self.normalized(&rows);
            let values = self.values_of(&norm);
            for (&e, &v) in envs.iter().zip(&values) {
                self.buffer.set_next_value(e, v);
            }
        }
        if self.cfg.normalize_obs {
            self.obs_rms.update(t.obs);
        }
        Ok(())
    }

    fn ready(&self) -> bool {
        self.buffer.is_full()
    }

    fn update(&mut self) -> CoreResult<UpdateStats> {
        let stats = update::ppo_update(self)?;
        self.finish_update();
        Ok(stats)
    }

    fn save(&self, dir: &Path) -> CoreResult<()> {
        self.adam.save(&dir.join("optim.safetensors"))?;
        self.write_state(dir, true)
    }

    fn save_policy(&self, dir: &Path) -> CoreResult<()> {
        self.write_state(dir, false)
    }

    fn load(&mut self, dir: &Path) -> CoreResult<()> {
        self.load_weights(dir, true)
    }

    fn load_policy(&mut self, dir: &Path) -> CoreResult<()> {
        self.load_weights(dir, false)
    }
}

impl PpoAgent {
    /// Writes the weights and `agent.json` (with `rngs`, the random streams' positions).
    fn write_state(&self, dir: &Path, rngs: bool) -> CoreResult<()> {
        self.model.save(&dir.join("model.safetensors"))?;
        let state = AgentState {
            obs_rms: self.obs_rms.clone(),
            lr: self.lr,
            updates: self.updates,
            rngs: rngs.then(|| [RngState::of(&self.act_rng), RngState::of(&self.shuffle_rng)]),
        };
        crate::checkpoint::save_json(&dir.join("agent.json"), &state)
    }

    /// Loads weights and normaliser from `dir`, and with `optimiser` the Adam moments and random streams where they
    /// were saved.
    fn load_weights(&mut self, dir: &Path, optimiser: bool) -> CoreResult<()> {
        let mut model = self.model.clone();
        model.load(&dir.join("model.safetensors"))?;
        let mut adam = Adam::new(&model.group_lens());
        let optim = dir.join("optim.safetensors");
        if optimiser && optim.exists() {
            adam.load(&optim)?;
        } else if optimiser {
            tracing::warn!(path = %optim.display(), "no optimiser state: Adam restarts from zero moments");
        }
        let state: AgentState = crate::checkpoint::load_json(&dir.join("agent.json"))?;
        if state.obs_rms.dim() != self.obs_dim {
            return Err(CoreError::Checkpoint {
                path: dir.join("agent.json"),
                message: format!(
                    "observation dimension {} does not match {}",
                    state.obs_rms.dim(),
                    self.obs_dim
                ),
            });
        }
        self.model = model;
        self.adam = adam;
        self.obs_rms = state.obs_rms;
        self.lr = state.lr;
        self.updates = state.updates;
        if optimiser && let Some([act, shuffle]) = &state.rngs {
            self.act_rng = act.restore();
            self.shuffle_rng = shuffle.restore();
        }
        Ok(())
    }
}

impl PpoAgent {
    /// Action bounds of the environment (for agents that squash or clip).
    pub fn action_bounds(&self) -> (&[f32], &[f32]) {
        (&self.act_low, &self.act_high)
    }
}
