//! `[algo.ppo]`: PPO's hyperparameters. Defaults follow Bi-DexHands' PPO (`cfg/ppo/config.yaml`) where they apply.

use ltc_core::{ConfigError, check_positive, check_range};
use serde::{Deserialize, Serialize};

use crate::nn::Activation;

/// How the learning rate evolves.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LrSchedule {
    /// Constant `learning_rate`.
    Fixed,
    /// Bi-DexHands' KL-adaptive rule, checked every minibatch: ÷1.5 when KL > 2·`desired_kl` (not below `lr_min`),
    /// ×1.5 when KL < `desired_kl`/2 (not above `lr_max`).
    Adaptive,
}

/// PPO's hyperparameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PpoConfig {
    /// Rollout length per environment between updates (Bi-DexHands `nsteps`).
    pub num_steps: usize,
    /// Passes over each rollout (`noptepochs`).
    pub num_epochs: usize,
    /// Minibatches per epoch (`nminibatches`).
    pub num_minibatches: usize,
    /// Clipping range ε of the surrogate objective.
    pub clip_eps: f32,
    /// Clip the value update to ±`clip_eps` around the old value (`use_clipped_value_loss`).
    pub clip_value_loss: bool,
    /// Discount factor γ.
    pub gamma: f32,
    /// GAE's λ.
    pub gae_lambda: f32,
    /// Advantage estimator by name (`ltc-bench list` shows them).
    pub advantage_estimator: String,
    /// Normalise advantages to mean 0, std 1 over the whole rollout (as Bi-DexHands).
    pub normalize_advantages: bool,
    /// Weight of the value loss (Bi-DexHands: 2).
    pub value_loss_coef: f32,
    /// Weight of the entropy bonus.
    pub entropy_coef: f32,
    /// Weight of rl_games' bound loss on the policy means, Σ_j max(μ_j − b⁺_j, 0)² + min(μ_j − b⁻_j, 0)² averaged
    /// over the minibatch, with soft bounds b± = centre ± 1.1 × half-width of the env's action bounds
    /// ([`super::loss::bounds_loss`]). It pulls back means that drift past the bounds, where the env's clip hides
    /// the exploration noise and the surrogate's gradient vanishes. 0 turns it off: our default, as Bi-DexHands'
    /// PPO has none (IsaacGymEnvs' rl_games configs use 1e-4).
    pub bounds_loss_coef: f32,
    /// Global gradient-norm clip over all parameters.
    pub max_grad_norm: f32,
    /// Adam's (initial) learning rate.
    pub learning_rate: f64,
    /// Learning-rate schedule.
    pub lr_schedule: LrSchedule,
    /// Target KL of the adaptive schedule.
    pub desired_kl: f64,
    /// Lower bound of the adaptive learning rate.
    pub lr_min: f64,
    /// Upper bound of the adaptive learning rate.
    pub lr_max: f64,
    /// Keep a running mean/std of observations and feed normalised observations to the networks.
    pub normalize_obs: bool,
    /// Clip normalised observations to ±this.
    pub obs_clip: f32,
    /// Hidden layer sizes of the policy network.
    pub actor_hidden: Vec<usize>,
    /// Hidden layer sizes of the value network.
    pub critic_hidden: Vec<usize>,
    /// Hidden activation of both networks (`elu` when `normalization` is on).
    pub activation: Activation,
    /// The LTC paper's "network structure parameter normalization" (ablation c): actor and critic become
    /// Linear → BatchNorm1d → ELU blocks of the `actor_hidden` / `critic_hidden` sizes, the penultimate L2
    /// normalisation of Bjorck et al. 2021 and a Linear output ([`crate::nn::dense::DenseNet::ltc`]). False: the
    /// plain MLP (our default, PPO as Bi-DexHands).
    pub normalization: bool,
    /// Length of the actor's and value network's penultimate features after the L2 normalisation (with
    /// `normalization` only; the Lyapunov critic keeps 1): 1.0 is the
    /// paper's unit sphere. Our addition for the ablation-c study (`results/ltc_catch/README.md`): √width (for
    /// example 11.31 for 128) gives the output layer features of RMS 1, so that an Adam step moves the policy mean
    /// about as much as on the plain MLP.
    pub penultimate_scale: f32,
    /// With `normalization`: keep the BatchNorm1d layers (true, the paper's network). False drops them and keeps the
    /// Linear → ELU blocks and the penultimate L2 normalisation: our study variant, to tell BatchNorm's part in
    /// ablation c from the L2 normalisation's (`results/ltc_catch/README.md`).
    pub batch_norm: bool,
    /// Initial standard deviation of the state-independent Gaussian policy (Bi-DexHands: 0.8).
    pub init_std: f32,
}

impl Default for PpoConfig {
    fn default() -> Self {
        Self {
            num_steps: 8,
            num_epochs: 5,
            num_minibatches: 4,
            clip_eps: 0.2,
            clip_value_loss: false,
            gamma: 0.96,
            gae_lambda: 0.95,
            advantage_estimator: "gae".into(),
            normalize_advantages: true,
            value_loss_coef: 2.0,
            entropy_coef: 0.0,
            bounds_loss_coef: 0.0,
            max_grad_norm: 1.0,
            learning_rate: 3e-4,
            lr_schedule: LrSchedule::Adaptive,
            desired_kl: 0.016,
            lr_min: 1e-5,
            lr_max: 1e-2,
            normalize_obs: true,
            obs_clip: 5.0,
            actor_hidden: vec![1024, 1024, 512],
            critic_hidden: vec![1024, 1024, 512],
            activation: Activation::Elu,
            normalization: false,
            penultimate_scale: 1.0,
            batch_norm: true,
            init_std: 0.8,
        }
    }
}

impl PpoConfig {
    /// Checks every value's range; `prefix` is the table's dotted path (for example `algo.ppo`).
    pub fn validate(&self, prefix: &str) -> Result<(), ConfigError> {
        let k = |name: &str| format!("{prefix}.{name}");
        check_positive(&k("num_steps"), self.num_steps)?;
        check_positive(&k("num_epochs"), self.num_epochs)?;
        check_positive(&k("num_minibatches"), self.num_minibatches)?;
        check_range(&k("clip_eps"), self.clip_eps, 1e-6, 1.0)?;
        check_range(&k("gamma"), self.gamma, 0.0, 1.0)?;
        check_range(&k("gae_lambda"), self.gae_lambda, 0.0, 1.0)?;
        check_range(&k("value_loss_coef"), self.value_loss_coef, 0.0, 1e6)?;
        check_range(&k("entropy_coef"), self.entropy_coef, -1e6, 1e6)?;
        check_range(&k("bounds_loss_coef"), self.bounds_loss_coef, 0.0, 1e6)?;
        check_positive(&k("max_grad_norm"), self.max_grad_norm)?;
        check_range(&k("learning_rate"), self.learning_rate, 1e-12, 1.0)?;
        check_positive(&k("desired_kl"), self.desired_kl)?;
        check_range(&k("lr_min"), self.lr_min, 0.0, self.lr_max)?;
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
        check_positive(&k("penultimate_scale"), self.penultimate_scale)?;
        if !self.normalization && !self.batch_norm {
            return Err(ConfigError::new(
                k("batch_norm"),
                format!(
                    "false with {} = false; allowed: true (only the normalised network has BatchNorm layers)",
                    k("normalization")
                ),
            ));
        }
        if !self.normalization && self.penultimate_scale != 1.0 {
            return Err(ConfigError::new(
                k("penultimate_scale"),
                format!(
                    "{} with {} = false; allowed: 1.0 (only the normalised network has a penultimate L2 \
                     normalisation)",
                    self.penultimate_scale,
                    k("normalization")
                ),
            ));
        }
        if self.normalization && self.activation != Activation::Elu {
            return Err(ConfigError::new(
                k("activation"),
                format!(
                    "`{}` with {} = true; allowed: elu (the normalised network's blocks are Linear → BatchNorm1d → \
                     ELU)",
                    format!("{:?}", self.activation).to_lowercase(),
                    k("normalization")
                ),
            ));
        }
        Ok(())
    }
}
