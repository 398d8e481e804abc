//! The env's step and reset entry points, and its `Env` implementation.

use ltc_core::{Env, EnvError, EnvSpec, SeedStream, StepOutcome};
use rand::SeedableRng;

use super::CatchEnv;
use crate::catch::error::{CatchError, CatchResult};
use crate::catch::flight::object_touches;
use crate::catch::obs::ACT_DIM;
use crate::catch::reset::check_reset;
use crate::catch::reward::{RewardInputs, reward_terms};

impl CatchEnv {
    /// Starts an episode (reseeding the env's stream with `seed` when given) and writes its first observation.
    /// Errors carry the task, object and step.
    pub fn try_reset(&mut self, seed: Option<u64>, obs: &mut [f32]) -> CatchResult<()> {
        if let Some(s) = seed {
            self.rng = SeedStream::seed_from_u64(s);
            if let Some(d) = &mut self.disturbance {
                d.reseed(s);
            }
        }
        self.reset_episode()
            .and_then(|()| self.write_obs(obs, true))
            .map_err(|e| self.in_context(e))
    }

    /// One control step: the 52 actions (each finite; clipped to [−1, 1] like Bi-DexHands' `clip_actions`), the
    /// physics, the reset rules, the reward and the next observation. A non-finite action, a hand that cannot be
    /// driven or read, a non-finite physics state, reward or observation value is an error with the task, object
    /// and step; nothing is replaced by a number.
    pub fn try_step(&mut self, action: &[f32], obs: &mut [f32]) -> CatchResult<StepOutcome> {
        self.step_inner(action, obs).map_err(|e| self.in_context(e))
    }

    fn step_inner(&mut self, action: &[f32], obs: &mut [f32]) -> CatchResult<StepOutcome> {
        if action.len() != ACT_DIM {
            return Err(CatchError::Input(format!(
                "expected {ACT_DIM} actions, got {}",
                action.len()
            )));
        }
        let mut a = [0.0; ACT_DIM];
        for (i, (dst, &src)) in a.iter_mut().zip(action).enumerate() {
            if !src.is_finite() {
                return Err(CatchError::NonFiniteAction {
                    index: i,
                    value: src,
                });
            }
            *dst = src.clamp(-1.0, 1.0);
        }
        self.apply_actions(&a)?;
        self.last_actions = a;
        self.simulate()?;
        self.steps += 1;
        let touch = object_touches(
            &self.world.narrow_phase,
            &self.world.colliders,
            &self.object.colliders,
        );
        let (pos, rot, _, _) = self.object_state()?;
        self.flight.record(touch, pos);
        let cause = check_reset(&self.params.reset, &self.reset_state()?);
        let inputs = RewardInputs {
            object_pos: pos,
            object_rot: rot,
            goal_pos: self.params.goal,
            goal_rot: self.goal_rot,
            actions: &a,
            failed: cause.is_some(),
        };
        let terms = reward_terms(&inputs, &self.reward);
        if !terms.total.is_finite() {
            return Err(CatchError::NonFinite {
                what: format!("reward ({})", terms.total),
            });
        }
        self.episode_return += f64::from(terms.total);
        self.write_obs(obs, false)?;
        let truncated = cause.is_none() && self.steps >= self.cfg.episode_length;
        Ok(StepOutcome {
            reward: terms.total,
            terminated: cause.is_some(),
            truncated,
            info: self.info(&terms, cause.map_or(0, |c| c.code()), truncated),
        })
    }
}

impl Env for CatchEnv {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }

    fn variant(&self) -> Option<&str> {
        Some(&self.object.source.name)
    }

    fn reset(&mut self, seed: Option<u64>, obs: &mut [f32]) -> Result<(), EnvError> {
        self.try_reset(seed, obs)
            .map_err(|e| EnvError::new(e.to_string()))
    }

    fn step(&mut self, action: &[f32], obs: &mut [f32]) -> Result<StepOutcome, EnvError> {
        self.try_step(action, obs)
            .map_err(|e| EnvError::new(e.to_string()))
    }
}
