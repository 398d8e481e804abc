//! `[algo.ltc]`: what LTC adds to PPO (whose hyperparameters stay in `[algo.ppo]`): the hybrid advantage's weights,
//! the Lyapunov critic and its schedule, the intrinsic advantage's coefficient.
//!
//! Sources of the defaults: α = 0.7 and k rising linearly from 0.1 to 1 are the paper's (appendix "Details of
//! Lyapunov Stability"). The paper gives no values for β1–β3, k_I or the Lyapunov critic's optimiser; those defaults
//! are our choice, stated on each field.

use ltc_core::{ConfigError, check_positive, check_range};
use serde::{Deserialize, Serialize};

use super::advantage::{PartScale, check_betas};

/// `[algo.ltc.lyapunov]`: the Lyapunov critic V_L and the Lyapunov advantage's constants.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LyapunovConfig {
    /// Exponent α of `k · V_L^α` in A_L (paper: 0.7).
    pub alpha: f32,
    /// k at the start of the run (paper: 0.1).
    pub k_start: f32,
    /// k at the end of the budget, reached linearly (paper: 1).
    pub k_end: f32,
    /// Hidden layer sizes of V_L (our choice: the critic's [256, 256, 128] of the catch configs).
    pub hidden: Vec<usize>,
    /// Adam's learning rate for V_L (our choice: PPO's initial 3e-4, fixed).
    pub learning_rate: f64,
    /// Passes over each rollout when minimising the Lyapunov risk (our choice: PPO's 5).
    pub num_epochs: usize,
    /// Minibatches per pass (our choice: PPO's 4).
    pub num_minibatches: usize,
    /// Global gradient-norm clip of V_L's step (our choice: PPO's 1).
    pub max_grad_norm: f32,
}

impl Default for LyapunovConfig {
    fn default() -> Self {
        Self {
            alpha: 0.7,
            k_start: 0.1,
            k_end: 1.0,
            hidden: vec![256, 256, 128],
            learning_rate: 3e-4,
            num_epochs: 5,
            num_minibatches: 4,
            max_grad_norm: 1.0,
        }
    }
}

/// `[algo.ltc.intrinsic]`: the intrinsic advantage `A_I = min(k · (V(s_{t+1}) − V(s_t)), 0)`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct IntrinsicConfig {
    /// The positive constant k of Eq. 6 (our choice: 1, the value difference unscaled).
    pub k: f32,
}

impl Default for IntrinsicConfig {
    fn default() -> Self {
        Self { k: 1.0 }
    }
}

/// `[algo.ltc]`: LTC's own keys. The advantage estimator is `algo.ppo.advantage_estimator` (`hybrid` for LTC).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LtcConfig {
    /// β1: weight of PPO's GAE advantage (our choice: 0.8).
    pub beta1: f32,
    /// β2: weight of the Lyapunov stability advantage A_L (our choice: 0.1). 0 switches the Lyapunov critic off.
    pub beta2: f32,
    /// β3: weight of the intrinsic advantage A_I (our choice: 0.1).
    pub beta3: f32,
    /// The Lyapunov critic and A_L.
    pub lyapunov: LyapunovConfig,
    /// A_I.
    pub intrinsic: IntrinsicConfig,
    /// How A_L and A_I are scaled before the mix: `raw` (Eq. 10 as written, the default) or `gae_std` (each
    /// rescaled to A_GAE's standard deviation over the rollout first; our variant, the paper is silent on scale).
    pub part_scale: PartScale,
}

impl Default for LtcConfig {
    fn default() -> Self {
        Self {
            beta1: 0.8,
            beta2: 0.1,
            beta3: 0.1,
            lyapunov: LyapunovConfig::default(),
            intrinsic: IntrinsicConfig::default(),
            part_scale: PartScale::Raw,
        }
    }
}

impl LtcConfig {
    /// The weights (β1, β2, β3).
    pub fn betas(&self) -> [f32; 3] {
        [self.beta1, self.beta2, self.beta3]
    }

    /// Checks every value; `prefix` is the table's dotted path (`algo.ltc`).
    pub fn validate(&self, prefix: &str) -> Result<(), ConfigError> {
        check_betas(prefix, self.betas())
            .map_err(|m| ConfigError::new(format!("{prefix}.beta1/beta2/beta3"), m))?;
        let k = |name: &str| format!("{prefix}.{name}");
        let l = &self.lyapunov;
        check_range(&k("lyapunov.alpha"), l.alpha, 0.0, 1.0)?;
        check_range(&k("lyapunov.k_start"), l.k_start, 0.0, 1e6)?;
        check_range(&k("lyapunov.k_end"), l.k_end, 0.0, 1e6)?;
        check_range(&k("lyapunov.learning_rate"), l.learning_rate, 1e-12, 1.0)?;
        check_positive(&k("lyapunov.num_epochs"), l.num_epochs)?;
        check_positive(&k("lyapunov.num_minibatches"), l.num_minibatches)?;
        check_positive(&k("lyapunov.max_grad_norm"), l.max_grad_norm)?;
        if l.hidden.is_empty() || l.hidden.contains(&0) {
            return Err(ConfigError::new(
                k("lyapunov.hidden"),
                "allowed: a non-empty list of positive layer sizes",
            ));
        }
        check_range(&k("intrinsic.k"), self.intrinsic.k, 0.0, 1e6)?;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_betas_are_checked_with_their_keys() {
        LtcConfig::default().validate("algo.ltc").expect("defaults");
        let bad = LtcConfig {
            beta1: 0.5,
            beta2: 0.1,
            beta3: 0.1,
            ..LtcConfig::default()
        };
        let msg = bad.validate("algo.ltc").expect_err("sum 0.7").to_string();
        assert!(
            msg.contains("algo.ltc.beta1 = 0.5") && msg.contains("sum to 1"),
            "{msg}"
        );
        let neg = LtcConfig {
            beta1: 1.1,
            beta2: -0.1,
            beta3: 0.0,
            ..LtcConfig::default()
        };
        assert!(neg.validate("algo.ltc").is_err());
    }

    #[test]
    fn unknown_keys_are_rejected() {
        let err = serde_json::from_str::<LtcConfig>(r#"{"beta4": 0.1}"#).expect_err("unknown key");
        assert!(err.to_string().contains("beta4"), "{err}");
    }
}
