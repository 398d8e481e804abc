//! The single-environment interface.
//!
//! An environment writes observations into caller-owned buffers, so a [`crate::VecEnv`] can keep all observations of
//! all its environments in one contiguous matrix. `terminated` (the MDP reached a terminal state: no bootstrapping)
//! and `truncated` (a time limit or another external cut: bootstrap from the final observation) are kept apart.

use std::ops::Range;

/// A named, contiguous block of the observation vector (for example `object_pose` at 398..405).
#[derive(Debug, Clone, PartialEq)]
pub struct ObsGroup {
    /// Name of the block.
    pub name: String,
    /// Index range inside the observation vector.
    pub range: Range<usize>,
    /// How raw values are scaled into this block (free text, for `describe`).
    pub scaling: String,
}

/// Static description of an environment: dimensions, bounds, horizon and observation layout.
#[derive(Debug, Clone, PartialEq)]
pub struct EnvSpec {
    /// Environment identifier, as in configs (`pendulum`, `overarm`, ...).
    pub id: String,
    /// Observation dimension.
    pub obs_dim: usize,
    /// Action dimension.
    pub act_dim: usize,
    /// Lower bound of each observation value (may be `-inf`).
    pub obs_low: Vec<f32>,
    /// Upper bound of each observation value (may be `inf`).
    pub obs_high: Vec<f32>,
    /// Lower bound of each action value.
    pub act_low: Vec<f32>,
    /// Upper bound of each action value.
    pub act_high: Vec<f32>,
    /// Episodes are truncated after this many steps.
    pub max_episode_steps: usize,
    /// Named observation blocks that together cover `0..obs_dim` in order.
    pub obs_groups: Vec<ObsGroup>,
}

impl EnvSpec {
    /// A spec with symmetric bounds `[-obs_bound, obs_bound]` and `[-act_bound, act_bound]` and one group `obs`.
    pub fn symmetric(
        id: &str,
        obs_dim: usize,
        obs_bound: f32,
        act_dim: usize,
        act_bound: f32,
        horizon: usize,
    ) -> Self {
        Self {
            id: id.to_owned(),
            obs_dim,
            act_dim,
            obs_low: vec![-obs_bound; obs_dim],
            obs_high: vec![obs_bound; obs_dim],
            act_low: vec![-act_bound; act_dim],
            act_high: vec![act_bound; act_dim],
            max_episode_steps: horizon,
            obs_groups: vec![ObsGroup {
                name: "obs".into(),
                range: 0..obs_dim,
                scaling: "raw".into(),
            }],
        }
    }
}

/// Extra per-step information.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct StepInfo {
    /// Task success at this step, where the task defines one.
    pub success: Option<bool>,
    /// Named scalar diagnostics (reward terms, distances), in a fixed order per environment.
    pub scalars: Vec<(&'static str, f64)>,
}

/// What one step returns besides the observation (which is written into the caller's buffer).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct StepOutcome {
    /// Reward of this transition.
    pub reward: f32,
    /// The episode reached a terminal state (no bootstrapping from the next observation).
    pub terminated: bool,
    /// The episode was cut (time limit): bootstrap from the next observation.
    pub truncated: bool,
    /// Diagnostics.
    pub info: StepInfo,
}

/// A reinforcement-learning environment with continuous actions.
pub trait Env: Send {
    /// The environment's static description.
    fn spec(&self) -> &EnvSpec;

    /// Starts a new episode and writes its first observation into `obs` (length `obs_dim`). With `Some(seed)` the
    /// environment's random stream is re-seeded first (same seed → same episode); with `None` it continues.
    fn reset(&mut self, seed: Option<u64>, obs: &mut [f32]);

    /// Applies `action` (length `act_dim`, clipped by the environment to its bounds) and writes the next
    /// observation into `obs`.
    fn step(&mut self, action: &[f32], obs: &mut [f32]) -> StepOutcome;
}
