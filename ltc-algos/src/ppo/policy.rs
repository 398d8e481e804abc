//! The actor-critic of PPO: a diagonal Gaussian policy with a state-independent log-std, and a value network, all
//! on the dense engine ([`crate::nn::dense`]): plain MLPs, or with `normalization` the LTC paper's BatchNorm network.

use std::path::Path;

use ltc_core::{CoreError, CoreResult, SeedStream};

use super::config::PpoConfig;
use super::loss::gaussian_log_probs;
use crate::nn::dense::{NamedTensor, Network, load_tensors, save_tensors};

/// ln(2π) / 2.
pub const HALF_LN_2PI: f32 = 0.918_938_5;

/// Policy mean network, log-std parameter and value network, trained by one optimiser.
#[derive(Debug, Clone)]
pub struct ActorCritic {
    /// μ(s).
    pub actor: Network,
    /// V(s).
    pub critic: Network,
    /// log σ, one per action dimension.
    pub log_std: Vec<f32>,
    /// ∂loss/∂log σ.
    pub log_std_grad: Vec<f32>,
}

impl ActorCritic {
    /// Builds the networks for the given dimensions (orthogonal init: gain √2 hidden, 0.01 policy output,
    /// 1 value output, as Bi-DexHands and SB3). Draws actor then critic from `rng`, as the burn version did.
    pub fn new(cfg: &PpoConfig, obs_dim: usize, act_dim: usize, rng: &mut SeedStream) -> Self {
        let net = |hidden: &[usize], out: usize, out_gain: f32, rng: &mut SeedStream| {
            let (act, norm) = (cfg.activation, cfg.normalization);
            let gains = (2f32.sqrt(), out_gain);
            let net = if norm {
                Network::ltc_net(obs_dim, hidden, out, cfg.batch_norm, gains, rng)
            } else {
                Network::new(obs_dim, hidden, out, act, norm, gains.0, gains.1, rng)
            };
            net.with_l2_scale(cfg.penultimate_scale)
        };
        let actor = net(&cfg.actor_hidden, act_dim, 0.01, rng);
        let critic = net(&cfg.critic_hidden, 1, 1.0, rng);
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

    /// Whether actor and critic are the normalised (BatchNorm) networks.
    pub fn is_normalized(&self) -> bool {
        self.actor.is_normalized()
    }

    /// log π(a|s) and V(s) of rows `obs` in training mode (BatchNorm with the statistics of this batch) without
    /// moving any running statistic: the "old" values PPO's ratio and value clipping compare with (see
    /// [`super`]'s docs). For plain MLPs the same as evaluation mode.
    pub fn batch_stat_outputs(
        &mut self,
        obs: &[f32],
        actions: &[f32],
        log_probs: &mut Vec<f32>,
        values: &mut Vec<f32>,
    ) {
        let mean = self.actor.forward_batch_stats(obs);
        gaussian_log_probs(mean, &self.log_std, actions, log_probs);
        values.clear();
        values.extend_from_slice(self.critic.forward_batch_stats(obs));
    }

    /// Entropy of the Gaussian (the same for every state): Σ (½ + ½ ln 2π + log σ).
    pub fn entropy(&self) -> f32 {
        self.log_std.iter().map(|s| s + 0.5 + HALF_LN_2PI).sum()
    }

    /// Writes all parameters to `path` (safetensors: `actor.layers.*`, `critic.layers.*`, `log_std`; with
    /// normalization also the BatchNorm running statistics, `*.running_mean` / `*.running_var`) atomically.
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

    /// Reads parameters written by [`Self::save`]; every shape must match this model, and a file of the normalised
    /// network does not load into plain MLPs (nor the reverse).
    pub fn load(&mut self, path: &Path) -> CoreResult<()> {
        let file = load_tensors(path)?;
        // The first BatchNorm of the normalised actor sits at index 1 (after the first Linear).
        let saved = file.contains("actor.layers.1.running_mean");
        if saved != self.actor.has_batch_norm() {
            let says = |on: bool| if on { "with" } else { "without" };
            return Err(CoreError::Checkpoint {
                path: path.to_owned(),
                message: format!(
                    "the policy was saved {} BatchNorm layers (algo.ppo.normalization, algo.ppo.batch_norm), this \
                     agent has them {}",
                    says(saved),
                    says(self.actor.has_batch_norm())
                ),
            });
        }
        let log_std = file.get("log_std", &[self.log_std.len()])?;
        let (mut actor, mut critic) = (self.actor.clone(), self.critic.clone());
        actor.load_named(&file, "actor.")?;
        critic.load_named(&file, "critic.")?;
        (self.actor, self.critic, self.log_std) = (actor, critic, log_std);
        Ok(())
    }
}
