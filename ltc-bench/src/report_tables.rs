//! The report's protocol section: Tables 1 and 2 (per-object and disturbed success) from the runs' `eval.csv`,
//! each measured value beside the paper's number for LTC.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

use anyhow::Result;

use crate::cmd_report::PaperTables;
use crate::plot_grid::{mean_std, mean_std_label};
use crate::plot_objects::Group;
use crate::protocol;
use crate::summary::RunRow;

/// (task, split, objects, disturbance) → variant → per-seed success (%), with the episodes per row.
type Cells = BTreeMap<Key, BTreeMap<String, Vec<(f64, usize)>>>;

/// The cells of one success column of the finished runs' `eval.csv` (`column`: the paper's `success_return`, or
/// our `success_caught`); rows without a value are left out.
fn collect_column(
    root: &Path,
    rows: &[RunRow],
    column: fn(&protocol::ProtocolRow) -> Option<f64>,
) -> Result<Cells> {
    let mut cells = Cells::new();
    for r in rows.iter().filter(|r| r.status == "finished") {
        for e in protocol::read(&root.join(&r.run))? {
            let Some(s) = column(&e) else { continue };
            let key = (
                r.task.clone(),
                e.split.clone(),
                e.objects.clone(),
                e.disturbance,
            );
            cells
                .entry(key)
                .or_default()
                .entry(r.variant.clone())
                .or_default()
                .push((100.0 * s, e.episodes));
        }
    }
    Ok(cells)
}

fn collect(root: &Path, rows: &[RunRow]) -> Result<Cells> {
    collect_column(root, rows, |e| e.success_return)
}

/// The META rows of `task` in `caught` as a Markdown table, one column per variant (empty when there are none).
fn caught_table(caught: &Cells, task: &str) -> String {
    let keys: Vec<&Key> = caught
        .keys()
        .filter(|k| k.0 == task && k.2 == "META")
        .collect();
    if keys.is_empty() {
        return String::new();
    }
    let variants: BTreeSet<&str> = keys
        .iter()
        .flat_map(|k| caught[*k].keys().map(String::as_str))
        .collect();
    let mut s = String::from(
        "\nHeld catches (`success_caught`, ours, beside the paper's metric: the threshold reached and the episode \
         at its time limit with the object on the catcher alone after a flight):\n\n| split | objects |",
    );
    for v in &variants {
        s.push_str(&format!(" {v} % |"));
    }
    s.push_str("\n|---|---|");
    s.push_str(&"---|".repeat(variants.len()));
    s.push('\n');
    for k in ordered(keys) {
        let objects = if k.3 { "META (disturbed)" } else { "META" };
        s.push_str(&format!("| {} | {objects} |", k.1));
        for v in &variants {
            s.push_str(&format!(" {} |", cell_text(caught[k].get(*v))));
        }
        s.push('\n');
    }
    s
}

/// The paper's LTC number for a row of Table 1 or 2.
fn paper_value(
    p: &PaperTables,
    task: &str,
    split: &str,
    objects: &str,
    disturbed: bool,
) -> Option<f64> {
    if disturbed {
        return p.disturbance.get(task)?.get("disturbed").copied();
    }
    let key = if objects == "META" {
        format!("meta_{split}")
    } else {
        objects.to_owned()
    };
    p.generalization.get(task)?.get(&key).copied()
}

/// The comparison table's META numbers of the variants named like its algorithms (`ppo 70.74, ltc 88.99`), for
/// undisturbed META rows; `—` otherwise.
fn comparison_values(
    p: &PaperTables,
    task: &str,
    split: &str,
    objects: &str,
    disturbed: bool,
    variants: &BTreeSet<&str>,
) -> String {
    let row = (objects == "META" && !disturbed)
        .then(|| p.comparison.get(split).and_then(|t| t.get(task)))
        .flatten();
    let found: Vec<String> = row
        .map(|r| {
            variants
                .iter()
                .filter_map(|v| {
                    r.get(&crate::cmd_report::paper_algo(task, v))
                        .map(|x| format!("{v} {x:.2}"))
                })
                .collect()
        })
        .unwrap_or_default();
    if found.is_empty() {
        "—".into()
    } else {
        found.join(", ")
    }
}

fn cell_text(v: Option<&Vec<(f64, usize)>>) -> String {
    match v {
        None => "—".into(),
        Some(v) => {
            let xs: Vec<f64> = v.iter().map(|x| x.0).collect();
            let (m, sd) = mean_std(&xs);
            let label = mean_std_label(m, sd, xs.len(), 1);
            match xs.len() {
                1 => label,
                n => format!("{label} ({n} seeds)"),
            }
        }
    }
}

type Key = (String, String, String, bool);

/// Train before test, META first, then objects by name, then the disturbed rows.
fn ordered(mut keys: Vec<&Key>) -> Vec<&Key> {
    keys.sort_by_key(|k| (k.3, k.1 != "train", k.1.clone(), k.2 != "META", k.2.clone()));
    keys
}

/// Writes `per_object_<task>.png` into `root` for every task with protocol rows.
pub fn figures(root: &Path, rows: &[RunRow], p: &PaperTables) -> Result<()> {
    let cells = collect(root, rows)?;
    let tasks: BTreeSet<&str> = cells.keys().map(|k| k.0.as_str()).collect();
    for task in tasks {
        let keys: Vec<&Key> = cells.keys().filter(|k| k.0 == task).collect();
        let variants: Vec<&str> = keys
            .iter()
            .flat_map(|k| cells[*k].keys().map(String::as_str))
            .collect::<BTreeSet<_>>()
            .into_iter()
            .collect();
        let groups: Vec<Group> = ordered(keys)
            .into_iter()
            .map(|k| {
                let per = &cells[k];
                let label = match (k.2.as_str(), k.3) {
                    ("META", false) => format!("{} META", k.1),
                    ("META", true) => format!("{} disturbed", k.1),
                    (o, _) => o.to_owned(),
                };
                let values = variants
                    .iter()
                    .map(|v| {
                        per.get(*v)
                            .map(|xs| mean_std(&xs.iter().map(|x| x.0).collect::<Vec<_>>()).0)
                    })
                    .collect();
                Group {
                    label,
                    values,
                    paper: paper_value(p, task, &k.1, &k.2, k.3),
                }
            })
            .collect();
        let out = root.join(format!("per_object_{task}.png"));
        crate::plot_objects::figure(task, &variants, &groups, &out)?;
    }
    Ok(())
}

/// Markdown for the protocol rows found under `root` (empty when no run has an `eval.csv`).
pub fn render(root: &Path, rows: &[RunRow], p: &PaperTables) -> Result<String> {
    let cells = collect(root, rows)?;
    if cells.is_empty() {
        return Ok(String::new());
    }
    let caught = collect_column(root, rows, |e| e.success_caught)?;
    let mut s = String::from(
        "\n## Per object and with the disturbance (Tables 1 and 2; the runs' `eval.csv`)\n\n\
         The `[protocol]` evaluation after training: the deterministic policy, META (every object of the split in \
         parallel envs) and each object alone; success = return above the task's threshold. The paper's column is \
         LTC's (Table 1; Table 2 for the disturbed rows, whose split the paper does not name: 6 objects). Episodes \
         are per object.\n",
    );
    let tasks: BTreeSet<&str> = cells.keys().map(|k| k.0.as_str()).collect();
    for task in tasks {
        let keys: Vec<&Key> = cells.keys().filter(|k| k.0 == task).collect();
        let variants: BTreeSet<&str> = keys
            .iter()
            .flat_map(|k| cells[*k].keys().map(String::as_str))
            .collect();
        s.push_str(&format!("\n### {task}\n\n| split | objects | episodes |"));
        for v in &variants {
            s.push_str(&format!(" {v} % |"));
        }
        s.push_str(" paper LTC % | paper, comparison table % |\n|---|---|---|");
        s.push_str(&"---|".repeat(variants.len() + 2));
        s.push('\n');
        for k in ordered(keys) {
            let per = &cells[k];
            let episodes: BTreeSet<usize> = per.values().flatten().map(|x| x.1).collect();
            let ep: Vec<String> = episodes.iter().map(usize::to_string).collect();
            let objects = if k.3 {
                format!("{} (disturbed)", k.2)
            } else {
                k.2.clone()
            };
            s.push_str(&format!("| {} | {objects} | {} |", k.1, ep.join("/")));
            for v in &variants {
                s.push_str(&format!(" {} |", cell_text(per.get(*v))));
            }
            let paper = paper_value(p, task, &k.1, &k.2, k.3);
            s.push_str(&format!(
                " {} | {} |\n",
                paper.map_or("—".into(), |x| format!("{x:.2}")),
                comparison_values(p, task, &k.1, &k.2, k.3, &variants)
            ));
        }
        s.push_str(&caught_table(&caught, task));
    }
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::cmd_report::paper;

    #[test]
    fn paper_values_map_rows_to_tables_1_and_2() {
        let p = paper();
        assert_eq!(
            paper_value(&p, "underarm", "train", "META", false),
            Some(88.99)
        );
        assert_eq!(
            paper_value(&p, "underarm", "test", "META", false),
            Some(80.47)
        );
        assert_eq!(
            paper_value(&p, "overarm", "test", "scissors", false),
            Some(56.83)
        );
        assert_eq!(
            paper_value(&p, "underarm", "train", "META", true),
            Some(83.65)
        );
        assert_eq!(paper_value(&p, "underarm", "train", "pear", false), None);
        let v: BTreeSet<&str> = ["ppo", "ltc", "mine"].into_iter().collect();
        assert_eq!(
            comparison_values(&p, "underarm", "test", "META", false, &v),
            "ltc 73.51, ppo 65.81"
        );
        assert_eq!(
            comparison_values(&p, "underarm", "test", "apple", false, &v),
            "—"
        );
    }

    #[test]
    fn the_held_catch_table_has_the_meta_rows_of_its_task() {
        let mut c = Cells::new();
        let key = |split: &str, objects: &str, d: bool| {
            (
                "underarm".to_owned(),
                split.to_owned(),
                objects.to_owned(),
                d,
            )
        };
        c.entry(key("test", "META", false))
            .or_default()
            .insert("ppo".into(), vec![(60.0, 10)]);
        c.entry(key("train", "META", true))
            .or_default()
            .insert("ppo".into(), vec![(50.0, 10), (70.0, 10)]);
        c.entry(key("train", "apple", false))
            .or_default()
            .insert("ppo".into(), vec![(90.0, 10)]);
        let t = caught_table(&c, "underarm");
        assert!(t.contains("| split | objects | ppo % |"), "{t}");
        assert!(t.contains("| test | META | 60.0 |"), "{t}");
        assert!(
            t.contains("| train | META (disturbed) | 60.0 ± 10.0 (2 seeds) |"),
            "{t}"
        );
        assert!(!t.contains("apple"), "META rows only: {t}");
        assert_eq!(caught_table(&c, "overarm"), "");
    }

    #[test]
    fn cells_print_the_mean_and_spread_over_seeds() {
        assert_eq!(cell_text(None), "—");
        assert_eq!(cell_text(Some(&vec![(50.0, 10)])), "50.0");
        assert_eq!(
            cell_text(Some(&vec![(40.0, 10), (60.0, 10)])),
            "50.0 ± 10.0 (2 seeds)"
        );
    }
}
