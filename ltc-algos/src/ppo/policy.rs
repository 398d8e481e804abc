//! The actor-critic of PPO: a diagonal Gaussian policy with a state-independent log-std, and a value network, all
//! on the dense engine ([`crate::nn::dense`]).

use std::path::Path;

use ltc_core::{CoreResult, SeedStream};

use super::config::PpoConfig;
use crate::nn::dense::{DenseMlp, NamedTensor, load_tensors, save_tensors};

/// ln(2π) / 2.
pub const HALF_LN_2PI: f32 = 0.918_938_5;

/// Policy mean network, log-std parameter and value network, trained by one optimiser.
#[derive(Debug, Clone)]
pub struct ActorCritic {
    /// μ(s).
    pub actor: DenseMlp,
    /// V(s).
    pub critic: DenseMlp,
    /// log σ, one per action dimension.
    pub log_std: Vec<f32>,
    /// ∂loss/∂log σ.
    pub log_std_grad: Vec<f32>,
}

impl ActorCritic {
    /// Builds the networks for the given dimensions (orthogonal init: gain √2 hidden, 0.01 policy output,
    /// 1 value output, as Bi-DexHands and SB3). Draws actor then critic from `rng`, as the burn version did.
    pub fn new(cfg: &PpoConfig, obs_dim: usize, act_dim: usize, rng: &mut SeedStream) -> Self {
        let sizes = |hidden: &[usize], out: usize| {
            let mut s = vec![obs_dim];
            s.extend_from_slice(hidden);
            s.push(out);
            s
        };
        let g = 2f32.sqrt();
        let actor = DenseMlp::new(
            &sizes(&cfg.actor_hidden, act_dim),
            cfg.activation,
            g,
            0.01,
            rng,
        );
        let critic = DenseMlp::new(&sizes(&cfg.critic_hidden, 1), cfg.activation, g, 1.0, rng);
        Self {
            actor,
            critic,
            log_std: vec![cfg.init_std.ln(); act_dim],
            log_std_grad: vec![0.0; act_dim],
        }
    }

    /// Parameter-group lengths in optimiser order: actor, critic, log σ.
    pub fn group_lens(&self) -> [usize; 3] {
        [
            self.actor.params().len(),
            self.critic.params().len(),
            self.log_std.len(),
        ]
    }

    /// Sets all gradients to zero.
    pub fn zero_grad(&mut self) {
        self.actor.zero_grad();
        self.critic.zero_grad();
        self.log_std_grad.fill(0.0);
    }

    /// Entropy of the Gaussian (the same for every state): Σ (½ + ½ ln 2π + log σ).
    pub fn entropy(&self) -> f32 {
        self.log_std.iter().map(|s| s + 0.5 + HALF_LN_2PI).sum()
    }

    /// Writes all parameters to `path` (safetensors: `actor.layers.*`, `critic.layers.*`, `log_std`) atomically.
    pub fn save(&self, path: &Path) -> CoreResult<()> {
        let mut tensors = self.actor.named_tensors("actor.");
        tensors.extend(self.critic.named_tensors("critic."));
        tensors.push(NamedTensor::new(
            "log_std",
            vec![self.log_std.len()],
            &self.log_std,
        ));
        save_tensors(path, &tensors, None)
    }

    /// Reads parameters written by [`Self::save`]; every shape must match this model.
    pub fn load(&mut self, path: &Path) -> CoreResult<()> {
        let file = load_tensors(path)?;
        let log_std = file.get("log_std", &[self.log_std.len()])?;
        let (mut actor, mut critic) = (self.actor.clone(), self.critic.clone());
        actor.load_named(&file, "actor.")?;
        critic.load_named(&file, "critic.")?;
        (self.actor, self.critic, self.log_std) = (actor, critic, log_std);
        Ok(())
    }
}
