//! Trust Region Policy Optimization (Schulman et al. 2015) as sb3-contrib implements it. Each update moves the
//! Gaussian policy (mean network and state-independent log σ) along the natural gradient: the surrogate's gradient
//! g, the direction s = F⁻¹g by conjugate gradient on Fisher-vector products of the mean KL, the step
//! √(2 δ / sᵀFs) · s with δ = `target_kl`, shrunk by a backtracking line search until the surrogate improves and
//! the KL stays below δ (or the old policy is kept). The value network is then fitted by regression with Adam.
//!
//! Acting, the rollout, observation normalisation and checkpoints are PPO's ([`PpoAgent`], built from
//! [`TrpoConfig::as_ppo`]): the two differ only in the update. The networks are plain MLPs (the Fisher-vector
//! product needs the MLP's Jacobian-vector product, [`crate::nn::dense::DenseMlp::jvp`]).

mod config;
pub mod natural;
#[cfg(test)]
mod tests;
mod update;

pub use config::TrpoConfig;

use std::path::Path;

use ltc_core::{ActMode, AdvantageEstimator, Agent, CoreResult, EnvSpec, Transition, UpdateStats};

use crate::ppo::PpoAgent;

/// A TRPO agent for `num_envs` parallel environments.
pub struct TrpoAgent {
    ppo: PpoAgent,
    cfg: TrpoConfig,
}

impl TrpoAgent {
    /// A new agent; every random stream derives from `seed` (the same streams as PPO's: weights, actions, the value
    /// regression's minibatches).
    pub fn new(
        cfg: TrpoConfig,
        spec: &EnvSpec,
        num_envs: usize,
        estimator: Box<dyn AdvantageEstimator>,
        seed: u64,
    ) -> Self {
        let ppo = PpoAgent::new(cfg.as_ppo(), spec, num_envs, estimator, seed);
        Self { ppo, cfg }
    }

    /// The configuration.
    pub fn config(&self) -> &TrpoConfig {
        &self.cfg
    }

    /// The actor-critic (for inspection and tests).
    pub fn model(&self) -> &crate::ppo::ActorCritic {
        self.ppo.model()
    }
}

impl Agent for TrpoAgent {
    fn name(&self) -> &str {
        "trpo"
    }

    fn act(&mut self, obs: &[f32], mode: ActMode) -> CoreResult<Vec<f32>> {
        self.ppo.act(obs, mode)
    }

    fn observe(&mut self, t: &Transition<'_>) -> CoreResult<()> {
        self.ppo.observe(t)
    }

    fn ready(&self) -> bool {
        self.ppo.ready()
    }

    fn update(&mut self) -> CoreResult<UpdateStats> {
        let stats = update::trpo_update(&mut self.ppo, &self.cfg)?;
        self.ppo.finish_update();
        Ok(stats)
    }

    fn save(&self, dir: &Path) -> CoreResult<()> {
        self.ppo.save(dir)
    }

    fn save_policy(&self, dir: &Path) -> CoreResult<()> {
        self.ppo.save_policy(dir)
    }

    fn load(&mut self, dir: &Path) -> CoreResult<()> {
        self.ppo.load(dir)
    }

    fn load_policy(&mut self, dir: &Path) -> CoreResult<()> {
        self.ppo.load_policy(dir)
    }
}
