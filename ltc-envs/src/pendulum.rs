//! Gymnasium's Pendulum-v1, exactly: the same dynamics, constants, reward, reset distribution and 200-step
//! truncation. State is kept in `f64` as Gymnasium's numpy state; observations are `f32`.

use std::f64::consts::PI;

use ltc_core::{
    ConfigError, Env, EnvError, EnvSpec, Equilibrium, ObsFill, ObsGroup, SeedStream, StepInfo,
    StepOutcome, check_finite_action, check_positive,
};
use rand::{RngExt, SeedableRng};
use serde::{Deserialize, Serialize};

/// `[env.pendulum]`: Pendulum-v1's constants (Gymnasium's defaults).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PendulumConfig {
    /// Gravity g (m/s²).
    pub g: f64,
    /// Mass m (kg).
    pub m: f64,
    /// Length l (m).
    pub l: f64,
    /// Time step (s).
    pub dt: f64,
    /// Angular speed clip (rad/s).
    pub max_speed: f64,
    /// Torque clip (N·m); also the action bound.
    pub max_torque: f64,
    /// Episode length in steps (Gymnasium's TimeLimit).
    pub max_episode_steps: usize,
}

impl Default for PendulumConfig {
    fn default() -> Self {
        Self {
            g: 10.0,
            m: 1.0,
            l: 1.0,
            dt: 0.05,
            max_speed: 8.0,
            max_torque: 2.0,
            max_episode_steps: 200,
        }
    }
}

impl PendulumConfig {
    /// Checks positivity of every constant.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check_positive("env.pendulum.g", self.g)?;
        check_positive("env.pendulum.m", self.m)?;
        check_positive("env.pendulum.l", self.l)?;
        check_positive("env.pendulum.dt", self.dt)?;
        check_positive("env.pendulum.max_speed", self.max_speed)?;
        check_positive("env.pendulum.max_torque", self.max_torque)?;
        check_positive("env.pendulum.max_episode_steps", self.max_episode_steps)
    }
}

/// Gymnasium's `angle_normalize`: maps x to [−π, π).
pub fn angle_normalize(x: f64) -> f64 {
    (x + PI).rem_euclid(2.0 * PI) - PI
}

/// The cost of Pendulum-v1: θ² + 0.1 θ̇² + 0.001 u² with θ normalised (reward is its negative).
pub fn pendulum_cost(theta: f64, theta_dot: f64, torque: f64) -> f64 {
    let th = angle_normalize(theta);
    th * th + 0.1 * theta_dot * theta_dot + 0.001 * torque * torque
}

/// The inverted pendulum swing-up task.
pub struct Pendulum {
    cfg: PendulumConfig,
    spec: EnvSpec,
    /// (θ, θ̇).
    state: [f64; 2],
    steps: usize,
    rng: SeedStream,
}

impl Pendulum {
    /// A pendulum with the given constants, seeded with 0 until the first `reset(Some(seed))`.
    pub fn new(cfg: PendulumConfig) -> Self {
        let ms = cfg.max_speed as f32;
        let mt = cfg.max_torque as f32;
        let spec = EnvSpec {
            id: "pendulum".into(),
            obs_dim: 3,
            act_dim: 1,
            obs_low: vec![-1.0, -1.0, -ms],
            obs_high: vec![1.0, 1.0, ms],
            act_low: vec![-mt],
            act_high: vec![mt],
            max_episode_steps: cfg.max_episode_steps,
            obs_groups: vec![
                ObsGroup {
                    name: "cos_sin_theta".into(),
                    range: 0..2,
                    scaling: "cos θ, sin θ".into(),
                },
                ObsGroup {
                    name: "theta_dot".into(),
                    range: 2..3,
                    scaling: "rad/s".into(),
                },
            ],
            control_dt: cfg.dt as f32,
            equilibrium: Some(Equilibrium {
                fills: vec![
                    (0, ObsFill::Const(1.0)),
                    (1, ObsFill::Const(0.0)),
                    (2, ObsFill::Const(0.0)),
                ],
                description: "upright at rest: θ = 0, θ̇ = 0 (cos θ = 1, sin θ = 0)".into(),
            }),
        };
        Self {
            cfg,
            spec,
            state: [0.0, 0.0],
            steps: 0,
            rng: SeedStream::seed_from_u64(0),
        }
    }

    /// Sets the state (θ, θ̇) directly, as tests replaying a known trajectory need.
    pub fn set_state(&mut self, theta: f64, theta_dot: f64) {
        self.state = [theta, theta_dot];
        self.steps = 0;
    }

    /// The state (θ, θ̇).
    pub fn state(&self) -> [f64; 2] {
        self.state
    }

    /// Writes the observation (cos θ, sin θ, θ̇).
    pub fn observe(&self, obs: &mut [f32]) {
        let [th, thdot] = self.state;
        obs[0] = th.cos() as f32;
        obs[1] = th.sin() as f32;
        obs[2] = thdot as f32;
    }
}

impl Env for Pendulum {
    fn spec(&self) -> &EnvSpec {
        &self.spec
    }

    fn reset(&mut self, seed: Option<u64>, obs: &mut [f32]) -> Result<(), EnvError> {
        if let Some(s) = seed {
            self.rng = SeedStream::seed_from_u64(s);
        }
        let th = self.rng.random_range(-PI..PI);
        let thdot = self.rng.random_range(-1.0..1.0);
        self.set_state(th, thdot);
        self.observe(obs);
        Ok(())
    }

    /// Errors: an action that is not one finite value.
    fn step(&mut self, action: &[f32], obs: &mut [f32]) -> Result<StepOutcome, EnvError> {
        let c = &self.cfg;
        let [th, thdot] = self.state;
        let &[raw] = action else {
            return Err(EnvError::new(format!(
                "pendulum: action has {} values, expected 1",
                action.len()
            )));
        };
        check_finite_action(action).map_err(|e| EnvError::new(format!("pendulum: {e}")))?;
        let u = f64::from(raw).clamp(-c.max_torque, c.max_torque);
        let cost = pendulum_cost(th, thdot, u);
        let accel = 3.0 * c.g / (2.0 * c.l) * th.sin() + 3.0 / (c.m * c.l * c.l) * u;
        let new_thdot = (thdot + accel * c.dt).clamp(-c.max_speed, c.max_speed);
        self.state = [th + new_thdot * c.dt, new_thdot];
        self.steps += 1;
        self.observe(obs);
        Ok(StepOutcome {
            reward: -cost as f32,
            terminated: false,
            truncated: self.steps >= c.max_episode_steps,
            info: StepInfo::default(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn angle_normalize_matches_gymnasium() {
        assert!((angle_normalize(PI) + PI).abs() < 1e-12);
        assert!((angle_normalize(3.0 * PI / 2.0) + PI / 2.0).abs() < 1e-12);
        assert!((angle_normalize(-3.0 * PI / 2.0) - PI / 2.0).abs() < 1e-12);
        assert_eq!(angle_normalize(0.5), 0.5);
    }

    #[test]
    fn a_non_finite_action_is_an_error_and_leaves_the_state() {
        let mut env = Pendulum::new(PendulumConfig::default());
        let mut obs = [0.0; 3];
        env.reset(Some(1), &mut obs).expect("reset");
        let before = env.state();
        for bad in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
            let err = env.step(&[bad], &mut obs).expect_err("non-finite action");
            assert!(err.message().contains("action[0]"), "{err}");
        }
        assert!(env.step(&[], &mut obs).is_err());
        assert_eq!(env.state(), before);
        assert!(env.step(&[0.5], &mut obs).is_ok());
    }

    #[test]
    fn cost_at_upright_rest_is_zero_and_grows() {
        assert_eq!(pendulum_cost(0.0, 0.0, 0.0), 0.0);
        assert!((pendulum_cost(2.0 * PI + 1.0, 2.0, 2.0) - (1.0 + 0.4 + 0.004)).abs() < 1e-9);
    }
}
