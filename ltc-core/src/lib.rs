//! Traits and plain data shared by every ltc crate: environments ([`Env`], [`VecEnv`]), agents ([`Agent`]),
//! advantage estimators ([`AdvantageEstimator`] and its registry), the rollout buffer, configuration sections,
//! seeding, recorders, atomic file writes and the [`check_env`] conformance test. No physics engine and no
//! neural-network backend live here.

mod advantage;
mod agent;
mod buffer;
mod check;
mod config;
mod env;
mod error;
mod fsutil;
mod recorder;
mod replay;
mod seed;
mod stats;
mod vec_env;

pub use advantage::{
    AdvantageEstimator, Advantages, EstimatorEntry, EstimatorParams, Gae, RolloutView,
    build_estimator, estimator_names, gae, registered_estimators,
};
pub use agent::{ActMode, Agent, Transition, UpdateStats};
pub use buffer::{RolloutBuffer, StepRows, minibatch_indices};
pub use check::{CheckReport, check_env};
pub use config::{
    ConfigError, EvalConfig, ExperimentSection, TrainConfig, check_path_name, check_positive,
    check_range,
};
pub use env::{
    Env, EnvError, EnvSpec, Equilibrium, ObsFill, ObsGroup, StepInfo, StepOutcome,
    check_finite_action, info_keys,
};
pub use error::{CoreError, CoreResult};
pub use fsutil::{write_atomic, write_atomic_with};
pub use recorder::{CsvRecorder, MemoryRecorder, Record, Recorder, Value};
pub use replay::{
    ReplayBuffer, ReplayParts, ReplaySample, available_memory_bytes, check_replay_fits,
    replay_bytes,
};
pub use seed::{RngState, SeedStream, derive_seed, rng_for};
pub use stats::RunningMeanStd;
pub use vec_env::{EpisodeRecord, VecEnv, VecStep};
