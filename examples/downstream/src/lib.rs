//! A crate outside the ltc workspace using ltc as a library: its own advantage estimator ([`estimator`], run by name
//! through the `ltc-bench-mc` binary), and a throw-catch env built with the default hands and the embedded object
//! catalog, stepped through ltc-core's env checker.

pub mod estimator;

use ltc_core::{CheckReport, CoreResult, Env, check_env};
use ltc_envs::catch::{CatchConfig, Task, build_catch_env};
use ltc_envs::hand::HandConfig;
use ltc_envs::objects::ObjectsConfig;

/// Builds the catch env of `task` (env 0 of 1, run seed 0, defaults everywhere).
pub fn catch_env(task: Task) -> Box<dyn Env> {
    let env = build_catch_env(
        &CatchConfig::for_task(task),
        &HandConfig::default(),
        &ObjectsConfig::default(),
        0,
        0,
        1,
    )
    .unwrap_or_else(|e| panic!("building the {} env: {e}", task.id()));
    Box::new(env)
}

/// Runs `episodes` episodes of seeded random actions through [`check_env`], which checks the spec, that every
/// observation and reward is finite and within bounds, and that every episode ends by `max_episode_steps`.
pub fn step_randomly(env: &mut dyn Env, seed: u64, episodes: usize) -> CoreResult<CheckReport> {
    check_env(env, seed, episodes)
}
