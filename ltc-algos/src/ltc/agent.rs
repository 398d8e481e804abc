//! The LTC agent (paper §5): PPO whose advantage is the hybrid `β1 · A_GAE + β2 · A_L + β3 · A_I`, with a learned
//! Lyapunov critic V_L beside the actor-critic.
//!
//! Each rollout the agent stores, besides what PPO stores, the normalised `s_t`, the true next observation `s_{t+1}`
//! (the final observation where an episode ended) and the equilibrium `s*` of `s_t` (the env's
//! [`ltc_core::Equilibrium`]: for a catch task, the same state with the object resting at the goal). Its update:
//! 1. minimises the empirical Lyapunov risk over the rollout (`num_epochs` × `num_minibatches` Adam steps of V_L);
//! 2. evaluates the trained V_L on every `s_t` and `s_{t+1}` — the `lyapunov` and `lyapunov_next` signals;
//! 3. builds the configured estimator (`algo.ppo.advantage_estimator`) with the current k (linear in the run's
//!    progress, from the runner's [`Agent::set_progress`]) and runs PPO's update with it;
//! 4. reports the spread of each advantage part ([`super::part_stats`]: `adv_gae_std`, `adv_lyapunov_std`, …).
//!
//! With `beta2 = 0` V_L is neither trained nor evaluated (A_L is unused), so PPO + the intrinsic advantage costs
//! nothing extra. All observations fed to V_L go through PPO's observation normaliser, as the actor's do, and
//! `algo.ppo.normalization` (ablation c) gives V_L the same normalised network shape as the actor and critic.

use std::path::Path;

use serde::{Deserialize, Serialize};

use ltc_core::{
    ActMode, Agent, CoreError, CoreResult, EnvSpec, Equilibrium, EstimatorParams, RngState,
    SeedStream, Transition, UpdateStats, build_estimator, minibatch_indices, rng_for,
};

use super::advantage::{
    EXTRA_LYAPUNOV, EXTRA_LYAPUNOV_NEXT, LtcAdvantageParams, lyapunov_k, part_stats,
};
use super::config::LtcConfig;
use super::critic::LyapunovCritic;
use crate::nn::Activation;
use crate::ppo::PpoAgent;
use crate::registry::estimator_entries;

/// V_L's inputs of one rollout, time-major like PPO's buffer (`(t · num_envs + e) × obs_dim`).
#[derive(Debug, Default)]
struct LyapunovRollout {
    obs: Vec<f32>,
    next_obs: Vec<f32>,
    eq_obs: Vec<f32>,
}

/// Schedule state saved beside the weights.
#[derive(Debug, Clone, Serialize, Deserialize)]
struct LtcState {
    progress: f64,
    /// V_L's minibatch stream, where V_L is on.
    lyapunov_rng: Option<RngState>,
}

/// The parts V_L needs: the critic, the env's Δt and equilibrium, its minibatch stream and the rollout.
struct Lyapunov {
    critic: LyapunovCritic,
    equilibrium: Equilibrium,
    rng: SeedStream,
    rollout: LyapunovRollout,
}

/// LTC: a [`PpoAgent`] plus the Lyapunov critic and the hybrid advantage.
pub struct LtcAgent {
    ppo: PpoAgent,
    cfg: LtcConfig,
    estimator: String,
    obs_dim: usize,
    control_dt: f32,
    lyapunov: Option<Lyapunov>,
    progress: f64,
}

impl LtcAgent {
    /// An LTC agent around `ppo` (built for the same `spec`); every random stream derives from `seed`. Errors when
    /// A_L is used (`beta2 > 0`) but the env defines no equilibrium.
    pub fn new(ppo: PpoAgent, cfg: LtcConfig, spec: &EnvSpec, seed: u64) -> CoreResult<Self> {
        let estimator = ppo.config().advantage_estimator.clone();
        let lyapunov = if cfg.beta2 > 0.0 {
            let equilibrium = spec.equilibrium.clone().ok_or_else(|| {
                CoreError::Agent(format!(
                    "env `{}` defines no equilibrium state, which the Lyapunov critic needs (algo.ltc.beta2 = {})",
                    spec.id, cfg.beta2
                ))
            })?;
            if equilibrium.max_index() >= spec.obs_dim {
                return Err(CoreError::Shape(format!(
                    "env `{}`: its equilibrium rule reads index {} of a {}-value observation",
                    spec.id,
                    equilibrium.max_index(),
                    spec.obs_dim
                )));
            }
            let mut init = rng_for(seed, "lyapunov_init", 0);
            let critic = LyapunovCritic::new(
                spec.obs_dim,
                &cfg.lyapunov.hidden,
                Activation::Elu,
                ppo.config().normalization,
                &mut init,
            );
            Some(Lyapunov {
                critic,
                equilibrium,
                rng: rng_for(seed, "lyapunov_minibatch", 0),
                rollout: LyapunovRollout::default(),
            })
        } else {
            None
        };
        Ok(Self {
            ppo,
            cfg,
            estimator,
            obs_dim: spec.obs_dim,
            control_dt: spec.control_dt,
            lyapunov,
            progress: 0.0,
        })
    }

    /// The Lyapunov coefficient k at the current progress.
    pub fn k(&self) -> f32 {
        let l = &self.cfg.lyapunov;
        lyapunov_k(self.progress, l.k_start, l.k_end)
    }

    /// V_L of every row of `obs` (raw observations, normalised here as the agent does); `None` when V_L is off.
    pub fn lyapunov_values(&mut self, obs: &[f32]) -> Option<Vec<f32>> {
        let norm = self.ppo.normalized(obs);
        self.lyapunov.as_mut().map(|l| l.critic.values(&norm))
    }

    /// The estimator's parameters: PPO's γ and λ, and LTC's coefficients at the current k.
    pub fn estimator_params(&self) -> EstimatorParams {
        let base = crate::ppo::estimator_params(self.ppo.config());
        ltc_config_params(base, &self.cfg, self.k(), self.control_dt)
    }
}

/// PPO's estimator parameters `p` (γ, λ) with LTC's coefficients added (`beta1..3`, `lyapunov_alpha`,
/// `lyapunov_k` = `k`, `control_dt`, `intrinsic_k`, `part_scale`).
pub(crate) fn ltc_config_params(
    mut p: EstimatorParams,
    cfg: &LtcConfig,
    k: f32,
    control_dt: f32,
) -> EstimatorParams {
    p.coefficients = vec![
        ("beta1".into(), cfg.beta1),
        ("beta2".into(), cfg.beta2),
        ("beta3".into(), cfg.beta3),
        ("lyapunov_alpha".into(), cfg.lyapunov.alpha),
        ("lyapunov_k".into(), k),
        ("control_dt".into(), control_dt),
        ("intrinsic_k".into(), cfg.intrinsic.k),
        ("part_scale".into(), cfg.part_scale.coefficient()),
    ];
    p
}

/// Rows `idx` of a row-major matrix with `width` columns.
fn gather(data: &[f32], width: usize, idx: &[usize]) -> Vec<f32> {
    let mut out = Vec::with_capacity(idx.len() * width);
    for &i in idx {
        out.extend_from_slice(&data[i * width..(i + 1) * width]);
    }
    out
}

/// Minimises the Lyapunov risk over the stored rollout; returns the mean risk and its three terms.
fn train_lyapunov(
    l: &mut Lyapunov,
    cfg: &LtcConfig,
    obs_dim: usize,
    dt: f32,
) -> CoreResult<[f64; 4]> {
    let len = l.rollout.obs.len() / obs_dim;
    let lc = &cfg.lyapunov;
    let (mut sums, mut n) = ([0.0f64; 4], 0.0f64);
    for _ in 0..lc.num_epochs {
        for idx in minibatch_indices(len, lc.num_minibatches, &mut l.rng) {
            let obs = gather(&l.rollout.obs, obs_dim, &idx);
            let next = gather(&l.rollout.next_obs, obs_dim, &idx);
            let eq = gather(&l.rollout.eq_obs, obs_dim, &idx);
            let r =
                l.critic
                    .train_step(&obs, &next, &eq, dt, lc.learning_rate, lc.max_grad_norm)?;
            let terms = [r.risk, r.positivity, r.decrease, r.equilibrium];
            sums.iter_mut()
                .zip(terms)
                .for_each(|(s, t)| *s += f64::from(t));
            n += 1.0;
        }
    }
    Ok(sums.map(|s| s / n.max(1.0)))
}

impl Agent for LtcAgent {
    fn name(&self) -> &str {
        "ltc"
    }

    fn act(&mut self, obs: &[f32], mode: ActMode) -> CoreResult<Vec<f32>> {
        self.ppo.act(obs, mode)
    }

    fn observe(&mut self, t: &Transition<'_>) -> CoreResult<()> {
        if let Some(l) = self.lyapunov.as_mut() {
            // Normalised before PPO's observe updates the normaliser, so these rows match the ones PPO stores.
            let r = &mut l.rollout;
            r.obs.extend(self.ppo.normalized(t.obs));
            r.next_obs.extend(self.ppo.normalized(t.final_obs));
            let eq = l.equilibrium.apply_rows(t.obs, self.obs_dim);
            r.eq_obs.extend(self.ppo.normalized(&eq));
        }
        self.ppo.observe(t)
    }

    fn ready(&self) -> bool {
        self.ppo.ready()
    }

    fn set_progress(&mut self, env_steps: u64, total_env_steps: u64) {
        self.progress = env_steps as f64 / total_env_steps.max(1) as f64;
    }

    fn update(&mut self) -> CoreResult<UpdateStats> {
        let (d, dt) = (self.obs_dim, self.control_dt);
        let mut lyap_stats = None;
        if let Some(l) = self.lyapunov.as_mut() {
            let risk = train_lyapunov(l, &self.cfg, d, dt)?;
            let v = l.critic.values(&l.rollout.obs);
            let v_next = l.critic.values(&l.rollout.next_obs);
            let mean = v.iter().map(|&x| f64::from(x)).sum::<f64>() / v.len().max(1) as f64;
            lyap_stats = Some((risk, mean));
            self.ppo
                .set_extras(vec![(EXTRA_LYAPUNOV, v), (EXTRA_LYAPUNOV_NEXT, v_next)]);
            l.rollout = LyapunovRollout::default();
        }
        let params = self.estimator_params();
        let parts = {
            let extras = self.ppo.extras_view();
            part_stats(
                &self.ppo.buffer.view(&extras),
                &LtcAdvantageParams::from_estimator_params(&params)?,
            )?
        };
        let est = build_estimator(&estimator_entries(), &self.estimator, &params)?;
        self.ppo.set_estimator(est);
        let mut stats = self.ppo.update()?;
        stats.push(("lyapunov_k", f64::from(self.k())));
        if let Some((risk, mean)) = lyap_stats {
            stats.extend([
                ("lyapunov_risk", risk[0]),
                ("lyapunov_positivity", risk[1]),
                ("lyapunov_decrease", risk[2]),
                ("lyapunov_equilibrium", risk[3]),
                ("lyapunov_mean", mean),
            ]);
        }
        stats.extend(parts);
        Ok(stats)
    }

    fn save(&self, dir: &Path) -> CoreResult<()> {
        self.ppo.save(dir)?;
        if let Some(l) = &self.lyapunov {
            l.critic.save(dir)?;
        }
        let state = LtcState {
            progress: self.progress,
            lyapunov_rng: self.lyapunov.as_ref().map(|l| RngState::of(&l.rng)),
        };
        crate::checkpoint::save_json(&dir.join("ltc.json"), &state)
    }

    fn load(&mut self, dir: &Path) -> CoreResult<()> {
        self.ppo.load(dir)?;
        if let Some(l) = self.lyapunov.as_mut() {
            l.critic.load(dir)?;
        }
        let state: LtcState = crate::checkpoint::load_json(&dir.join("ltc.json"))?;
        self.progress = state.progress;
        if let (Some(l), Some(rng)) = (self.lyapunov.as_mut(), &state.lyapunov_rng) {
            l.rng = rng.restore();
        }
        Ok(())
    }

    fn save_policy(&self, dir: &Path) -> CoreResult<()> {
        self.ppo.save_policy(dir)
    }

    fn load_policy(&mut self, dir: &Path) -> CoreResult<()> {
        self.ppo.load_policy(dir)
    }
}
