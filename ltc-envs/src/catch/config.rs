//! `[env.catch]`: the task and every constant of the throw-catch environment. Per-task constants (poses, k,
//! dist_scale, force scales, reset thresholds) come from the task table ([`Task::params`]); an `Option` key here
//! overrides the task's value when set.

use ltc_core::{ConfigError, check_positive, check_range};
use serde::{Deserialize, Serialize};

use super::obs::CONTROL_DT;
use super::reward::RewardParams;
use super::task::{Task, TaskParams};
use crate::hand::SolverConfig;

/// How the step and the physics are integrated.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PhysicsConfig {
    /// Physics steps (collision detection + solve) per 1/60 s control step. Default 1: one step whose two solver
    /// iterations (below) integrate at 1/120 s. Semi-implicit Euler drops a falling body `g·h·t/2` too far for an
    /// integration step h (1.7 % of the fall after 1 s at h = 1/60 s, 0.8 % at 1/120 s; `tests/catch_physics.rs`),
    /// so the default keeps h = 1/120 s like Bi-DexHands' two 1/120 s steps; `substeps = 2` with one iteration is
    /// that literally (~1.5× slower).
    pub substeps: usize,
    /// rapier `num_solver_iterations`: substeps of the solver inside one physics step, each integrating velocities
    /// and positions over `1/(60·substeps·num_solver_iterations)` s. Default 2.
    pub num_solver_iterations: usize,
    /// rapier `num_internal_pgs_iterations`. Default 4.
    pub num_internal_pgs_iterations: usize,
    /// Continuous collision detection on the object. Default true.
    pub object_ccd: bool,
    /// Refresh the hands' mass matrices and free accelerations at every solver iteration (rapier's behaviour);
    /// `false` computes them once per physics step and holds them over its solver iterations, as rapier already
    /// holds the contact responses. Default false: as accurate against the 4-iteration 2 × 1/120 s reference as
    /// two full 1/120 s steps (`ltc-bench bench hand --accuracy`, `docs/physics.md`), ~1.2× faster.
    pub multibody_dynamics_per_substep: bool,
    /// Treat the hands' Coriolis, centrifugal and gyroscopic forces semi-implicitly (rapier's behaviour) instead
    /// of as explicit forces. Default false: in a random-action catch episode rapier's energy check rejects the
    /// semi-implicit solve in ~96 % of the steps and re-solves with the plain mass matrix, which is what `false`
    /// does directly (MuJoCo's default Euler integrator is explicit in them too); joint springs and damping stay
    /// implicit. ~1.1× faster, accuracy in `docs/physics.md`.
    pub implicit_coriolis: bool,
    /// rapier's speculative-contact distance in metres: shapes closer than this get contact points and solver rows
    /// before they touch. Default 0.005 (5 mm). rapier's own default, 2 cm (`normalized_prediction_distance` 0.02
    /// for a `length_unit` of 1 m), is sized for metre-scale bodies: with it every finger within 2 cm of the object
    /// is in contact with it, 54–65 % of the object's solver contacts are 5 mm apart or more (random actions,
    /// Underarm), the cup gets 63 solver contacts per step, and a step runs 1.23× the instructions. 5 mm passes the
    /// same contact tests (`tests/objects_physics.rs`, `tests/catch_*.rs`); `docs/physics.md`.
    pub prediction_distance: f32,
    /// The broad phase's change-detection margin in metres: a collider's tree leaf (and its candidate pairs) is
    /// updated when it moves further than this, and pairs exist while the boxes grown by it overlap. Default 0.001
    /// (1 mm). rapier's, 4 cm (`4e-2 × length_unit`), keeps pairs of fingers and object pieces up to 8 cm apart in the
    /// narrow phase (the cup: ~220 pairs per step for ~12 touching ones); at 1 mm a step runs 8 % fewer
    /// instructions with the same contacts, resets and returns (`docs/physics.md`). Must be positive.
    pub broad_phase_margin: f32,
}

impl PhysicsConfig {
    /// These settings as the hand's solver configuration (one mapping onto rapier's parameters:
    /// [`SolverConfig::apply`]); the stabilization pass keeps its default.
    pub fn solver(&self) -> SolverConfig {
        SolverConfig {
            control_dt: CONTROL_DT,
            substeps: self.substeps,
            num_solver_iterations: self.num_solver_iterations,
            num_internal_pgs_iterations: self.num_internal_pgs_iterations,
            multibody_dynamics_per_substep: self.multibody_dynamics_per_substep,
            implicit_coriolis: self.implicit_coriolis,
            prediction_distance: self.prediction_distance,
            broad_phase_margin: self.broad_phase_margin,
            ..SolverConfig::default()
        }
    }
}

impl Default for PhysicsConfig {
    fn default() -> Self {
        Self {
            substeps: 1,
            num_solver_iterations: 2,
            num_internal_pgs_iterations: 4,
            object_ccd: true,
            multibody_dynamics_per_substep: false,
            implicit_coriolis: false,
            prediction_distance: 0.005,
            broad_phase_margin: 0.001,
        }
    }
}

/// Reward constants (see `catch::reward`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RewardConfig {
    /// Exponent coefficient k; unset: the task's (0.1 for overarm, under2overarm, overarmout45; 0.2 otherwise).
    pub k: Option<f32>,
    /// Distance scale; unset: the task's (50; 20 with a vertical thrower; Overarm 50, Overarmout45 40,
    /// Overarmrightleft45 30: see `Task::params`).
    pub dist_scale: Option<f32>,
    /// Weight w of the action penalty `w·Σa²` over all 52 actions. Default 0: the authors' code computes the
    /// Bi-DexHands penalty (yaml 0.0002) but never adds it.
    pub action_penalty: f32,
    /// Success bonus c1 added on a step with object–goal distance ≤ the bonus tolerance. Default 250
    /// (Bi-DexHands `reachGoalBonus`; the DexCatch value is unknown).
    pub success_bonus: f32,
    /// Bonus tolerance in m; unset: the task's (never, except overarmout45: 0.01). A negative value disables it.
    pub bonus_tolerance: Option<f32>,
    /// Fall penalty c2 subtracted on the step a reset rule fires. Default 0 (Bi-DexHands `fallPenalty`).
    pub fall_penalty: f32,
}

impl Default for RewardConfig {
    fn default() -> Self {
        Self {
            k: None,
            dist_scale: None,
            action_penalty: 0.0,
            success_bonus: 250.0,
            bonus_tolerance: None,
            fall_penalty: 0.0,
        }
    }
}

/// Which success definition fills `StepInfo::success` (the other one is reported as a scalar).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum SuccessMetric {
    /// Episode return so far ≥ the task's threshold (the paper's metric).
    #[default]
    Return,
    /// Current object–goal distance < `distance_tolerance` (so, on the last step: the final distance).
    Distance,
}

/// Episode success.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SuccessConfig {
    /// Which definition goes into `StepInfo::success`. Default `return`.
    pub metric: SuccessMetric,
    /// Return threshold; unset: the task's (15; 20 for under2overarm, as the paper).
    pub return_threshold: Option<f32>,
    /// Distance tolerance in m. Default 0.03 (Bi-DexHands' success flag).
    pub distance_tolerance: f32,
    /// Control steps the object must fly touching neither hand (after its first contact with a hand) for an
    /// episode to count in `success_caught`: the return threshold reached, such a flight, the episode run to its
    /// time limit, and at the last step the object touching the catcher and not the thrower. A diagnostic beside
    /// the paper's metric, not the paper's (which has no such condition); it tells a held catch from a hand-over
    /// or a late drop. Default 3 (50 ms at 60 Hz; ours).
    pub min_flight_steps: usize,
}

impl Default for SuccessConfig {
    fn default() -> Self {
        Self {
            metric: SuccessMetric::Return,
            return_threshold: None,
            distance_tolerance: 0.03,
            min_flight_steps: 3,
        }
    }
}

/// Base force/torque scales (§3b); unset: the task's.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct ActionConfig {
    /// `F = a · dt · transition_scale · 1e5` N; unset: the task's (0.05 palm-up, 0.1 vertical, 0.5 abreast thrower;
    /// Under2Overarm 0.1).
    pub transition_scale: Option<f32>,
    /// `τ = a · dt · orientation_scale · 1e3` N·m; unset: the task's (0.5, 2, 1 likewise; Under2Overarm 2).
    pub orientation_scale: Option<f32>,
}

/// Overrides of the task's reset thresholds (§7.3); unset keys keep the task's rule. Distances in m.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct ResetConfig {
    /// Object floor: reset when z ≤ this.
    pub z_min: Option<f32>,
    /// Object ceiling: reset when z ≥ this (enables the rule where the task has none).
    pub z_max: Option<f32>,
    /// Reset when |x_obj − x_goal| ≥ this.
    pub dx_max: Option<f32>,
    /// Largest drift of the thrower's watched point (only where the task has a thrower rule).
    pub thrower_drift: Option<f32>,
    /// Largest drift of the catcher's watched point (only where the task has a catcher rule).
    pub catcher_drift: Option<f32>,
}

/// Start-state randomization owned by the task (object physics and start noise live in `[env.objects]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CatchRandomization {
    /// Draw a fresh goal orientation `Rx(u0·π)·Ry(u1·π)` at each reset (§2.6). Default true.
    pub random_goal_orientation: bool,
    /// Hand joint reset noise (Bi-DexHands `resetDofPosRandomInterval`): q = noise · (lower + (upper − lower)·u),
    /// u ~ U(−1, 1), the same draw for both hands. Default 0 (CatchOver2Underarm/CatchAbreast; Underarm used 0.2).
    pub dof_reset_noise: f32,
}

impl Default for CatchRandomization {
    fn default() -> Self {
        Self {
            random_goal_orientation: true,
            dof_reset_noise: 0.0,
        }
    }
}

/// `[env.catch]`: one throw-catch task and its constants.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CatchConfig {
    /// The task. Not a config key: `env.id` is the one place a config names the task (the registry sets this from
    /// it, so `config.resolved.toml` shows the task that ran as `env.id`, and an `env.catch.task` key is rejected as
    /// unknown). Default `underarm` (for a `CatchConfig` built in code).
    #[serde(skip)]
    pub task: Task,
    /// Episode length in control steps (1/60 s each); the episode is truncated after it. Default 100 (DexCatch).
    pub episode_length: usize,
    /// Append the object's 2-D shape feature (424 values); false gives the 422-value Bi-DexHands observation
    /// (ablation d). Default true.
    pub shape_feature: bool,
    /// Physics integration.
    pub physics: PhysicsConfig,
    /// Reward constants.
    pub reward: RewardConfig,
    /// Success definition.
    pub success: SuccessConfig,
    /// Base force/torque scales.
    pub action: ActionConfig,
    /// Reset-threshold overrides.
    pub reset: ResetConfig,
    /// Goal orientation and hand joint randomization.
    pub randomization: CatchRandomization,
}

impl Default for CatchConfig {
    fn default() -> Self {
        Self {
            task: Task::default(),
            episode_length: 100,
            shape_feature: true,
            physics: PhysicsConfig::default(),
            reward: RewardConfig::default(),
            success: SuccessConfig::default(),
            action: ActionConfig::default(),
            reset: ResetConfig::default(),
            randomization: CatchRandomization::default(),
        }
    }
}

fn check_opt(key: &str, v: Option<f32>, lo: f32, hi: f32) -> Result<(), ConfigError> {
    match v {
        Some(x) if !x.is_finite() => Err(ConfigError::new(
            key,
            format!("is {x}; allowed: a finite number"),
        )),
        Some(x) => check_range(key, x, lo, hi),
        None => Ok(()),
    }
}

fn check_finite(key: &str, x: f32, lo: f32, hi: f32) -> Result<(), ConfigError> {
    if x.is_finite() {
        check_range(key, x, lo, hi)
    } else {
        Err(ConfigError::new(key, format!("is {x}; allowed: finite")))
    }
}

impl CatchConfig {
    /// A default config for `task`.
    pub fn for_task(task: Task) -> Self {
        Self {
            task,
            ..Self::default()
        }
    }

    /// Checks every value; errors name the key (`env.catch.…`) and the allowed values.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check_range("env.catch.episode_length", self.episode_length, 1, 100_000)?;
        check_range("env.catch.physics.substeps", self.physics.substeps, 1, 64)?;
        check_range(
            "env.catch.physics.num_solver_iterations",
            self.physics.num_solver_iterations,
            1,
            64,
        )?;
        check_range(
            "env.catch.physics.num_internal_pgs_iterations",
            self.physics.num_internal_pgs_iterations,
            1,
            64,
        )?;
        check_finite(
            "env.catch.physics.prediction_distance",
            self.physics.prediction_distance,
            0.0,
            1.0,
        )?;
        check_finite(
            "env.catch.physics.broad_phase_margin",
            self.physics.broad_phase_margin,
            1e-6,
            1.0,
        )?;
        let r = &self.reward;
        check_opt("env.catch.reward.k", r.k, 0.0, 100.0)?;
        check_opt("env.catch.reward.dist_scale", r.dist_scale, 0.0, 1000.0)?;
        check_finite(
            "env.catch.reward.action_penalty",
            r.action_penalty,
            0.0,
            100.0,
        )?;
        check_finite("env.catch.reward.success_bonus", r.success_bonus, -1e6, 1e6)?;
        check_opt(
            "env.catch.reward.bonus_tolerance",
            r.bonus_tolerance,
            -1.0,
            10.0,
        )?;
        check_finite("env.catch.reward.fall_penalty", r.fall_penalty, -1e6, 1e6)?;
        check_opt(
            "env.catch.success.return_threshold",
            self.success.return_threshold,
            -1e9,
            1e9,
        )?;
        check_positive(
            "env.catch.success.distance_tolerance",
            self.success.distance_tolerance,
        )?;
        check_opt(
            "env.catch.action.transition_scale",
            self.action.transition_scale,
            0.0,
            100.0,
        )?;
        check_opt(
            "env.catch.action.orientation_scale",
            self.action.orientation_scale,
            0.0,
            100.0,
        )?;
        let s = &self.reset;
        check_opt("env.catch.reset.z_min", s.z_min, -10.0, 10.0)?;
        check_opt("env.catch.reset.z_max", s.z_max, -10.0, 10.0)?;
        check_opt("env.catch.reset.dx_max", s.dx_max, 0.0, 10.0)?;
        check_opt("env.catch.reset.thrower_drift", s.thrower_drift, 0.0, 10.0)?;
        check_opt("env.catch.reset.catcher_drift", s.catcher_drift, 0.0, 10.0)?;
        check_finite(
            "env.catch.randomization.dof_reset_noise",
            self.randomization.dof_reset_noise,
            0.0,
            1.0,
        )
    }

    /// The task's parameters with this config's overrides applied.
    pub fn resolved(&self) -> TaskParams {
        let mut p = self.task.params();
        let r = &self.reward;
        p.reward_k = r.k.unwrap_or(p.reward_k);
        p.dist_scale = r.dist_scale.unwrap_or(p.dist_scale);
        if let Some(t) = r.bonus_tolerance {
            p.bonus_tolerance = (t >= 0.0).then_some(t);
        }
        p.return_threshold = self.success.return_threshold.unwrap_or(p.return_threshold);
        p.transition_scale = self.action.transition_scale.unwrap_or(p.transition_scale);
        p.orientation_scale = self.action.orientation_scale.unwrap_or(p.orientation_scale);
        let s = &self.reset;
        p.reset.z_min = s.z_min.unwrap_or(p.reset.z_min);
        p.reset.z_max = s.z_max.or(p.reset.z_max);
        p.reset.dx_max = s.dx_max.or(p.reset.dx_max);
        if let (Some(d), Some(rule)) = (s.thrower_drift, p.reset.thrower_drift.as_mut()) {
            rule.max_dist = d;
        }
        if let (Some(d), Some(rule)) = (s.catcher_drift, p.reset.catcher_drift.as_mut()) {
            rule.max_dist = d;
        }
        p
    }

    /// The reward constants of the resolved task with this config's weights.
    pub fn reward_params(&self) -> RewardParams {
        let p = self.resolved();
        RewardParams {
            k: p.reward_k,
            dist_scale: p.dist_scale,
            action_penalty: self.reward.action_penalty,
            success_bonus: self.reward.success_bonus,
            bonus_tolerance: p.bonus_tolerance,
            fall_penalty: self.reward.fall_penalty,
        }
    }

    /// Observation dimension: 424, or 422 without the shape feature.
    pub fn obs_dim(&self) -> usize {
        if self.shape_feature {
            super::obs::OBS_DIM
        } else {
            super::obs::BASE_OBS
        }
    }
}
