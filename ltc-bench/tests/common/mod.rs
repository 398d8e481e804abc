//! Helpers shared by the command-line tests: the binary, temporary folders, outputs, metrics without wall clock.
#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The `ltc-bench` binary, run from the workspace root with warnings-only logs.
pub fn bin() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_ltc-bench"));
    c.current_dir(workspace());
    c.env("RUST_LOG", "warn");
    c
}

/// The workspace root.
pub fn workspace() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// A fresh temporary folder name for this process (removed if present, not created).
pub fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("ltc-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// Runs `ltc-bench ARGS`.
pub fn run(args: &[&str]) -> Output {
    bin().args(args).output().expect("run ltc-bench")
}

/// `ltc-bench run CONFIG --out OUT [--set S]...`.
pub fn run_config(config: &str, out: &Path, sets: &[&str]) -> Output {
    let flags: Vec<&str> = sets.iter().flat_map(|s| ["--set", s]).collect();
    run_with_flags(config, out, &flags)
}

/// `ltc-bench run CONFIG --out OUT FLAGS...`.
pub fn run_with_flags(config: &str, out: &Path, flags: &[&str]) -> Output {
    let mut args = vec!["run", config, "--out", out.to_str().expect("path")];
    args.extend_from_slice(flags);
    run(&args)
}

/// Stdout and stderr together.
pub fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// A metrics CSV as rows of strings (header first), without the wall-clock columns.
pub fn metrics_without_wall_clock(path: &Path) -> Vec<Vec<String>> {
    let mut rd = csv::Reader::from_path(path).expect("metrics.csv");
    let h: Vec<String> = rd
        .headers()
        .expect("header")
        .iter()
        .map(str::to_owned)
        .collect();
    let keep: Vec<usize> = (0..h.len())
        .filter(|&i| h[i] != "wall_s" && h[i] != "env_steps_per_s")
        .collect();
    let mut rows = vec![keep.iter().map(|&i| h[i].clone()).collect()];
    for r in rd.records() {
        let r = r.expect("row");
        rows.push(keep.iter().map(|&i| r[i].to_owned()).collect());
    }
    rows
}

/// `--set` flags that shrink a catch run to seconds: 9 envs (one per training object), 9 evaluation episodes, no
/// periodic evaluation or checkpoint, a row every 72 steps, no `[protocol]` evaluation.
pub const SMALL_CATCH: &[&str] = &[
    "--set",
    "train.num_envs=9",
    "--set",
    "eval.num_envs=9",
    "--set",
    "eval.episodes=9",
    "--set",
    "train.eval_every_steps=0",
    "--set",
    "train.checkpoint_every_steps=0",
    "--set",
    "train.log_every_steps=72",
    "--set",
    "protocol.enabled=false",
];

/// `--set`s that make a catch run of `configs/catch_underarm_ppo.toml` take seconds: 9 envs, 576 env steps, small
/// networks, one protocol episode per object on the test split.
pub const SMALL_PROTOCOL: &[&str] = &[
    "train.num_envs=9",
    "eval.num_envs=9",
    "eval.episodes=9",
    "train.total_env_steps=576",
    "train.eval_every_steps=0",
    "train.checkpoint_every_steps=0",
    "train.log_every_steps=72",
    "algo.ppo.actor_hidden=[32, 32]",
    "algo.ppo.critic_hidden=[32, 32]",
    "protocol.episodes_per_object=1",
    "protocol.splits=[\"test\"]",
];
