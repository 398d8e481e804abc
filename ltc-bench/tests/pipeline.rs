//! The experiment pipeline end to end: grids (`--cell`, `--jobs`, `--list-cells`), the accumulated summary, the
//! report, the Slurm script, refusing to resume under a changed config, and a run killed with SIGKILL and resumed
//! ending identical to an uninterrupted one.

mod common;

use std::path::Path;
use std::process::Stdio;
use std::time::{Duration, Instant};

use common::{bin, metrics_without_wall_clock, run, run_config, run_with_flags, text, tmp};

/// A two-variant, two-seed grid over `configs/smoke.toml` (Pendulum, seconds per cell).
fn write_grid(dir: &Path) -> String {
    std::fs::create_dir_all(dir).expect("mkdir");
    let smoke = common::workspace().join("configs/smoke.toml");
    let g = dir.join("grid.toml");
    std::fs::write(
        &g,
        format!(
            "[grid]\nname = \"tiny\"\ntasks = [\"pendulum\"]\nseeds = [0, 1]\nscale = \"quick\"\n\
             [grid.scales]\nquick = [\"train.total_env_steps=1024\"]\n\
             [[grid.variants]]\nname = \"ppo\"\nconfig = {smoke:?}\n\
             [[grid.variants]]\nname = \"ppo_clip01\"\nconfig = {smoke:?}\nset = [\"algo.ppo.clip_eps=0.1\"]\n"
        ),
    )
    .expect("write grid");
    g.to_str().expect("path").to_owned()
}

#[test]
fn a_grid_runs_by_cell_and_by_jobs_and_its_summary_accumulates() {
    let dir = tmp("grid");
    let g = write_grid(&dir);
    let out = dir.join("out");
    let o = run(&["validate", &g]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let o = run(&[
        "run",
        &g,
        "--list-cells",
        "--out",
        out.to_str().expect("path"),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let list = String::from_utf8_lossy(&o.stdout).into_owned();
    assert_eq!(list.lines().count(), 5, "header + 4 cells: {list}");
    assert!(list.contains("3\tpendulum\tppo_clip01\t1\t"), "{list}");
    let o = run(&[
        "run",
        &g,
        "--cell",
        "9",
        "--out",
        out.to_str().expect("path"),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("0..=3"), "{}", text(&o));
    let o = run(&[
        "run",
        &g,
        "--cell",
        "2",
        "--out",
        out.to_str().expect("path"),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let summary = out.join("tiny/summary.csv");
    let rows = |p: &Path| std::fs::read_to_string(p).expect("summary").lines().count() - 1;
    assert_eq!(rows(&summary), 1, "one cell so far");
    let resolved =
        std::fs::read_to_string(out.join("tiny/pendulum/ppo_clip01/seed_0/config.resolved.toml"))
            .expect("cell 2's run folder");
    assert!(
        resolved.contains("clip_eps = 0.1"),
        "the variant's set applied"
    );
    let o = run(&[
        "run",
        &g,
        "--jobs",
        "2",
        "--out",
        out.to_str().expect("path"),
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert_eq!(rows(&summary), 4, "every cell, the earlier one included");
    for f in [
        "learning_curves.png",
        "learning_curves_wall.png",
        "success.png",
        "report.md",
        "logs/cell_0.log",
    ] {
        assert!(out.join("tiny").join(f).is_file(), "{f}");
    }
    let o = run(&["report", out.join("tiny").to_str().expect("path")]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert!(text(&o).contains("| pendulum | ppo | 2 |"), "{}", text(&o));
}

#[test]
fn slurm_writes_one_array_task_per_cell() {
    let dir = tmp("slurm");
    let g = write_grid(&dir);
    let out = dir.join("out");
    let o = run(&[
        "slurm",
        &g,
        "--out",
        out.to_str().expect("path"),
        "--time",
        "00:10:00",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let script = std::fs::read_to_string(out.join("tiny/slurm.sh")).expect("script");
    assert!(script.starts_with("#!/bin/bash\n"), "{script}");
    for line in [
        "#SBATCH --array=0-3\n",
        "#SBATCH --cpus-per-task=1\n",
        "#SBATCH --time=00:10:00\n",
        "#SBATCH --requeue\n",
    ] {
        assert!(script.contains(line), "{line}: {script}");
    }
    assert!(
        script.contains("--cell \"$SLURM_ARRAY_TASK_ID\""),
        "{script}"
    );
    let o = run(&[
        "slurm",
        "configs/smoke.toml",
        "--out",
        out.to_str().expect("path"),
    ]);
    assert_eq!(o.status.code(), Some(2), "not a grid: {}", text(&o));
}

#[test]
fn resuming_under_a_changed_config_is_refused_naming_the_keys() {
    let out = tmp("changed");
    let o = run_config("configs/smoke.toml", &out, &["train.total_env_steps=1024"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let metrics = out.join("smoke/seed_0/metrics.csv");
    let before = std::fs::read(&metrics).expect("metrics");
    let o = run_config("configs/smoke.toml", &out, &["algo.ppo.clip_eps=0.1"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let msg = text(&o);
    assert!(
        msg.contains("algo.ppo.clip_eps") && msg.contains("train.total_env_steps: 1024 → 2048"),
        "{msg}"
    );
    assert_eq!(
        std::fs::read(&metrics).expect("metrics"),
        before,
        "nothing written"
    );
    let o = run_config("configs/smoke.toml", &out, &["train.threads=2"]);
    assert_eq!(
        o.status.code(),
        Some(2),
        "the budget still differs: {}",
        text(&o)
    );
    let o = run_with_flags("configs/smoke.toml", &out, &["--allow-budget-change"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
}

/// Runs the deterministic smoke config to the end, killing it with SIGKILL at `kills` moments after checkpoints
/// appear and starting the same command again each time; returns the metrics without wall-clock columns.
fn run_with_kills(out: &Path, kills: &[u64]) -> Vec<Vec<String>> {
    let args = [
        "run",
        "configs/smoke.toml",
        "--out",
        out.to_str().expect("path"),
        "--set",
        "experiment.deterministic=true",
        "--set",
        "train.total_env_steps=24576",
        "--set",
        "train.checkpoint_every_steps=2048",
        "--set",
        "train.eval_every_steps=4096",
        "--set",
        "train.log_every_steps=1024",
    ];
    let state = out.join("smoke/seed_0/checkpoint/runner.json");
    for &delay_ms in kills {
        let mut child = bin()
            .args(args)
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .expect("start");
        let t0 = Instant::now();
        let before = std::fs::metadata(&state).and_then(|m| m.modified()).ok();
        while std::fs::metadata(&state).and_then(|m| m.modified()).ok() == before {
            assert!(
                t0.elapsed() < Duration::from_secs(120),
                "no checkpoint appeared"
            );
            assert!(
                child.try_wait().expect("poll").is_none(),
                "finished before it was killed"
            );
            std::thread::sleep(Duration::from_millis(2));
        }
        std::thread::sleep(Duration::from_millis(delay_ms));
        assert!(
            child.try_wait().expect("poll").is_none(),
            "finished before it was killed"
        );
        child.kill().expect("SIGKILL");
        child.wait().expect("reap");
    }
    let o = run(&args);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    metrics_without_wall_clock(&out.join("smoke/seed_0/metrics.csv"))
}

#[test]
fn a_run_killed_with_sigkill_and_resumed_ends_identical_to_an_uninterrupted_one() {
    let whole = run_with_kills(&tmp("kill-none"), &[]);
    let killed = run_with_kills(&tmp("kill-three"), &[0, 7, 40]);
    let steps: Vec<&str> = whole[1..].iter().map(|r| r[0].as_str()).collect();
    assert!(
        steps.len() >= 20,
        "a row every 1024 steps and the final one: {steps:?}"
    );
    assert_eq!(
        killed, whole,
        "same rows, no duplicates, no gaps, same numbers"
    );
}

/// Rewrites the vector extensions in `dir`'s manifest, as if the checkpoint had been written on another CPU.
fn pretend_other_cpu(dir: &Path) {
    let p = dir.join("manifest.json");
    let mut m: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&p).expect("manifest")).expect("json");
    m["host"]["vector_extensions"] = serde_json::json!(["sse4.2", "avx512f"]);
    std::fs::write(&p, serde_json::to_vec(&m).expect("json")).expect("write manifest");
}

#[test]
fn resuming_on_another_cpu_is_refused_when_deterministic_and_warned_otherwise() {
    let out = tmp("other-cpu");
    let det = [
        "experiment.deterministic=true",
        "train.total_env_steps=1024",
    ];
    let o = run_config("configs/smoke.toml", &out, &det);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let dir = out.join("smoke/seed_0");
    pretend_other_cpu(&dir);
    let metrics = std::fs::read(dir.join("metrics.csv")).expect("metrics");
    let longer = [
        "--set",
        "experiment.deterministic=true",
        "--allow-budget-change",
    ];
    let o = run_with_flags("configs/smoke.toml", &out, &longer);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let msg = text(&o);
    assert!(
        msg.contains("host.vector_extensions") && msg.contains("avx512f"),
        "{msg}"
    );
    assert_eq!(
        std::fs::read(dir.join("metrics.csv")).expect("metrics"),
        metrics,
        "nothing written"
    );

    let out = tmp("other-cpu-warn");
    let o = run_config("configs/smoke.toml", &out, &["train.total_env_steps=1024"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    pretend_other_cpu(&out.join("smoke/seed_0"));
    let o = run_with_flags("configs/smoke.toml", &out, &["--allow-budget-change"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert!(text(&o).contains("not bit-identical"), "{}", text(&o));
}
