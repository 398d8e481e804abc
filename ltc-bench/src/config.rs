//! The experiment file: typed sections from every crate, `--set KEY=VALUE` overrides, and validation that names
//! the file, the key and the allowed values.

use std::path::{Path, PathBuf};

use ltc_algos::AlgoConfig;
use ltc_core::{ConfigError, EvalConfig, ExperimentSection, TrainConfig};
use ltc_envs::EnvConfig;
use serde::{Deserialize, Serialize};

/// A whole experiment: `[experiment]`, `[env]`, `[train]`, `[eval]`, `[protocol]`, `[algo]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct ExperimentConfig {
    /// Name, seeds, description.
    pub experiment: ExperimentSection,
    /// Environment selection and its tables.
    pub env: EnvConfig,
    /// Training budget and loop.
    pub train: TrainConfig,
    /// Evaluation during training.
    pub eval: EvalConfig,
    /// The paper's evaluation protocol after training (`eval.csv`).
    pub protocol: crate::protocol::ProtocolConfig,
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
        self.protocol.validate()?;
        self.algo.validate()
    }

    /// Checks that the training and evaluation vectors fit the env (for the catch tasks: every selected object
    /// gets envs, `env.objects.envs_per_object` holds). Part of loading a file to run, not of commands that read
    /// only `[env]`.
    pub fn check_vectors(&self) -> Result<(), ConfigError> {
        self.env
            .check_vector_size("train.num_envs", self.train.num_envs)?;
        self.env
            .check_vector_size("eval.num_envs", self.eval.num_envs)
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

/// The dotted key of a `KEY=VALUE` override, as `apply_set` reads it (`None` without `=`).
pub fn set_key(set: &str) -> Option<&str> {
    set.split_once('=').map(|(key, _)| key.trim())
}

/// Applies `KEY=VALUE` to a table, creating intermediate tables.
fn apply_set(table: &mut toml::Table, set: &str) -> Result<(), InputError> {
    let (key, raw) = set.split_once('=').ok_or_else(|| {
        InputError::new(
            "--set",
            format!("`{set}` is not KEY=VALUE (for example algo.ppo.clip_eps=0.1)"),
        )
    })?;
    let key = key.trim();
    let parts: Vec<&str> = key.split('.').collect();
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

/// The keys an experiment file must set itself (the struct has a default for each, but an experiment that leaves
/// them out is not one anybody described). `algo` must be a table.
pub const REQUIRED_KEYS: [&str; 6] = [
    "experiment.name",
    "experiment.seeds",
    "train.total_env_steps",
    "train.num_envs",
    "eval.episodes",
    "algo",
];

/// The keys of [`REQUIRED_KEYS`] that `table` lacks, in that order (`algo` counts as missing unless it is a table).
pub fn missing_keys(table: &toml::Table) -> Vec<&'static str> {
    REQUIRED_KEYS
        .into_iter()
        .filter(|key| {
            let mut parts = key.split('.').peekable();
            let mut cur = table;
            while let Some(p) = parts.next() {
                match (cur.get(p), parts.peek()) {
                    (Some(toml::Value::Table(t)), Some(_)) => cur = t,
                    (Some(toml::Value::Table(_)), None) => return false,
                    (Some(_), None) => return *key == "algo",
                    _ => return true,
                }
            }
            true
        })
        .collect()
}

/// Reads, overrides and validates an experiment file; the keys of [`REQUIRED_KEYS`] must be present (after the
/// `--set` overrides). Nothing is written.
pub fn load(path: &Path, sets: &[String]) -> Result<ExperimentConfig, InputError> {
    load_table(path, sets, true, false)
}

/// Like [`load`], for a run's `config.resolved.toml`: each key of [`LEGACY_VALUES`] the file lacks takes its legacy
/// value before `sets` apply, so a run written before a key existed is evaluated or replayed in the env it trained in.
pub fn load_resolved(path: &Path, sets: &[String]) -> Result<ExperimentConfig, InputError> {
    load_table(path, sets, true, true)
}

/// Like [`load`] but without the presence check: for commands that read only some sections of a file (`bench env
/// --config`, `describe --config`, `render` read `[env]`), where a file with only an `[env]` table is fine.
pub fn load_sections(path: &Path, sets: &[String]) -> Result<ExperimentConfig, InputError> {
    load_table(path, sets, false, false)
}

fn load_table(
    path: &Path,
    sets: &[String],
    require: bool,
    legacy: bool,
) -> Result<ExperimentConfig, InputError> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path)
        .map_err(|e| InputError::new(&file, format!("cannot read: {e}")))?;
    let mut table: toml::Table = text
        .parse()
        .map_err(|e: toml::de::Error| InputError::new(&file, format!("not valid TOML: {e}")))?;
    if legacy {
        fill_legacy(&mut table);
    }
    for s in sets {
        apply_set(&mut table, s).map_err(|e| InputError::new(&file, e.to_string()))?;
    }
    let missing = if require {
        missing_keys(&table)
    } else {
        Vec::new()
    };
    if !missing.is_empty() {
        let list = missing
            .iter()
            .map(|k| format!("`{k}`"))
            .collect::<Vec<_>>()
            .join(", ");
        return Err(InputError::new(
            &file,
            format!(
                "missing required key(s) {list} (an experiment file sets {} and has an [algo] table)",
                REQUIRED_KEYS[..REQUIRED_KEYS.len() - 1].join(", ")
            ),
        ));
    }
    let cfg: ExperimentConfig = serde_path_to_error::deserialize(toml::Value::Table(table))
        .map_err(|e| InputError::new(&file, describe(e)))?;
    cfg.validate()
        .and_then(|()| if require { cfg.check_vectors() } else { Ok(()) })
        .map_err(|e| InputError::new(&file, e.to_string()))?;
    Ok(cfg)
}

/// `--out` names a folder (made if absent): an existing file there is invalid input, named in the error.
pub fn check_out_dir(out: &Path) -> Result<(), InputError> {
    if out.exists() && !out.is_dir() {
        return Err(InputError::new(
            "--out",
            format!(
                "`{}` is an existing file, not a folder; name a folder (it is made if absent)",
                out.display()
            ),
        ));
    }
    Ok(())
}

/// The resolved config as TOML text (every field, defaults included).
pub fn to_toml(cfg: &ExperimentConfig) -> String {
    toml::to_string_pretty(cfg)
        .unwrap_or_else(|e| format!("# could not serialise the config: {e}\n"))
}

/// Keys whose change does not change a run's numbers, so resuming under a different value is allowed:
/// the thread count (the update's products and the env vector give the same bits on any count,
/// `docs/throughput.md`), `train.resume` itself, the seed list (a run is one seed) and the description.
pub const RESUME_NEUTRAL_KEYS: [&str; 5] = [
    "train.threads",
    "train.keep_checkpoints",
    "train.resume",
    "experiment.seeds",
    "experiment.description",
];

fn flatten(prefix: &str, v: &toml::Value, out: &mut std::collections::BTreeMap<String, String>) {
    match v {
        toml::Value::Table(t) => {
            for (k, v) in t {
                let key = if prefix.is_empty() {
                    k.clone()
                } else {
                    format!("{prefix}.{k}")
                };
                flatten(&key, v, out);
            }
        }
        other => {
            out.insert(prefix.to_owned(), other.to_string());
        }
    }
}

/// The dotted keys of a config with their values as TOML text (every key, defaults included).
pub fn flat_keys(cfg: &ExperimentConfig) -> std::collections::BTreeMap<String, String> {
    let mut out = std::collections::BTreeMap::new();
    if let Ok(v) = toml::Value::try_from(cfg) {
        flatten("", &v, &mut out);
    }
    out
}

/// Every key whose value differs between `old` and `new`, as `key: old → new` in key order (`(absent)` for a
/// key only one side has), leaving out [`RESUME_NEUTRAL_KEYS`], the `[protocol]` table (it never changes
/// training) and the keys in `allowed`.
pub fn changed_keys(
    old: &ExperimentConfig,
    new: &ExperimentConfig,
    allowed: &[&str],
) -> Vec<String> {
    let (a, b) = (flat_keys(old), flat_keys(new));
    let keys: std::collections::BTreeSet<&String> = a.keys().chain(b.keys()).collect();
    let absent = "(absent)".to_string();
    keys.into_iter()
        .filter(|k| !RESUME_NEUTRAL_KEYS.contains(&k.as_str()) && !allowed.contains(&k.as_str()))
        .filter(|k| !k.starts_with("protocol."))
        .filter_map(|k| {
            let (x, y) = (a.get(k).unwrap_or(&absent), b.get(k).unwrap_or(&absent));
            (x != y).then(|| format!("{k}: {x} → {y}"))
        })
        .collect()
}

/// Keys added to the config after runs were made, each with the value (TOML text) that reproduces the behaviour
/// before the key existed. A run's `config.resolved.toml` written before a key lacks it; parsed as it is, the key
/// would take its current default, and a run made under the old behaviour would resume under the new one unnoticed.
/// [`parse_resolved`] fills each listed key the text lacks with this value instead, so resuming such a run under a
/// new default is refused (the key is listed as changed) and `--set KEY=VALUE` continues it. A key added later
/// whose default changes behaviour must be listed here.
pub const LEGACY_VALUES: &[(&str, &str)] = &[
    // Before it, the object's mass and inertia were drawn uniformly at every reset.
    ("env.objects.randomization.mass_distribution", "\"uniform\""),
    // Before it, the object's body frame and centre of mass sat at its bounding-box centre and centroid.
    ("env.objects.origin", "\"bbox_centre\""),
];

/// Whether `table` (a parsed experiment file) holds the dotted `key`.
fn holds_key(table: &toml::Table, key: &str) -> bool {
    let mut cur = table;
    let mut parts = key.split('.').peekable();
    while let Some(p) = parts.next() {
        match (cur.get(p), parts.peek()) {
            (None, _) => return false,
            (Some(_), None) => return true,
            (Some(toml::Value::Table(t)), Some(_)) => cur = t,
            (Some(_), Some(_)) => return false,
        }
    }
    false
}

/// Parses a run's `config.resolved.toml` text, each key of [`LEGACY_VALUES`] the text lacks set to its legacy value
/// (a key under `[env.<table>]` only where the run's env reads that table: `EnvConfig::reads_table`; a Pendulum
/// run's `[env.objects]` stays at its defaults).
pub fn parse_resolved(text: &str) -> Result<ExperimentConfig, toml::de::Error> {
    let mut table: toml::Table = toml::from_str(text)?;
    fill_legacy(&mut table);
    toml::Value::Table(table).try_into()
}

/// Sets each key of [`LEGACY_VALUES`] that `table` (a run's resolved config) lacks to its legacy value, where the
/// run's env (`env.id`, else the default) reads the key's table.
fn fill_legacy(table: &mut toml::Table) {
    let id = table
        .get("env")
        .and_then(|e| e.get("id"))
        .and_then(toml::Value::as_str)
        .map_or_else(|| EnvConfig::default().id, str::to_owned);
    for (key, value) in LEGACY_VALUES {
        let read = match key.strip_prefix("env.").and_then(|k| k.split('.').next()) {
            Some(t) => EnvConfig::id_reads_table(&id, t),
            None => true,
        };
        if read && !holds_key(table, key) {
            // Fails only where a table on the key's path is a plain value (no resolved text has one); the key
            // then keeps its default.
            let _ = apply_set(table, &format!("{key}={value}"));
        }
    }
}

/// The folder of one run: `<out>/<experiment>/seed_<seed>`.
pub fn run_dir(out: &Path, cfg: &ExperimentConfig, seed: u64) -> PathBuf {
    out.join(&cfg.experiment.name).join(format!("seed_{seed}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The required keys, for tests that are about something else.
    const REQUIRED: &str = "[experiment]\nname = \"x\"\nseeds = [0]\n[train]\ntotal_env_steps = 1024\nnum_envs = 2\n[eval]\nepisodes = 2\n";

    fn write(name: &str, text: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("ltc-cfg-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("mkdir");
        let p = dir.join(name);
        std::fs::write(&p, text).expect("write");
        p
    }

    #[test]
    fn typo_is_rejected_with_file_and_key() {
        let p = write(
            "typo.toml",
            &format!("{REQUIRED}[algo.ppo]\nclip_epss = 0.1\n"),
        );
        let e = load(&p, &[]).expect_err("rejected").to_string();
        assert!(e.contains("typo.toml"), "{e}");
        assert!(e.contains("key `algo.ppo.clip_epss`"), "{e}");
        assert!(e.contains("clip_eps"), "allowed keys listed: {e}");
    }

    #[test]
    fn missing_required_keys_are_all_named() {
        let p = write("empty.toml", "");
        let e = load(&p, &[]).expect_err("empty file").to_string();
        assert!(e.contains("empty.toml"), "{e}");
        for key in REQUIRED_KEYS {
            assert!(e.contains(&format!("`{key}`")), "{key} named: {e}");
        }
        let p = write(
            "partial.toml",
            "algo = 3\n[experiment]\nname = \"x\"\n[train]\nnum_envs = 2\n",
        );
        let t: toml::Table = std::fs::read_to_string(&p)
            .expect("read")
            .parse()
            .expect("toml");
        assert_eq!(
            missing_keys(&t),
            [
                "experiment.seeds",
                "train.total_env_steps",
                "eval.episodes",
                "algo"
            ]
        );
        let e = load(&p, &[]).expect_err("partial").to_string();
        assert!(
            !e.contains("`experiment.name`") && e.contains("`eval.episodes`"),
            "{e}"
        );
        let p = write("full.toml", &format!("{REQUIRED}[algo]\n"));
        load(&p, &[]).expect("every required key present");
        let p = write("no_algo.toml", REQUIRED);
        let e = load(&p, &[]).expect_err("no [algo]").to_string();
        assert!(e.contains("`algo`"), "{e}");
        load(&p, &["algo.name=ppo".into()]).expect("a --set counts as present");
        load_sections(&write("env_only.toml", "[env]\nid = \"underarm\"\n"), &[])
            .expect("commands that read [env] only accept a file without the rest");
    }

    #[test]
    fn set_overrides_before_validation() {
        let p = write("ok.toml", &format!("{REQUIRED}[algo]\n"));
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
        let p = write("type.toml", &format!("{REQUIRED}[algo]\n"));
        let e = load(&p, &["train.num_envs=\"eight\"".into()])
            .expect_err("type")
            .to_string();
        assert!(e.contains("train.num_envs"), "{e}");
        let e = load(&p, &["experiment.name=\"../escape\"".into()])
            .expect_err("name")
            .to_string();
        assert!(e.contains("experiment.name"), "{e}");
    }

    #[test]
    fn out_must_not_be_an_existing_file() {
        let f = write("a_file.txt", "x");
        let e = check_out_dir(&f).expect_err("a file").to_string();
        assert!(e.contains("a_file.txt"), "{e}");
        check_out_dir(f.parent().expect("dir")).expect("an existing folder");
        check_out_dir(&f.with_extension("new")).expect("a folder to create");
    }

    #[test]
    fn changed_keys_lists_differences_except_neutral_and_allowed_ones() {
        let a = ExperimentConfig::default();
        let mut b = a.clone();
        assert!(changed_keys(&a, &b, &[]).is_empty());
        b.train.threads = a.train.threads + 3;
        b.experiment.seeds = vec![7, 8];
        assert!(changed_keys(&a, &b, &[]).is_empty(), "neutral keys");
        b.algo.ppo.clip_eps = 0.125;
        b.train.total_env_steps = a.train.total_env_steps + 1;
        let c = changed_keys(&a, &b, &[]);
        assert_eq!(c.len(), 2, "{c:?}");
        assert!(
            c[0].starts_with("algo.ppo.clip_eps: ") && c[0].ends_with("→ 0.125"),
            "{c:?}"
        );
        assert!(c[1].starts_with("train.total_env_steps: "), "{c:?}");
        let c = changed_keys(&a, &b, &["train.total_env_steps"]);
        assert_eq!(c.len(), 1, "{c:?}");
    }

    /// The resolved TOML of a default experiment on env `id`, as a run written before every key of
    /// [`LEGACY_VALUES`] has it.
    fn legacy_resolved(id: &str) -> String {
        let mut cfg = ExperimentConfig::default();
        cfg.env.id = id.into();
        let text = to_toml(&cfg);
        let leaf = |key: &str| format!("{} =", key.rsplit('.').next().unwrap_or(key));
        for (key, _) in LEGACY_VALUES {
            assert_eq!(
                text.matches(&format!("\n{}", leaf(key))).count(),
                1,
                "{key} once in the text"
            );
        }
        text.lines()
            .filter(|l| !LEGACY_VALUES.iter().any(|(k, _)| l.starts_with(&leaf(k))))
            .map(|l| format!("{l}\n"))
            .collect()
    }

    /// A config with the legacy values of [`LEGACY_VALUES`] on env `id`.
    fn legacy_config(id: &str) -> ExperimentConfig {
        let mut cfg = ExperimentConfig::default();
        cfg.env.id = id.into();
        cfg.env.objects.randomization.mass_distribution =
            ltc_envs::objects::MassDistribution::Uniform;
        cfg.env.objects.origin = ltc_envs::objects::ObjectOrigin::BboxCentre;
        cfg
    }

    #[test]
    fn a_resolved_config_without_a_later_key_takes_its_legacy_value() {
        let old = parse_resolved(&legacy_resolved("underarm")).expect("parse");
        let mut now = ExperimentConfig::default();
        now.env.id = "underarm".into();
        assert_eq!(
            changed_keys(&old, &now, &[]),
            [
                "env.objects.origin: \"bbox_centre\" → \"model\"",
                "env.objects.randomization.mass_distribution: \"uniform\" → \"authors\"",
            ]
        );
        let legacy = legacy_config("underarm");
        assert!(
            changed_keys(&old, &legacy, &[]).is_empty(),
            "--set continues it"
        );
        // Present in the text: as written.
        let text = to_toml(&legacy);
        assert!(text.contains("mass_distribution = \"uniform\""), "{text}");
        assert!(text.contains("origin = \"bbox_centre\""), "{text}");
        assert_eq!(parse_resolved(&text).expect("parse"), legacy);
        assert_eq!(parse_resolved(&to_toml(&now)).expect("parse"), now);
        // A Pendulum run does not read [env.objects]: nothing filled in, it resumes as before.
        let old = parse_resolved(&legacy_resolved("pendulum")).expect("parse");
        assert!(changed_keys(&old, &ExperimentConfig::default(), &[]).is_empty());
    }

    #[test]
    fn a_run_folders_resolved_config_loads_with_its_legacy_values() {
        use ltc_envs::objects::{MassDistribution, ObjectOrigin};
        let text = legacy_resolved("underarm")
            .replace("num_envs = 8\n", "num_envs = 9\n")
            .replace("num_envs = 4\n", "num_envs = 9\n");
        let p = write("legacy.resolved.toml", &text);
        let objects = |c: ExperimentConfig| {
            let o = c.env.objects;
            (o.randomization.mass_distribution, o.origin)
        };
        assert_eq!(
            objects(load_resolved(&p, &[]).expect("load")),
            (MassDistribution::Uniform, ObjectOrigin::BboxCentre),
            "eval and replay see the env the run trained in"
        );
        assert_eq!(
            objects(load(&p, &[]).expect("load")),
            (MassDistribution::Authors, ObjectOrigin::Model),
            "an experiment file takes today's default"
        );
        let sets = [
            "env.objects.randomization.mass_distribution=\"authors\"".into(),
            "env.objects.origin=\"model\"".into(),
        ];
        assert_eq!(
            objects(load_resolved(&p, &sets).expect("load")),
            (MassDistribution::Authors, ObjectOrigin::Model),
            "--set still wins"
        );
    }

    #[test]
    fn a_bad_legacy_key_value_names_the_key_and_the_values() {
        let p = write("legacy-values.toml", &format!("{REQUIRED}[algo]\n"));
        for (key, bad, allowed) in [
            (
                "env.objects.randomization.mass_distribution",
                "normal",
                ["authors", "uniform"],
            ),
            ("env.objects.origin", "centre", ["model", "bbox_centre"]),
        ] {
            let e = load(
                &p,
                &["env.id=\"underarm\"".into(), format!("{key}=\"{bad}\"")],
            )
            .expect_err("unknown value")
            .to_string();
            assert!(
                e.contains(key) && allowed.iter().all(|a| e.contains(a)),
                "{e}"
            );
        }
    }

    #[test]
    fn resolved_config_round_trips() {
        let cfg = ExperimentConfig::default();
        let back: ExperimentConfig = toml::from_str(&to_toml(&cfg)).expect("parse");
        assert_eq!(cfg, back);
    }
}
