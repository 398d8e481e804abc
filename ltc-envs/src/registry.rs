//! `[env]`: which environment a run uses, and the factory that builds it by name.

use ltc_core::{ConfigError, Env};
use serde::{Deserialize, Serialize};

use crate::catch::{CatchConfig, Task, build_catch_env};
use crate::hand::HandConfig;
use crate::objects::ObjectsConfig;
use crate::pendulum::{Pendulum, PendulumConfig};

/// `[env]`: the environment id and each environment's own table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EnvConfig {
    /// Environment id; `ltc-bench list` shows the allowed values.
    pub id: String,
    /// Pendulum-v1 constants (used when `id = "pendulum"`).
    pub pendulum: PendulumConfig,
    /// Throw-catch task constants (used when `id` is one of the eight catch tasks; `catch.task` is set from `id`).
    pub catch: CatchConfig,
    /// The Shadow-style hand (catch tasks; its `solver` table is not used there, `catch.physics` is).
    pub hand: HandConfig,
    /// The object catalog (catch tasks).
    pub objects: ObjectsConfig,
}

impl Default for EnvConfig {
    fn default() -> Self {
        Self {
            id: "pendulum".into(),
            pendulum: PendulumConfig::default(),
            catch: CatchConfig::default(),
            hand: HandConfig::default(),
            objects: ObjectsConfig::default(),
        }
    }
}

/// A known environment: its id and a one-line description.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct EnvEntry {
    /// Id used in configs.
    pub id: &'static str,
    /// One line for `ltc-bench list`.
    pub description: &'static str,
}

/// Every environment this crate can build.
pub fn env_entries() -> Vec<EnvEntry> {
    let mut v = vec![EnvEntry {
        id: "pendulum",
        description: "Gymnasium Pendulum-v1 (3-dim observation, 1-dim torque)",
    }];
    v.extend(Task::ALL.map(|t| EnvEntry {
        id: t.id(),
        description: t.description(),
    }));
    v
}

fn unknown_id(id: &str) -> ConfigError {
    let allowed = env_entries()
        .iter()
        .map(|e| e.id)
        .collect::<Vec<_>>()
        .join(", ");
    ConfigError::new(
        "env.id",
        format!("unknown environment `{id}`; allowed: {allowed}"),
    )
}

impl EnvConfig {
    /// Checks the id and the selected environment's table.
    pub fn validate(&self) -> Result<(), ConfigError> {
        match self.id.as_str() {
            "pendulum" => self.pendulum.validate(),
            id if Task::from_id(id).is_some() => self
                .catch_config(id)
                .validate()
                .and(self.objects.validate()),
            other => Err(unknown_id(other)),
        }
    }

    /// Builds environment number `index` of a vector of `count` (the index lets multi-object tasks assign an
    /// object per environment).
    pub fn build(&self, index: usize, count: usize) -> Result<Box<dyn Env>, ConfigError> {
        self.validate()?;
        match self.id.as_str() {
            "pendulum" => Ok(Box::new(Pendulum::new(self.pendulum.clone()))),
            id if Task::from_id(id).is_some() => {
                let env = build_catch_env(
                    &self.catch_config(id),
                    &self.hand,
                    &self.objects,
                    index,
                    count,
                )
                .map_err(|e| ConfigError::new("env", e.to_string()))?;
                Ok(Box::new(env))
            }
            other => Err(unknown_id(other)),
        }
    }
}

impl EnvConfig {
    /// `catch` with `task` set from the catch task id `id`.
    fn catch_config(&self, id: &str) -> CatchConfig {
        CatchConfig {
            task: Task::from_id(id).unwrap_or_default(),
            ..self.catch.clone()
        }
    }
}
