//! `ltc-bench render <CONFIG> --out DIR`: orthographic pictures of each throw-catch task's initial scene (hands
//! as their collision shapes, the object, the goal marker), and optionally an animated GIF of a short episode with
//! random actions — or, with `--policy <RUN_DIR>`, with a trained run's deterministic policy — so a person can check
//! poses and motion by eye.

use std::io::Write;
use std::path::{Path, PathBuf};

use anyhow::{Context, Result, anyhow};
use clap::Args;
use ltc_core::{ActMode, Agent, Env, rng_for};
use ltc_envs::catch::{CatchConfig, Owner, SceneOutline, Task, build_catch_env, scene_outline};
use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::{FontStyle, register_font};
use rand::RngExt;

use crate::cmd_catch::load_env_config;
use crate::config::InputError;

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
    /// Also write `<task>_episode.gif`: this many control steps (or until the episode ends) of uniformly random
    /// actions from the side view, seed 0. 0 writes no GIF.
    #[arg(long, default_value_t = 0)]
    pub gif_steps: usize,
    /// Drive the GIF's episode with this finished run's deterministic policy (its `policy/` folder) instead of
    /// random actions. CONFIG must be the run's task: for example `<RUN_DIR>/config.resolved.toml`.
    #[arg(long, value_name = "RUN_DIR", conflicts_with = "all_tasks")]
    pub policy: Option<PathBuf>,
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

/// Where the view plane lands in the image: the centre in world units and pixels per metre.
#[derive(Clone, Copy)]
struct Frame {
    centre: (f32, f32),
    scale: f32,
    size: u32,
}

impl Frame {
    /// The frame that shows every piece and goal of `scenes`, with a margin.
    fn fit<'a>(scenes: impl IntoIterator<Item = &'a SceneOutline>, view: &View, size: u32) -> Self {
        let (mut lo, mut hi) = ((f32::MAX, f32::MAX), (f32::MIN, f32::MIN));
        for scene in scenes {
            let goal = view.project(scene.goal_pos);
            let pts = scene.pieces.iter().flat_map(|p| p.points.iter());
            for (x, y) in pts.map(|&p| view.project(p)).chain([goal]) {
                lo = (lo.0.min(x), lo.1.min(y));
                hi = (hi.0.max(x), hi.1.max(y));
            }
        }
        let span = (hi.0 - lo.0).max(hi.1 - lo.1).max(0.1) * 1.15;
        Self {
            centre: (0.5 * (lo.0 + hi.0), 0.5 * (lo.1 + hi.1)),
            scale: size as f32 / span,
            size,
        }
    }

    fn px(&self, (x, y): (f32, f32)) -> (i32, i32) {
        let half = self.size as f32 / 2.0;
        (
            ((x - self.centre.0) * self.scale + half) as i32,
            (half - (y - self.centre.1) * self.scale) as i32,
        )
    }
}

/// Draws one picture of `scene` onto `root` (not yet presented).
fn draw_scene<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    scene: &SceneOutline,
    title: &str,
    view: &View,
    frame: &Frame,
) -> Result<()> {
    let err = |e: DrawingAreaErrorKind<DB::ErrorType>| anyhow!("{e}");
    root.fill(&WHITE).map_err(err)?;
    let ps = patches(scene, view);
    let goal = view.project(scene.goal_pos);
    let (size, scale) = (frame.size, frame.scale);
    let px = |p: (f32, f32)| frame.px(p);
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
    // The object's reference point (`env.objects.origin`): the point the reward measures from the goal.
    root.draw(&Circle::new(
        px(view.project(scene.object_pos)),
        4,
        BLACK.filled(),
    ))
    .map_err(err)?;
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
    let legend =
        "blue: thrower (hand 0), orange: catcher (hand 1), green: object (black dot: its reference point); 1 m = "
            .to_string()
        + &format!("{scale:.0} px");
    root.draw(&Text::new(
        legend,
        (10, size as i32 - 26),
        ("sans-serif", 16).into_font().color(&BLACK),
    ))
    .map_err(err)?;
    Ok(())
}

/// One PNG of `scene`.
fn draw_png(scene: &SceneOutline, title: &str, view: &View, size: u32, path: &Path) -> Result<()> {
    let root = BitMapBackend::new(path, (size, size)).into_drawing_area();
    draw_scene(&root, scene, title, view, &Frame::fit([scene], view, size))?;
    root.present().map_err(|e| anyhow!("{e}"))
}

/// The scenes of one episode from the env's seed-0 reset, with `policy`'s deterministic actions or uniformly random
/// ones: the initial scene, then one per control step until the episode ends or `steps` are done.
fn episode_scenes(
    env: &mut ltc_envs::catch::CatchEnv,
    steps: usize,
    mut policy: Option<&mut Box<dyn Agent>>,
) -> Result<Vec<SceneOutline>> {
    let spec = env.spec().clone();
    let mut obs = vec![0.0; spec.obs_dim];
    env.reset(Some(0), &mut obs).context("resetting the env")?;
    let mut rng = rng_for(0, "render", 0);
    let mut scenes = vec![scene_outline(env)];
    let mut action = vec![0.0; spec.act_dim];
    for _ in 0..steps {
        match policy.as_mut() {
            Some(agent) => action = agent.act(&obs, ActMode::Deterministic)?,
            None => action
                .iter_mut()
                .for_each(|a| *a = rng.random_range(-1.0f32..=1.0)),
        }
        let out = env
            .step(&action, &mut obs)
            .with_context(|| format!("stepping the env (step {})", scenes.len()))?;
        scenes.push(scene_outline(env));
        if out.terminated || out.truncated {
            break;
        }
    }
    Ok(scenes)
}

/// The agent of `config` (a run's resolved config) for envs of `spec`, with the run's final policy loaded from
/// `dir/policy`.
fn load_policy(config: &Path, dir: &Path, spec: &ltc_core::EnvSpec) -> Result<Box<dyn Agent>> {
    let cfg = crate::config::load(config, &[])?;
    crate::cmd_eval::load_run_agent(dir, &cfg, spec, 1, 0)
}

/// The GIF palette: the 6 × 6 × 6 colour cube (levels 0, 51, …, 255).
fn cube_palette() -> Vec<u8> {
    (0..216u32)
        .flat_map(|i| [i / 36, (i / 6) % 6, i % 6].map(|l| (l * 51) as u8))
        .collect()
}

/// The nearest colour of [`cube_palette`] to an RGB pixel.
fn cube_index(p: &[u8]) -> u8 {
    let l = |c: u8| (u16::from(c) + 25) / 51;
    (l(p[0]) * 36 + l(p[1]) * 6 + l(p[2])) as u8
}

/// An animated GIF of `scenes` from `view`, one frame per control step, all in one fixed frame. Frames are drawn
/// into an RGB buffer and mapped onto a fixed colour cube (an adaptive quantiser drops the few orange and green
/// pixels of a mostly white picture).
fn draw_gif(
    scenes: &[SceneOutline],
    title: &str,
    view: &View,
    size: u32,
    path: &Path,
) -> Result<()> {
    let side = u16::try_from(size).map_err(|_| anyhow!("--size {size} is too large for a GIF"))?;
    let frame = Frame::fit(scenes, view, size);
    let file = std::fs::File::create(path)?;
    let mut enc = gif::Encoder::new(std::io::BufWriter::new(file), side, side, &cube_palette())?;
    enc.set_repeat(gif::Repeat::Infinite)?;
    let mut rgb = vec![0u8; 3 * size as usize * size as usize];
    for (k, scene) in scenes.iter().enumerate() {
        {
            let root = BitMapBackend::with_buffer(&mut rgb, (size, size)).into_drawing_area();
            draw_scene(&root, scene, &format!("{title}, step {k}"), view, &frame)?;
            root.present().map_err(|e| anyhow!("{e}"))?;
        }
        let pixels: Vec<u8> = rgb.chunks_exact(3).map(cube_index).collect();
        let mut f = gif::Frame::from_indexed_pixels(side, side, pixels, None);
        // In 1/100 s: 50 frames/s, close to the 60 Hz control rate.
        f.delay = 2;
        enc.write_frame(&f)?;
    }
    Ok(())
}

/// Draws the initial scene of the config's task (or of every task) from three orthographic viewpoints (side:
/// looking along −x, front: along +y, top: down −z) into `<out>/<task>_<view>.png`, and with `--gif-steps` a
/// random-action episode into `<out>/<task>_episode.gif`.
pub fn run_render(args: &RenderArgs) -> Result<()> {
    register_font(
        "sans-serif",
        FontStyle::Normal,
        epaint_default_fonts::UBUNTU_LIGHT,
    )
    .map_err(|_| anyhow!("the embedded Ubuntu Light font failed to load"))?;
    let cfg = load_env_config(&args.config)?;
    if args.policy.is_some() && args.gif_steps == 0 {
        return Err(InputError::new(
            "--policy",
            "drives the GIF's episode: give --gif-steps N too",
        )
        .into());
    }
    let mut policy: Option<Box<dyn Agent>> = None;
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
        let mut env = build_catch_env(&catch, &cfg.hand, &cfg.objects, 0, 0, 1)?;
        let mut obs = vec![0.0; env.spec().obs_dim];
        env.reset(Some(0), &mut obs)
            .with_context(|| format!("resetting {}", task.id()))?;
        let scene = scene_outline(&env);
        let title = format!("{} (object {})", task.id(), env.object().name);
        for view in &VIEWS {
            let path = args.out.join(format!("{}_{}.png", task.id(), view.name));
            ltc_core::write_atomic_with(&path, |tmp| {
                draw_png(&scene, &title, view, args.size, tmp)
            })
            .with_context(|| format!("drawing {}", path.display()))?;
            writeln!(out, "{}", path.display())?;
        }
        if let Some(dir) = &args.policy {
            policy = Some(load_policy(&args.config, dir, env.spec())?);
        }
        if args.gif_steps > 0 {
            let scenes = episode_scenes(&mut env, args.gif_steps, policy.as_mut())
                .with_context(|| format!("{}: the GIF's episode", task.id()))?;
            let path = args.out.join(format!("{}_episode.gif", task.id()));
            ltc_core::write_atomic_with(&path, |tmp| {
                draw_gif(&scenes, &title, &VIEWS[0], args.size, tmp)
            })
            .with_context(|| format!("drawing {}", path.display()))?;
            writeln!(out, "{}", path.display())?;
        }
    }
    Ok(())
}
