//! The single-environment interface.
//!
//! An environment writes observations into caller-owned buffers, so a [`crate::VecEnv`] can keep all observations of
//! all its environments in one contiguous matrix. `terminated` (the MDP reached a terminal state: no bootstrapping)
//! and `truncated` (a time limit or another external cut: bootstrap from the final observation) are kept apart.

use std::ops::Range;

/// A failure inside an environment's `reset` or `step`. The message is written by the environment and names what
/// failed (which value, which body, which file); the [`crate::VecEnv`] adds the env index and step when it wraps it
/// into [`crate::CoreError::Env`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{message}")]
pub struct EnvError {
    message: String,
}

impl EnvError {
    /// An error with the environment's own description of what failed.
    pub fn new(message: impl Into<String>) -> Self {
        Self {
            message: message.into(),
        }
    }

    /// Action value `index` is `value` (NaN or infinite): an agent produced it, and it is not replaced.
    pub fn non_finite_action(index: usize, value: f32) -> Self {
        Self::new(format!("action[{index}] is {value}, not a finite number"))
    }

    /// What failed.
    pub fn message(&self) -> &str {
        &self.message
    }
}

/// Checks that every value of `action` is finite; the first one that is not is the error.
pub fn check_finite_action(action: &[f32]) -> Result<(), EnvError> {
    match action.iter().position(|a| !a.is_finite()) {
        Some(i) => Err(EnvError::non_finite_action(i, action[i])),
        None => Ok(()),
    }
}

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
    /// Simulated time between two observations (s): the Δt of a finite-difference Lie derivative.
    pub control_dt: f32,
    /// How the environment's equilibrium observation s* is made from a current one, where it defines one
    /// (LTC's Lyapunov risk asks `V_L(s*) = 0`).
    pub equilibrium: Option<Equilibrium>,
}

/// One value of an equilibrium observation: a constant, or a copy of another value of the current observation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ObsFill {
    /// This value.
    Const(f32),
    /// The current observation's value at this index.
    Copy(usize),
}

/// The equilibrium state s* of an environment, as a rule over observations: the current observation with the
/// listed values replaced (for a catch task: the object moved to the goal pose, at rest), so s* keeps what the
/// policy cannot be asked to change (the hands' own state).
#[derive(Debug, Clone, PartialEq)]
pub struct Equilibrium {
    /// `(index, fill)`: observation value `index` of s* is `fill`; every other value is the current one.
    pub fills: Vec<(usize, ObsFill)>,
    /// What s* is, in words (for `describe` and the docs).
    pub description: String,
}

impl Equilibrium {
    /// s* for one current observation row, written over `row` in place. Copies read the row as it was, so the
    /// order of `fills` does not matter.
    pub fn apply(&self, row: &mut [f32]) {
        let current = row.to_vec();
        for &(i, fill) in &self.fills {
            row[i] = match fill {
                ObsFill::Const(v) => v,
                ObsFill::Copy(j) => current[j],
            };
        }
    }

    /// s* of every row of `obs` (`rows × obs_dim`).
    pub fn apply_rows(&self, obs: &[f32], obs_dim: usize) -> Vec<f32> {
        let mut out = obs.to_vec();
        out.chunks_mut(obs_dim.max(1))
            .for_each(|row| self.apply(row));
        out
    }

    /// The largest observation index this rule reads or writes (to check it against `obs_dim`).
    pub fn max_index(&self) -> usize {
        self.fills
            .iter()
            .map(|&(i, f)| match f {
                ObsFill::Copy(j) => i.max(j),
                ObsFill::Const(_) => i,
            })
            .max()
            .unwrap_or(0)
    }
}

impl EnvSpec {
    /// A spec with symmetric bounds `[-obs_bound, obs_bound]` and `[-act_bound, act_bound]`, one group `obs`,
    /// control period `control_dt` and no equilibrium.
    pub fn symmetric(
        id: &str,
        obs_dim: usize,
        obs_bound: f32,
        act_dim: usize,
        act_bound: f32,
        horizon: usize,
        control_dt: f32,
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
            control_dt,
            equilibrium: None,
        }
    }
}

/// Names of [`StepInfo::scalars`] that the runner's evaluation reads where an environment reports them (the catch
/// tasks do; Pendulum does not, and its evaluation leaves these columns blank).
pub mod info_keys {
    /// 1 when the episode's return so far reached the task's success threshold (the paper's metric), else 0.
    pub const SUCCESS_RETURN: &str = "success_return";
    /// 1 when the object is within the success distance of the goal at this step, else 0.
    pub const SUCCESS_DISTANCE: &str = "success_distance";
    /// 1 on the last step of an episode that reached the return threshold, ran to its time limit and ends with the
    /// object on the catcher and off the thrower after a flight free of both hands (the catch tasks' held-catch
    /// diagnostic beside the paper's metric), else 0.
    pub const SUCCESS_CAUGHT: &str = "success_caught";
    /// Distance from the object to the goal (m).
    pub const GOAL_DIST: &str = "goal_dist";
    /// Why the episode ended early, as an integer code in `0..RESET_CAUSE_CODES`; 0 means it did not end early.
    /// The environment documents its codes (the catch tasks: `ResetCause::code` in `ltc-envs/src/catch/reset.rs`).
    pub const RESET_CAUSE: &str = "reset_cause";
    /// Number of distinct reset-cause codes (one metrics column each).
    pub const RESET_CAUSE_CODES: usize = 8;
}

/// Extra per-step information.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct StepInfo {
    /// Task success at this step, where the task defines one.
    pub success: Option<bool>,
    /// Named scalar diagnostics (reward terms, distances), in a fixed order per environment.
    pub scalars: Vec<(&'static str, f64)>,
}

impl StepInfo {
    /// The scalar `name` of this step, if the environment reports it.
    pub fn scalar(&self, name: &str) -> Option<f64> {
        find_scalar(&self.scalars, name)
    }
}

/// The value of `name` in a list of named scalars (the first, should a name repeat).
pub(crate) fn find_scalar(scalars: &[(&'static str, f64)], name: &str) -> Option<f64> {
    scalars.iter().find(|(k, _)| *k == name).map(|&(_, v)| v)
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
    /// An error means the environment is unusable until the next successful reset.
    fn reset(&mut self, seed: Option<u64>, obs: &mut [f32]) -> Result<(), EnvError>;

    /// Applies `action` (length `act_dim`, clipped by the environment to its bounds) and writes the next
    /// observation into `obs`. A non-finite action value is an error, not clipped or replaced.
    fn step(&mut self, action: &[f32], obs: &mut [f32]) -> Result<StepOutcome, EnvError>;

    /// The name of this instance's variant where environments of one id differ (the catch tasks: the object's
    /// name), for per-variant evaluation rows and error messages; `None` when all instances are alike.
    fn variant(&self) -> Option<&str> {
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equilibrium_fills_constants_and_copies_from_the_current_row() {
        let eq = Equilibrium {
            fills: vec![
                (0, ObsFill::Copy(2)),
                (2, ObsFill::Const(0.0)),
                (3, ObsFill::Copy(0)),
            ],
            description: "test".into(),
        };
        // Copies read the row as it was: index 3 gets the old index 0, not the new one.
        let out = eq.apply_rows(&[1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0], 4);
        assert_eq!(out, vec![3.0, 2.0, 0.0, 1.0, 7.0, 6.0, 0.0, 5.0]);
        assert_eq!(eq.max_index(), 3);
    }

    #[test]
    fn step_info_finds_a_scalar_by_name_and_says_when_it_is_absent() {
        let info = StepInfo {
            success: None,
            scalars: vec![("goal_dist", 0.25), ("touch", 1.0), ("goal_dist", 9.0)],
        };
        assert_eq!(info.scalar("touch"), Some(1.0));
        assert_eq!(info.scalar("goal_dist"), Some(0.25));
        assert_eq!(info.scalar("flight_steps"), None);
    }
}
