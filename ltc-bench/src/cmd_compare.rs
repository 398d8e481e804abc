//! `ltc-bench compare LABEL=DIR ... --out FOLDER`: experiments that live in different folders (PPO in one, an
//! ablation in another, a study variant in a third) side by side. Each `DIR` is an experiment folder (it holds
//! `seed_<n>` runs; a grid's variant folder is one too); its runs are drawn under `LABEL`. Writes the grid figures
//! ([`crate::plot_grid`]: `learning_curves.png`, `learning_curves_wall.png`, `success.png`) into `--out` and prints
//! a Markdown table of every evaluation: the evaluation return and the paper's success (return threshold) in
//! percent, each the mean over the experiment's seeds at that step. Nothing under the `DIR`s is written.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};

use crate::config::InputError;
use crate::plot_grid::{self, mean_std, read_eval};
use crate::summary::{self, RunRow};

/// Arguments of `ltc-bench compare`.
#[derive(Debug, clap::Args)]
pub struct CompareArgs {
    /// `LABEL=DIR`: an experiment folder (one that holds `seed_<n>` runs) and its name in the table and figures.
    #[arg(required = true, value_name = "LABEL=DIR")]
    pub experiments: Vec<String>,
    /// Folder the figures are written to (created if missing).
    #[arg(long)]
    pub out: PathBuf,
    /// The figures' title.
    #[arg(long, default_value = "comparison")]
    pub title: String,
}

/// `LABEL=DIR` → (label, dir); the label may not be empty or repeated.
fn parse(args: &[String]) -> Result<Vec<(String, PathBuf)>> {
    let mut out: Vec<(String, PathBuf)> = Vec::new();
    for a in args {
        let Some((label, dir)) = a
            .split_once('=')
            .filter(|(l, d)| !l.is_empty() && !d.is_empty())
        else {
            return Err(InputError::new(
                a.clone(),
                "is not LABEL=DIR; allowed: a non-empty label, `=`, an experiment folder",
            )
            .into());
        };
        if out.iter().any(|(l, _)| l == label) {
            return Err(
                InputError::new(a.clone(), "repeats a label; each LABEL must differ").into(),
            );
        }
        out.push((label.to_owned(), PathBuf::from(dir)));
    }
    Ok(out)
}

/// The runs of every experiment, relabelled: `variant` is the label, `run` the run's path from the working folder.
fn runs(experiments: &[(String, PathBuf)]) -> Result<Vec<RunRow>> {
    let mut rows = Vec::new();
    for (label, dir) in experiments {
        let found = if dir.is_dir() {
            summary::collect(dir)?
        } else {
            Vec::new()
        };
        if found.is_empty() {
            return Err(InputError::new(
                format!("{label}={}", dir.display()),
                "holds no runs; allowed: an experiment folder (seed_<n>/manifest.json below it)",
            )
            .into());
        }
        rows.extend(found.into_iter().map(|mut r| {
            r.run = dir.join(&r.run).to_string_lossy().into_owned();
            r.variant.clone_from(label);
            r
        }));
    }
    Ok(rows)
}

/// One evaluation: its return and its success by the return threshold (when the run logged it).
type Eval = (f64, Option<f64>);

/// Evaluation steps are grouped to the nearest 10k env steps, so that runs whose rollouts differ in size share a
/// row, and each run's last evaluation in a group is its value there (a final evaluation replaces a periodic one
/// at the same step).
const STEP_GROUP: u64 = 10_000;

/// One run's evaluation rows by step group (`step / STEP_GROUP`, rounded).
fn evals(run: &Path) -> Result<BTreeMap<u64, Eval>> {
    let (rows, _) = read_eval(&run.join("metrics.csv"))?;
    Ok(rows
        .into_iter()
        .map(|r| ((r.step + STEP_GROUP / 2) / STEP_GROUP, (r.ret, r.success)))
        .collect())
}

/// The Markdown table: one row per evaluation step (in millions, one decimal), one column per label (`return / success %`, the mean over the
/// seeds evaluated at that step; `—` where none was).
pub fn table(rows: &[RunRow], labels: &[String]) -> Result<String> {
    let mut cells: BTreeMap<(u64, &str), Vec<Eval>> = BTreeMap::new();
    let mut steps = BTreeSet::new();
    for r in rows {
        for (step, v) in evals(Path::new(&r.run))? {
            steps.insert(step);
            cells.entry((step, r.variant.as_str())).or_default().push(v);
        }
    }
    let mut s = format!("| env steps | {} |\n|---|", labels.join(" | "));
    s.push_str(&"---|".repeat(labels.len()));
    s.push('\n');
    for step in steps {
        s.push_str(&format!("| {:.1}M |", (step * STEP_GROUP) as f64 / 1e6));
        for l in labels {
            let cell = match cells.get(&(step, l.as_str())) {
                None => "—".to_owned(),
                Some(vs) => {
                    let ret = mean_std(&vs.iter().map(|v| v.0).collect::<Vec<_>>()).0;
                    let succ: Option<Vec<f64>> = vs.iter().map(|v| v.1).collect();
                    match succ {
                        Some(xs) => format!("{ret:.1} / {:.1}", 100.0 * mean_std(&xs).0),
                        None => format!("{ret:.1}"),
                    }
                }
            };
            s.push_str(&format!(" {cell} |"));
        }
        s.push('\n');
    }
    Ok(s)
}

/// Runs `ltc-bench compare`.
pub fn run_compare(args: &CompareArgs) -> Result<()> {
    let experiments = parse(&args.experiments)?;
    let rows = runs(&experiments)?;
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    plot_grid::figures_to(Path::new(""), &args.out, &args.title, &rows)?;
    let labels: Vec<String> = experiments.into_iter().map(|e| e.0).collect();
    let md = table(&rows, &labels)?;
    use std::io::Write;
    write!(std::io::stdout().lock(), "{md}")?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_must_be_given_and_distinct() {
        let ok = parse(&["ppo=a/b".into(), "ltc=c".into()]).expect("two labels");
        assert_eq!(ok[1], ("ltc".into(), PathBuf::from("c")));
        for bad in [vec!["a/b".to_owned()], vec!["=a".into()], vec!["x=".into()]] {
            let e = parse(&bad).expect_err("no label");
            assert!(format!("{e:#}").contains("LABEL=DIR"), "{e:#}");
        }
        let e = parse(&["x=a".into(), "x=b".into()]).expect_err("repeated");
        assert!(format!("{e:#}").contains("repeats a label"), "{e:#}");
    }

    /// A fresh scratch folder for one test.
    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("ltc-compare-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("mkdir");
        dir
    }

    #[test]
    fn an_empty_folder_is_refused_with_its_label() {
        let dir = scratch("empty");
        let e = runs(&[("ppo".into(), dir.clone())]).expect_err("no runs");
        assert!(format!("{e:#}").contains("ppo=") && format!("{e:#}").contains("holds no runs"));
        std::fs::remove_dir_all(dir).expect("clean");
    }

    #[test]
    fn the_table_averages_seeds_per_step_and_marks_missing_cells() {
        let dir = scratch("table");
        let write = |name: &str, body: &str| {
            let d = dir.join(name);
            std::fs::create_dir_all(&d).expect("mkdir");
            std::fs::write(d.join("metrics.csv"), body).expect("write");
            d.to_string_lossy().into_owned()
        };
        let head = "step,eval_return_mean,eval_success_return\n";
        let a0 = write(
            "a0",
            &format!("{head}100,,\n500000,2.0,0.0\n1000000,10.0,0.5\n"),
        );
        let a1 = write("a1", &format!("{head}500000,4.0,0.0\n1000000,20.0,0.25\n"));
        let b0 = write("b0", "step,eval_return_mean\n500000,3.0\n");
        let row = |run: String, variant: &str| RunRow {
            run,
            task: "underarm".into(),
            variant: variant.into(),
            seed: 0,
            env_steps: 0,
            status: "unfinished".into(),
            final_eval_return_mean: None,
            final_eval_return_std: None,
            final_eval_success_rate: None,
            wall_s: 0.0,
            git_revision: String::new(),
        };
        let rows = vec![row(a0, "a"), row(a1, "a"), row(b0, "b")];
        let md = table(&rows, &["a".into(), "b".into()]).expect("table");
        assert_eq!(
            md,
            "| env steps | a | b |\n|---|---|---|\n| 0.5M | 3.0 / 0.0 | 3.0 |\n| 1.0M | 15.0 / 37.5 | — |\n"
        );
        std::fs::remove_dir_all(dir).expect("clean");
    }
}
