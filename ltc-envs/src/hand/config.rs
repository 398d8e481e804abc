//! Configuration of one hand and of the physics step it is simulated with.

use std::path::PathBuf;

use rapier3d::pipeline::PhysicsWorld;
use serde::{Deserialize, Serialize};

/// How the forearm (the multibody root) is attached to the world.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum BaseMode {
    /// A free 6-DoF base driven by a force and a torque each control step (the catch tasks).
    #[default]
    Free,
    /// The forearm is fixed in the world (ShadowHandOver-style scenes, kinematics checks).
    Fixed,
}

/// How the position servos are realised in rapier.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum ServoModel {
    /// A rapier joint motor (force-based PD): one solver row per actuator, torque limit enforced by the solver.
    Motor,
    /// An implicit joint spring `kp·(rest − q)` integrated in the multibody's generalized dynamics: no solver row.
    /// The torque limit is applied once per control step by moving the rest point to
    /// `q + clamp(target − q, ±force_max/kp)`.
    #[default]
    Spring,
}

/// Configuration of one Shadow-style hand.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct HandConfig {
    /// MJCF file describing the hand. `None` (the default) uses the embedded `ltc-envs/assets/shadow_hand.xml`.
    pub hand_file: Option<PathBuf>,
    /// Free (force-driven) or fixed forearm. Default: free.
    pub base: BaseMode,
    /// Scale on every actuator's position gain `kp` (and `kv`). Default 1 (the MJCF values).
    pub motor_gain_scale: f32,
    /// Scale on every actuator's force limit (`forcerange`). Default 1.
    pub motor_force_scale: f32,
    /// Whether the hand links feel gravity. Default false (Bi-DexHands disables gravity on the hands).
    pub hand_gravity: bool,
    /// Linear velocity damping of the free base in 1/s, applied as generalized damping
    /// `c · total_hand_mass` on the three linear root DoFs. Default 100 (Bi-DexHands' per-link damping).
    pub base_linear_damping: f32,
    /// Angular velocity damping of the free base in 1/s, applied as `c · trace(I_hand)/3` on the three angular
    /// root DoFs. Default 100. Replaces rapier's hidden default of 0.1 N·m·s on the free root's angular DoFs.
    pub base_angular_damping: f32,
    /// Keep the MJCF `frictionloss` (dry joint friction, 0.001 N·m) as one box-bounded solver row per joint.
    /// Default false: at 0.001 N·m it is below the motors' resolution, and each row costs solver time.
    pub joint_frictionloss: bool,
    /// How the 20 position servos are realised (see [`ServoModel`]). Default: implicit springs.
    pub servo: ServoModel,
    /// Enable rapier's CCD on the hand links. Default false (the links are slow and thick; the objects may use CCD).
    pub ccd: bool,
    /// Physics step settings used by [`HandScene`](super::HandScene) and the bench.
    pub solver: SolverConfig,
}

impl Default for HandConfig {
    fn default() -> Self {
        Self {
            hand_file: None,
            base: BaseMode::Free,
            motor_gain_scale: 1.0,
            motor_force_scale: 1.0,
            hand_gravity: false,
            base_linear_damping: 100.0,
            base_angular_damping: 100.0,
            joint_frictionloss: false,
            servo: ServoModel::Spring,
            ccd: false,
            solver: SolverConfig::default(),
        }
    }
}

/// How one control step is integrated. The defaults are the fastest configuration that meets the accuracy bar
/// (see `docs/physics.md`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SolverConfig {
    /// Control period in seconds. Default 1/60 s.
    pub control_dt: f32,
    /// Physics steps per control step (each `control_dt / substeps` long). Default 1.
    pub substeps: usize,
    /// rapier `num_solver_iterations` (each rebuilds and refactorises every multibody's mass matrix). Default 1.
    pub num_solver_iterations: usize,
    /// rapier `num_internal_pgs_iterations` (cheap inner PGS sweeps). Default 4.
    pub num_internal_pgs_iterations: usize,
    /// rapier `num_internal_stabilization_iterations` (the unbiased relax pass after each solve). Default 1.
    pub num_internal_stabilization_iterations: usize,
    /// Refresh the multibodies' mass matrices and free accelerations at every solver iteration (rapier's
    /// behaviour); `false` computes them once per physics step. Default true.
    pub multibody_dynamics_per_substep: bool,
    /// Treat the multibodies' Coriolis, centrifugal and gyroscopic forces semi-implicitly (rapier's behaviour:
    /// solve with the Coriolis-augmented mass matrix, with an energy check that falls back to the plain one);
    /// `false` makes them explicit forces solved with the plain mass matrix (MuJoCo's Euler integrator; joint
    /// springs and damping stay implicit). Default true.
    pub implicit_coriolis: bool,
    /// rapier's speculative-contact distance in metres: shapes closer than this get contact points (and solver
    /// rows) before they touch. Default 0.02, rapier's (`normalized_prediction_distance` 0.02 × `length_unit` 1 m).
    pub prediction_distance: f32,
    /// The broad phase's change-detection margin in metres (how far a collider may move before its tree leaf and
    /// its candidate pairs are updated; pairs exist while the boxes grown by it overlap). Default 0.04, rapier's
    /// (`4e-2 × length_unit`). Must be positive.
    pub broad_phase_margin: f32,
}

impl Default for SolverConfig {
    fn default() -> Self {
        Self {
            control_dt: 1.0 / 60.0,
            substeps: 1,
            num_solver_iterations: 1,
            num_internal_pgs_iterations: 4,
            num_internal_stabilization_iterations: 1,
            multibody_dynamics_per_substep: true,
            implicit_coriolis: true,
            prediction_distance: 0.02,
            broad_phase_margin: 0.04,
        }
    }
}

impl SolverConfig {
    /// The physics step length in seconds.
    pub fn physics_dt(&self) -> f32 {
        self.control_dt / self.substeps.max(1) as f32
    }

    /// Writes these settings into `world`'s integration parameters and broad phase.
    pub fn apply(&self, world: &mut PhysicsWorld) {
        let params = &mut world.integration_parameters;
        params.dt = self.physics_dt();
        params.num_solver_iterations = self.num_solver_iterations.max(1);
        params.num_internal_pgs_iterations = self.num_internal_pgs_iterations.max(1);
        params.num_internal_stabilization_iterations = self.num_internal_stabilization_iterations;
        params.multibody_dynamics_per_substep = self.multibody_dynamics_per_substep;
        params.multibody_implicit_coriolis = self.implicit_coriolis;
        params.normalized_prediction_distance = self.prediction_distance / params.length_unit;
        world.broad_phase.change_detection_margin = Some(self.broad_phase_margin);
    }
}
