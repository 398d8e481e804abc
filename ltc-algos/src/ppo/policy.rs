//! The actor-critic of PPO: a diagonal Gaussian policy with a state-independent log-std, and a value network.

use burn::module::{Module, Param};
use burn::tensor::{Device, Tensor};

use ltc_core::SeedStream;

use super::config::PpoConfig;
use crate::nn::{Mlp, vector};

/// ln(2π) / 2.
pub const HALF_LN_2PI: f32 = 0.918_938_5;

/// Policy mean network, log-std parameter and value network, trained by one optimiser.
#[derive(Module, Debug)]
pub struct ActorCritic {
    /// μ(s).
    pub actor: Mlp,
    /// V(s).
    pub critic: Mlp,
    /// log σ, one per action dimension.
    pub log_std: Param<Tensor<1>>,
}

impl ActorCritic {
    /// Builds the networks for the given dimensions (orthogonal init: gain √2 hidden, 0.01 policy output,
    /// 1 value output, as Bi-DexHands and SB3).
    pub fn new(
        cfg: &PpoConfig,
        obs_dim: usize,
        act_dim: usize,
        rng: &mut SeedStream,
        device: &Device,
    ) -> Self {
        let sizes = |hidden: &[usize], out: usize| {
            let mut s = vec![obs_dim];
            s.extend_from_slice(hidden);
            s.push(out);
            s
        };
        let g = 2f32.sqrt();
        let actor = Mlp::new(
            &sizes(&cfg.actor_hidden, act_dim),
            cfg.activation,
            g,
            0.01,
            rng,
            device,
        );
        let critic = Mlp::new(
            &sizes(&cfg.critic_hidden, 1),
            cfg.activation,
            g,
            1.0,
            rng,
            device,
        );
        let log_std = Param::from_tensor(vector(&vec![cfg.init_std.ln(); act_dim], device));
        Self {
            actor,
            critic,
            log_std,
        }
    }

    /// V(s) as a 1-D tensor.
    pub fn value(&self, obs: Tensor<2>) -> Tensor<1> {
        let v = self.critic.forward(obs);
        let n = v.dims()[0];
        v.reshape([n])
    }

    /// log π(a|s) of `actions` under mean `mean` (both `batch × act_dim`), summed over action dimensions.
    pub fn log_prob(&self, mean: Tensor<2>, actions: Tensor<2>) -> Tensor<1> {
        let [n, d] = mean.dims();
        let log_std = self.log_std.val().reshape([1, d]);
        let z = (actions - mean) / log_std.clone().exp();
        let per_dim = z.square().mul_scalar(-0.5) - log_std - HALF_LN_2PI;
        per_dim.sum_dim(1).reshape([n])
    }

    /// Entropy of the Gaussian (the same for every state): Σ (½ + ½ ln 2π + log σ).
    pub fn entropy(&self) -> Tensor<1> {
        let d = self.log_std.val().dims()[0];
        self.log_std
            .val()
            .sum()
            .add_scalar(d as f32 * (0.5 + HALF_LN_2PI))
    }
}
