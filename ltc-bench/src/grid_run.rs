//! `ltc-bench run <GRID>`: every cell in this process, one cell (`--cell K`), or the cells in N child processes
//! (`--jobs N`, each child `ltc-bench run <GRID> --cell K`, its log in `<out>/<grid>/logs/cell_<K>.log`). Every
//! way ends by rewriting the grid's `summary.csv` and figures from what is on disk, so they hold every cell ever
//! finished there, and `report.md` (`ltc-bench report`).

use std::path::Path;
use std::process::{Child, Command, Stdio};

use anyhow::{Context, Result, bail};

use crate::config::InputError;
use crate::grid::{self, Cell};
use crate::manifest;
use crate::run::{RunArgs, RunOptions, print_rows, run_one, set_threads};

/// `ltc-bench run <GRID> [--cell K | --jobs N | --list-cells]`.
pub fn run(args: &RunArgs) -> Result<()> {
    let (g, cells) = grid::cells(
        &args.config,
        &args.out,
        args.scale.as_deref(),
        args.seed,
        &args.all_sets(),
    )?;
    let grid_dir = args.out.join(&g.name);
    if args.list_cells {
        return list(&cells);
    }
    if args.jobs == 0 {
        return Err(InputError::new("--jobs", "is 0; allowed: 1 or more processes").into());
    }
    let command = manifest::command_line(std::env::args());
    let opts = RunOptions {
        command: &command,
        allow_budget_change: args.allow_budget_change,
    };
    let mut failed = Vec::new();
    if let Some(k) = args.cell {
        let cell = cells.get(k).ok_or_else(|| {
            InputError::new(
                "--cell",
                format!(
                    "{k} is out of range for {}; allowed: 0..={} ({} cells, `--list-cells` shows them)",
                    args.config.display(),
                    cells.len().saturating_sub(1),
                    cells.len()
                ),
            )
        })?;
        set_threads(cell.config.train.threads);
        run_cell(cell, &opts)?;
    } else if args.jobs > 1 {
        failed = run_children(args, &cells, &grid_dir)?;
    } else {
        set_threads(
            cells
                .iter()
                .map(|c| c.config.train.threads)
                .max()
                .unwrap_or(1),
        );
        for cell in &cells {
            run_cell(cell, &opts)?;
        }
    }
    let (rows, _) = crate::cmd_report::write_all(&grid_dir, &g.name)?;
    print_rows(&rows)?;
    if !failed.is_empty() {
        bail!(
            "cells {failed:?} failed; their logs are in {} (the other cells' results are kept)",
            grid_dir.join("logs").display()
        );
    }
    Ok(())
}

fn list(cells: &[Cell]) -> Result<()> {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    writeln!(out, "cell\ttask\tvariant\tseed\trun_dir")?;
    for c in cells {
        let dir = c.out.join(&c.variant).join(format!("seed_{}", c.seed));
        writeln!(
            out,
            "{}\t{}\t{}\t{}\t{}",
            c.index,
            c.task,
            c.variant,
            c.seed,
            dir.display()
        )?;
    }
    Ok(())
}

fn run_cell(cell: &Cell, opts: &RunOptions<'_>) -> Result<()> {
    tracing::info!(cell = cell.index, task = %cell.task, variant = %cell.variant, seed = cell.seed, "cell");
    let m = run_one(&cell.config, cell.seed, &cell.out, opts).with_context(|| {
        format!(
            "cell {} ({} / {} / seed {})",
            cell.index, cell.task, cell.variant, cell.seed
        )
    })?;
    tracing::info!(cell = cell.index, eval_return = ?m.final_eval_return_mean, wall_s = m.wall_s, "cell finished");
    Ok(())
}

/// The child's arguments: the same grid, flags and overrides, one cell.
fn child_args(args: &RunArgs, k: usize) -> Vec<String> {
    let mut a = vec![
        "run".to_string(),
        args.config.display().to_string(),
        "--out".into(),
        args.out.display().to_string(),
        "--cell".into(),
        k.to_string(),
    ];
    if let Some(s) = &args.scale {
        a.extend(["--scale".into(), s.clone()]);
    }
    if let Some(s) = args.seed {
        a.extend(["--seed".into(), s.to_string()]);
    }
    for s in &args.sets {
        a.extend(["--set".into(), s.clone()]);
    }
    if args.resume {
        a.push("--resume".into());
    }
    if args.allow_budget_change {
        a.push("--allow-budget-change".into());
    }
    a
}

/// Runs the cells in `args.jobs` child processes; returns the cells whose process failed.
fn run_children(args: &RunArgs, cells: &[Cell], grid_dir: &Path) -> Result<Vec<usize>> {
    let exe = std::env::current_exe().context("locating the ltc-bench executable")?;
    let logs = grid_dir.join("logs");
    std::fs::create_dir_all(&logs).with_context(|| format!("creating {}", logs.display()))?;
    let mut queue = cells.iter().map(|c| c.index).rev().collect::<Vec<_>>();
    let mut running: Vec<(usize, Child)> = Vec::new();
    let mut failed = Vec::new();
    while !queue.is_empty() || !running.is_empty() {
        while running.len() < args.jobs
            && let Some(k) = queue.pop()
        {
            let log = logs.join(format!("cell_{k}.log"));
            let file = std::fs::File::create(&log)
                .with_context(|| format!("creating {}", log.display()))?;
            let child = Command::new(&exe)
                .args(child_args(args, k))
                .stdin(Stdio::null())
                .stdout(file.try_clone()?)
                .stderr(file)
                .spawn()
                .with_context(|| format!("starting cell {k}"))?;
            tracing::info!(cell = k, log = %log.display(), "cell started");
            running.push((k, child));
        }
        let mut i = 0;
        while i < running.len() {
            if let Some(status) = running[i].1.try_wait()? {
                let (k, _) = running.swap_remove(i);
                if status.success() {
                    tracing::info!(cell = k, "cell finished");
                } else {
                    tracing::error!(cell = k, ?status, log = %logs.join(format!("cell_{k}.log")).display(), "cell failed");
                    failed.push(k);
                }
            } else {
                i += 1;
            }
        }
        std::thread::sleep(std::time::Duration::from_millis(200));
    }
    failed.sort_unstable();
    Ok(failed)
}
