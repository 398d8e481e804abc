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
    /// Throw-catch task constants (used when `id` is one of the eight catch tasks, which `id` names).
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
        self.check_unused_tables()?;
        match self.id.as_str() {
            "pendulum" => self.pendulum.validate(),
            id if Task::from_id(id).is_some() => self
                .catch_config(id)
                .validate()
                .and(self.objects.validate()),
            other => Err(unknown_id(other)),
        }
    }

    /// Checks that a vector of `count` envs, its size set by the config key `size_key` (`train.num_envs`,
    /// `eval.num_envs`), covers every selected object of a catch task (`objects.envs_per_object`); always fine for
    /// the other envs.
    pub fn check_vector_size(&self, size_key: &str, count: usize) -> Result<(), ConfigError> {
        if Task::from_id(&self.id).is_some() {
            self.objects.check_vector_size(size_key, count)
        } else {
            Ok(())
        }
    }

    /// Builds environment number `index` of a vector of `count` in the run seeded with `run_seed` (the index lets
    /// multi-object tasks assign an object per environment; a catch vector must cover every selected object,
    /// [`EnvConfig::check_vector_size`]; a catch env's per-env object mass comes from `run_seed`, `index` and
    /// `count`, `objects.randomization.mass_distribution`). Episodes are seeded apart, by `Env::reset`.
    pub fn build(
        &self,
        run_seed: u64,
        index: usize,
        count: usize,
    ) -> Result<Box<dyn Env>, ConfigError> {
        self.validate()?;
        self.check_vector_size("the number of envs (train.num_envs / eval.num_envs)", count)?;
        match self.id.as_str() {
            "pendulum" => Ok(Box::new(Pendulum::new(self.pendulum.clone()))),
            id if Task::from_id(id).is_some() => {
                let env = build_catch_env(
                    &self.catch_config(id),
                    &self.hand,
                    &self.objects,
                    run_seed,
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
    /// Whether the selected environment reads the table `[env.<table>]` (`pendulum`, `catch`, `hand`, `objects`):
    /// Pendulum reads only `pendulum`, a catch task all but `pendulum`; an unknown id counts as reading every
    /// table (it is refused as unknown instead).
    pub fn reads_table(&self, table: &str) -> bool {
        Self::id_reads_table(&self.id, table)
    }

    /// [`EnvConfig::reads_table`] for the environment `id`.
    pub fn id_reads_table(id: &str, table: &str) -> bool {
        if id == "pendulum" {
            table == "pendulum"
        } else if Task::from_id(id).is_some() {
            table != "pendulum"
        } else {
            true
        }
    }

    /// Refuses a table the selected environment does not read ([`EnvConfig::reads_table`]), set to other than its
    /// defaults (a key that would be parsed and ignored): `[env.pendulum]` for a catch task, `[env.catch]`,
    /// `[env.hand]` or `[env.objects]` for Pendulum. A resolved config lists every table, the unused ones at their
    /// defaults.
    fn check_unused_tables(&self) -> Result<(), ConfigError> {
        let set = [
            ("catch", self.catch != CatchConfig::default()),
            ("hand", self.hand != HandConfig::default()),
            ("objects", self.objects != ObjectsConfig::default()),
            ("pendulum", self.pendulum != PendulumConfig::default()),
        ];
        match set
            .iter()
            .find(|(t, differs)| *differs && !self.reads_table(t))
        {
            None => Ok(()),
            Some((t, _)) => {
                let table = format!("env.{t}");
                Err(ConfigError::new(
                    &table,
                    format!(
                        "is set, but env.id = \"{}\" does not read it; remove [{table}] or choose an environment \
                         that uses it",
                        self.id
                    ),
                ))
            }
        }
    }

    /// The resolved constants of the catch task `id` names ([`crate::catch::TaskParams::named_constants`]: the
    /// task's own values under this config's overrides); `None` for a task that is not a catch task.
    pub fn task_constants(&self) -> Option<Vec<(&'static str, String)>> {
        Task::from_id(&self.id).map(|_| self.catch_config(&self.id).resolved().named_constants())
    }

    /// `catch` with `task` set from the catch task id `id`.
    fn catch_config(&self, id: &str) -> CatchConfig {
        CatchConfig {
            task: Task::from_id(id).unwrap_or_default(),
            ..self.catch.clone()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_table_the_environment_does_not_read_is_refused() {
        let cfg: EnvConfig =
            toml::from_str("id = \"underarm\"\n[pendulum]\ng = 9.0").expect("parse");
        assert_eq!(cfg.validate().expect_err("unused").key, "env.pendulum");
        let cfg: EnvConfig =
            toml::from_str("id = \"pendulum\"\n[objects]\nsplit = \"test\"").expect("parse");
        assert_eq!(cfg.validate().expect_err("unused").key, "env.objects");
        let resolved = toml::to_string(&EnvConfig {
            id: "pendulum".into(),
            ..EnvConfig::default()
        })
        .expect("serialise");
        let back: EnvConfig = toml::from_str(&resolved).expect("parse");
        assert!(
            back.validate().is_ok(),
            "defaults everywhere else: {resolved}"
        );
    }

    #[test]
    fn the_task_is_named_once_by_env_id() {
        let cfg: EnvConfig = toml::from_str("id = \"under2overarm\"").expect("parse");
        assert_eq!(cfg.catch_config("under2overarm").task, Task::Under2Overarm);
        let text = toml::to_string(&cfg).expect("serialise");
        assert!(text.contains("id = \"under2overarm\""), "{text}");
        assert!(!text.contains("task"), "no second task key: {text}");
        assert_eq!(toml::from_str::<EnvConfig>(&text).expect("reparse"), cfg);
        let e = toml::from_str::<EnvConfig>("id = \"under2overarm\"\n[catch]\ntask = \"overarm\"")
            .expect_err("a second task key is rejected")
            .to_string();
        assert!(e.contains("task"), "{e}");
    }

    #[test]
    fn a_catch_vector_covers_every_selected_object() {
        let mut cfg = EnvConfig {
            id: "underarm".into(),
            ..EnvConfig::default()
        };
        cfg.check_vector_size("train.num_envs", 9)
            .expect("9 envs, 9 objects");
        cfg.check_vector_size("train.num_envs", 64)
            .expect("blocks of 7 or 8");
        let e = cfg
            .check_vector_size("train.num_envs", 8)
            .expect_err("one object dropped");
        assert_eq!(e.key, "train.num_envs");
        assert!(e.message.contains("at least 9"), "{e}");
        assert!(
            cfg.build(0, 0, 8).is_err(),
            "build refuses a vector that drops an object"
        );
        cfg.objects.envs_per_object = 32;
        cfg.check_vector_size("eval.num_envs", 288).expect("9 x 32");
        let e = cfg
            .check_vector_size("eval.num_envs", 64)
            .expect_err("contradiction");
        assert_eq!(e.key, "eval.num_envs");
        assert!(
            e.message.contains("env.objects.envs_per_object = 32") && e.message.contains("288"),
            "{e}"
        );
        let pendulum = EnvConfig::default();
        pendulum
            .check_vector_size("train.num_envs", 1)
            .expect("no objects");
    }

    #[test]
    fn envs_per_object_assigns_blocks_of_that_size() {
        let objects = ObjectsConfig {
            envs_per_object: 3,
            only: vec!["apple".into(), "poker".into()],
            ..ObjectsConfig::default()
        };
        let slots: Vec<Option<usize>> = (0..7).map(|i| objects.selection_slot(i, 6)).collect();
        assert_eq!(
            slots,
            vec![Some(0), Some(0), Some(0), Some(1), Some(1), Some(1), None]
        );
        let auto = ObjectsConfig {
            envs_per_object: 0,
            ..objects
        };
        let slots: Vec<Option<usize>> = (0..5).map(|i| auto.selection_slot(i, 5)).collect();
        assert_eq!(slots, vec![Some(0), Some(0), Some(0), Some(1), Some(1)]);
    }
}
