//! The Lyapunov critic V_L (paper §5.2.1): a network of the observation with its own Adam, trained by minimising
//! the empirical Lyapunov risk ([`super::lyapunov_risk`]) of sampled transitions and equilibrium states.
//!
//! One step stacks the batch's `s_t`, `s_{t+1}` and `s*` rows into one forward pass, so a single backward pass
//! carries the three gradients (`∂R/∂V_L(s_t)`, `∂R/∂V_L(s_{t+1})`, `∂R/∂V_L(s*)`) into the weights.

use std::path::Path;

use ltc_core::{CoreError, CoreResult, SeedStream};

use super::risk::{LyapunovRisk, lyapunov_risk};
use crate::nn::Activation;
use crate::nn::dense::{Adam, Network, clip_grad_norm, load_tensors, save_tensors};

/// V_L with its optimiser.
#[derive(Debug, Clone)]
pub struct LyapunovCritic {
    net: Network,
    adam: Adam,
    obs_dim: usize,
    /// Rows of the last step's `[s_t; s_{t+1}; s*]` stack (reused).
    stack: Vec<f32>,
}

impl LyapunovCritic {
    /// A critic for `obs_dim` inputs with hidden sizes `hidden` (orthogonal init, gain √2 hidden and 1 output, as
    /// the value network), drawn from `rng`. With `normalization` it is the paper's Lyapunov network: Linear →
    /// BatchNorm1d → ELU blocks, the penultimate L2 normalisation and a Linear output (training steps use batch
    /// statistics over the stacked `[s_t; s_{t+1}; s*]` rows, [`Self::values`] the running ones).
    pub fn new(
        obs_dim: usize,
        hidden: &[usize],
        activation: Activation,
        normalization: bool,
        rng: &mut SeedStream,
    ) -> Self {
        let net = Network::new(
            obs_dim,
            hidden,
            1,
            activation,
            normalization,
            2f32.sqrt(),
            1.0,
            rng,
        );
        let adam = Adam::new(&[net.params().len()]);
        Self {
            net,
            adam,
            obs_dim,
            stack: Vec::new(),
        }
    }

    /// The network (for inspection and tests).
    pub fn net(&self) -> &Network {
        &self.net
    }

    /// V_L of every row of `obs` (`batch × obs_dim`).
    pub fn values(&mut self, obs: &[f32]) -> Vec<f32> {
        self.net.forward(obs).to_vec()
    }

    /// One Adam step (learning rate `lr`, global gradient norm clipped to `max_grad_norm`) on the Lyapunov risk of
    /// transitions `obs → next_obs` (equal row counts, the true next observations) and equilibria `eq_obs`, with
    /// control period `dt`. Returns the risk before the step.
    pub fn train_step(
        &mut self,
        obs: &[f32],
        next_obs: &[f32],
        eq_obs: &[f32],
        dt: f32,
        lr: f64,
        max_grad_norm: f32,
    ) -> CoreResult<LyapunovRisk> {
        let d = self.obs_dim;
        if obs.is_empty()
            || obs.len() != next_obs.len()
            || eq_obs.is_empty()
            || !obs.len().is_multiple_of(d)
            || !eq_obs.len().is_multiple_of(d)
        {
            return Err(CoreError::Shape(format!(
                "Lyapunov step: {} / {} / {} values are not non-empty, equal rows of width {d}",
                obs.len(),
                next_obs.len(),
                eq_obs.len()
            )));
        }
        let (n, m) = (obs.len() / d, eq_obs.len() / d);
        self.stack.clear();
        self.stack.extend_from_slice(obs);
        self.stack.extend_from_slice(next_obs);
        self.stack.extend_from_slice(eq_obs);
        let out = self.net.forward_train(&self.stack).to_vec();
        let risk = lyapunov_risk(&out[..n], &out[n..2 * n], &out[2 * n..2 * n + m], dt);
        let mut d_out = Vec::with_capacity(out.len());
        d_out.extend_from_slice(&risk.grad_v);
        d_out.extend_from_slice(&risk.grad_v_next);
        d_out.extend_from_slice(&risk.grad_v_eq);
        self.net.zero_grad();
        self.net.backward(&d_out, None);
        let (params, grads) = self.net.params_and_grads();
        clip_grad_norm(&mut [&mut *grads], max_grad_norm);
        self.adam.step(lr, &mut [(params, &*grads)])?;
        Ok(risk)
    }

    /// Writes the weights (`lyapunov.safetensors`) and Adam's moments (`lyapunov_optim.safetensors`) into `dir`.
    pub fn save(&self, dir: &Path) -> CoreResult<()> {
        let tensors = self.net.named_tensors("lyapunov.");
        save_tensors(&dir.join("lyapunov.safetensors"), &tensors, None)?;
        self.adam.save(&dir.join("lyapunov_optim.safetensors"))
    }

    /// Reads what [`Self::save`] wrote; shapes must match this critic.
    pub fn load(&mut self, dir: &Path) -> CoreResult<()> {
        let file = load_tensors(&dir.join("lyapunov.safetensors"))?;
        let mut net = self.net.clone();
        net.load_named(&file, "lyapunov.")?;
        let mut adam = Adam::new(&[net.params().len()]);
        adam.load(&dir.join("lyapunov_optim.safetensors"))?;
        self.net = net;
        self.adam = adam;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use ltc_core::rng_for;
    use rand::RngExt;

    /// x_{t+1} = 0.8 x_t in 2-D: stable at 0. Training makes V_L positive away from 0, near 0 at 0 and decreasing
    /// along trajectories, so the risk falls by orders of magnitude.
    #[test]
    fn learns_a_lyapunov_function_of_a_stable_linear_system() {
        let mut rng = rng_for(7, "test", 0);
        let mut critic = LyapunovCritic::new(2, &[32, 32], Activation::Elu, false, &mut rng);
        let mut data = rng_for(7, "data", 0);
        let (mut first, mut last) = (None, 0.0);
        for _ in 0..600 {
            let obs: Vec<f32> = (0..128).map(|_| data.random_range(-1.0f32..1.0)).collect();
            let next: Vec<f32> = obs.iter().map(|x| 0.8 * x).collect();
            let r = critic
                .train_step(&obs, &next, &[0.0, 0.0], 0.1, 3e-3, 1.0)
                .expect("step");
            first.get_or_insert(r.risk);
            last = r.risk;
        }
        let first = first.expect("ran");
        assert!(last < 0.05 * first && last < 0.05, "risk {first} -> {last}");
        let v = critic.values(&[0.0, 0.0, 0.8, -0.6]);
        assert!(
            v[0].abs() < 0.05 && v[1] > v[0],
            "V_L(0) = {}, V_L(far) = {}",
            v[0],
            v[1]
        );
    }

    #[test]
    fn save_load_round_trip_continues_bit_identically() {
        let dir = std::env::temp_dir().join(format!("ltc_lyap_{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("dir");
        let mut a = LyapunovCritic::new(2, &[8], Activation::Elu, false, &mut rng_for(1, "t", 0));
        let (obs, next) = ([0.5f32, -0.2, 0.1, 0.9], [0.4f32, -0.1, 0.0, 0.7]);
        a.train_step(&obs, &next, &[0.0, 0.0], 0.1, 1e-2, 1.0)
            .expect("step");
        a.save(&dir).expect("save");
        let mut b = LyapunovCritic::new(2, &[8], Activation::Elu, false, &mut rng_for(2, "t", 0));
        b.load(&dir).expect("load");
        let ra = a
            .train_step(&obs, &next, &[0.0, 0.0], 0.1, 1e-2, 1.0)
            .expect("a");
        let rb = b
            .train_step(&obs, &next, &[0.0, 0.0], 0.1, 1e-2, 1.0)
            .expect("b");
        assert_eq!(ra, rb);
        assert_eq!(a.net().params(), b.net().params());
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn mismatched_batches_are_rejected() {
        let mut c = LyapunovCritic::new(2, &[4], Activation::Elu, false, &mut rng_for(1, "t", 0));
        assert!(
            c.train_step(&[0.0; 4], &[0.0; 2], &[0.0; 2], 0.1, 1e-3, 1.0)
                .is_err()
        );
        assert!(
            c.train_step(&[0.0; 4], &[0.0; 4], &[], 0.1, 1e-3, 1.0)
                .is_err()
        );
    }
}
