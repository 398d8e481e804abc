//! `[algo]`: which algorithm a run uses, its hyperparameter tables, and `build_agent`.

use ltc_core::{
    Agent, ConfigError, EnvSpec, EstimatorEntry, build_estimator, estimator_names,
    registered_estimators,
};
use serde::{Deserialize, Serialize};

use crate::ppo::{PpoAgent, PpoConfig};

/// `[algo]`: the algorithm's name and one table per algorithm (only the named one is used).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AlgoConfig {
    /// Algorithm name; `ltc-bench list` shows the allowed values.
    pub name: String,
    /// PPO's hyperparameters (`[algo.ppo]`).
    pub ppo: PpoConfig,
}

impl Default for AlgoConfig {
    fn default() -> Self {
        Self {
            name: "ppo".into(),
            ppo: PpoConfig::default(),
        }
    }
}

/// A known algorithm.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct AlgoEntry {
    /// Name used in configs.
    pub name: &'static str,
    /// One line for `ltc-bench list`.
    pub description: &'static str,
}

/// Every algorithm this crate can build.
pub fn algo_entries() -> Vec<AlgoEntry> {
    vec![AlgoEntry {
        name: "ppo",
        description: "PPO with clipped surrogate and GAE (Schulman et al. 2017)",
    }]
}

/// Every advantage estimator: the core ones and this crate's.
pub fn estimator_entries() -> Vec<EstimatorEntry> {
    registered_estimators()
}

fn unknown_algo(name: &str) -> ConfigError {
    let allowed = algo_entries()
        .iter()
        .map(|e| e.name)
        .collect::<Vec<_>>()
        .join(", ");
    ConfigError::new(
        "algo.name",
        format!("unknown algorithm `{name}`; allowed: {allowed}"),
    )
}

impl AlgoConfig {
    /// Checks the name, the named algorithm's table and its estimator name.
    pub fn validate(&self) -> Result<(), ConfigError> {
        match self.name.as_str() {
            "ppo" => {
                self.ppo.validate("algo.ppo")?;
                let entries = estimator_entries();
                if !entries
                    .iter()
                    .any(|e| e.name == self.ppo.advantage_estimator)
                {
                    return Err(ConfigError::new(
                        "algo.ppo.advantage_estimator",
                        format!(
                            "unknown estimator `{}`; allowed: {}",
                            self.ppo.advantage_estimator,
                            estimator_names(&entries)
                        ),
                    ));
                }
                Ok(())
            }
            other => Err(unknown_algo(other)),
        }
    }
}

/// Builds the configured agent for environments with `spec`, `num_envs` of them in parallel.
pub fn build_agent(
    cfg: &AlgoConfig,
    spec: &EnvSpec,
    num_envs: usize,
    seed: u64,
) -> Result<Box<dyn Agent>, ConfigError> {
    cfg.validate()?;
    match cfg.name.as_str() {
        "ppo" => {
            let params = crate::ppo::estimator_params(&cfg.ppo);
            let est = build_estimator(&estimator_entries(), &cfg.ppo.advantage_estimator, &params)
                .map_err(|e| ConfigError::new("algo.ppo.advantage_estimator", e.to_string()))?;
            Ok(Box::new(PpoAgent::new(
                cfg.ppo.clone(),
                spec,
                num_envs,
                est,
                seed,
            )))
        }
        other => Err(unknown_algo(other)),
    }
}
