//! `ltc-bench describe <TASK>` and `ltc-bench bench env`: the throw-catch tasks' layout and constants, and their
//! stepping throughput. Pictures are in `cmd_render`.

use std::fmt::Write as _;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, anyhow, bail};
use clap::Args;
use ltc_core::{VecEnv, rng_for};
use ltc_envs::EnvConfig;
use ltc_envs::catch::{
    CONTROL_DT, CatchConfig, FORCE_UNIT, HandPose, TORQUE_UNIT, Task, TaskParams, action_layout,
    equilibrium, euler_xyz, layout,
};
use rand::RngExt;
use serde_json::json;

use crate::peer_mujoco::{Clock, MujocoPeer, process_cpu_seconds, random_rate};

/// The `[env]` section of an experiment file (read and validated like `ltc-bench validate`; a file with only an
/// `[env]` table is fine), with `objects.dir` resolved against the file's folder.
pub fn load_env_config(path: &Path) -> Result<EnvConfig> {
    let mut cfg = crate::config::load_sections(path, &[])?.env;
    cfg.objects
        .resolve_relative_to(path.parent().unwrap_or_else(|| Path::new(".")));
    cfg.validate().with_context(|| path.display().to_string())?;
    Ok(cfg)
}

fn parse_task(id: &str) -> Result<Task> {
    Task::from_id(id)
        .ok_or_else(|| anyhow!("unknown task `{id}`; allowed: {}", Task::allowed_ids()))
}

/// clap's check of a task id: an unknown one is a usage error (exit 2) that lists the allowed ids.
fn task_id_arg(id: &str) -> Result<String, String> {
    parse_task(id)
        .map(|_| id.to_owned())
        .map_err(|e| e.to_string())
}

/// [`task_id_arg`], also accepting `all`.
fn task_id_or_all_arg(id: &str) -> Result<String, String> {
    if id == "all" {
        Ok(id.to_owned())
    } else {
        task_id_arg(id)
    }
}

/// `ltc-bench describe <TASK> [--config FILE]`.
#[derive(Args, Debug, Clone)]
pub struct DescribeArgs {
    /// Task id (`overarm`, `overarm2abreast`, `under2overarm`, `abreast`, `underarm`, `overarmout45`, `abreastin45`,
    /// `overarmrightleft45`).
    #[arg(value_parser = task_id_arg)]
    pub task: String,
    /// Experiment config whose `[env.catch]` overrides are applied (default: the built-in defaults).
    #[arg(long)]
    pub config: Option<PathBuf>,
}

fn fmt_v(v: impl Into<[f32; 3]>) -> String {
    let v: [f32; 3] = v.into();
    let v = V3 {
        x: v[0],
        y: v[1],
        z: v[2],
    };
    format!("({:.4}, {:.4}, {:.4})", v.x, v.y, v.z)
}

fn fmt_pose(name: &str, p: &HandPose) -> String {
    let [r, pi, y] = euler_xyz(p.rot.to_array());
    let q = p.rot.to_array();
    format!(
        "  {name:<8} actor {}  quat xyzw ({:.4}, {:.4}, {:.4}, {:.4})  euler zyx (roll, pitch, yaw; one equivalent triple, each in [0, 2pi)) ({r:.4}, {pi:.4}, {y:.4})  palm {}\n",
        fmt_v(p.pos),
        q[0],
        q[1],
        q[2],
        q[3],
        fmt_v(p.palm())
    )
}

/// The text `describe` prints.
pub fn describe_text(cfg: &CatchConfig) -> String {
    let p: TaskParams = cfg.resolved();
    let mut s = String::new();
    let _ = writeln!(s, "task {}: {}", cfg.task.id(), cfg.task.description());
    let _ = writeln!(
        s,
        "control 60 Hz, {} physics step(s) of {} solver iteration(s), integration step {:.5} s, mass matrices {}, Coriolis forces {}, episode {} steps",
        cfg.physics.substeps,
        cfg.physics.num_solver_iterations,
        cfg.physics.solver().physics_dt() / cfg.physics.num_solver_iterations as f32,
        if cfg.physics.multibody_dynamics_per_substep {
            "per iteration"
        } else {
            "per physics step"
        },
        if cfg.physics.implicit_coriolis {
            "semi-implicit"
        } else {
            "explicit"
        },
        cfg.episode_length
    );
    let _ = writeln!(
        s,
        "\nobservation ({} values; every value clipped to [-5, 5]):",
        cfg.obs_dim()
    );
    for g in layout(cfg.shape_feature) {
        let _ = writeln!(
            s,
            "  {:>3}..{:<3} {:<30} {}",
            g.range.start, g.range.end, g.name, g.scaling
        );
    }
    let _ = writeln!(
        s,
        "\nequilibrium s* (LTC's Lyapunov critic): {}",
        equilibrium(cfg.shape_feature).description
    );
    let _ = writeln!(s, "\naction (52 values in [-1, 1]):");
    for (name, r, how) in action_layout() {
        let _ = writeln!(s, "  {:>3}..{:<3} {:<30} {}", r.start, r.end, name, how);
    }
    let (fmax, tmax) = (
        CONTROL_DT * p.transition_scale * FORCE_UNIT,
        CONTROL_DT * p.orientation_scale * TORQUE_UNIT,
    );
    let _ = writeln!(
        s,
        "  transition_scale {} (|F| <= {fmax:.1} N per axis), orientation_scale {} (|tau| <= {tmax:.2} N m per axis)",
        p.transition_scale, p.orientation_scale
    );
    let _ = writeln!(s, "\nposes (m, rad; hand 0 = thrower, hand 1 = catcher):");
    s += &fmt_pose("thrower", &p.thrower);
    s += &fmt_pose("catcher", &p.catcher);
    let _ = writeln!(
        s,
        "  object start {} (+ objects.randomization.position_noise per axis), goal {} (orientation random per reset: {})",
        fmt_v(p.object_start),
        fmt_v(p.goal),
        cfg.randomization.random_goal_orientation
    );
    let r = &cfg.reward;
    let _ = writeln!(
        s,
        "\nreward r = exp(-k (dist_scale d + rot_dist)) - w sum(a^2) + c1 [d <= bonus_tol] - c2 [reset rule fired]:"
    );
    let tol = p
        .bonus_tolerance
        .map_or("never".to_string(), |t| format!("{t} m"));
    let _ = writeln!(
        s,
        "  k {}  dist_scale {}  w {}  c1 {}  bonus_tol {tol}  c2 {}",
        p.reward_k, p.dist_scale, r.action_penalty, r.success_bonus, r.fall_penalty
    );
    let _ = writeln!(
        s,
        "  success: return >= {} (paper), or final distance < {} m; StepInfo.success uses {:?}",
        p.return_threshold, cfg.success.distance_tolerance, cfg.success.metric
    );
    let _ = writeln!(
        s,
        "\nreset rules (besides the {}-step time limit, which truncates):",
        cfg.episode_length
    );
    let x = &p.reset;
    let _ = writeln!(s, "  object z <= {}", x.z_min);
    if let Some(z) = x.z_max {
        let _ = writeln!(s, "  object z >= {z}");
    }
    if let Some(d) = x.dx_max {
        let _ = writeln!(s, "  |x_obj - x_goal| >= {d}");
    }
    if let Some([lo, hi]) = x.y_range {
        let _ = writeln!(s, "  object y <= {lo} or >= {hi}");
    }
    for (who, d) in [("thrower", x.thrower_drift), ("catcher", x.catcher_drift)] {
        if let Some(d) = d {
            let _ = writeln!(
                s,
                "  {who} {:?} further than {} m from {}",
                d.point,
                d.max_dist,
                fmt_v(d.reference)
            );
        }
    }
    if let Some(l) = x.low_near_goal {
        let _ = writeln!(s, "  y_obj - y_goal <= {} and z <= {}", l.dy, l.z);
    }
    s
}

/// Prints the observation and action layout, poses, reward constants and reset rules of a task.
pub fn run_describe(args: &DescribeArgs) -> Result<()> {
    let task = parse_task(&args.task)?;
    let base = match &args.config {
        Some(p) => load_env_config(p)?.catch,
        None => CatchConfig::default(),
    };
    let cfg = CatchConfig { task, ..base };
    cfg.validate()?;
    write!(std::io::stdout().lock(), "{}", describe_text(&cfg))?;
    Ok(())
}

/// `ltc-bench bench env --task <TASK> --envs N --threads T --seconds S`.
#[derive(Args, Debug, Clone)]
pub struct BenchEnvArgs {
    /// Task id, or `all` for every task one after the other.
    #[arg(long, value_parser = task_id_or_all_arg)]
    pub task: String,
    /// Number of environments in the vector.
    #[arg(long, default_value_t = 1)]
    pub envs: usize,
    /// Worker threads (1: the envs are stepped on the main thread).
    #[arg(long, default_value_t = 1)]
    pub threads: usize,
    /// Seconds of stepping (after building and resetting).
    #[arg(long, default_value_t = 5.0)]
    pub seconds: f64,
    /// Stop after this many env steps instead of after `--seconds` (fixed work, for profiles).
    #[arg(long)]
    pub steps: Option<u64>,
    /// Vector steps taken before the clock starts. The first episodes of a fresh process fault in the memory of
    /// every world's working buffers and of the first resets' copies (in the kernel, ~5 % of a 3-second 64-env run
    /// when not excluded); the default of one full episode length (100) means every env has reset at least once, so
    /// the rate is the steady state a training run sees. The MuJoCo peer allocates its data before its clock too.
    #[arg(long, default_value_t = 100)]
    pub warmup_steps: u64,
    /// Physics steps and solver iterations (default: the config's, 1 and 2).
    #[command(flatten)]
    pub step: crate::cmd_hand::StepFlags,
    /// Experiment config for `[env.catch]`, `[env.hand]`, `[env.objects]` (default: built-in defaults).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Seed of the envs and of the random actions.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// The MuJoCo peer (its two-hand scene, run after the tasks of each round; ratios are per core against its `flight`
    /// and `rest` cases).
    #[command(flatten)]
    pub peer: MujocoPeer,
    /// Runs per case of the MuJoCo peer (it reports the median).
    #[arg(long, default_value_t = 1)]
    pub peer_runs: usize,
    /// Rounds of (every task, then the peer): each round's ratios pair measurements taken minutes apart at most, and
    /// with more than one round a `ratio_summary` line per task, clock and case gives the median over the rounds.
    #[arg(long, default_value_t = 1)]
    pub rounds: usize,
}

/// Steps `args.envs` envs of `task` (built from `base` with its id set to the task) with uniform random actions and
/// returns the JSON line.
fn bench_task(
    args: &BenchEnvArgs,
    base: &EnvConfig,
    task: Task,
    pool: &rayon::ThreadPool,
) -> Result<serde_json::Value> {
    let cfg = EnvConfig {
        id: task.id().to_string(),
        ..base.clone()
    };
    let t0 = Instant::now();
    let envs = (0..args.envs)
        .map(|i| cfg.build(args.seed, i, args.envs))
        .collect::<Result<Vec<_>, _>>()?;
    let mut venv = VecEnv::new(envs, args.threads > 1)?;
    venv.reset(args.seed)
        .with_context(|| format!("resetting {} envs of {}", args.envs, task.id()))?;
    let build_s = t0.elapsed().as_secs_f64();
    let mut rng = rng_for(args.seed, "bench-actions", 0);
    let mut actions = vec![0.0f32; args.envs * venv.spec().act_dim];
    let mut random_step = |venv: &mut VecEnv| -> Result<usize> {
        actions
            .iter_mut()
            .for_each(|a| *a = rng.random_range(-1.0..1.0));
        Ok(venv.step(&actions)?.episodes.len())
    };
    pool.install(|| -> Result<()> {
        for _ in 0..args.warmup_steps {
            random_step(&mut venv)?;
        }
        Ok(())
    })?;
    let (mut steps, mut episodes) = (0u64, 0usize);
    let t1 = Instant::now();
    let more = |steps: u64| match args.steps {
        Some(n) => steps < n,
        None => t1.elapsed().as_secs_f64() < args.seconds,
    };
    let (secs, cpu) = pool.install(|| -> Result<(f64, Option<f64>)> {
        let cpu0 = process_cpu_seconds();
        while more(steps) {
            episodes += random_step(&mut venv)?;
            steps += args.envs as u64;
        }
        let cpu = process_cpu_seconds().zip(cpu0).map(|(b, a)| b - a);
        Ok((t1.elapsed().as_secs_f64(), cpu))
    })?;
    Ok(json!({
        "bench": "env", "task": task.id(), "envs": args.envs, "threads": args.threads,
        "substeps": cfg.catch.physics.substeps,
        "solver_iterations": cfg.catch.physics.num_solver_iterations, "seconds": secs, "env_steps": steps, "episodes": episodes,
        "warmup_steps": args.warmup_steps,
        "env_steps_per_s": steps as f64 / secs, "env_steps_per_cpu_s": cpu.map(|c| steps as f64 / c),
        "build_s": build_s, "profile": if cfg!(debug_assertions) { "debug" } else { "release" },
    }))
}

/// Steps `envs` envs with uniform random actions for `seconds` (per task) and prints one JSON line per task with
/// `env_steps_per_s`; with `--mujoco`, then the peer's lines and the per-core ratios. With `--rounds R > 1` it does
/// that R times (lines tagged with `round`) and ends with the per-task `ratio_summary` lines (median over rounds).
pub fn run_bench_env(args: &BenchEnvArgs) -> Result<()> {
    let tasks = if args.task == "all" {
        Task::ALL.to_vec()
    } else {
        vec![parse_task(&args.task)?]
    };
    if args.envs == 0 || args.threads == 0 || args.seconds.is_nan() || args.seconds <= 0.0 {
        bail!("--envs, --threads and --seconds must be positive");
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(args.threads)
        .build()?;
    let mut base = match &args.config {
        Some(p) => load_env_config(p)?,
        None => EnvConfig::default(),
    };
    let physics = &mut base.catch.physics;
    args.step
        .apply(&mut physics.substeps, &mut physics.num_solver_iterations);
    base.catch
        .validate()
        .context("--substeps / --solver-iters")?;
    if args.rounds == 0 {
        bail!("--rounds must be positive");
    }
    let mut out = std::io::stdout().lock();
    let mut per_round = RatioRounds::new();
    for round in 0..args.rounds {
        let tag = |mut v: serde_json::Value| {
            if args.rounds > 1 {
                v["round"] = json!(round);
            }
            v
        };
        let mut ours = Vec::new();
        for &task in &tasks {
            let line = tag(bench_task(args, &base, task, &pool)?);
            writeln!(out, "{line}")?;
            ours.push(line);
        }
        if !args.peer.mujoco {
            continue;
        }
        for clock in [Clock::Wall, Clock::ThreadCpu] {
            let lines = args.peer.run(clock, args.seconds, args.peer_runs)?;
            for v in &lines {
                writeln!(out, "{}", tag(v.clone()))?;
            }
            for ratio in ratios(args, clock, &lines, &ours) {
                per_round.add(&ratio);
                writeln!(out, "{}", tag(ratio))?;
            }
        }
    }
    if args.rounds > 1 {
        for line in per_round.summary() {
            writeln!(out, "{line}")?;
        }
    }
    Ok(())
}

/// The per-core ratios of our task lines `ours` to the peer's random-control rates in `lines` (one clock), for its
/// `flight` and `rest` cases.
fn ratios(
    args: &BenchEnvArgs,
    clock: Clock,
    lines: &[serde_json::Value],
    ours: &[serde_json::Value],
) -> Vec<serde_json::Value> {
    let key = match clock {
        Clock::Wall => "env_steps_per_s",
        Clock::ThreadCpu => "env_steps_per_cpu_s",
    };
    let mut res = Vec::new();
    for case in ["flight", "rest"] {
        let Some(peer) = random_rate(lines, case) else {
            continue;
        };
        for o in ours {
            let Some(mine) = o[key].as_f64() else {
                continue;
            };
            // Wall rates are divided by the thread count to give a per-core figure; CPU-time rates already are.
            let per_core = if clock == Clock::Wall {
                mine / args.threads as f64
            } else {
                mine
            };
            res.push(json!({
                "ratio": format!("ltc env per core / mujoco two-hand scene ({case}, random)"),
                "clock": clock.name(), "case": case, "task": o["task"], "envs": args.envs,
                "threads": args.threads, "ltc_per_core": per_core, "mujoco": peer,
                "value": per_core / peer }));
        }
    }
    res
}

/// Ratio values per (clock, case, task) over the rounds of one `bench env` invocation.
struct RatioRounds(std::collections::BTreeMap<(String, String, String), Vec<f64>>);

impl RatioRounds {
    fn new() -> Self {
        Self(std::collections::BTreeMap::new())
    }

    /// Records a ratio line of [`ratios`].
    fn add(&mut self, ratio: &serde_json::Value) {
        let field = |k: &str| ratio[k].as_str().unwrap_or_default().to_string();
        if let Some(v) = ratio["value"].as_f64() {
            self.0
                .entry((field("clock"), field("case"), field("task")))
                .or_default()
                .push(v);
        }
    }

    /// One `ratio_summary` line per (clock, case, task): median, minimum and maximum over the rounds.
    fn summary(&self) -> Vec<serde_json::Value> {
        self.0
            .iter()
            .map(|((clock, case, task), v)| {
                let min = v.iter().copied().fold(f64::INFINITY, f64::min);
                let max = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
                json!({
                    "ratio_summary": format!("median over rounds of ltc env per core / mujoco ({case}, random)"),
                    "clock": clock, "case": case, "task": task, "rounds": v.len(),
                    "median": median(v), "min": min, "max": max })
            })
            .collect()
    }
}

/// The median of `v` (the mean of the middle two for an even count); NaN for an empty slice.
fn median(v: &[f64]) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    match s.len() {
        0 => f64::NAN,
        n if n % 2 == 1 => s[n / 2],
        n => (s[n / 2 - 1] + s[n / 2]) / 2.0,
    }
}

/// A point for formatting.
struct V3 {
    x: f32,
    y: f32,
    z: f32,
}

#[cfg(test)]
mod tests {
    use super::{RatioRounds, median};
    use serde_json::json;

    #[test]
    fn median_of_odd_even_and_empty() {
        assert_eq!(median(&[3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&[4.0, 1.0, 3.0, 2.0]), 2.5);
        assert!(median(&[]).is_nan());
    }

    #[test]
    fn ratio_rounds_summarise_per_clock_case_and_task() {
        let mut r = RatioRounds::new();
        for v in [1.2, 0.8, 1.0] {
            r.add(&json!({"clock": "wall", "case": "flight", "task": "underarm", "value": v}));
        }
        r.add(&json!({"clock": "wall", "case": "rest", "task": "underarm", "value": 2.0}));
        let s = r.summary();
        assert_eq!(s.len(), 2);
        let flight = s
            .iter()
            .find(|l| l["case"] == "flight")
            .expect("a flight summary");
        assert_eq!(flight["rounds"], 3);
        assert_eq!(flight["median"], 1.0);
        assert_eq!(flight["min"], 0.8);
        assert_eq!(flight["max"], 1.2);
    }
}
