//! `[algo]`: which algorithm a run uses, its hyperparameter tables, `build_agent`, and the advantage-estimator
//! registry (the built-in estimators plus those a downstream crate adds with [`register_estimator`]).

use std::sync::Mutex;

use ltc_core::{
    Agent, ConfigError, EnvSpec, EstimatorEntry, EstimatorParams, available_memory_bytes,
    build_estimator, check_replay_fits, estimator_names, registered_estimators,
};
use serde::{Deserialize, Serialize};

use crate::ddpg::{DdpgAgent, DdpgConfig};
use crate::ltc::{LtcAgent, LtcConfig, ltc_estimator_entries};
use crate::ppo::{PpoAgent, PpoConfig};
use crate::sac::{SacAgent, SacConfig};
use crate::trpo::{TrpoAgent, TrpoConfig};

/// `[algo]`: the algorithm's name and its tables. `ppo` uses `[algo.ppo]`; `ltc` uses `[algo.ppo]` (LTC is PPO
/// with a different advantage) and `[algo.ltc]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct AlgoConfig {
    /// Algorithm name; `ltc-bench list` shows the allowed values.
    pub name: String,
    /// PPO's hyperparameters (`[algo.ppo]`), also LTC's.
    pub ppo: PpoConfig,
    /// LTC's own keys (`[algo.ltc]`): β1–β3, the Lyapunov critic, the intrinsic advantage.
    pub ltc: LtcConfig,
    /// SAC's hyperparameters (`[algo.sac]`).
    pub sac: SacConfig,
    /// DDPG's hyperparameters (`[algo.ddpg]`).
    pub ddpg: DdpgConfig,
    /// TRPO's hyperparameters (`[algo.trpo]`).
    pub trpo: TrpoConfig,
}

impl Default for AlgoConfig {
    fn default() -> Self {
        Self {
            name: "ppo".into(),
            ppo: PpoConfig::default(),
            ltc: LtcConfig::default(),
            sac: SacConfig::default(),
            ddpg: DdpgConfig::default(),
            trpo: TrpoConfig::default(),
        }
    }
}

/// Estimators registered at run time by [`register_estimator`].
static USER_ESTIMATORS: Mutex<Vec<EstimatorEntry>> = Mutex::new(Vec::new());

/// Adds an advantage estimator that configs can then select by name (`algo.ppo.advantage_estimator`), without
/// editing this crate: call it before loading the config (for example first thing in `main`). An error when the
/// name is already taken.
pub fn register_estimator(entry: EstimatorEntry) -> Result<(), ConfigError> {
    if estimator_entries().iter().any(|e| e.name == entry.name) {
        return Err(ConfigError::new(
            "algo.ppo.advantage_estimator",
            format!("an estimator called `{}` is already registered", entry.name),
        ));
    }
    USER_ESTIMATORS
        .lock()
        .unwrap_or_else(std::sync::PoisonError::into_inner)
        .push(entry);
    Ok(())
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
    vec![
        AlgoEntry {
            name: "ppo",
            description: "PPO with clipped surrogate and GAE (Schulman et al. 2017)",
        },
        AlgoEntry {
            name: "ltc",
            description: "LTC: PPO with a learned Lyapunov critic and the hybrid advantage (paper §5)",
        },
        AlgoEntry {
            name: "sac",
            description: "SAC with twin critics and automatic entropy tuning (Haarnoja et al. 2018)",
        },
        AlgoEntry {
            name: "trpo",
            description: "TRPO: natural gradient by conjugate gradient, KL line search (Schulman et al. 2015)",
        },
        AlgoEntry {
            name: "ddpg",
            description: "DDPG with target networks and Gaussian exploration (Lillicrap et al. 2015)",
        },
    ]
}

/// Every advantage estimator: the core ones, LTC's, and those added with [`register_estimator`].
pub fn estimator_entries() -> Vec<EstimatorEntry> {
    let mut all = registered_estimators();
    all.extend(ltc_estimator_entries());
    all.extend(
        USER_ESTIMATORS
            .lock()
            .unwrap_or_else(std::sync::PoisonError::into_inner)
            .iter()
            .copied(),
    );
    all
}

/// The estimator parameters an agent of `cfg` supplies at the start of a run (LTC: k = `k_start`; the control
/// period is not known before the env is, so a placeholder 1 s stands in for validation).
fn validation_params(cfg: &AlgoConfig) -> EstimatorParams {
    if cfg.name == "trpo" {
        return crate::ppo::estimator_params(&cfg.trpo.as_ppo());
    }
    let ppo = crate::ppo::estimator_params(&cfg.ppo);
    if cfg.name == "ltc" {
        crate::ltc::ltc_config_params(ppo, &cfg.ltc, cfg.ltc.lyapunov.k_start, 1.0)
    } else {
        ppo
    }
}

/// The config key naming the on-policy estimator of `cfg`, and its value.
fn estimator_key(cfg: &AlgoConfig) -> (&'static str, &str) {
    if cfg.name == "trpo" {
        (
            "algo.trpo.advantage_estimator",
            &cfg.trpo.advantage_estimator,
        )
    } else {
        ("algo.ppo.advantage_estimator", &cfg.ppo.advantage_estimator)
    }
}

/// Checks that the configured estimator exists and can be built from what the configured agent supplies.
fn check_estimator(cfg: &AlgoConfig) -> Result<(), ConfigError> {
    let (key, name) = estimator_key(cfg);
    let entries = estimator_entries();
    if !entries.iter().any(|e| e.name == name) {
        return Err(ConfigError::new(
            key,
            format!(
                "unknown estimator `{name}`; allowed: {}",
                estimator_names(&entries)
            ),
        ));
    }
    if cfg.name == "ltc" && name == "gae" {
        return Err(ConfigError::new(
            key,
            "algo.name = \"ltc\" with estimator `gae` would ignore algo.ltc (β, the Lyapunov critic); \
             choose `hybrid` (or `lyapunov`, `intrinsic`), or algo.name = \"ppo\" for GAE",
        ));
    }
    build_estimator(&entries, name, &validation_params(cfg))
        .map(|_| ())
        .map_err(|e| {
            ConfigError::new(
                key,
                format!("`{name}` for algo.name = \"{}\": {e}", cfg.name),
            )
        })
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
        self.check_unused_tables()?;
        match self.name.as_str() {
            "ppo" => {
                self.ppo.validate("algo.ppo")?;
                check_estimator(self)
            }
            "ltc" => {
                self.ppo.validate("algo.ppo")?;
                self.ltc.validate("algo.ltc")?;
                check_estimator(self)
            }
            "trpo" => {
                self.trpo.validate("algo.trpo")?;
                check_estimator(self)
            }
            "sac" => self.sac.validate("algo.sac"),
            "ddpg" => self.ddpg.validate("algo.ddpg"),
            other => Err(unknown_algo(other)),
        }
    }
}

impl AlgoConfig {
    /// The `[algo.*]` tables `name` reads.
    fn tables_used(&self) -> &'static [&'static str] {
        match self.name.as_str() {
            "ppo" => &["ppo"],
            "ltc" => &["ppo", "ltc"],
            "trpo" => &["trpo"],
            "sac" => &["sac"],
            "ddpg" => &["ddpg"],
            _ => &[],
        }
    }

    /// Refuses an `[algo.*]` table that differs from its defaults while `name` does not read it (a config key that
    /// would be parsed and then ignored). A resolved config lists every table, the unused ones at their defaults.
    fn check_unused_tables(&self) -> Result<(), ConfigError> {
        let set = [
            ("ppo", self.ppo != PpoConfig::default()),
            ("ltc", self.ltc != LtcConfig::default()),
            ("trpo", self.trpo != TrpoConfig::default()),
            ("sac", self.sac != SacConfig::default()),
            ("ddpg", self.ddpg != DdpgConfig::default()),
        ];
        let used = self.tables_used();
        if used.is_empty() {
            return Ok(());
        }
        match set
            .iter()
            .find(|(t, changed)| *changed && !used.contains(t))
        {
            None => Ok(()),
            Some((t, _)) => Err(ConfigError::new(
                format!("algo.{t}"),
                format!(
                    "is set, but algo.name = \"{}\" does not read it (it reads {}); remove [algo.{t}] or \
                     choose the algorithm that uses it",
                    self.name,
                    used.iter()
                        .map(|u| format!("[algo.{u}]"))
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            )),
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
    if cfg.name == "sac" {
        check_replay_fits(
            "algo.sac.buffer_size",
            cfg.sac.buffer_size,
            spec.obs_dim,
            spec.act_dim,
            available_memory_bytes(),
        )?;
        let agent = SacAgent::new(cfg.sac.clone(), spec, seed)
            .map_err(|e| ConfigError::new("algo.sac", e.to_string()))?;
        return Ok(Box::new(agent));
    }
    if cfg.name == "ddpg" {
        check_replay_fits(
            "algo.ddpg.buffer_size",
            cfg.ddpg.buffer_size,
            spec.obs_dim,
            spec.act_dim,
            available_memory_bytes(),
        )?;
        let agent = DdpgAgent::new(cfg.ddpg.clone(), spec, seed)
            .map_err(|e| ConfigError::new("algo.ddpg", e.to_string()))?;
        return Ok(Box::new(agent));
    }
    let (key, name) = estimator_key(cfg);
    let est = build_estimator(&estimator_entries(), name, &validation_params(cfg))
        .map_err(|e| ConfigError::new(key, e.to_string()))?;
    if cfg.name == "trpo" {
        let agent = TrpoAgent::new(cfg.trpo.clone(), spec, num_envs, est, seed);
        return Ok(Box::new(agent));
    }
    let ppo = PpoAgent::new(cfg.ppo.clone(), spec, num_envs, est, seed);
    match cfg.name.as_str() {
        "ppo" => Ok(Box::new(ppo)),
        "ltc" => {
            let agent = LtcAgent::new(ppo, cfg.ltc.clone(), spec, seed)
                .map_err(|e| ConfigError::new("algo.ltc", e.to_string()))?;
            Ok(Box::new(agent))
        }
        other => Err(unknown_algo(other)),
    }
}
