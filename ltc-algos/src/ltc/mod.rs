//! LTC (Lyapunov-based Throw-Catch, paper §5): PPO with a learned Lyapunov critic and the hybrid advantage.
//! The advantage terms, their estimators and the Lyapunov risk are pure functions; [`LtcAgent`] trains V_L each
//! rollout and hands PPO's update the signals the estimators read.

mod advantage;
mod agent;
mod config;
mod critic;
mod risk;

pub use advantage::{
    EXTRA_LYAPUNOV, EXTRA_LYAPUNOV_NEXT, LtcAdvantageParams, LtcEstimator, LtcTerm, PartScale,
    check_betas, intrinsic_advantage, intrinsic_advantages, lie_derivative, ltc_estimator_entries,
    lyapunov_advantage, lyapunov_advantages, lyapunov_k, part_stats,
};
pub use agent::LtcAgent;
pub(crate) use agent::ltc_config_params;
pub use config::{IntrinsicConfig, LtcConfig, LyapunovConfig};
pub use critic::LyapunovCritic;
pub use risk::{LyapunovRisk, lyapunov_risk};
