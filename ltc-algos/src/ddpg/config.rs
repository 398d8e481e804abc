//! `[algo.ddpg]`: DDPG's hyperparameters. Defaults are rl-baselines3-zoo's Pendulum-v1 DDPG (`hyperparams/ddpg.yml`:
//! γ 0.98, buffer 200k, 10k warm-up steps, Gaussian noise σ 0.1, lr 1e-3, [400, 300]) on top of Stable-Baselines3's
//! DDPG defaults (batch 256, τ 0.005, one gradient step per env step); TD3's target-policy smoothing and delayed
//! actor updates are off, as in SB3's DDPG.

use ltc_core::{ConfigError, check_positive, check_range};
use serde::{Deserialize, Serialize};

use crate::nn::Activation;

/// Exploration noise added to the deterministic action (in the squashed space `[-1, 1]`, then clipped).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum NoiseKind {
    /// Independent Gaussian noise N(0, σ²) per step.
    Normal,
    /// Ornstein-Uhlenbeck noise `x ← x + θ(−x)dt + σ√dt·N(0, 1)`, θ = 0.15, dt = 0.01 (SB3's), one process per env.
    OrnsteinUhlenbeck,
}

/// DDPG's hyperparameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DdpgConfig {
    /// Replay capacity in transitions (rl-zoo Pendulum: 200,000).
    pub buffer_size: usize,
    /// Transitions collected with uniform random actions before learning starts (rl-zoo Pendulum: 10,000).
    pub learning_starts: usize,
    /// Minibatch size (SB3: 256).
    pub batch_size: usize,
    /// Polyak coefficient τ of the target networks (SB3: 0.005).
    pub tau: f32,
    /// Discount factor γ (rl-zoo Pendulum: 0.98).
    pub gamma: f32,
    /// Vector steps between updates (SB3: 1).
    pub train_freq: usize,
    /// Gradient steps per update (SB3: 1).
    pub gradient_steps: usize,
    /// Adam's learning rate of actor and critic (rl-zoo Pendulum: 1e-3).
    pub learning_rate: f64,
    /// Exploration noise process.
    pub noise: NoiseKind,
    /// Noise scale σ, in the squashed action space (rl-zoo Pendulum: 0.1).
    pub noise_std: f32,
    /// Hidden sizes of the actor and the critic (rl-zoo Pendulum: [400, 300]).
    pub hidden: Vec<usize>,
    /// Hidden activation (SB3: ReLU).
    pub activation: Activation,
    /// Save the replay buffer in checkpoints (needed for a bit-identical continuation; can be large).
    pub save_replay: bool,
}

impl Default for DdpgConfig {
    fn default() -> Self {
        Self {
            buffer_size: 200_000,
            learning_starts: 10_000,
            batch_size: 256,
            tau: 0.005,
            gamma: 0.98,
            train_freq: 1,
            gradient_steps: 1,
            learning_rate: 1e-3,
            noise: NoiseKind::Normal,
            noise_std: 0.1,
            hidden: vec![400, 300],
            activation: Activation::Relu,
            save_replay: true,
        }
    }
}

impl DdpgConfig {
    /// Checks every value's range; `prefix` is the table's dotted path (`algo.ddpg`).
    pub fn validate(&self, prefix: &str) -> Result<(), ConfigError> {
        let k = |name: &str| format!("{prefix}.{name}");
        check_positive(&k("buffer_size"), self.buffer_size)?;
        check_positive(&k("batch_size"), self.batch_size)?;
        check_range(&k("tau"), self.tau, 0.0, 1.0)?;
        check_range(&k("gamma"), self.gamma, 0.0, 1.0)?;
        check_positive(&k("train_freq"), self.train_freq)?;
        check_positive(&k("gradient_steps"), self.gradient_steps)?;
        check_range(&k("learning_rate"), self.learning_rate, 1e-12, 1.0)?;
        check_range(&k("noise_std"), self.noise_std, 0.0, 10.0)?;
        if self.hidden.is_empty() || self.hidden.contains(&0) {
            return Err(ConfigError::new(
                k("hidden"),
                "allowed: a non-empty list of positive layer sizes",
            ));
        }
        Ok(())
    }
}
