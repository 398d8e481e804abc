//! Deep Deterministic Policy Gradient (Lillicrap et al. 2015), as Stable-Baselines3's DDPG: a deterministic tanh
//! actor, one Q critic, polyak-averaged target networks of both, Gaussian (or Ornstein-Uhlenbeck) exploration noise,
//! seeded uniform warm-up actions, a replay buffer. TD3's target smoothing and delayed actor are off.
//!
//! One gradient step: `y = r + γ (1 − d) Q'(s', μ'(s'))`; the critic minimises `mean (Q(s, a) − y)²`; the actor
//! maximises `mean Q(s, μ(s))` through the updated critic; then both targets move by τ. Actions are stored in the
//! squashed space `[-1, 1]` and scaled to the env's bounds only for the env.

mod config;

pub use config::{DdpgConfig, NoiseKind};

use std::path::Path;

use rand_distr::{Distribution, StandardNormal};
use serde::{Deserialize, Serialize};

use ltc_core::{
    ActMode, Agent, CoreError, CoreResult, EnvSpec, ReplayBuffer, RngState, SeedStream, Transition,
    UpdateStats, rng_for,
};

use crate::nn::dense::{Adam, DenseMlp, load_tensors, save_tensors};
use crate::offpolicy::{
    concat_rows, load_replay, polyak_update, save_replay, scale_rows, uniform_actions,
};

/// SB3's Ornstein-Uhlenbeck constants.
const OU_THETA: f32 = 0.15;
const OU_DT: f32 = 1e-2;

#[derive(Debug, Clone, Serialize, Deserialize)]
struct DdpgState {
    gradient_steps: u64,
    since_update: usize,
    ou: Vec<f32>,
    rngs: [RngState; 2],
    replay_pos_len: Option<(usize, usize)>,
}

/// A DDPG agent.
pub struct DdpgAgent {
    cfg: DdpgConfig,
    obs_dim: usize,
    act_dim: usize,
    act_low: Vec<f32>,
    act_high: Vec<f32>,
    actor: DenseMlp,
    critic: DenseMlp,
    actor_target: DenseMlp,
    critic_target: DenseMlp,
    actor_adam: Adam,
    critic_adam: Adam,
    replay: ReplayBuffer,
    act_rng: SeedStream,
    sample_rng: SeedStream,
    /// Ornstein-Uhlenbeck state per env and action value (grown on first use).
    ou: Vec<f32>,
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

/// `tanh` of every actor output: the actions in `[-1, 1]`.
fn squash(out: &[f32]) -> Vec<f32> {
    out.iter().map(|x| x.tanh()).collect()
}

impl DdpgAgent {
    /// A new agent; every random stream derives from `seed`.
    pub fn new(cfg: DdpgConfig, spec: &EnvSpec, seed: u64) -> CoreResult<Self> {
        let (d, a) = (spec.obs_dim, spec.act_dim);
        let mut init = rng_for(seed, "init", 0);
        let g = 2f32.sqrt();
        let actor = DenseMlp::new(
            &sizes(d, &cfg.hidden, a),
            cfg.activation,
            g,
            0.01,
            &mut init,
        );
        let critic = DenseMlp::new(
            &sizes(d + a, &cfg.hidden, 1),
            cfg.activation,
            g,
            1.0,
            &mut init,
        );
        Ok(Self {
            actor_adam: Adam::new(&[actor.params().len()]),
            critic_adam: Adam::new(&[critic.params().len()]),
            actor_target: actor.clone(),
            critic_target: critic.clone(),
            replay: ReplayBuffer::new(cfg.buffer_size, d, a)?,
            act_rng: rng_for(seed, "policy", 0),
            sample_rng: rng_for(seed, "replay", 0),
            ou: Vec::new(),
            pending: None,
            gradient_steps: 0,
            since_update: 0,
            obs_dim: d,
            act_dim: a,
            act_low: spec.act_low.clone(),
            act_high: spec.act_high.clone(),
            actor,
            critic,
            cfg,
        })
    }

    fn noise(&mut self, n: usize) -> Vec<f32> {
        let sigma = self.cfg.noise_std;
        let z: Vec<f32> = (0..n)
            .map(|_| StandardNormal.sample(&mut self.act_rng))
            .collect();
        match self.cfg.noise {
            NoiseKind::Normal => z.iter().map(|x| sigma * x).collect(),
            NoiseKind::OrnsteinUhlenbeck => {
                self.ou.resize(n, 0.0);
                for (x, e) in self.ou.iter_mut().zip(&z) {
                    *x += OU_THETA * -*x * OU_DT + sigma * OU_DT.sqrt() * e;
                }
                self.ou.clone()
            }
        }
    }

    fn gradient_step(&mut self) -> CoreResult<[f64; 3]> {
        let (d, a, bsz) = (self.obs_dim, self.act_dim, self.cfg.batch_size);
        let batch = self.replay.sample(bsz, &mut self.sample_rng)?;
        let a_next = squash(self.actor_target.forward(&batch.next_obs));
        let x_next = concat_rows(&batch.next_obs, &a_next, d, a);
        let q_next = self.critic_target.forward(&x_next).to_vec();
        let y: Vec<f32> = (0..bsz)
            .map(|b| batch.rewards[b] + self.cfg.gamma * (1.0 - batch.terminated[b]) * q_next[b])
            .collect();
        // Critic: mean (Q − y)², gradient 2 (Q − y) / B.
        let x = concat_rows(&batch.obs, &batch.actions, d, a);
        let q = self.critic.forward_train(&x).to_vec();
        let mut critic_loss = 0.0f64;
        let grad: Vec<f32> = q
            .iter()
            .zip(&y)
            .map(|(&qi, &yi)| {
                critic_loss += f64::from((qi - yi) * (qi - yi)) / bsz as f64;
                2.0 * (qi - yi) / bsz as f32
            })
            .collect();
        let q_mean = q.iter().map(|&v| f64::from(v)).sum::<f64>() / bsz as f64;
        self.critic.zero_grad();
        self.critic.backward(&grad, None);
        let lr = self.cfg.learning_rate;
        let (p, g) = self.critic.params_and_grads();
        self.critic_adam.step(lr, &mut [(p, &*g)])?;
        // Actor: −mean Q(s, tanh(o(s))) through the updated critic.
        let out = self.actor.forward_train(&batch.obs).to_vec();
        let a_pi = squash(&out);
        let x_pi = concat_rows(&batch.obs, &a_pi, d, a);
        let q_pi = self.critic.forward_train(&x_pi).to_vec();
        let actor_loss = -q_pi.iter().map(|&v| f64::from(v)).sum::<f64>() / bsz as f64;
        let (ones, mut d_input) = (vec![1.0f32; bsz], Vec::new());
        self.critic.backward(&ones, Some(&mut d_input));
        let mut d_out = vec![0.0f32; bsz * a];
        for b in 0..bsz {
            for i in 0..a {
                let t = a_pi[b * a + i];
                d_out[b * a + i] = -d_input[b * (d + a) + d + i] * (1.0 - t * t) / bsz as f32;
            }
        }
        self.critic.zero_grad();
        self.actor.zero_grad();
        self.actor.backward(&d_out, None);
        let (p, g) = self.actor.params_and_grads();
        self.actor_adam.step(lr, &mut [(p, &*g)])?;
        let tau = self.cfg.tau;
        let src = self.critic.params().to_vec();
        polyak_update(self.critic_target.params_mut(), &src, tau);
        let src = self.actor.params().to_vec();
        polyak_update(self.actor_target.params_mut(), &src, tau);
        self.gradient_steps += 1;
        Ok([actor_loss, critic_loss, q_mean])
    }
}

impl Agent for DdpgAgent {
    fn name(&self) -> &str {
        "ddpg"
    }

    fn act(&mut self, obs: &[f32], mode: ActMode) -> CoreResult<Vec<f32>> {
        if !obs.len().is_multiple_of(self.obs_dim) {
            return Err(CoreError::Shape(format!(
                "observations of length {} are not rows of width {}",
                obs.len(),
                self.obs_dim
            )));
        }
        let n = obs.len() / self.obs_dim * self.act_dim;
        let squashed = match mode {
            ActMode::Deterministic => squash(self.actor.forward(obs)),
            ActMode::Explore if self.replay.len() < self.cfg.learning_starts => {
                uniform_actions(n, &mut self.act_rng)?
            }
            ActMode::Explore => {
                let mean = squash(self.actor.forward(obs));
                let noise = self.noise(n);
                mean.iter()
                    .zip(&noise)
                    .map(|(m, e)| (m + e).clamp(-1.0, 1.0))
                    .collect()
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
        // An episode that ended restarts its env's Ornstein-Uhlenbeck process.
        let a = self.act_dim;
        for (e, (&te, &tr)) in t.terminated.iter().zip(t.truncated).enumerate() {
            if (te || tr) && self.ou.len() >= (e + 1) * a {
                self.ou[e * a..(e + 1) * a].fill(0.0);
            }
        }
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
        let mut sums = [0.0f64; 3];
        for _ in 0..self.cfg.gradient_steps {
            let s = self.gradient_step()?;
            sums.iter_mut().zip(s).for_each(|(a, b)| *a += b);
        }
        let n = self.cfg.gradient_steps.max(1) as f64;
        Ok(vec![
            ("actor_loss", sums[0] / n),
            ("critic_loss", sums[1] / n),
            ("q_mean", sums[2] / n),
        ])
    }

    fn save(&self, dir: &Path) -> CoreResult<()> {
        self.save_policy(dir)?;
        let mut tensors = self.critic.named_tensors("critic.");
        tensors.extend(self.critic_target.named_tensors("critic_target."));
        tensors.extend(self.actor_target.named_tensors("actor_target."));
        save_tensors(&dir.join("targets_critic.safetensors"), &tensors, None)?;
        self.actor_adam.save(&dir.join("actor_optim.safetensors"))?;
        self.critic_adam
            .save(&dir.join("critic_optim.safetensors"))?;
        let replay_pos_len = if self.cfg.save_replay {
            Some(save_replay(&self.replay, &dir.join("replay.safetensors"))?)
        } else {
            None
        };
        let state = DdpgState {
            gradient_steps: self.gradient_steps,
            since_update: self.since_update,
            ou: self.ou.clone(),
            rngs: [RngState::of(&self.act_rng), RngState::of(&self.sample_rng)],
            replay_pos_len,
        };
        crate::checkpoint::save_json(&dir.join("ddpg.json"), &state)
    }

    fn load(&mut self, dir: &Path) -> CoreResult<()> {
        self.load_policy(dir)?;
        let file = load_tensors(&dir.join("targets_critic.safetensors"))?;
        self.critic.load_named(&file, "critic.")?;
        self.critic_target.load_named(&file, "critic_target.")?;
        self.actor_target.load_named(&file, "actor_target.")?;
        self.actor_adam.load(&dir.join("actor_optim.safetensors"))?;
        self.critic_adam
            .load(&dir.join("critic_optim.safetensors"))?;
        let state: DdpgState = crate::checkpoint::load_json(&dir.join("ddpg.json"))?;
        if let Some(pos_len) = state.replay_pos_len {
            load_replay(&mut self.replay, &dir.join("replay.safetensors"), pos_len)?;
        } else {
            tracing::warn!(
                "the checkpoint holds no replay buffer (algo.ddpg.save_replay = false): it restarts empty"
            );
        }
        self.gradient_steps = state.gradient_steps;
        self.since_update = state.since_update;
        self.ou = state.ou;
        let [a, s] = &state.rngs;
        (self.act_rng, self.sample_rng) = (a.restore(), s.restore());
        Ok(())
    }

    fn save_policy(&self, dir: &Path) -> CoreResult<()> {
        self.actor.save(&dir.join("actor.safetensors"))
    }

    fn load_policy(&mut self, dir: &Path) -> CoreResult<()> {
        self.actor.load(&dir.join("actor.safetensors"))
    }
}
