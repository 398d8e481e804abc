//! `ltc-bench replay`: a tiny PPO run on underarm replayed as a shaded GIF (and OBJ frames), and bad input exiting
//! with 2.

mod common;

use std::path::{Path, PathBuf};

use common::{SMALL_CATCH, run, run_with_flags, text, tmp};

const SMALL: &[&str] = &[
    "--set",
    "train.total_env_steps=288",
    "--set",
    "algo.ppo.actor_hidden=[32, 32]",
    "--set",
    "algo.ppo.critic_hidden=[32, 32]",
];

/// Trains the tiny run; its `seed_0` folder.
fn tiny_run(out: &Path) -> PathBuf {
    let flags = [SMALL_CATCH, SMALL].concat();
    let o = run_with_flags("configs/catch_underarm_ppo.toml", out, &flags);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let dir = out.join("catch_underarm_ppo").join("seed_0");
    assert!(dir.join("policy").is_dir(), "{}", dir.display());
    dir
}

/// The frames of a GIF as RGB pixels.
fn gif_frames(path: &Path) -> Vec<Vec<[u8; 3]>> {
    let mut opts = gif::DecodeOptions::new();
    opts.set_color_output(gif::ColorOutput::RGBA);
    let mut dec = opts
        .read_info(std::fs::File::open(path).expect("gif"))
        .expect("a GIF");
    let mut frames = Vec::new();
    while let Some(f) = dec.read_next_frame().expect("a frame") {
        frames.push(
            f.buffer
                .chunks_exact(4)
                .map(|p| [p[0], p[1], p[2]])
                .collect(),
        );
    }
    frames
}

#[test]
fn a_trained_run_replays_as_a_shaded_gif_and_bad_input_exits_2() {
    let base = tmp("replay");
    let dir = tiny_run(&base.join("runs"));
    let run_dir = dir.to_str().expect("path");
    let gif = base.join("x.gif");
    let objs = base.join("frames");
    let o = run(&[
        "replay",
        run_dir,
        "--out",
        gif.to_str().expect("path"),
        "--max-steps",
        "5",
        "--size",
        "160",
        "--frames-dir",
        objs.to_str().expect("path"),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let frames = gif_frames(&gif);
    // The scene after the reset and after each of the 5 steps.
    assert_eq!(frames.len(), 6);
    for f in &frames {
        assert_eq!(f.len(), 160 * 160);
        let first = f[0];
        assert!(f.iter().any(|&p| p != first), "a one-colour frame");
        // Both hands are drawn: shades of the thrower's blue and of the catcher's orange.
        let blue = f
            .iter()
            .filter(|p| i32::from(p[2]) > i32::from(p[0]) + 50)
            .count();
        let orange = f
            .iter()
            .filter(|p| i32::from(p[0]) > i32::from(p[2]) + 80 && p[1] > p[2])
            .count();
        assert!(
            blue > 50 && orange > 50,
            "blue {blue} px, orange {orange} px"
        );
    }
    assert!(objs.join("replay.mtl").is_file());
    assert!(objs.join("frame_0005.obj").is_file() && !objs.join("frame_0006.obj").exists());
    let obj = std::fs::read_to_string(objs.join("frame_0000.obj")).expect("obj");
    assert!(
        obj.contains("usemtl thrower")
            && obj.contains("usemtl catcher")
            && obj.contains("usemtl object")
    );

    for (flags, named) in [
        (vec!["--object", "no-such-object"], "--object"),
        (vec!["--task", "juggling"], "--task"),
        (vec!["--size", "10"], "--size"),
    ] {
        let mut args = vec!["replay", run_dir, "--out", gif.to_str().expect("path")];
        args.extend(flags);
        let o = run(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", text(&o));
        assert!(text(&o).contains(named), "{args:?}: {}", text(&o));
    }
    // The unknown object's message lists the allowed ones.
    let o = run(&[
        "replay",
        run_dir,
        "--out",
        gif.to_str().expect("path"),
        "--object",
        "nope",
    ]);
    assert!(text(&o).contains("allowed:"), "{}", text(&o));
    // A run folder without a policy is bad input too.
    let bare = base.join("bare");
    std::fs::create_dir_all(&bare).expect("mkdir");
    std::fs::copy(
        dir.join("config.resolved.toml"),
        bare.join("config.resolved.toml"),
    )
    .expect("copy");
    let o = run(&[
        "replay",
        bare.to_str().expect("path"),
        "--out",
        gif.to_str().expect("path"),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("policy"), "{}", text(&o));
}
