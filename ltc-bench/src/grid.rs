//! Grid files: tasks × algorithm variants × seeds, each cell a normal run. A grid file has one `[grid]` table
//! (and `[[grid.variants]]`); each variant names an ordinary experiment file, and a cell is that file with the
//! grid's overrides applied, in this order: `grid.set`, the chosen scale's list, `env.id = <task>`, the variant's
//! `set`, `experiment.name = <variant>` and `experiment.seeds = [<seed>]`, then the command line's `--set`; the
//! cell's `experiment.description` is then the grid's (unless one of those overrides sets it).
//! Cell `K` is `(task, variant, seed)` in that nesting order (tasks outermost); its run folder is
//! `<out>/<grid.name>/<task>/<variant>/seed_<seed>/`.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use ltc_core::check_path_name;
use serde::{Deserialize, Serialize};

use crate::config::{self, ExperimentConfig, InputError};

/// A grid file: the `[grid]` table only.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct GridFile {
    /// The grid.
    pub grid: GridSection,
}

/// `[grid]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct GridSection {
    /// Grid name; results go to `<out>/<name>/<task>/<variant>/seed_<seed>/`.
    pub name: String,
    /// Free text.
    pub description: String,
    /// Env ids, one cell row each (`env.id`); empty: each variant's own `env.id`, under its name.
    pub tasks: Vec<String>,
    /// Seeds; every (task, variant) runs each.
    pub seeds: Vec<u64>,
    /// The scale used when `--scale` is not given: a key of `scales`, or `""` for the variants' own budgets.
    pub scale: String,
    /// Named `KEY=VALUE` lists applied to every cell, chosen by `scale` / `--scale` (budgets: `quick` finishes
    /// in minutes on 2 cores, `paper` is the paper's).
    pub scales: BTreeMap<String, Vec<String>>,
    /// `KEY=VALUE` overrides applied to every cell first.
    pub set: Vec<String>,
    /// The algorithm variants (`[[grid.variants]]`).
    pub variants: Vec<Variant>,
}

impl Default for GridSection {
    fn default() -> Self {
        Self {
            name: "grid".into(),
            description: String::new(),
            tasks: Vec::new(),
            seeds: vec![0],
            scale: String::new(),
            scales: BTreeMap::new(),
            set: Vec::new(),
            variants: Vec::new(),
        }
    }
}

/// `[[grid.variants]]`: one algorithm variant.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct Variant {
    /// Its name: the folder under each task, and the label in figures and reports (`ltc`, `ppo`, `trpo`, `sac`,
    /// `ddpg` are matched to the paper's columns).
    pub name: String,
    /// The experiment file it starts from, relative to the grid file.
    pub config: PathBuf,
    /// Its own `KEY=VALUE` overrides.
    pub set: Vec<String>,
}

/// One cell: what runs and where.
#[derive(Debug, Clone)]
pub struct Cell {
    /// Its index, `0..cells.len()`.
    pub index: usize,
    /// The task (env id).
    pub task: String,
    /// The variant's name.
    pub variant: String,
    /// The seed.
    pub seed: u64,
    /// The resolved experiment.
    pub config: ExperimentConfig,
    /// The folder `run_one` is given as `out` (`<out>/<grid>/<task>`).
    pub out: PathBuf,
}

/// Whether the TOML file at `path` is a grid file (has a `[grid]` table). Unreadable files are not (the
/// experiment loader then reports them).
pub fn is_grid(path: &Path) -> bool {
    std::fs::read_to_string(path)
        .ok()
        .and_then(|t| t.parse::<toml::Table>().ok())
        .is_some_and(|t| t.contains_key("grid"))
}

fn err(path: &Path, msg: impl Into<String>) -> InputError {
    InputError::new(path.display().to_string(), msg)
}

/// Reads and checks a grid file (not yet its cells).
pub fn load(path: &Path) -> Result<GridSection, InputError> {
    let text = std::fs::read_to_string(path).map_err(|e| err(path, format!("cannot read: {e}")))?;
    let table: toml::Table = text
        .parse()
        .map_err(|e: toml::de::Error| err(path, format!("not valid TOML: {e}")))?;
    let g: GridFile = serde_path_to_error::deserialize(toml::Value::Table(table)).map_err(|e| {
        err(
            path,
            format!("key `{}`: {}", e.path(), e.inner().message().trim()),
        )
    })?;
    let g = g.grid;
    let check =
        |key: &str, name: &str| check_path_name(key, name).map_err(|e| err(path, e.to_string()));
    check("grid.name", &g.name)?;
    for t in &g.tasks {
        check("grid.tasks", t)?;
    }
    if g.seeds.is_empty() {
        return Err(err(
            path,
            "key `grid.seeds`: is empty; allowed: a list of one or more integers",
        ));
    }
    if g.variants.is_empty() {
        return Err(err(
            path,
            "key `grid.variants`: none given; allowed: one or more [[grid.variants]] with `name` and `config`",
        ));
    }
    let mut names = std::collections::BTreeSet::new();
    for v in &g.variants {
        check("grid.variants.name", &v.name)?;
        if !names.insert(&v.name) {
            return Err(err(
                path,
                format!(
                    "key `grid.variants.name`: `{}` appears twice; allowed: distinct names",
                    v.name
                ),
            ));
        }
    }
    if !g.scale.is_empty() && !g.scales.contains_key(&g.scale) {
        return Err(err(path, scale_message("grid.scale", &g.scale, &g)));
    }
    Ok(g)
}

fn scale_message(key: &str, scale: &str, g: &GridSection) -> String {
    let allowed: Vec<String> = g.scales.keys().map(|k| format!("`{k}`")).collect();
    format!(
        "key `{key}`: `{scale}` is not a scale of this grid; allowed: {}",
        if allowed.is_empty() {
            "none (the file has no [grid.scales])".into()
        } else {
            allowed.join(", ")
        }
    )
}

/// Every cell of the grid at `path`, resolved and validated: the scale (`--scale`, else `grid.scale`), `seed`
/// (only that seed, as `run --seed`) and the command line's `sets` applied. An invalid cell is an error naming
/// the cell and the variant's file.
pub fn cells(
    path: &Path,
    out: &Path,
    scale: Option<&str>,
    seed: Option<u64>,
    sets: &[String],
) -> Result<(GridSection, Vec<Cell>), InputError> {
    let g = load(path)?;
    let scale = scale.unwrap_or(&g.scale);
    let scale_sets: &[String] = if scale.is_empty() {
        &[]
    } else {
        g.scales
            .get(scale)
            .ok_or_else(|| err(path, scale_message("--scale", scale, &g)))?
    };
    let base = path.parent().unwrap_or(Path::new("."));
    let seeds = seed.map_or_else(|| g.seeds.clone(), |s| vec![s]);
    let tasks: Vec<Option<&String>> = if g.tasks.is_empty() {
        vec![None]
    } else {
        g.tasks.iter().map(Some).collect()
    };
    let mut cells = Vec::new();
    for task in &tasks {
        for v in &g.variants {
            let file = base.join(&v.config);
            for &s in &seeds {
                let mut all: Vec<String> = g.set.clone();
                all.extend(scale_sets.iter().cloned());
                if let Some(t) = task {
                    all.push(format!("env.id=\"{t}\""));
                }
                all.extend(v.set.iter().cloned());
                all.push(format!("experiment.name=\"{}\"", v.name));
                all.push(format!("experiment.seeds=[{s}]"));
                all.extend(sets.iter().cloned());
                let mut cfg = config::load(&file, &all).map_err(|e| {
                    err(
                        path,
                        format!("variant `{}` ({}), seed {s}: {e}", v.name, file.display()),
                    )
                })?;
                let task = cfg.env.id.clone();
                if !all
                    .iter()
                    .any(|k| config::set_key(k) == Some("experiment.description"))
                {
                    // The variant file's own description names its own task and budget, which the grid replaces.
                    let budget = cfg.train.total_env_steps;
                    cfg.experiment.description =
                        cell_description(&g.name, &v.name, &v.config, &task, s, scale, budget);
                }
                cells.push(Cell {
                    index: cells.len(),
                    out: out.join(&g.name).join(&task),
                    task,
                    variant: v.name.clone(),
                    seed: s,
                    config: cfg,
                });
            }
        }
    }
    Ok((g, cells))
}

/// What a cell is, for its `config.resolved.toml` and manifest: the grid, the variant and its file, the task,
/// the seed and the budget.
fn cell_description(
    grid: &str,
    variant: &str,
    file: &Path,
    task: &str,
    seed: u64,
    scale: &str,
    budget: u64,
) -> String {
    let scale = if scale.is_empty() {
        String::new()
    } else {
        format!(" (scale `{scale}`)")
    };
    format!(
        "grid `{grid}`: variant `{variant}` ({}) on {task}, seed {seed}, {budget} env steps{scale}",
        file.display()
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
        std::fs::create_dir_all(dir).expect("mkdir");
        let p = dir.join(name);
        std::fs::write(&p, text).expect("write");
        p
    }

    const BASE: &str = "[experiment]\nname = \"base\"\nseeds = [0]\n[train]\ntotal_env_steps = 4096\nnum_envs = 2\n[eval]\nepisodes = 2\n[algo]\nname = \"ppo\"\n";

    #[test]
    fn cells_nest_tasks_variants_seeds_and_apply_overrides_in_order() {
        let dir = std::env::temp_dir().join(format!("ltc-grid-{}", std::process::id()));
        write(&dir, "base.toml", BASE);
        let g = write(
            &dir,
            "g.toml",
            "[grid]\nname = \"g\"\ntasks = [\"pendulum\"]\nseeds = [3, 4]\nscale = \"quick\"\n\
             [grid.scales]\nquick = [\"train.total_env_steps=1024\"]\n\
             [[grid.variants]]\nname = \"a\"\nconfig = \"base.toml\"\n\
             [[grid.variants]]\nname = \"b\"\nconfig = \"base.toml\"\nset = [\"algo.ppo.clip_eps=0.25\"]\n",
        );
        assert!(is_grid(&g));
        let (_, all) = cells(&g, Path::new("out"), None, None, &[]).expect("cells");
        let ids: Vec<(String, u64)> = all.iter().map(|c| (c.variant.clone(), c.seed)).collect();
        assert_eq!(
            ids,
            [
                ("a".into(), 3),
                ("a".into(), 4),
                ("b".into(), 3),
                ("b".into(), 4)
            ]
        );
        assert!(all.iter().all(|c| c.config.train.total_env_steps == 1024));
        assert_eq!(all[2].config.experiment.name, "b");
        assert_eq!(all[2].config.experiment.seeds, [3]);
        assert!((all[2].config.algo.ppo.clip_eps - 0.25).abs() < 1e-7);
        assert_eq!(all[0].out, Path::new("out/g/pendulum"));
        assert_eq!(
            all[2].config.experiment.description,
            "grid `g`: variant `b` (base.toml) on pendulum, seed 3, 1024 env steps (scale `quick`)"
        );
        let (_, paper) = cells(
            &g,
            Path::new("o"),
            Some(""),
            Some(4),
            &["train.num_envs=4".into()],
        )
        .expect("own budget, one seed");
        assert_eq!(paper.len(), 2);
        assert!(
            paper
                .iter()
                .all(|c| c.config.train.total_env_steps == 4096 && c.config.train.num_envs == 4)
        );
        let e = cells(&g, Path::new("o"), Some("huge"), None, &[])
            .expect_err("unknown scale")
            .to_string();
        assert!(
            e.contains("g.toml") && e.contains("--scale") && e.contains("`quick`"),
            "{e}"
        );
    }

    #[test]
    fn bad_grids_are_rejected_naming_the_key() {
        let dir = std::env::temp_dir().join(format!("ltc-grid-bad-{}", std::process::id()));
        write(&dir, "base.toml", BASE);
        let cases = [
            ("[grid]\nname = \"g\"\nvariantz = 1\n", "grid.variantz"),
            ("[grid]\nname = \"g\"\n", "grid.variants"),
            (
                "[grid]\nname = \"g\"\nseeds = []\n[[grid.variants]]\nname = \"a\"\nconfig = \"base.toml\"\n",
                "grid.seeds",
            ),
            (
                "[grid]\nname = \"g\"\nscale = \"x\"\n[[grid.variants]]\nname = \"a\"\nconfig = \"base.toml\"\n",
                "grid.scale",
            ),
            (
                "[grid]\nname = \"g\"\n[[grid.variants]]\nname = \"a\"\nconfig = \"base.toml\"\n[[grid.variants]]\nname = \"a\"\nconfig = \"base.toml\"\n",
                "grid.variants.name",
            ),
        ];
        for (i, (text, key)) in cases.iter().enumerate() {
            let p = write(&dir, &format!("bad{i}.toml"), text);
            let e = load(&p).expect_err(key).to_string();
            assert!(
                e.contains(&format!("bad{i}.toml")) && e.contains(key),
                "{key}: {e}"
            );
        }
        let p = write(
            &dir,
            "badcell.toml",
            "[grid]\nname = \"g\"\n[[grid.variants]]\nname = \"a\"\nconfig = \"base.toml\"\nset = [\"algo.ppo.clip_eps=9\"]\n",
        );
        let e = cells(&p, Path::new("o"), None, None, &[])
            .expect_err("bad cell")
            .to_string();
        assert!(
            e.contains("variant `a`") && e.contains("algo.ppo.clip_eps"),
            "{e}"
        );
    }
}
