//! The experiment file: typed sections from every crate, `--set KEY=VALUE` overrides, and validation that names
//! the file, the key and the allowed values.

use std::path::{Path, PathBuf};

use ltc_algos::AlgoConfig;
use ltc_core::{ConfigError, EvalConfig, ExperimentSection, TrainConfig};
use ltc_envs::EnvConfig;
use serde::{Deserialize, Serialize};

/// A whole experiment: `[experiment]`, `[env]`, `[train]`, `[eval]`, `[algo]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct ExperimentConfig {
    /// Name, seeds, description.
    pub experiment: ExperimentSection,
    /// Environment selection and its tables.
    pub env: EnvConfig,
    /// Training budget and loop.
    pub train: TrainConfig,
    /// Evaluation.
    pub eval: EvalConfig,
    /// Algorithm and hyperparameters.
    pub algo: AlgoConfig,
}

/// Invalid input: a bad config, flag or file. The binary exits with code 2 on these.
#[derive(Debug, thiserror::Error)]
#[error("{file}: {message}")]
pub struct InputError {
    /// The file (or `--set`) the problem is in.
    pub file: String,
    /// What is wrong.
    pub message: String,
}

impl InputError {
    /// An input error about `file`.
    pub fn new(file: impl Into<String>, message: impl Into<String>) -> Self {
        Self {
            file: file.into(),
            message: message.into(),
        }
    }
}

impl ExperimentConfig {
    /// Checks every section.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.experiment.validate()?;
        self.env.validate()?;
        self.train.validate()?;
        self.eval.validate()?;
        self.env
            .check_vector_size("train.num_envs", self.train.num_envs)?;
        self.env
            .check_vector_size("eval.num_envs", self.eval.num_envs)?;
        self.algo.validate()
    }
}

/// Parses a `--set` value as TOML (number, bool, array, quoted string), falling back to a bare string.
fn parse_value(raw: &str) -> toml::Value {
    let doc = format!("v = {raw}");
    match doc.parse::<toml::Table>() {
        Ok(mut t) => t
            .remove("v")
            .unwrap_or_else(|| toml::Value::String(raw.to_owned())),
        Err(_) => toml::Value::String(raw.to_owned()),
    }
}

/// Applies `KEY=VALUE` to a table, creating intermediate tables.
fn apply_set(table: &mut toml::Table, set: &str) -> Result<(), InputError> {
    let (key, raw) = set.split_once('=').ok_or_else(|| {
        InputError::new(
            "--set",
            format!("`{set}` is not KEY=VALUE (for example algo.ppo.clip_eps=0.1)"),
        )
    })?;
    let parts: Vec<&str> = key.trim().split('.').collect();
    if parts.iter().any(|p| p.is_empty()) {
        return Err(InputError::new(
            "--set",
            format!("`{key}` is not a dotted key"),
        ));
    }
    let mut cur = table;
    for p in &parts[..parts.len() - 1] {
        let entry = cur
            .entry((*p).to_owned())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        cur = entry.as_table_mut().ok_or_else(|| {
            InputError::new("--set", format!("`{p}` in `{key}` is a value, not a table"))
        })?;
    }
    cur.insert(parts[parts.len() - 1].to_owned(), parse_value(raw.trim()));
    Ok(())
}

/// Turns a deserialisation error into `key ...: message`, naming the offending key (for an unknown key the path
/// already ends with it).
fn describe(err: serde_path_to_error::Error<toml::de::Error>) -> String {
    let path = err.path().to_string();
    let msg = err.inner().message().trim().to_owned();
    format!("key `{path}`: {msg}")
}

/// Reads, overrides and validates an experiment file. Nothing is written.
pub fn load(path: &Path, sets: &[String]) -> Result<ExperimentConfig, InputError> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path)
        .map_err(|e| InputError::new(&file, format!("cannot read: {e}")))?;
    let mut table: toml::Table = text
        .parse()
        .map_err(|e: toml::de::Error| InputError::new(&file, format!("not valid TOML: {e}")))?;
    for s in sets {
        apply_set(&mut table, s).map_err(|e| InputError::new(&file, e.to_string()))?;
    }
    let cfg: ExperimentConfig = serde_path_to_error::deserialize(toml::Value::Table(table))
        .map_err(|e| InputError::new(&file, describe(e)))?;
    cfg.validate()
        .map_err(|e| InputError::new(&file, e.to_string()))?;
    Ok(cfg)
}

/// The resolved config as TOML text (every field, defaults included).
pub fn to_toml(cfg: &ExperimentConfig) -> String {
    toml::to_string_pretty(cfg)
        .unwrap_or_else(|e| format!("# could not serialise the config: {e}\n"))
}

/// The folder of one run: `<out>/<experiment>/seed_<seed>`.
pub fn run_dir(out: &Path, cfg: &ExperimentConfig, seed: u64) -> PathBuf {
    out.join(&cfg.experiment.name).join(format!("seed_{seed}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(name: &str, text: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("ltc-cfg-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("mkdir");
        let p = dir.join(name);
        std::fs::write(&p, text).expect("write");
        p
    }

    #[test]
    fn typo_is_rejected_with_file_and_key() {
        let p = write("typo.toml", "[algo.ppo]\nclip_epss = 0.1\n");
        let e = load(&p, &[]).expect_err("rejected").to_string();
        assert!(e.contains("typo.toml"), "{e}");
        assert!(e.contains("key `algo.ppo.clip_epss`"), "{e}");
        assert!(e.contains("clip_eps"), "allowed keys listed: {e}");
    }

    #[test]
    fn set_overrides_before_validation() {
        let p = write("ok.toml", "[experiment]\nname = \"x\"\n");
        let cfg = load(
            &p,
            &[
                "algo.ppo.clip_eps=0.1".into(),
                "experiment.seeds=[1,2]".into(),
            ],
        )
        .expect("load");
        assert!((cfg.algo.ppo.clip_eps - 0.1).abs() < 1e-7);
        assert_eq!(cfg.experiment.seeds, vec![1, 2]);
        let e = load(&p, &["algo.ppo.clip_eps=7".into()])
            .expect_err("range")
            .to_string();
        assert!(
            e.contains("algo.ppo.clip_eps") && e.contains("allowed"),
            "{e}"
        );
        let e = load(&p, &["env.id=cartpole".into()])
            .expect_err("unknown env")
            .to_string();
        assert!(e.contains("env.id") && e.contains("pendulum"), "{e}");
    }

    #[test]
    fn wrong_type_and_bad_names_are_rejected() {
        let p = write("type.toml", "[train]\nnum_envs = \"eight\"\n");
        let e = load(&p, &[]).expect_err("type").to_string();
        assert!(e.contains("train.num_envs"), "{e}");
        let p = write("name.toml", "[experiment]\nname = \"../escape\"\n");
        let e = load(&p, &[]).expect_err("name").to_string();
        assert!(e.contains("experiment.name"), "{e}");
    }

    #[test]
    fn resolved_config_round_trips() {
        let cfg = ExperimentConfig::default();
        let back: ExperimentConfig = toml::from_str(&to_toml(&cfg)).expect("parse");
        assert_eq!(cfg, back);
    }
}
