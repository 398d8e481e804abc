//! `[env]`: which environment a run uses, and the factory that builds it by name.

use ltc_core::{ConfigError, Env};
use serde::{Deserialize, Serialize};

use crate::pendulum::{Pendulum, PendulumConfig};

/// `[env]`: the environment id and each environment's own table.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EnvConfig {
    /// Environment id; `ltc-bench list` shows the allowed values.
    pub id: String,
    /// Pendulum-v1 constants (used when `id = "pendulum"`).
    pub pendulum: PendulumConfig,
}

impl Default for EnvConfig {
    fn default() -> Self {
        Self { id: "pendulum".into(), pendulum: PendulumConfig::default() }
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
    vec![EnvEntry { id: "pendulum", description: "Gymnasium Pendulum-v1 (3-dim observation, 1-dim torque)" }]
}

fn allowed_ids() -> String {
    env_entries().iter().map(|e| e.id).collect::<Vec<_>>().join(", ")
}

impl EnvConfig {
    /// Checks the id and the selected environment's table.
    pub fn validate(&self) -> Result<(), ConfigError> {
        match self.id.as_str() {
            "pendulum" => self.pendulum.validate(),
            other => Err(ConfigError::new("env.id", format!("unknown environment `{other}`; allowed: {}", allowed_ids()))),
        }
    }

    /// Builds environment number `index` of a vector of `count` (the index lets multi-object tasks assign an
    /// object per environment).
    pub fn build(&self, index: usize, count: usize) -> Result<Box<dyn Env>, ConfigError> {
        let _ = (index, count);
        self.validate()?;
        match self.id.as_str() {
            "pendulum" => Ok(Box::new(Pendulum::new(self.pendulum.clone()))),
            other => Err(ConfigError::new("env.id", format!("unknown environment `{other}`; allowed: {}", allowed_ids()))),
        }
    }
}
