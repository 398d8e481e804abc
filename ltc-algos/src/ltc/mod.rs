//! LTC (Lyapunov-based Throw-Catch, paper §5): PPO with a learned Lyapunov critic and the hybrid advantage.
//! This module holds the pure pieces — the advantage terms, their estimators and the Lyapunov risk; the agent that
//! trains the Lyapunov critic builds on them.

mod advantage;
mod critic;
mod risk;

pub use advantage::{
    EXTRA_LYAPUNOV, EXTRA_LYAPUNOV_NEXT, LtcAdvantageParams, LtcEstimator, LtcTerm, check_betas,
    intrinsic_advantage, intrinsic_advantages, lie_derivative, lyapunov_advantage,
    lyapunov_advantages, lyapunov_k,
};
pub use critic::LyapunovCritic;
pub use risk::{LyapunovRisk, lyapunov_risk};
