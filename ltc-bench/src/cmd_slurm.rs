//! `ltc-bench slurm <GRID>`: writes a Slurm array script, one array task per cell, each running
//! `ltc-bench run <GRID> --cell $SLURM_ARRAY_TASK_ID` (resumable: a requeued task continues from its checkpoint).
//! Each task rewrites the grid's `summary.csv` when it ends; `ltc-bench report <OUT>/<GRID_NAME>` merges them.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};

use crate::config::InputError;
use crate::grid;

/// Arguments of `ltc-bench slurm`.
#[derive(Debug, clap::Args)]
pub struct SlurmArgs {
    /// The grid file.
    pub config: PathBuf,
    /// Results folder the array tasks write to.
    #[arg(long, default_value = "runs")]
    pub out: PathBuf,
    /// Budget scale (a key of `[grid.scales]`).
    #[arg(long)]
    pub scale: Option<String>,
    /// Override a key in every cell (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    pub sets: Vec<String>,
    /// Where to write the script (default `<out>/<grid name>/slurm.sh`).
    #[arg(long)]
    pub script: Option<PathBuf>,
    /// `#SBATCH --partition`.
    #[arg(long)]
    pub partition: Option<String>,
    /// `#SBATCH --time` (for example `04:00:00`).
    #[arg(long)]
    pub time: Option<String>,
    /// `#SBATCH --mem` (for example `8G`).
    #[arg(long)]
    pub mem: Option<String>,
    /// At most this many array tasks at once (`--array=0-N%M`).
    #[arg(long)]
    pub max_parallel: Option<usize>,
    /// The ltc-bench executable the tasks run (default: this one).
    #[arg(long)]
    pub ltc_bench: Option<PathBuf>,
}

fn abs(p: &Path) -> Result<PathBuf> {
    if p.is_absolute() {
        Ok(p.to_path_buf())
    } else {
        Ok(std::env::current_dir()?.join(p))
    }
}

/// Single-quotes a word for the shell.
fn q(s: &str) -> String {
    format!("'{}'", s.replace('\'', "'\\''"))
}

/// The script's text.
pub fn script(args: &SlurmArgs, name: &str, cells: usize, cpus: usize) -> Result<String> {
    let exe = match &args.ltc_bench {
        Some(p) => abs(p)?,
        None => std::env::current_exe().context("locating the ltc-bench executable")?,
    };
    let out = abs(&args.out)?;
    let logs = out.join(name).join("logs");
    let mut s = String::from("#!/bin/bash\n");
    s.push_str(&format!(
        "# Written by `ltc-bench slurm {}`: one array task per grid cell.\n",
        args.config.display()
    ));
    s.push_str(&format!("#SBATCH --job-name=ltc-{name}\n"));
    let limit = args.max_parallel.map_or(String::new(), |m| format!("%{m}"));
    s.push_str(&format!("#SBATCH --array=0-{}{limit}\n", cells - 1));
    s.push_str(&format!(
        "#SBATCH --cpus-per-task={cpus}\n#SBATCH --ntasks=1\n"
    ));
    s.push_str(&format!(
        "#SBATCH --output={}/slurm_%A_%a.log\n",
        logs.display()
    ));
    s.push_str("#SBATCH --requeue\n#SBATCH --open-mode=append\n");
    for (k, v) in [
        ("partition", &args.partition),
        ("time", &args.time),
        ("mem", &args.mem),
    ] {
        if let Some(v) = v {
            s.push_str(&format!("#SBATCH --{k}={v}\n"));
        }
    }
    s.push_str("set -euo pipefail\n");
    s.push_str(&format!(
        "cd {}\n",
        q(&std::env::current_dir()?.display().to_string())
    ));
    let mut cmd = vec![
        q(&exe.display().to_string()),
        "run".into(),
        q(&abs(&args.config)?.display().to_string()),
        "--out".into(),
        q(&out.display().to_string()),
        "--cell".into(),
        "\"$SLURM_ARRAY_TASK_ID\"".into(),
    ];
    if let Some(sc) = &args.scale {
        cmd.extend(["--scale".into(), q(sc)]);
    }
    for set in &args.sets {
        cmd.extend(["--set".into(), q(set)]);
    }
    s.push_str(&format!("exec {}\n", cmd.join(" ")));
    Ok(s)
}

/// `ltc-bench slurm`.
pub fn run_slurm(args: &SlurmArgs) -> Result<()> {
    if !grid::is_grid(&args.config) {
        return Err(InputError::new(
            args.config.display().to_string(),
            "is not a grid file (no [grid] table); `slurm` writes one array task per grid cell",
        )
        .into());
    }
    let (g, cells) = grid::cells(
        &args.config,
        &args.out,
        args.scale.as_deref(),
        None,
        &args.sets,
    )?;
    let cpus = cells
        .iter()
        .map(|c| c.config.train.threads)
        .max()
        .unwrap_or(1);
    let text = script(args, &g.name, cells.len(), cpus)?;
    let path = args
        .script
        .clone()
        .unwrap_or_else(|| args.out.join(&g.name).join("slurm.sh"));
    if let Some(d) = path.parent() {
        std::fs::create_dir_all(d).with_context(|| format!("creating {}", d.display()))?;
        std::fs::create_dir_all(args.out.join(&g.name).join("logs"))?;
    }
    ltc_core::write_atomic(&path, text.as_bytes())?;
    use std::io::Write;
    writeln!(
        std::io::stdout().lock(),
        "{} ({} array tasks); submit with: sbatch {}",
        path.display(),
        cells.len(),
        path.display()
    )?;
    Ok(())
}
