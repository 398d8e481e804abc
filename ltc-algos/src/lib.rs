//! Algorithms for ltc: the `nn` module (the only place that names the NN backend), PPO, LTC, TRPO, SAC, DDPG,
//! the advantage-estimator entries, the one runner loop and the registry (`build_agent`).

mod checkpoint;
pub mod ddpg;
pub mod ltc;
pub mod nn;
pub mod offpolicy;
pub mod ppo;
mod registry;
pub mod runner;
pub mod sac;
pub mod trpo;

pub use checkpoint::{load_json, save_json};
pub use registry::{
    AlgoConfig, AlgoEntry, algo_entries, build_agent, estimator_entries, register_estimator,
};
pub use runner::{
    EvalResult, PhaseTimes, Progress, RunHooks, RunSettings, RunState, TrainOutcome, VariantEval,
    checkpoint_history, collect_rollout, evaluate, evaluate_episodes, load_run_state,
    recover_checkpoint, resume_from, summarize, timed_update, train,
};
