//! `ltc-bench replay <RUN_DIR> --out FILE.gif`: one deterministic episode of a finished catch run's policy as a
//! shaded perspective animation (the hands' links, the object, the goal marker, a chequered floor), drawn by a
//! small software rasteriser; with `--frames-dir` also as one Wavefront OBJ per frame for stepping through in a
//! 3-D viewer.
//!
//! - [`hull`]: the 3-D convex hull that turns each convex outline piece into a surface.
//! - [`mesh`]: scenes as coloured parts, the floor, the goal marker.
//! - [`camera`], [`raster`], [`draw`]: perspective camera, z-buffered triangles with Lambert shading, a frame.
//! - [`gif_out`], [`obj`]: the outputs.
//! - [`episode`]: the run's config and policy, and the recorded episode.

mod camera;
mod draw;
mod episode;
mod gif_out;
mod hull;
mod mesh;
mod obj;
mod raster;

use std::io::Write;
use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Args;
use ltc_core::Env;

use crate::cmd_eval::SplitArg;
use crate::config::InputError;
use camera::Camera;
use mesh::{Mesher, Part};

/// `ltc-bench replay <RUN_DIR> --out FILE.gif`.
#[derive(Args, Debug, Clone)]
pub struct ReplayArgs {
    /// A finished catch run's folder (holding `config.resolved.toml` and `policy/`).
    pub run_dir: PathBuf,
    /// Replay on this task instead of the run's (`ltc-bench list` shows the catch task ids).
    #[arg(long)]
    pub task: Option<String>,
    /// Replay with this object (default: the first object of the split).
    #[arg(long)]
    pub object: Option<String>,
    /// The object split to pick from (default: the run's `env.objects.split`).
    #[arg(long, value_enum)]
    pub split: Option<SplitArg>,
    /// The GIF to write (`.gif`; its folder is made if absent).
    #[arg(long)]
    pub out: PathBuf,
    /// Image width and height in pixels (64 to 2048).
    #[arg(long, default_value_t = 480)]
    pub size: u32,
    /// Stop after this many control steps (default: when the episode ends).
    #[arg(long)]
    pub max_steps: Option<usize>,
    /// Seed of the episode's reset (and of the agent).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// GIF frames per second (1 to 100; one frame per control step, and the control rate is 60 Hz, so 50 plays at
    /// about real time — GIF delays are whole hundredths of a second).
    #[arg(long, default_value_t = 50)]
    pub fps: u32,
    /// Also write the episode as `frame_0000.obj`, … and `replay.mtl` into this folder (open it with
    /// `f3d --up=+Z DIR` and step with the arrow keys).
    #[arg(long, value_name = "DIR")]
    pub frames_dir: Option<PathBuf>,
}

/// The replay a finished run writes with `protocol.replay`: `<run>/replay.gif` (480 px, 50 fps, the whole
/// episode, reset seed `seed`, the run's task and the first object of its split).
pub fn write_run_gif(run: &std::path::Path, seed: u64) -> Result<PathBuf> {
    let out = run.join(RUN_GIF);
    let args = ReplayArgs {
        run_dir: run.to_path_buf(),
        task: None,
        object: None,
        split: None,
        out: out.clone(),
        size: 480,
        max_steps: None,
        seed,
        fps: 50,
        frames_dir: None,
    };
    run_replay(&args)?;
    Ok(out)
}

/// The file [`write_run_gif`] writes in a run folder.
pub const RUN_GIF: &str = "replay.gif";

fn check_args(args: &ReplayArgs) -> Result<(), InputError> {
    if args.out.extension().and_then(|e| e.to_str()) != Some("gif") || args.out.is_dir() {
        return Err(InputError::new(
            "--out",
            format!("`{}` is not a .gif file path", args.out.display()),
        ));
    }
    if !(64..=2048).contains(&args.size) {
        return Err(InputError::new(
            "--size",
            format!("{} is not in 64..=2048", args.size),
        ));
    }
    if !(1..=100).contains(&args.fps) {
        return Err(InputError::new(
            "--fps",
            format!("{} is not in 1..=100", args.fps),
        ));
    }
    if args.max_steps == Some(0) {
        return Err(InputError::new("--max-steps", "must be at least 1"));
    }
    Ok(())
}

/// `ltc-bench replay`: records the episode, fits one camera to all of it, writes the GIF (and the OBJ frames) and
/// prints the written paths.
pub fn run_replay(args: &ReplayArgs) -> Result<()> {
    check_args(args)?;
    let setup = episode::setup(
        &args.run_dir,
        args.task.as_deref(),
        args.split,
        args.object.as_deref(),
    )?;
    let mut env = episode::build_env(&setup, args.seed)?;
    let mut agent = episode::load_agent(&args.run_dir, &setup.cfg, env.spec(), args.seed)?;
    let moments = episode::record(&mut env, agent.as_mut(), args.seed, args.max_steps)?;
    let mut mesher = Mesher::default();
    let scenes: Vec<Vec<Part>> = moments.iter().map(|m| mesher.parts(&m.scene)).collect();
    if mesher.flat_pieces > 0 {
        tracing::warn!(
            "{} flat collider pieces have no surface and are not drawn",
            mesher.flat_pieces
        );
    }
    let (lo, hi) = mesh::bounds(scenes.iter().flatten());
    let floor = mesh::floor(lo.map(|c| c - 0.1), hi.map(|c| c + 0.1));
    // Fitted to every point of the episode and its shadow: the floor may run out of the picture.
    let points: Vec<[f32; 3]> = scenes
        .iter()
        .flatten()
        .flat_map(|p| &p.points)
        .flat_map(|&[x, y, z]| [[x, y, z], [x, y, 0.0]])
        .collect();
    let side = args.size * draw::SUPERSAMPLE as u32;
    let inset = draw::caption_inset(args.size);
    let cam = Camera::fit(&points, draw::VIEW_FROM, draw::FOV_DEG, (side, side), inset);
    let title = format!(
        "{} - object {} - seed {}",
        setup.task.id(),
        setup.object,
        args.seed
    );
    let last = moments.last().map_or(0, |m| m.step);
    let footer =
        "blue: thrower, orange: catcher, green: object, red ball + axes: goal; floor tiles 10 cm";
    let frames = moments.iter().zip(&scenes).map(|(m, parts)| {
        let all: Vec<&Part> = parts.iter().chain(&floor).collect();
        let mut rgb = draw::render(&all, &cam, args.size);
        let flag = if m.success == Some(true) {
            " - success"
        } else {
            ""
        };
        let lines = [
            title.clone(),
            format!("step {}/{last}, return {:.2}{flag}", m.step, m.ret),
        ];
        draw::caption(&mut rgb, args.size, &lines, footer)?;
        Ok(rgb)
    });
    let delay = (100 / args.fps) as u16;
    ltc_core::write_atomic_with(&args.out, |tmp| {
        gif_out::write_gif(tmp, args.size, delay, frames)
    })
    .with_context(|| format!("writing {}", args.out.display()))?;
    let mut out = std::io::stdout().lock();
    writeln!(out, "{}", args.out.display())?;
    if let Some(dir) = &args.frames_dir {
        let frames = moments.iter().zip(&scenes).map(|(m, parts)| {
            let all: Vec<&Part> = parts.iter().chain(&floor).collect();
            (
                all,
                format!("{title}, step {}, return {:.3}", m.step, m.ret),
            )
        });
        let n = obj::write_frames(dir, frames)?;
        writeln!(out, "{} ({n} OBJ frames)", dir.display())?;
    }
    Ok(())
}
