//! `[algo.trpo]`: TRPO's hyperparameters. Defaults are sb3-contrib's `TRPO` (v2.x) and its `MlpPolicy`; the
//! committed configs override them from rl-baselines3-zoo (`configs/pendulum_trpo.toml`) and Bi-DexHands'
//! `cfg/trpo/config.yaml` (`configs/catch_underarm_trpo.toml`).

use ltc_core::{ConfigError, check_positive, check_range};
use serde::{Deserialize, Serialize};

use crate::nn::Activation;
use crate::ppo::{LrSchedule, PpoConfig};

/// TRPO's hyperparameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TrpoConfig {
    /// Rollout length per environment between updates (sb3-contrib `n_steps`: 2048).
    pub num_steps: usize,
    /// Discount factor γ (sb3-contrib: 0.99).
    pub gamma: f32,
    /// GAE's λ (sb3-contrib: 0.95).
    pub gae_lambda: f32,
    /// Advantage estimator by name (`ltc-bench list`); sb3-contrib uses GAE.
    pub advantage_estimator: String,
    /// Normalise advantages to mean 0, std 1 over the rollout (sb3-contrib `normalize_advantage`: true).
    pub normalize_advantages: bool,
    /// Adam's learning rate of the value network (sb3-contrib: 1e-3). The policy moves by the natural-gradient
    /// step only.
    pub learning_rate: f64,
    /// Passes of value regression over each rollout (sb3-contrib `n_critic_updates`: 10).
    pub n_critic_updates: usize,
    /// Minibatch size of the value regression (sb3-contrib `batch_size`: 128); the rollout is split into
    /// `ceil(rollout / batch_size)` equal minibatches.
    pub batch_size: usize,
    /// Conjugate-gradient iterations for the natural-gradient direction (sb3-contrib `cg_max_steps`: 15).
    pub cg_max_steps: usize,
    /// Damping added to the Fisher-vector product, F + damping·I (sb3-contrib `cg_damping`: 0.1).
    pub cg_damping: f32,
    /// The trust region: the mean KL(π_new ‖ π_old) a step may reach (sb3-contrib `target_kl`: 0.01;
    /// Bi-DexHands `max_kl`).
    pub target_kl: f32,
    /// Factor by which the line search shrinks the step after a rejection (sb3-contrib: 0.8).
    pub line_search_shrinking_factor: f32,
    /// Steps the line search tries before it keeps the old policy (sb3-contrib: 10).
    pub line_search_max_iter: usize,
    /// Keep a running mean/std of observations and feed normalised observations to the networks (sb3-contrib:
    /// none, the `VecNormalize` wrapper is separate; we default to false as it does).
    pub normalize_obs: bool,
    /// Clip normalised observations to ±this.
    pub obs_clip: f32,
    /// Hidden layer sizes of the policy network (SB3 `MlpPolicy`: [64, 64]).
    pub actor_hidden: Vec<usize>,
    /// Hidden layer sizes of the value network (SB3 `MlpPolicy`: [64, 64]).
    pub critic_hidden: Vec<usize>,
    /// Hidden activation of both networks (SB3 `MlpPolicy`: tanh).
    pub activation: Activation,
    /// Initial standard deviation of the state-independent Gaussian policy (SB3 `log_std_init` 0: 1.0).
    pub init_std: f32,
}

impl Default for TrpoConfig {
    fn default() -> Self {
        Self {
            num_steps: 2048,
            gamma: 0.99,
            gae_lambda: 0.95,
            advantage_estimator: "gae".into(),
            normalize_advantages: true,
            learning_rate: 1e-3,
            n_critic_updates: 10,
            batch_size: 128,
            cg_max_steps: 15,
            cg_damping: 0.1,
            target_kl: 0.01,
            line_search_shrinking_factor: 0.8,
            line_search_max_iter: 10,
            normalize_obs: false,
            obs_clip: 5.0,
            actor_hidden: vec![64, 64],
            critic_hidden: vec![64, 64],
            activation: Activation::Tanh,
            init_std: 1.0,
        }
    }
}

impl TrpoConfig {
    /// Checks every value's range; `prefix` is the table's dotted path (for example `algo.trpo`).
    pub fn validate(&self, prefix: &str) -> Result<(), ConfigError> {
        let k = |name: &str| format!("{prefix}.{name}");
        check_positive(&k("num_steps"), self.num_steps)?;
        check_range(&k("gamma"), self.gamma, 0.0, 1.0)?;
        check_range(&k("gae_lambda"), self.gae_lambda, 0.0, 1.0)?;
        check_range(&k("learning_rate"), self.learning_rate, 1e-12, 1.0)?;
        check_positive(&k("n_critic_updates"), self.n_critic_updates)?;
        check_positive(&k("batch_size"), self.batch_size)?;
        check_positive(&k("cg_max_steps"), self.cg_max_steps)?;
        check_range(&k("cg_damping"), self.cg_damping, 0.0, 1e6)?;
        check_positive(&k("target_kl"), self.target_kl)?;
        check_range(
            &k("line_search_shrinking_factor"),
            self.line_search_shrinking_factor,
            1e-6,
            0.999_999,
        )?;
        check_positive(&k("line_search_max_iter"), self.line_search_max_iter)?;
        check_positive(&k("obs_clip"), self.obs_clip)?;
        check_positive(&k("init_std"), self.init_std)?;
        for (name, layers) in [
            ("actor_hidden", &self.actor_hidden),
            ("critic_hidden", &self.critic_hidden),
        ] {
            if layers.is_empty() || layers.contains(&0) {
                return Err(ConfigError::new(
                    k(name),
                    "allowed: a non-empty list of positive layer sizes",
                ));
            }
        }
        Ok(())
    }

    /// The rollout, acting and value-network settings as a [`PpoConfig`], for the actor-critic and rollout that
    /// TRPO shares with PPO. The PPO-only keys (clipping, epochs, schedule) keep defaults nothing reads.
    pub(crate) fn as_ppo(&self) -> PpoConfig {
        PpoConfig {
            num_steps: self.num_steps,
            gamma: self.gamma,
            gae_lambda: self.gae_lambda,
            advantage_estimator: self.advantage_estimator.clone(),
            normalize_advantages: self.normalize_advantages,
            learning_rate: self.learning_rate,
            lr_schedule: LrSchedule::Fixed,
            normalize_obs: self.normalize_obs,
            obs_clip: self.obs_clip,
            actor_hidden: self.actor_hidden.clone(),
            critic_hidden: self.critic_hidden.clone(),
            activation: self.activation,
            normalization: false,
            init_std: self.init_std,
            ..PpoConfig::default()
        }
    }
}
