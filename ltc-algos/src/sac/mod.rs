//! Soft Actor-Critic (Haarnoja et al. 2018, "Soft Actor-Critic Algorithms and Applications"), as Stable-Baselines3
//! implements it: a tanh-squashed Gaussian actor, twin Q critics with polyak-averaged targets, automatic entropy
//! temperature, seeded uniform warm-up actions, a replay buffer. The runner owns the loop; this module owns acting,
//! storing and the update ([`update`]).
//!
//! Actions are stored in the replay buffer in the squashed space `[-1, 1]` and scaled linearly to the env's bounds
//! only when handed to the env.

mod config;
pub mod loss;
mod update;

pub use config::SacConfig;

use std::path::Path;

use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

use ltc_core::{
    ActMode, Agent, CoreError, CoreResult, EnvSpec, ReplayBuffer, RngState, SeedStream, Transition,
    UpdateStats, rng_for,
};

use crate::nn::dense::{Adam, DenseMlp, load_tensors, save_tensors};
use crate::offpolicy::{scale_rows, uniform_actions};

/// Counters and random streams saved beside the weights.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct SacState {
    log_alpha: f32,
    gradient_steps: u64,
    since_update: usize,
    rngs: [RngState; 3],
    replay_pos_len: Option<(usize, usize)>,
}

/// A SAC agent.
pub struct SacAgent {
    cfg: SacConfig,
    obs_dim: usize,
    act_dim: usize,
    act_low: Vec<f32>,
    act_high: Vec<f32>,
    actor: DenseMlp,
    critics: [DenseMlp; 2],
    targets: [DenseMlp; 2],
    actor_adam: Adam,
    critic_adam: Adam,
    alpha_adam: Adam,
    log_alpha: Vec<f32>,
    target_entropy: f32,
    replay: ReplayBuffer,
    act_rng: SeedStream,
    noise_rng: SeedStream,
    sample_rng: SeedStream,
    /// Squashed actions of the last exploring `act`, stored by `observe`.
    pending: Option<Vec<f32>>,
    gradient_steps: u64,
    since_update: usize,
}

fn sizes(input: usize, hidden: &[usize], output: usize) -> Vec<usize> {
    let mut s = vec![input];
    s.extend_from_slice(hidden);
    s.push(output);
    s
}

impl SacAgent {
    /// A new agent; every random stream derives from `seed`. The replay buffer is allocated here (check its size
    /// with [`ltc_core::check_replay_fits`] first).
    pub fn new(cfg: SacConfig, spec: &EnvSpec, seed: u64) -> CoreResult<Self> {
        let (d, a) = (spec.obs_dim, spec.act_dim);
        let mut init = rng_for(seed, "init", 0);
        let g = 2f32.sqrt();
        let actor = DenseMlp::new(
            &sizes(d, &cfg.hidden, 2 * a),
            cfg.activation,
            g,
            0.01,
            &mut init,
        );
        let q = |rng: &mut SeedStream| {
            DenseMlp::new(&sizes(d + a, &cfg.hidden, 1), cfg.activation, g, 1.0, rng)
        };
        let critics = [q(&mut init), q(&mut init)];
        let targets = critics.clone();
        let critic_lens = [critics[0].params().len(), critics[1].params().len()];
        Ok(Self {
            actor_adam: Adam::new(&[actor.params().len()]),
            critic_adam: Adam::new(&critic_lens),
            alpha_adam: Adam::new(&[1]),
            log_alpha: vec![cfg.init_ent_coef.ln()],
            target_entropy: cfg.target_entropy.unwrap_or(-(a as f32)),
            replay: ReplayBuffer::new(cfg.buffer_size, d, a)?,
            act_rng: rng_for(seed, "policy", 0),
            noise_rng: rng_for(seed, "sac_noise", 0),
            sample_rng: rng_for(seed, "replay", 0),
            pending: None,
            gradient_steps: 0,
            since_update: 0,
            obs_dim: d,
            act_dim: a,
            act_low: spec.act_low.clone(),
            act_high: spec.act_high.clone(),
            actor,
            critics,
            targets,
            cfg,
        })
    }

    /// The entropy temperature α.
    pub fn alpha(&self) -> f32 {
        self.log_alpha[0].exp()
    }

    /// Transitions in the replay buffer.
    pub fn replay_len(&self) -> usize {
        self.replay.len()
    }

    fn normal(rng: &mut SeedStream, n: usize) -> Vec<f32> {
        (0..n).map(|_| StandardNormal.sample(rng)).collect()
    }
}

impl Agent for SacAgent {
    fn name(&self) -> &str {
        "sac"
    }

    fn act(&mut self, obs: &[f32], mode: ActMode) -> CoreResult<Vec<f32>> {
        if !obs.len().is_multiple_of(self.obs_dim) {
            return Err(CoreError::Shape(format!(
                "observations of length {} are not rows of width {}",
                obs.len(),
                self.obs_dim
            )));
        }
        let (n, a) = (obs.len() / self.obs_dim, self.act_dim);
        let squashed = match mode {
            ActMode::Deterministic => {
                let out = self.actor.forward(obs);
                (0..n * a)
                    .map(|k| out[(k / a) * 2 * a + k % a].tanh())
                    .collect()
            }
            ActMode::Explore if self.replay.len() < self.cfg.learning_starts => {
                uniform_actions(n * a, &mut self.act_rng)?
            }
            ActMode::Explore => {
                let out = self.actor.forward(obs).to_vec();
                let eps = Self::normal(&mut self.act_rng, n * a);
                loss::squashed_actions(&out, &eps, a).0
            }
        };
        let scaled = scale_rows(&squashed, &self.act_low, &self.act_high);
        if mode == ActMode::Explore {
            self.pending = Some(squashed);
        }
        Ok(scaled)
    }

    fn observe(&mut self, t: &Transition<'_>) -> CoreResult<()> {
        let actions = self
            .pending
            .take()
            .ok_or_else(|| CoreError::Agent("observe() without a preceding act()".into()))?;
        self.replay
            .push(t.obs, &actions, t.rewards, t.final_obs, t.terminated)?;
        self.since_update += 1;
        Ok(())
    }

    fn ready(&self) -> bool {
        self.replay.len() >= self.cfg.learning_starts.max(1)
            && self.since_update >= self.cfg.train_freq
    }

    fn warming_up(&self) -> bool {
        self.replay.len() < self.cfg.learning_starts
    }

    fn update(&mut self) -> CoreResult<UpdateStats> {
        self.since_update = 0;
        update::sac_update(self)
    }

    fn save(&self, dir: &Path) -> CoreResult<()> {
        self.save_policy(dir)?;
        let mut tensors = Vec::new();
        for (k, (c, t)) in self.critics.iter().zip(&self.targets).enumerate() {
            tensors.extend(c.named_tensors(&format!("q{k}.")));
            tensors.extend(t.named_tensors(&format!("q{k}_target.")));
        }
        save_tensors(&dir.join("critics.safetensors"), &tensors, None)?;
        self.actor_adam.save(&dir.join("actor_optim.safetensors"))?;
        self.critic_adam
            .save(&dir.join("critic_optim.safetensors"))?;
        self.alpha_adam.save(&dir.join("alpha_optim.safetensors"))?;
        let replay_pos_len = if self.cfg.save_replay {
            Some(crate::offpolicy::save_replay(
                &self.replay,
                &dir.join("replay.safetensors"),
            )?)
        } else {
            None
        };
        let state = SacState {
            log_alpha: self.log_alpha[0],
            gradient_steps: self.gradient_steps,
            since_update: self.since_update,
            rngs: [
                RngState::of(&self.act_rng),
                RngState::of(&self.noise_rng),
                RngState::of(&self.sample_rng),
            ],
            replay_pos_len,
        };
        crate::checkpoint::save_json(&dir.join("sac.json"), &state)
    }

    fn load(&mut self, dir: &Path) -> CoreResult<()> {
        self.load_policy(dir)?;
        let file = load_tensors(&dir.join("critics.safetensors"))?;
        for k in 0..2 {
            self.critics[k].load_named(&file, &format!("q{k}."))?;
            self.targets[k].load_named(&file, &format!("q{k}_target."))?;
        }
        self.actor_adam.load(&dir.join("actor_optim.safetensors"))?;
        self.critic_adam
            .load(&dir.join("critic_optim.safetensors"))?;
        self.alpha_adam.load(&dir.join("alpha_optim.safetensors"))?;
        let state: SacState = crate::checkpoint::load_json(&dir.join("sac.json"))?;
        if let Some(pos_len) = state.replay_pos_len {
            crate::offpolicy::load_replay(
                &mut self.replay,
                &dir.join("replay.safetensors"),
                pos_len,
            )?;
        } else {
            tracing::warn!(
                "the checkpoint holds no replay buffer (algo.sac.save_replay = false): it restarts empty"
            );
        }
        self.log_alpha[0] = state.log_alpha;
        self.gradient_steps = state.gradient_steps;
        self.since_update = state.since_update;
        let [a, n, s] = &state.rngs;
        (self.act_rng, self.noise_rng, self.sample_rng) = (a.restore(), n.restore(), s.restore());
        Ok(())
    }

    fn save_policy(&self, dir: &Path) -> CoreResult<()> {
        self.actor.save(&dir.join("actor.safetensors"))
    }

    fn load_policy(&mut self, dir: &Path) -> CoreResult<()> {
        self.actor.load(&dir.join("actor.safetensors"))
    }
}
