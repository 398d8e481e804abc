//! `ltc-bench report <RESULTS_DIR>`: rescans the folder's runs (`summary.csv`, the figures), then writes
//! `report.md`: each (task, variant)'s final success beside the paper's number, and which of the paper's orderings
//! hold, then the protocol's per-object and disturbed rows ([`crate::report_tables`]). The paper's tables are data
//! (`data/paper_tables.toml`, with the citation).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use serde::Deserialize;

use crate::config::InputError;
use crate::plot_grid::{mean_std, mean_std_label, success_table};
use crate::summary::{self, RunRow};

/// Arguments of `ltc-bench report`.
#[derive(Debug, clap::Args)]
pub struct ReportArgs {
    /// A results folder: an experiment's or a grid's (`<out>/<name>`).
    pub dir: PathBuf,
}

type TaskTable = BTreeMap<String, BTreeMap<String, f64>>;

/// The paper's tables (`data/paper_tables.toml`).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PaperTables {
    /// How to cite them.
    pub citation: String,
    /// tab_comp: `train` and `test` META success per task and algorithm.
    pub comparison: BTreeMap<String, TaskTable>,
    /// Table 1 (tab_exp): LTC per task, META and single objects.
    pub generalization: TaskTable,
    /// Table 2 (tab_add): LTC with and without the disturbance.
    pub disturbance: TaskTable,
    /// Table 3 (tab_newtask): LTC on the three extra poses.
    pub new_tasks: TaskTable,
}

/// The embedded paper tables.
pub fn paper() -> PaperTables {
    toml::from_str(include_str!("../data/paper_tables.toml"))
        .expect("data/paper_tables.toml parses (tested)")
}

/// The paper's algorithm name for a variant folder on `task`: lower case, without the `catch_<task>_` prefix of
/// the experiment files' names (`catch_underarm_trpo` → `trpo`; a grid's `trpo` stays `trpo`).
pub fn paper_algo(task: &str, variant: &str) -> String {
    let v = variant.to_ascii_lowercase();
    v.strip_prefix(&format!("catch_{task}_"))
        .map_or(v.clone(), str::to_owned)
}

impl PaperTables {
    /// The paper's META success (training objects) for `variant` on `task`: the comparison table, else Table 3.
    pub fn train_success(&self, task: &str, variant: &str) -> Option<f64> {
        let v = paper_algo(task, variant);
        self.comparison
            .get("train")
            .and_then(|t| t.get(task))
            .and_then(|r| r.get(&v))
            .or_else(|| self.new_tasks.get(task).and_then(|r| r.get(&v)))
            .copied()
    }
}

/// The variants from best to worst, `a > b`, with equal values as `a = b` (tied names in name order), so that a
/// tie never reads as an ordering.
fn order(xs: &[(String, f64)]) -> String {
    let mut v = xs.to_vec();
    v.sort_by(|a, b| b.1.total_cmp(&a.1).then_with(|| a.0.cmp(&b.0)));
    let mut s = String::new();
    for (i, (name, x)) in v.iter().enumerate() {
        if i > 0 {
            s.push_str(if *x == v[i - 1].1 { " = " } else { " > " });
        }
        s.push_str(name);
    }
    s
}

/// The report's Markdown.
pub fn render(dir_name: &str, rows: &[RunRow], p: &PaperTables) -> String {
    let finished = rows.iter().filter(|r| r.status == "finished").count();
    let revs: std::collections::BTreeSet<&str> =
        rows.iter().map(|r| r.git_revision.as_str()).collect();
    let mut s = format!(
        "# {dir_name}: results beside the paper\n\nWritten by `ltc-bench report` from `summary.csv`: {} run{}, {finished} finished; \
         revisions {}. Paper: {}. Success is the final deterministic evaluation's rate of episodes whose return is above the \
         task's threshold (15; 20 for Under2Overarm), META over the training objects, as the paper's tables.\n\n",
        rows.len(),
        if rows.len() == 1 { "" } else { "s" },
        revs.into_iter().collect::<Vec<_>>().join(", "),
        p.citation
    );
    s.push_str("| task | variant | seeds | env steps | success % (mean ± std) | eval return (mean ± std) | paper % |\n|---|---|---|---|---|---|---|\n");
    let table = success_table(rows);
    let mut groups: Vec<(&str, &str)> = Vec::new();
    for r in rows.iter().filter(|r| r.status == "finished") {
        if !groups.contains(&(r.task.as_str(), r.variant.as_str())) {
            groups.push((&r.task, &r.variant));
        }
    }
    let mut by_task: BTreeMap<&str, Vec<(String, f64)>> = BTreeMap::new();
    let mut paper_by_task: BTreeMap<&str, Vec<(String, f64)>> = BTreeMap::new();
    for (task, variant) in groups {
        let runs: Vec<&RunRow> = rows
            .iter()
            .filter(|r| r.task == task && r.variant == variant && r.status == "finished")
            .collect();
        let n = runs.len();
        let success = table
            .iter()
            .find(|t| t.0 == task && t.1 == variant)
            .map(|t| (t.2, t.3));
        let rets: Vec<f64> = runs
            .iter()
            .filter_map(|r| r.final_eval_return_mean)
            .collect();
        let (rm, rs) = mean_std(&rets);
        let steps = runs.iter().map(|r| r.env_steps).max().unwrap_or(0);
        let paper = p.train_success(task, variant);
        s.push_str(&format!(
            "| {task} | {variant} | {n} | {} | {} | {} | {} |\n",
            crate::plot_grid::steps_label(steps as f64),
            success.map_or("—".into(), |(m, sd)| mean_std_label(m, sd, n, 1)),
            mean_std_label(rm, rs, n, 2),
            paper.map_or("—".into(), |x| format!("{x:.2}"))
        ));
        if let (Some(x), Some((m, _))) = (paper, success) {
            by_task
                .entry(task)
                .or_default()
                .push((variant.to_owned(), m));
            paper_by_task
                .entry(task)
                .or_default()
                .push((variant.to_owned(), x));
        }
    }
    s.push_str("\n## Orderings\n\n");
    let mut any = false;
    for (task, ours) in &by_task {
        if ours.len() < 2 {
            continue;
        }
        any = true;
        let theirs = &paper_by_task[task];
        let (o, t) = (order(ours), order(theirs));
        let verdict = if o == t { "holds" } else { "does not hold" };
        s.push_str(&format!(
            "- {task}: paper {t}; here {o} — the paper's ordering {verdict}.\n"
        ));
    }
    if !any {
        s.push_str("No task has two finished variants with a paper number yet.\n");
    }
    let tasks: std::collections::BTreeSet<&str> = rows.iter().map(|r| r.task.as_str()).collect();
    let ctx: Vec<String> = tasks
        .iter()
        .filter_map(|t| {
            let g = p.generalization.get(*t)?;
            let d = p.disturbance.get(*t)?;
            Some(format!(
                "- {t}: LTC META {:.2} % (train objects), {:.2} % (test objects, Table 1); with the disturbance {:.2} % (Table 2).\n",
                g.get("meta_train")?,
                g.get("meta_test")?,
                d.get("disturbed")?
            ))
        })
        .collect();
    if !ctx.is_empty() {
        s.push_str("\n## The paper's other numbers for these tasks\n\n");
        s.push_str(&ctx.concat());
    }
    let open: Vec<&RunRow> = rows.iter().filter(|r| r.status != "finished").collect();
    if !open.is_empty() {
        s.push_str("\n## Not finished\n\n");
        for r in open {
            s.push_str(&format!(
                "- `{}`: {}, at {} env steps\n",
                r.run, r.status, r.env_steps
            ));
        }
    }
    s
}

/// Rescans `dir`'s runs and rewrites its `summary.csv`, figures and `report.md` (titled `name`); returns the rows
/// and the report. A grid run ends with this, and so does `ltc-bench report`.
pub fn write_all(dir: &Path, name: &str) -> Result<(Vec<RunRow>, String)> {
    let rows = summary::write(dir)?;
    crate::plot_grid::figures(dir, name, &rows)?;
    let p = paper();
    let mut md = render(name, &rows, &p);
    md.push_str(&crate::report_tables::render(dir, &rows, &p)?);
    crate::report_tables::figures(dir, &rows, &p)?;
    let out = dir.join("report.md");
    ltc_core::write_atomic(&out, md.as_bytes())
        .with_context(|| format!("writing {}", out.display()))?;
    Ok((rows, md))
}

/// `ltc-bench report`.
pub fn run_report(args: &ReportArgs) -> Result<()> {
    if !args.dir.is_dir() {
        return Err(InputError::new(
            args.dir.display().to_string(),
            "is not a folder; allowed: a results folder (`<out>/<experiment or grid name>`)",
        )
        .into());
    }
    if summary::collect(&args.dir)?.is_empty() {
        return Err(InputError::new(
            args.dir.display().to_string(),
            "holds no runs (no seed_<n>/manifest.json below it)",
        )
        .into());
    }
    let name = args
        .dir
        .file_name()
        .and_then(|n| n.to_str())
        .unwrap_or("results");
    let (_, md) = write_all(&args.dir, name)?;
    use std::io::Write;
    write!(std::io::stdout().lock(), "{md}")?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row(task: &str, variant: &str, seed: u64, success: f64) -> RunRow {
        RunRow {
            run: format!("{task}/{variant}/seed_{seed}"),
            task: task.into(),
            variant: variant.into(),
            seed,
            env_steps: 1_000_000,
            status: "finished".into(),
            final_eval_return_mean: Some(10.0),
            final_eval_return_std: Some(1.0),
            final_eval_success_rate: Some(success),
            wall_s: 1.0,
            git_revision: "abc".into(),
        }
    }

    #[test]
    fn paper_tables_parse_and_hold_the_papers_numbers() {
        let p = paper();
        assert_eq!(p.train_success("underarm", "LTC"), Some(88.99));
        assert_eq!(p.train_success("under2overarm", "sac"), Some(68.82));
        assert_eq!(p.train_success("abreastin45", "ltc"), Some(68.77));
        assert_eq!(p.train_success("underarm", "ablation_a"), None);
        assert_eq!(
            p.train_success("underarm", "catch_underarm_trpo"),
            p.train_success("underarm", "trpo"),
            "an experiment file's name"
        );
        assert!(p.train_success("underarm", "trpo").is_some());
        assert_eq!(p.train_success("overarm", "catch_underarm_trpo"), None);
        assert_eq!(p.comparison["test"]["underarm"]["trpo"], 4.425);
        assert_eq!(p.generalization["overarm"]["scissors"], 56.83);
        assert_eq!(p.disturbance["underarm"]["disturbed"], 83.65);
    }

    #[test]
    fn report_states_whether_an_ordering_holds() {
        let p = paper();
        let rows = [
            row("underarm", "ltc", 0, 0.2),
            row("underarm", "ppo", 0, 0.5),
            row("underarm", "ppo", 1, 0.7),
        ];
        let md = render("g", &rows, &p);
        assert!(
            md.contains("| underarm | ppo | 2 | 1M | 60.0 ± 10.0 |"),
            "{md}"
        );
        assert!(
            md.contains("paper ltc > ppo; here ppo > ltc — the paper's ordering does not hold"),
            "{md}"
        );
        let rows = [
            row("underarm", "ltc", 0, 0.9),
            row("underarm", "ppo", 0, 0.5),
        ];
        let md = render("g", &rows, &p);
        assert!(md.contains("the paper's ordering holds"), "{md}");
        assert!(
            md.contains("| underarm | ltc | 1 | 1M | 90.0 | 10.00 | 88.99 |"),
            "one seed: no ± 0.0\n{md}"
        );
        let rows = [
            row("underarm", "ppo", 0, 0.0),
            row("underarm", "ltc", 0, 0.0),
        ];
        let md = render("g", &rows, &p);
        assert!(
            md.contains("here ltc = ppo — the paper's ordering does not hold"),
            "{md}"
        );
        let rows = [
            row("underarm", "sac", 0, 0.1),
            row("underarm", "ddpg", 0, 0.0),
            row("underarm", "trpo", 0, 0.0),
        ];
        let md = render("g", &rows, &p);
        assert!(
            md.contains("paper trpo > ddpg = sac; here sac > ddpg = trpo"),
            "{md}"
        );
    }
}
