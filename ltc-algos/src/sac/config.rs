//! `[algo.sac]`: SAC's hyperparameters. Defaults are Stable-Baselines3's SAC defaults with rl-baselines3-zoo's
//! Pendulum-v1 learning rate (`hyperparams/sac.yml`: `learning_rate: 1e-3`, everything else default).

use ltc_core::{ConfigError, check_positive, check_range};
use serde::{Deserialize, Serialize};

use crate::nn::Activation;

/// SAC's hyperparameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SacConfig {
    /// Replay capacity in transitions (SB3: 1,000,000). Its memory is computed before anything is allocated.
    pub buffer_size: usize,
    /// Transitions collected with uniform random actions before learning starts (SB3: 100).
    pub learning_starts: usize,
    /// Minibatch size of every gradient step (SB3: 256).
    pub batch_size: usize,
    /// Polyak coefficient τ of the target critics (SB3: 0.005).
    pub tau: f32,
    /// Discount factor γ (SB3: 0.99).
    pub gamma: f32,
    /// Vector steps between updates (SB3 `train_freq`: 1).
    pub train_freq: usize,
    /// Gradient steps per update (SB3: 1).
    pub gradient_steps: usize,
    /// Adam's learning rate of actor, critics and temperature (rl-zoo Pendulum: 1e-3; SB3 default 3e-4).
    pub learning_rate: f64,
    /// Tune the entropy temperature α automatically towards `target_entropy` (SB3 `ent_coef = "auto"`).
    pub auto_entropy: bool,
    /// The initial α (SB3 "auto": 1.0), or the fixed α when `auto_entropy` is off.
    pub init_ent_coef: f32,
    /// Target entropy; `None` means `−act_dim` (SB3's "auto").
    pub target_entropy: Option<f32>,
    /// Target-network update every this many gradient steps (SB3: 1).
    pub target_update_interval: usize,
    /// Hidden sizes of the actor and of each critic (SB3: [256, 256]).
    pub hidden: Vec<usize>,
    /// Hidden activation (SB3: ReLU).
    pub activation: Activation,
    /// Save the replay buffer in checkpoints (needed for a bit-identical continuation; can be large).
    pub save_replay: bool,
}

impl Default for SacConfig {
    fn default() -> Self {
        Self {
            buffer_size: 1_000_000,
            learning_starts: 100,
            batch_size: 256,
            tau: 0.005,
            gamma: 0.99,
            train_freq: 1,
            gradient_steps: 1,
            learning_rate: 1e-3,
            auto_entropy: true,
            init_ent_coef: 1.0,
            target_entropy: None,
            target_update_interval: 1,
            hidden: vec![256, 256],
            activation: Activation::Relu,
            save_replay: true,
        }
    }
}

impl SacConfig {
    /// Checks every value's range; `prefix` is the table's dotted path (`algo.sac`).
    pub fn validate(&self, prefix: &str) -> Result<(), ConfigError> {
        let k = |name: &str| format!("{prefix}.{name}");
        check_positive(&k("buffer_size"), self.buffer_size)?;
        check_positive(&k("batch_size"), self.batch_size)?;
        check_range(&k("tau"), self.tau, 0.0, 1.0)?;
        check_range(&k("gamma"), self.gamma, 0.0, 1.0)?;
        check_positive(&k("train_freq"), self.train_freq)?;
        check_positive(&k("gradient_steps"), self.gradient_steps)?;
        check_range(&k("learning_rate"), self.learning_rate, 1e-12, 1.0)?;
        check_positive(&k("init_ent_coef"), self.init_ent_coef)?;
        check_positive(&k("target_update_interval"), self.target_update_interval)?;
        if self.hidden.is_empty() || self.hidden.contains(&0) {
            return Err(ConfigError::new(
                k("hidden"),
                "allowed: a non-empty list of positive layer sizes",
            ));
        }
        Ok(())
    }
}
