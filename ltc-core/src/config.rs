//! Configuration sections shared by every experiment (`[experiment]`, `[train]`, `[eval]`) and the validation
//! helpers every crate's `validate()` uses. Errors name the key and the allowed values; the command line adds the
//! file name.

use serde::{Deserialize, Serialize};

/// A configuration value that failed validation.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("key `{key}`: {message}")]
pub struct ConfigError {
    /// Dotted path of the key (for example `algo.ppo.clip_eps`).
    pub key: String,
    /// What is wrong and what is allowed.
    pub message: String,
}

impl ConfigError {
    /// A new error for `key`.
    pub fn new(key: impl Into<String>, message: impl Into<String>) -> Self {
        Self {
            key: key.into(),
            message: message.into(),
        }
    }
}

/// Checks `value > 0`.
pub fn check_positive<T: PartialOrd + Default + std::fmt::Display>(
    key: &str,
    value: T,
) -> Result<(), ConfigError> {
    if value > T::default() {
        Ok(())
    } else {
        Err(ConfigError::new(key, format!("is {value}; allowed: > 0")))
    }
}

/// Checks `lo <= value <= hi`.
pub fn check_range<T: PartialOrd + std::fmt::Display>(
    key: &str,
    value: T,
    lo: T,
    hi: T,
) -> Result<(), ConfigError> {
    if value >= lo && value <= hi {
        Ok(())
    } else {
        Err(ConfigError::new(
            key,
            format!("is {value}; allowed: {lo} ..= {hi}"),
        ))
    }
}

/// Checks that `name` can be used as one path component: non-empty, no path separator, not `.` or `..`.
pub fn check_path_name(key: &str, name: &str) -> Result<(), ConfigError> {
    let bad = name.is_empty()
        || name == "."
        || name == ".."
        || name.contains(['/', '\\', '\0'])
        || name.contains("..");
    if bad {
        Err(ConfigError::new(
            key,
            format!(
                "`{name}` is not a valid name; allowed: a non-empty name without `/`, `\\` or `..`"
            ),
        ))
    } else {
        Ok(())
    }
}

/// `[experiment]`: what the run is called and which seeds it runs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ExperimentSection {
    /// Experiment name; results go to `<out>/<name>/`.
    pub name: String,
    /// One run per seed, each in `<out>/<name>/seed_<seed>/`.
    pub seeds: Vec<u64>,
    /// Free text describing the experiment.
    pub description: String,
    /// Make a run killed at any moment and resumed end identical to an uninterrupted one: the training envs are
    /// reset (seeded from the run seed and the step) at every checkpoint boundary, as a resumed run's are.
    /// Off by default: the episodes in progress at each boundary are cut short. Runs are deterministic for a seed
    /// on one machine either way, at any thread count.
    pub deterministic: bool,
}

impl Default for ExperimentSection {
    fn default() -> Self {
        Self {
            name: "experiment".into(),
            seeds: vec![0],
            description: String::new(),
            deterministic: false,
        }
    }
}

impl ExperimentSection {
    /// Checks the name and that there is at least one seed.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check_path_name("experiment.name", &self.name)?;
        if self.seeds.is_empty() {
            return Err(ConfigError::new(
                "experiment.seeds",
                "is empty; allowed: a list of one or more integers",
            ));
        }
        Ok(())
    }
}

/// `[train]`: the training budget and loop settings (counts are total environment steps over all envs).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TrainConfig {
    /// Total environment steps (summed over all parallel environments).
    pub total_env_steps: u64,
    /// Number of parallel training environments.
    pub num_envs: usize,
    /// Worker threads (rayon) for stepping environments and for the update's large matrix products; 1 runs
    /// everything on the main thread.
    pub threads: usize,
    /// Evaluate the deterministic policy every this many environment steps (0: only at the end).
    pub eval_every_steps: u64,
    /// Write a checkpoint every this many environment steps (0: only at the end).
    pub checkpoint_every_steps: u64,
    /// Write a metrics row at most every this many environment steps (rows also follow every evaluation).
    pub log_every_steps: u64,
    /// Continue from the run folder's checkpoint if one exists.
    pub resume: bool,
    /// Checkpoints kept: the newest in `checkpoint/`, the older ones as `checkpoint.<env steps>/` beside it (to
    /// go back to one, move it to `checkpoint/`; later `metrics.csv` rows are dropped on resume).
    pub keep_checkpoints: usize,
}

impl Default for TrainConfig {
    fn default() -> Self {
        Self {
            total_env_steps: 100_000,
            num_envs: 8,
            threads: 1,
            eval_every_steps: 10_000,
            checkpoint_every_steps: 50_000,
            log_every_steps: 2_000,
            resume: true,
            keep_checkpoints: 3,
        }
    }
}

impl TrainConfig {
    /// Checks positivity of counts.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check_positive("train.total_env_steps", self.total_env_steps)?;
        check_range("train.num_envs", self.num_envs, 1, 65_536)?;
        check_range("train.threads", self.threads, 1, 1024)?;
        check_range("train.keep_checkpoints", self.keep_checkpoints, 1, 1000)
    }
}

/// `[eval]`: how the deterministic policy is evaluated.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EvalConfig {
    /// Episodes per evaluation.
    pub episodes: usize,
    /// Parallel evaluation environments.
    pub num_envs: usize,
    /// Use the deterministic (mean) action; `false` samples from the policy.
    pub deterministic: bool,
}

impl Default for EvalConfig {
    fn default() -> Self {
        Self {
            episodes: 10,
            num_envs: 10,
            deterministic: true,
        }
    }
}

impl EvalConfig {
    /// Checks positivity.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check_positive("eval.episodes", self.episodes)?;
        check_range("eval.num_envs", self.num_envs, 1, 65_536)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn path_names_reject_separators_and_dots() {
        assert!(check_path_name("k", "ok_name-1").is_ok());
        for bad in ["", ".", "..", "a/b", "a\\b", "../x", "x..y"] {
            let e = check_path_name("experiment.name", bad).expect_err("rejected");
            assert_eq!(e.key, "experiment.name");
        }
    }

    #[test]
    fn ranges_name_key_and_bounds() {
        let e = check_range("algo.ppo.clip_eps", 2.0, 0.0, 1.0).expect_err("rejected");
        assert_eq!(
            e.to_string(),
            "key `algo.ppo.clip_eps`: is 2; allowed: 0 ..= 1"
        );
        assert!(check_positive("train.num_envs", 0usize).is_err());
    }

    #[test]
    fn unknown_keys_are_rejected() {
        let e = toml::from_str::<TrainConfig>("num_env = 3")
            .expect_err("rejected")
            .to_string();
        assert!(e.contains("num_env"), "{e}");
    }
}
