//! `ltc-bench describe <TASK>`, `ltc-bench render <CONFIG> --out DIR` and `ltc-bench bench env`: the throw-catch
//! tasks' layout and constants, pictures of their initial scenes, and their stepping throughput.

use std::fmt::Write as _;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, anyhow, bail};
use clap::Args;
use ltc_core::{Env, VecEnv, rng_for};
use ltc_envs::EnvConfig;
use ltc_envs::catch::{
    CONTROL_DT, CatchConfig, FORCE_UNIT, HandPose, Owner, SceneOutline, TORQUE_UNIT, Task,
    TaskParams, action_layout, build_catch_env, euler_xyz, layout, scene_outline,
};
use plotters::prelude::*;
use plotters::style::{FontStyle, register_font};
use rand::RngExt;
use serde_json::json;

/// The `[env]` section of an experiment file (read and validated like `ltc-bench validate`; a file with only an
/// `[env]` table is fine), with `objects.dir` resolved against the file's folder.
pub fn load_env_config(path: &Path) -> Result<EnvConfig> {
    let mut cfg = crate::config::load(path, &[])?.env;
    cfg.objects
        .resolve_relative_to(path.parent().unwrap_or_else(|| Path::new(".")));
    cfg.validate().with_context(|| path.display().to_string())?;
    Ok(cfg)
}

fn parse_task(id: &str) -> Result<Task> {
    Task::from_id(id)
        .ok_or_else(|| anyhow!("unknown task `{id}`; allowed: {}", Task::allowed_ids()))
}

/// `ltc-bench describe <TASK> [--config FILE]`.
#[derive(Args, Debug, Clone)]
pub struct DescribeArgs {
    /// Task id (`overarm`, `overarm2abreast`, `under2overarm`, `abreast`, `underarm`, `overarmout45`, `abreastin45`,
    /// `overarmrightleft45`).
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
        "control 60 Hz, {} physics step(s) of {:.5} s, episode {} steps",
        cfg.physics.substeps,
        CONTROL_DT / cfg.physics.substeps as f32,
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
    /// Task id.
    #[arg(long)]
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
    /// Physics steps per control step (default: the config's, 2).
    #[arg(long)]
    pub substeps: Option<usize>,
    /// Experiment config for `[env.catch]`, `[env.hand]`, `[env.objects]` (default: built-in defaults).
    #[arg(long)]
    pub config: Option<PathBuf>,
    /// Seed of the envs and of the random actions.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
}

/// Steps `envs` envs with uniform random actions for `seconds` and prints one JSON line with `env_steps_per_s`.
pub fn run_bench_env(args: &BenchEnvArgs) -> Result<()> {
    let task = parse_task(&args.task)?;
    if args.envs == 0 || args.threads == 0 || args.seconds.is_nan() || args.seconds <= 0.0 {
        bail!("--envs, --threads and --seconds must be positive");
    }
    let mut cfg = match &args.config {
        Some(p) => load_env_config(p)?,
        None => EnvConfig::default(),
    };
    cfg.id = task.id().to_string();
    if let Some(s) = args.substeps {
        cfg.catch.physics.substeps = s;
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(args.threads)
        .build()?;
    let t0 = Instant::now();
    let envs = (0..args.envs)
        .map(|i| cfg.build(i, args.envs))
        .collect::<Result<Vec<_>, _>>()?;
    let mut venv = VecEnv::new(envs, args.threads > 1)?;
    venv.reset(args.seed);
    let build_s = t0.elapsed().as_secs_f64();
    let mut rng = rng_for(args.seed, "bench-actions", 0);
    let mut actions = vec![0.0f32; args.envs * venv.spec().act_dim];
    let (mut steps, mut episodes) = (0u64, 0usize);
    let t1 = Instant::now();
    pool.install(|| -> Result<()> {
        while t1.elapsed().as_secs_f64() < args.seconds {
            actions
                .iter_mut()
                .for_each(|a| *a = rng.random_range(-1.0..1.0));
            episodes += venv.step(&actions)?.episodes.len();
            steps += args.envs as u64;
        }
        Ok(())
    })?;
    let secs = t1.elapsed().as_secs_f64();
    let line = json!({
        "bench": "env", "task": task.id(), "envs": args.envs, "threads": args.threads,
        "substeps": cfg.catch.physics.substeps, "seconds": secs, "env_steps": steps, "episodes": episodes,
        "env_steps_per_s": steps as f64 / secs, "build_s": build_s,
        "profile": if cfg!(debug_assertions) { "debug" } else { "release" },
    });
    writeln!(std::io::stdout().lock(), "{line}")?;
    Ok(())
}

/// `ltc-bench render <CONFIG> --out DIR`.
#[derive(Args, Debug, Clone)]
pub struct RenderArgs {
    /// Experiment config (its `[env]` table). With a catch task as `env.id` only that task is drawn, otherwise all
    /// eight.
    pub config: PathBuf,
    /// Output folder for `<task>_<view>.png`.
    #[arg(long)]
    pub out: PathBuf,
    /// Draw all eight tasks whatever `env.id` is.
    #[arg(long)]
    pub all_tasks: bool,
    /// Image width and height in pixels.
    #[arg(long, default_value_t = 900)]
    pub size: u32,
}

/// A point for formatting.
struct V3 {
    x: f32,
    y: f32,
    z: f32,
}

/// An orthographic view: the world axes mapped to image right and image up, and the direction towards the viewer.
#[derive(Clone, Copy)]
struct View {
    name: &'static str,
    right: [f32; 3],
    up: [f32; 3],
    toward_viewer: [f32; 3],
}

const VIEWS: [View; 3] = [
    View {
        name: "side",
        right: [0.0, -1.0, 0.0],
        up: [0.0, 0.0, 1.0],
        toward_viewer: [1.0, 0.0, 0.0],
    },
    View {
        name: "front",
        right: [1.0, 0.0, 0.0],
        up: [0.0, 0.0, 1.0],
        toward_viewer: [0.0, -1.0, 0.0],
    },
    View {
        name: "top",
        right: [1.0, 0.0, 0.0],
        up: [0.0, 1.0, 0.0],
        toward_viewer: [0.0, 0.0, 1.0],
    },
];

fn dot(a: [f32; 3], b: [f32; 3]) -> f32 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

impl View {
    fn project(&self, p: [f32; 3]) -> (f32, f32) {
        (dot(p, self.right), dot(p, self.up))
    }
}

/// One projected shape: its outline in world units of the view plane, its depth and colour.
struct Patch {
    outline: Vec<(f32, f32)>,
    depth: f32,
    colour: RGBColor,
}

/// 2-D convex hull (monotone chain), counter-clockwise.
fn hull(mut p: Vec<(f32, f32)>) -> Vec<(f32, f32)> {
    p.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    p.dedup();
    if p.len() < 3 {
        return p;
    }
    let cross = |o: (f32, f32), a: (f32, f32), b: (f32, f32)| {
        (a.0 - o.0) * (b.1 - o.1) - (a.1 - o.1) * (b.0 - o.0)
    };
    let mut h: Vec<(f32, f32)> = Vec::with_capacity(2 * p.len());
    for pass in 0..2 {
        let start = h.len();
        let pts: Vec<(f32, f32)> = if pass == 0 {
            p.clone()
        } else {
            p.iter().rev().copied().collect()
        };
        for q in pts {
            while h.len() >= start + 2 && cross(h[h.len() - 2], h[h.len() - 1], q) <= 0.0 {
                h.pop();
            }
            h.push(q);
        }
        h.pop();
    }
    h
}

fn patches(scene: &SceneOutline, view: &View) -> Vec<Patch> {
    let mut out: Vec<Patch> = scene
        .pieces
        .iter()
        .map(|piece| {
            let colour = match piece.owner {
                Owner::Thrower => RGBColor(66, 110, 200),
                Owner::Catcher => RGBColor(230, 140, 40),
                Owner::Object => RGBColor(60, 170, 80),
            };
            let n = piece.points.len().max(1) as f32;
            let depth = piece
                .points
                .iter()
                .map(|&p| dot(p, view.toward_viewer))
                .sum::<f32>()
                / n;
            Patch {
                outline: hull(piece.points.iter().map(|&p| view.project(p)).collect()),
                depth,
                colour,
            }
        })
        .collect();
    out.sort_by(|a, b| a.depth.total_cmp(&b.depth));
    out
}

fn draw_view(scene: &SceneOutline, title: &str, view: &View, size: u32, path: &Path) -> Result<()> {
    let err = |e: DrawingAreaErrorKind<_>| anyhow!("{e}");
    let root = BitMapBackend::new(path, (size, size)).into_drawing_area();
    root.fill(&WHITE).map_err(err)?;
    let ps = patches(scene, view);
    let goal = view.project(scene.goal_pos);
    let pts = ps
        .iter()
        .flat_map(|p| p.outline.iter().copied())
        .chain([goal]);
    let (mut lo, mut hi) = ((f32::MAX, f32::MAX), (f32::MIN, f32::MIN));
    for (x, y) in pts {
        lo = (lo.0.min(x), lo.1.min(y));
        hi = (hi.0.max(x), hi.1.max(y));
    }
    let span = (hi.0 - lo.0).max(hi.1 - lo.1).max(0.1) * 1.15;
    let centre = (0.5 * (lo.0 + hi.0), 0.5 * (lo.1 + hi.1));
    let scale = size as f32 / span;
    let px = |(x, y): (f32, f32)| {
        (
            ((x - centre.0) * scale + size as f32 / 2.0) as i32,
            (size as f32 / 2.0 - (y - centre.1) * scale) as i32,
        )
    };
    if view.up == [0.0, 0.0, 1.0] {
        let y0 = px((0.0, 0.0)).1;
        root.draw(&PathElement::new(
            vec![(0, y0), (size as i32, y0)],
            BLACK.stroke_width(2),
        ))
        .map_err(err)?;
    }
    for p in &ps {
        let poly: Vec<(i32, i32)> = p.outline.iter().map(|&q| px(q)).collect();
        root.draw(&Polygon::new(poly.clone(), p.colour.mix(0.55).filled()))
            .map_err(err)?;
        let mut ring = poly.clone();
        ring.extend(poly.first().copied());
        root.draw(&PathElement::new(ring, p.colour.stroke_width(1)))
            .map_err(err)?;
    }
    let g = px(goal);
    root.draw(&Circle::new(g, 10, RED.stroke_width(2)))
        .map_err(err)?;
    for (axis, colour) in scene.goal_axes.iter().zip([RED, GREEN, BLUE]) {
        let tip = [0, 1, 2].map(|k| scene.goal_pos[k] + 0.05 * axis[k]);
        root.draw(&PathElement::new(
            vec![g, px(view.project(tip))],
            colour.stroke_width(2),
        ))
        .map_err(err)?;
    }
    let title = format!(
        "{title} - {} view - goal: red circle with its x/y/z axes (red/green/blue)",
        view.name
    );
    root.draw(&Text::new(
        title,
        (10, 10),
        ("sans-serif", 18).into_font().color(&BLACK),
    ))
    .map_err(err)?;
    let legend = "blue: thrower (hand 0), orange: catcher (hand 1), green: object; 1 m = "
        .to_string()
        + &format!("{scale:.0} px");
    root.draw(&Text::new(
        legend,
        (10, size as i32 - 26),
        ("sans-serif", 16).into_font().color(&BLACK),
    ))
    .map_err(err)?;
    root.present().map_err(err)?;
    Ok(())
}

/// Draws the initial scene of the config's task (or of every task) from three orthographic viewpoints (side:
/// looking along −x, front: along +y, top: down −z) into `<out>/<task>_<view>.png`.
pub fn run_render(args: &RenderArgs) -> Result<()> {
    register_font(
        "sans-serif",
        FontStyle::Normal,
        epaint_default_fonts::UBUNTU_LIGHT,
    )
    .map_err(|_| anyhow!("the embedded Ubuntu Light font failed to load"))?;
    let cfg = load_env_config(&args.config)?;
    let tasks: Vec<Task> = match Task::from_id(&cfg.id) {
        Some(t) if !args.all_tasks => vec![t],
        _ => Task::ALL.to_vec(),
    };
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let mut out = std::io::stdout().lock();
    for task in tasks {
        let catch = CatchConfig {
            task,
            ..cfg.catch.clone()
        };
        let mut env = build_catch_env(&catch, &cfg.hand, &cfg.objects, 0, 1)?;
        let mut obs = vec![0.0; env.spec().obs_dim];
        env.reset(Some(0), &mut obs);
        let scene = scene_outline(&env);
        let title = format!("{} (object {})", task.id(), env.object().name);
        for view in &VIEWS {
            let path = args.out.join(format!("{}_{}.png", task.id(), view.name));
            let tmp = args.out.join(format!(
                ".{}_{}.{}.png",
                task.id(),
                view.name,
                std::process::id()
            ));
            draw_view(&scene, &title, view, args.size, &tmp)
                .with_context(|| format!("drawing {}", tmp.display()))?;
            std::fs::rename(&tmp, &path)
                .with_context(|| format!("renaming to {}", path.display()))?;
            writeln!(out, "{}", path.display())?;
        }
    }
    Ok(())
}
