//! The eight two-hand throw-catch tasks of DexCatch: task table, config, 424-value observation, 52-value
//! action, reward, resets, and the rapier env.
//!
//! - [`Task`] / [`TaskParams`]: the eight ids (`overarm`, …, `overarmrightleft45`), poses, goals and constants.
//! - [`CatchConfig`]: the `[env.catch]` section.
//! - [`write_observation`] / [`layout`], [`reward_terms`], [`check_reset`]: pure functions over plain state.
//! - [`CatchEnv`]: the `ltc_core::Env`; [`build_catch_env`] builds env `index` of `count` from configs.
//! - [`scene_outline`]: the scene as plain point sets, for drawing.
//! - [`disturb_hand_poses`] / [`disturb_observation`]: the paper's disturbance test (`[env.objects.disturbance]`),
//!   which [`CatchEnv`] applies when it is enabled.

mod assets;
mod config;
mod disturbance;
mod env;
mod error;
mod flight;
mod obs;
mod outline;
mod reset;
mod reward;
mod sense;
mod start;
mod task;

pub use assets::{build_catch_env, object_for_env, shared_assets};
pub use config::{
    ActionConfig, CatchConfig, CatchRandomization, PhysicsConfig, ResetConfig, RewardConfig,
    SuccessConfig, SuccessMetric,
};
pub use disturbance::{disturb_hand_poses, disturb_observation};
pub use env::CatchEnv;
pub use error::{CatchError, CatchResult};
pub use obs::{
    ACT_DIM, BASE_OBS, CONTROL_DT, FORCE_SCALE, FORCE_UNIT, HAND_ACTIONS, HAND_OBS, HandObs,
    LayoutRow, OBJECT_ANGVEL_SCALE, OBS_CLIP, OBS_DIM, ObsState, TORQUE_UNIT, TipObs, VEL_SCALE,
    action_layout, clip_observation, equilibrium, euler_xyz, layout, quat_mul_conj, unscale,
    write_observation, write_raw_observation,
};
pub use outline::{OutlinePiece, Owner, SceneOutline, scene_outline};
pub use reset::{
    DriftPoint, DriftRule, LowNearGoal, ResetCause, ResetRules, ResetState, check_reset,
};
pub use reward::{
    RewardInputs, RewardParams, RewardTerms, action_penalty, pose_reward, quat_diff, reward_terms,
    rot_dist,
};
pub use start::START_CLEARANCE;
pub use task::{HandPose, PALM_IN_ACTOR, Task, TaskParams};
