//! `summary.csv`: one row per run found under an experiment's (or a grid's) folder, read from the runs' own
//! `manifest.json` and `config.resolved.toml`, so it holds every cell and seed ever run there, whichever invocation
//! (or Slurm array task) ran it.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use ltc_core::write_atomic;

use crate::manifest;
use crate::run::{CHECKPOINT_DIR, POLICY_DIR, RESOLVED_CONFIG};

/// One run's line of `summary.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct RunRow {
    /// The run's folder, relative to the summary's folder (`underarm/ppo/seed_0`, or `seed_0`).
    pub run: String,
    /// `env.id` of the run's resolved config.
    pub task: String,
    /// The folder above `seed_<n>`: the experiment's name (a grid's variant).
    pub variant: String,
    /// The run's seed.
    pub seed: u64,
    /// Env steps: a finished run's total; an unfinished one's latest checkpoint (`checkpoint/runner.json`), or
    /// where its invocation started when it has none.
    pub env_steps: u64,
    /// `finished` (final evaluation written), `failed` (the manifest's error) or `unfinished` (still running, or
    /// stopped: the folder cannot tell which; its checkpoint continues it).
    pub status: String,
    /// Final evaluation return mean, when finished.
    pub final_eval_return_mean: Option<f64>,
    /// Final evaluation return standard deviation.
    pub final_eval_return_std: Option<f64>,
    /// Final evaluation success rate (catch tasks).
    pub final_eval_success_rate: Option<f64>,
    /// The run's training wall time in seconds, summed over every invocation that continued it: the last
    /// `wall_s` of its `metrics.csv` (the runner's clock, carried in the checkpoints), or the manifest's (the
    /// latest invocation's) while `metrics.csv` has no row.
    pub wall_s: f64,
    /// The revision that built the binary.
    pub git_revision: String,
}

const HEADER: &str = "run,task,variant,seed,env_steps,status,final_eval_return_mean,final_eval_return_std,final_eval_success_rate,wall_s,git_revision";

fn env_id(dir: &Path) -> Result<String> {
    let p = dir.join(RESOLVED_CONFIG);
    let text = std::fs::read_to_string(&p).with_context(|| format!("reading {}", p.display()))?;
    let t: toml::Table = text
        .parse()
        .with_context(|| format!("parsing {}", p.display()))?;
    Ok(t.get("env")
        .and_then(|e| e.get("id"))
        .and_then(|v| v.as_str())
        .unwrap_or("")
        .to_owned())
}

/// The env steps of `run`'s latest checkpoint (`checkpoint/`), if it has one.
fn checkpoint_steps(run: &Path) -> Result<Option<u64>> {
    let dir = run.join(CHECKPOINT_DIR);
    let state = ltc_algos::load_run_state(&dir)
        .with_context(|| format!("reading the checkpoint in {}", dir.display()))?;
    Ok(state.map(|s| s.env_steps))
}

/// The last `wall_s` of `run`'s `metrics.csv`, if it has a row.
fn metrics_wall_s(run: &Path) -> Result<Option<f64>> {
    let p = run.join("metrics.csv");
    if !p.exists() {
        return Ok(None);
    }
    let mut rd = csv::Reader::from_path(&p).with_context(|| format!("reading {}", p.display()))?;
    let col = rd
        .headers()
        .with_context(|| format!("reading {}", p.display()))?
        .iter()
        .position(|h| h == "wall_s")
        .with_context(|| format!("{}: no wall_s column", p.display()))?;
    let mut last = None;
    for (i, rec) in rd.records().enumerate() {
        let rec = rec.with_context(|| format!("reading {}", p.display()))?;
        let v = rec.get(col).unwrap_or("");
        last = Some(v.parse::<f64>().with_context(|| {
            format!(
                "{}: row {}: wall_s {v:?} is not a number",
                p.display(),
                i + 1
            )
        })?);
    }
    Ok(last)
}

fn walk(root: &Path, dir: &Path, rows: &mut Vec<RunRow>) -> Result<()> {
    let mut entries: Vec<PathBuf> = std::fs::read_dir(dir)
        .with_context(|| format!("reading {}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_dir())
        .collect();
    entries.sort();
    for p in entries {
        let name = p.file_name().and_then(|n| n.to_str()).unwrap_or("");
        let seed = name
            .strip_prefix("seed_")
            .and_then(|s| s.parse::<u64>().ok());
        match (seed, manifest::read(&p.join("manifest.json"))) {
            (Some(seed), Some(m)) => {
                let finished = m.final_eval_return_mean.is_some();
                let status = if finished {
                    "finished"
                } else if m.error.is_some() {
                    "failed"
                } else {
                    "unfinished"
                };
                let env_steps = if finished {
                    m.env_steps
                } else {
                    m.env_steps.max(checkpoint_steps(&p)?.unwrap_or(0))
                };
                rows.push(RunRow {
                    run: rel(root, &p),
                    task: env_id(&p)?,
                    variant: p
                        .parent()
                        .and_then(|d| d.file_name())
                        .and_then(|n| n.to_str())
                        .unwrap_or("")
                        .to_owned(),
                    seed,
                    env_steps,
                    status: status.into(),
                    final_eval_return_mean: m.final_eval_return_mean,
                    final_eval_return_std: m.final_eval_return_std,
                    final_eval_success_rate: m.final_eval_success_rate,
                    wall_s: metrics_wall_s(&p)?.unwrap_or(m.wall_s),
                    git_revision: m.git_revision,
                });
            }
            (Some(_), None) => {}
            (None, _) if name != CHECKPOINT_DIR && name != POLICY_DIR && name != "logs" => {
                walk(root, &p, rows)?;
            }
            _ => {}
        }
    }
    Ok(())
}

fn rel(root: &Path, p: &Path) -> String {
    p.strip_prefix(root)
        .unwrap_or(p)
        .components()
        .map(|c| c.as_os_str().to_string_lossy())
        .collect::<Vec<_>>()
        .join("/")
}

/// Every run (a `seed_<n>` folder with a `manifest.json`) under `root`, in path order.
pub fn collect(root: &Path) -> Result<Vec<RunRow>> {
    let mut rows = Vec::new();
    if root.is_dir() {
        walk(root, root, &mut rows)?;
    }
    Ok(rows)
}

fn opt(x: Option<f64>) -> String {
    x.map_or(String::new(), |v| format!("{v}"))
}

/// Writes `<root>/summary.csv` from [`collect`]; returns the rows.
pub fn write(root: &Path) -> Result<Vec<RunRow>> {
    let rows = collect(root)?;
    let mut text = String::from(HEADER);
    text.push('\n');
    for r in &rows {
        text.push_str(&format!(
            "{},{},{},{},{},{},{},{},{},{:.1},{}\n",
            r.run,
            r.task,
            r.variant,
            r.seed,
            r.env_steps,
            r.status,
            opt(r.final_eval_return_mean),
            opt(r.final_eval_return_std),
            opt(r.final_eval_success_rate),
            r.wall_s,
            r.git_revision
        ));
    }
    write_atomic(&root.join("summary.csv"), text.as_bytes())?;
    Ok(rows)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_unfinished_run_counts_its_latest_checkpoints_steps() {
        let root = std::env::temp_dir().join(format!("ltc-summary-{}", std::process::id()));
        let run = root.join("exp").join("seed_3");
        std::fs::create_dir_all(run.join("checkpoint")).expect("mkdir");
        std::fs::write(
            run.join("config.resolved.toml"),
            "[env]\nid = \"underarm\"\n",
        )
        .expect("config");
        let m = manifest::Manifest::start(3, "ltc-bench run x.toml".into(), 1, 0);
        manifest::write(&run.join("manifest.json"), &m).expect("manifest");
        let rows = collect(&root).expect("collect");
        assert_eq!(rows.len(), 1);
        assert_eq!(
            (rows[0].status.as_str(), rows[0].env_steps),
            ("unfinished", 0)
        );
        let state = ltc_algos::RunState {
            env_steps: 5_001_984,
            ..Default::default()
        };
        std::fs::write(
            run.join("checkpoint").join("runner.json"),
            serde_json::to_vec(&state).expect("json"),
        )
        .expect("runner");
        let rows = collect(&root).expect("collect");
        assert_eq!(
            rows[0].env_steps, 5_001_984,
            "the checkpoint, not the manifest's start"
        );
        assert_eq!(
            (rows[0].task.as_str(), rows[0].variant.as_str()),
            ("underarm", "exp")
        );
        std::fs::remove_dir_all(&root).ok();
    }

    #[test]
    fn the_wall_time_is_the_runs_across_its_invocations_not_the_last_ones() {
        let root = std::env::temp_dir().join(format!("ltc-summary-wall-{}", std::process::id()));
        let run = root.join("exp").join("seed_0");
        std::fs::create_dir_all(&run).expect("mkdir");
        std::fs::write(
            run.join("config.resolved.toml"),
            "[env]\nid = \"pendulum\"\n",
        )
        .expect("config");
        let mut m = manifest::Manifest::start(0, "ltc-bench run x.toml".into(), 1, 0);
        m.wall_s = 5.0;
        manifest::write(&run.join("manifest.json"), &m).expect("manifest");
        assert_eq!(
            collect(&root).expect("collect")[0].wall_s,
            5.0,
            "no metrics.csv yet"
        );
        // A run resumed once: the runner's clock carries the first invocation's 120 s into the second's rows.
        std::fs::write(
            run.join("metrics.csv"),
            "step,wall_s,return_mean\n1000,60.0,1.0\n2000,120.0,2.0\n3000,125.0,2.5\n",
        )
        .expect("metrics");
        assert_eq!(collect(&root).expect("collect")[0].wall_s, 125.0);
        std::fs::write(run.join("metrics.csv"), "step,wall_s\n1000,soon\n").expect("metrics");
        let e = collect(&root).expect_err("a wall_s that is not a number");
        assert!(format!("{e:#}").contains("wall_s \"soon\""), "{e:#}");
        std::fs::remove_dir_all(&root).ok();
    }
}
