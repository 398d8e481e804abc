//! The paper's evaluation protocol (the notes under its Tables 1 and 2), run when a catch run finishes and by
//! `ltc-bench eval <RUN_DIR> --protocol`: the deterministic policy on every object split, META (all objects of
//! the split in parallel envs) and each object alone, optionally also with the observation disturbance; the
//! rows go to the run's `eval.csv`.

use std::path::Path;

use anyhow::{Context, Result};
use ltc_algos::{EvalResult, evaluate};
use ltc_core::{ActMode, Agent, ConfigError, check_positive, write_atomic};
use ltc_envs::objects::SplitSelection;
use serde::{Deserialize, Serialize};

use crate::config::ExperimentConfig;
use crate::run::make_vec_env;

/// The run's file of protocol rows.
pub const EVAL_CSV: &str = "eval.csv";

/// `[protocol]`: the evaluation of the paper's tables, after training (catch tasks only; ignored by Pendulum).
/// Changing it never changes training: a finished run is re-evaluated when the rows it asks for are missing.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ProtocolConfig {
    /// Run the protocol when a catch run finishes and write `eval.csv`.
    pub enabled: bool,
    /// Episodes per object in every row (the paper: 10k episodes per table cell; ours is smaller by default to
    /// fit 2 cores, and each row says how many it ran).
    pub episodes_per_object: usize,
    /// The object splits evaluated (`train`, `test`).
    pub splits: Vec<ProtocolSplit>,
    /// Also evaluate every object of each split alone (Table 1's per-object columns).
    pub per_object: bool,
    /// Also evaluate META on each split with `env.objects.disturbance` switched on (Table 2); the disturbance's
    /// magnitudes come from that table.
    pub disturbance: bool,
    /// Also write `replay.gif` in the run folder: one deterministic episode with the split's first object, drawn
    /// as `ltc-bench replay` draws it (480 px, reset seed = the run's seed).
    pub replay: bool,
}

impl Default for ProtocolConfig {
    fn default() -> Self {
        Self {
            enabled: true,
            episodes_per_object: 10,
            splits: vec![ProtocolSplit::Train, ProtocolSplit::Test],
            per_object: true,
            disturbance: false,
            replay: false,
        }
    }
}

/// An object split of the protocol.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ProtocolSplit {
    /// The training objects.
    Train,
    /// The held-out objects.
    Test,
}

impl ProtocolSplit {
    /// The name in configs and `eval.csv`.
    pub fn name(self) -> &'static str {
        match self {
            ProtocolSplit::Train => "train",
            ProtocolSplit::Test => "test",
        }
    }
}

impl ProtocolConfig {
    /// Checks the episode count and that no split is listed twice.
    pub fn validate(&self) -> Result<(), ConfigError> {
        check_positive("protocol.episodes_per_object", self.episodes_per_object)?;
        let mut s = self.splits.clone();
        s.sort();
        s.dedup();
        if s.len() != self.splits.len() {
            return Err(ConfigError::new(
                "protocol.splits",
                "lists a split twice; allowed: train, test, each at most once",
            ));
        }
        Ok(())
    }
}

/// One row of `eval.csv`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ProtocolRow {
    /// `train` or `test`.
    pub split: String,
    /// `META` or the object's name (evaluated alone).
    pub objects: String,
    /// Whether the observation disturbance was on.
    pub disturbance: bool,
    /// Episodes run.
    pub episodes: usize,
    /// Fraction of episodes with a return above the task's threshold (the paper's success).
    pub success_return: Option<f64>,
    /// Fraction of episodes that ended with the object within the success distance of the goal.
    pub success_distance: Option<f64>,
    /// Fraction of episodes above the return threshold that end, at the time limit, with the object held by the
    /// catcher alone after a flight free of both hands; blank in rows written before it existed.
    #[serde(default)]
    pub success_caught: Option<f64>,
    /// Mean and standard deviation of the episode return.
    pub return_mean: f64,
    /// Standard deviation of the episode return.
    pub return_std: f64,
    /// Mean final goal distance (m).
    pub goal_dist_mean: Option<f64>,
    /// Mean episode length (steps).
    pub episode_length_mean: f64,
    /// Seed of the evaluation episodes.
    pub eval_seed: u64,
    /// Revision of the binary that evaluated.
    pub git_revision: String,
}

impl ProtocolRow {
    fn key(&self) -> (String, String, bool) {
        (self.split.clone(), self.objects.clone(), self.disturbance)
    }
}

/// One evaluation the protocol asks for: split, object (`None`: META), disturbance.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Cell {
    /// The split.
    pub split: ProtocolSplit,
    /// One object alone, or `None` for META.
    pub object: Option<String>,
    /// With the disturbance.
    pub disturbance: bool,
}

impl Cell {
    fn key(&self) -> (String, String, bool) {
        let objects = self.object.clone().unwrap_or_else(|| "META".into());
        (self.split.name().into(), objects, self.disturbance)
    }
}

/// The cells `cfg.protocol` asks for, in order: per split META, then each object alone, then META disturbed.
pub fn cells(cfg: &ExperimentConfig) -> Vec<Cell> {
    let p = &cfg.protocol;
    let mut out = Vec::new();
    for &split in &p.splits {
        let names = match split {
            ProtocolSplit::Train => &cfg.env.objects.train,
            ProtocolSplit::Test => &cfg.env.objects.test,
        };
        out.push(Cell {
            split,
            object: None,
            disturbance: false,
        });
        if p.per_object {
            out.extend(names.iter().map(|n| Cell {
                split,
                object: Some(n.clone()),
                disturbance: false,
            }));
        }
        if p.disturbance {
            out.push(Cell {
                split,
                object: None,
                disturbance: true,
            });
        }
    }
    out
}

/// Whether `id` is a catch task (the protocol's objects exist only there).
pub fn applies(cfg: &ExperimentConfig) -> bool {
    ltc_envs::catch::Task::from_id(&cfg.env.id).is_some()
}

/// Envs per object: the largest divisor of `episodes` up to 16, so that every env runs the same number of
/// episodes and every object exactly `episodes`.
fn envs_per_object(episodes: usize) -> usize {
    (1..=episodes.min(16))
        .rev()
        .find(|d| episodes.is_multiple_of(*d))
        .unwrap_or(1)
}

/// The config of one cell's evaluation env.
pub fn cell_config(cfg: &ExperimentConfig, cell: &Cell) -> (ExperimentConfig, usize, usize) {
    let mut c = cfg.clone();
    c.env.objects.split = match cell.split {
        ProtocolSplit::Train => SplitSelection::Train,
        ProtocolSplit::Test => SplitSelection::Test,
    };
    c.env.objects.only = cell.object.iter().cloned().collect();
    c.env.objects.disturbance.enabled = cell.disturbance;
    let per = cfg.protocol.episodes_per_object;
    let objects = match (&cell.object, cell.split) {
        (Some(_), _) => 1,
        (None, ProtocolSplit::Train) => cfg.env.objects.train.len(),
        (None, ProtocolSplit::Test) => cfg.env.objects.test.len(),
    };
    let e = envs_per_object(per);
    c.env.objects.envs_per_object = e;
    (c, objects * e, objects * per)
}

fn row(cell: &Cell, e: &EvalResult, seed: u64) -> ProtocolRow {
    let (split, objects, disturbance) = cell.key();
    ProtocolRow {
        split,
        objects,
        disturbance,
        episodes: e.returns.len(),
        success_return: e.success_return_rate.or(e.success_rate),
        success_distance: e.success_distance_rate,
        success_caught: e.success_caught_rate,
        return_mean: e.return_mean,
        return_std: e.return_std,
        goal_dist_mean: e.goal_dist_mean,
        episode_length_mean: e.episode_length_mean,
        eval_seed: seed,
        git_revision: env!("LTC_GIT_REVISION").into(),
    }
}

/// Reads a run's `eval.csv` (empty when there is none).
pub fn read(dir: &Path) -> Result<Vec<ProtocolRow>> {
    let path = dir.join(EVAL_CSV);
    if !path.is_file() {
        return Ok(Vec::new());
    }
    let mut r =
        csv::Reader::from_path(&path).with_context(|| format!("reading {}", path.display()))?;
    r.deserialize()
        .collect::<Result<Vec<ProtocolRow>, _>>()
        .with_context(|| format!("parsing {}", path.display()))
}

/// The cells of `cfg.protocol` that `dir/eval.csv` does not hold yet with `episodes_per_object` episodes per
/// object.
pub fn missing(cfg: &ExperimentConfig, dir: &Path) -> Result<Vec<Cell>> {
    let have = read(dir)?;
    Ok(cells(cfg)
        .into_iter()
        .filter(|c| {
            let (_, _, want) = cell_config(cfg, c);
            !have
                .iter()
                .any(|r| r.key() == c.key() && r.episodes == want)
        })
        .collect())
}

/// Evaluates `agent` (its policy loaded) on `cells` with episodes seeded by `seed`, merges the rows into
/// `dir/eval.csv` (a row of the same split, objects and disturbance is replaced) and returns the new rows.
pub fn run(
    cfg: &ExperimentConfig,
    cells: &[Cell],
    agent: &mut dyn Agent,
    seed: u64,
    dir: &Path,
) -> Result<Vec<ProtocolRow>> {
    let mut rows = read(dir)?;
    let mut new = Vec::with_capacity(cells.len());
    for cell in cells {
        let (c, envs, episodes) = cell_config(cfg, cell);
        let mut env = make_vec_env(&c, seed, envs)?;
        let e = evaluate(agent, &mut env, episodes, ActMode::Deterministic, seed)?;
        let r = row(cell, &e, seed);
        tracing::info!(split = %r.split, objects = %r.objects, disturbance = r.disturbance,
            success = ?r.success_return, return_mean = r.return_mean, "protocol row");
        rows.retain(|x| x.key() != r.key());
        rows.push(r.clone());
        new.push(r);
        write(dir, &rows)?;
    }
    Ok(new)
}

fn write(dir: &Path, rows: &[ProtocolRow]) -> Result<()> {
    let mut w = csv::Writer::from_writer(Vec::new());
    for r in rows {
        w.serialize(r)?;
    }
    let bytes = w.into_inner().context("eval.csv buffer")?;
    let path = dir.join(EVAL_CSV);
    write_atomic(&path, &bytes).with_context(|| format!("writing {}", path.display()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_env_runs_the_same_number_of_episodes() {
        assert_eq!(envs_per_object(10), 10);
        assert_eq!(envs_per_object(24), 12);
        assert_eq!(envs_per_object(17), 1);
        assert_eq!(envs_per_object(1), 1);
        for n in 1usize..200 {
            assert!(n.is_multiple_of(envs_per_object(n)));
        }
    }

    #[test]
    fn cells_cover_meta_each_object_and_the_disturbance() {
        let mut cfg = ExperimentConfig::default();
        cfg.env.id = "underarm".into();
        let default = cells(&cfg);
        assert_eq!(default.len(), 2 + 9 + 11);
        assert_eq!(default[0].object, None);
        assert_eq!(default[10].split, ProtocolSplit::Test);
        cfg.protocol.per_object = false;
        cfg.protocol.disturbance = true;
        cfg.protocol.splits = vec![ProtocolSplit::Test];
        let c = cells(&cfg);
        assert_eq!(c.len(), 2);
        assert!(c[1].disturbance);
        let (ec, envs, episodes) = cell_config(&cfg, &c[1]);
        assert!(ec.env.objects.disturbance.enabled);
        assert_eq!((envs, episodes), (11 * 10, 11 * 10));
        assert_eq!(ec.env.objects.split, SplitSelection::Test);
        cfg.protocol.splits = vec![ProtocolSplit::Test, ProtocolSplit::Test];
        assert_eq!(
            cfg.protocol.validate().expect_err("dup").key,
            "protocol.splits"
        );
    }
}
