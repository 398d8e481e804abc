//! The command line end to end: validation exit codes, the smoke run's outputs, and same-seed determinism.

mod common;

use std::path::PathBuf;

use common::{metrics_without_wall_clock, run, run_config, run_with_flags, text, tmp, workspace};

#[test]
fn validate_accepts_shipped_configs_and_rejects_a_typo_with_exit_2() {
    for cfg in ["configs/pendulum_ppo.toml", "configs/smoke.toml"] {
        let o = run(&["validate", cfg]);
        assert_eq!(o.status.code(), Some(0), "{cfg}: {}", text(&o));
        assert_eq!(String::from_utf8_lossy(&o.stdout).trim(), "ok");
    }
    let dir = tmp("typo");
    std::fs::create_dir_all(&dir).expect("mkdir");
    let bad = dir.join("bad.toml");
    let smoke =
        std::fs::read_to_string(workspace().join("configs/smoke.toml")).expect("smoke.toml");
    std::fs::write(
        &bad,
        smoke.replace("[algo.ppo]\n", "[algo.ppo]\nclip_epss = 0.1\n"),
    )
    .expect("write");
    let o = run(&["validate", bad.to_str().expect("path")]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let msg = text(&o);
    assert!(
        msg.contains("bad.toml") && msg.contains("algo.ppo.clip_epss") && msg.contains("clip_eps"),
        "{msg}"
    );
    // A table the selected algorithm does not read is refused, not ignored.
    let o = run(&[
        "validate",
        "configs/smoke.toml",
        "--set",
        "algo.sac.batch_size=7",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let msg = text(&o);
    assert!(
        msg.contains("algo.sac") && msg.contains("does not read it"),
        "{msg}"
    );
}

#[test]
fn every_shipped_config_validates() {
    let mut configs: Vec<PathBuf> = std::fs::read_dir(workspace().join("configs"))
        .expect("configs/")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    configs.sort();
    assert!(configs.len() >= 4, "{configs:?}");
    for cfg in configs {
        let o = run(&["validate", cfg.to_str().expect("path")]);
        assert_eq!(o.status.code(), Some(0), "{}: {}", cfg.display(), text(&o));
    }
}

#[test]
fn an_empty_config_names_every_missing_key_and_exits_2() {
    let dir = tmp("empty");
    std::fs::create_dir_all(&dir).expect("mkdir");
    let empty = dir.join("empty.toml");
    std::fs::write(&empty, "").expect("write");
    let out = dir.join("out");
    for cmd in ["validate", "run"] {
        let mut args = vec![cmd, empty.to_str().expect("path")];
        if cmd == "run" {
            args.extend(["--out", out.to_str().expect("path")]);
        }
        let o = run(&args);
        assert_eq!(o.status.code(), Some(2), "{cmd}: {}", text(&o));
        let msg = text(&o);
        assert!(msg.contains("empty.toml"), "{msg}");
        for key in [
            "`experiment.name`",
            "`experiment.seeds`",
            "`train.total_env_steps`",
            "`train.num_envs`",
            "`eval.episodes`",
            "`algo`",
        ] {
            assert!(msg.contains(key), "{cmd}: {key} not named: {msg}");
        }
    }
    assert!(!out.exists(), "nothing is written for an empty config");
}

#[test]
fn describe_an_unknown_task_exits_2_with_the_allowed_names() {
    let o = run(&["describe", "juggling"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let msg = text(&o);
    assert!(
        msg.contains("juggling") && msg.contains("underarm") && msg.contains("overarmrightleft45"),
        "{msg}"
    );
    let o = run(&["describe", "underarm"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
}

#[test]
fn out_naming_an_existing_file_exits_2_and_names_it() {
    let dir = tmp("out-file");
    std::fs::create_dir_all(&dir).expect("mkdir");
    let file = dir.join("not_a_folder.txt");
    std::fs::write(&file, "keep me").expect("write");
    let f = file.to_str().expect("path");
    for args in [
        vec!["run", "configs/smoke.toml", "--out", f],
        vec![
            "render",
            "configs/catch_underarm_ppo_smoke.toml",
            "--out",
            f,
        ],
        vec!["objects", "--out", f],
    ] {
        let o = run(&args);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", text(&o));
        assert!(
            text(&o).contains("not_a_folder.txt"),
            "{args:?}: {}",
            text(&o)
        );
    }
    assert_eq!(std::fs::read_to_string(&file).expect("file"), "keep me");
}

#[test]
fn bench_env_and_bench_hand_share_the_step_flags() {
    for cmd in ["env", "hand"] {
        let o = run(&["bench", cmd, "--help"]);
        assert_eq!(o.status.code(), Some(0), "{}", text(&o));
        let help = text(&o);
        for flag in ["--substeps <SUBSTEPS>", "--solver-iters <SOLVER_ITERS>"] {
            assert!(
                help.contains(flag),
                "bench {cmd} --help lacks {flag}: {help}"
            );
        }
    }
    let o = run(&["bench", "env", "--task", "underarm", "--solver-iters", "0"]);
    assert_eq!(
        o.status.code(),
        Some(2),
        "a zero iteration count is refused: {}",
        text(&o)
    );
    assert!(text(&o).contains("num_solver_iterations"), "{}", text(&o));
}

#[test]
fn invalid_run_writes_nothing_and_exits_2() {
    let out = tmp("invalid");
    let o = run_config("configs/smoke.toml", &out, &["train.num_envs=0"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("train.num_envs"));
    assert!(
        !out.exists(),
        "an invalid config must not create the results folder"
    );
    let o = run(&["run", "configs/does_not_exist.toml"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
}

#[test]
fn smoke_run_writes_results_and_is_deterministic() {
    let (a, b) = (tmp("smoke-a"), tmp("smoke-b"));
    for out in [&a, &b] {
        let o = run_config("configs/smoke.toml", out, &["train.resume=false"]);
        assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    }
    let run_a = a.join("smoke/seed_0");
    for f in [
        "config.resolved.toml",
        "metrics.csv",
        "manifest.json",
        "learning_curve.png",
        "checkpoint/model.safetensors",
    ] {
        assert!(run_a.join(f).exists(), "missing {f}");
    }
    assert!(a.join("smoke/summary.csv").exists());
    let header = metrics_without_wall_clock(&run_a.join("metrics.csv"));
    for col in [
        "step",
        "episodes",
        "return_mean",
        "return_std",
        "eval_return_mean",
        "policy_loss",
        "value_loss",
        "entropy",
        "lr",
    ] {
        assert!(
            header[0].iter().any(|h| h == col),
            "metrics.csv lacks {col}: {:?}",
            header[0]
        );
    }
    assert_eq!(
        header.len(),
        1 + 4,
        "2048 steps logged every 512 give 4 rows"
    );
    assert_eq!(
        header,
        metrics_without_wall_clock(&b.join("smoke/seed_0/metrics.csv"))
    );
    let manifest: serde_json::Value =
        serde_json::from_slice(&std::fs::read(run_a.join("manifest.json")).expect("manifest"))
            .expect("json");
    assert_eq!(manifest["seed"], 0);
    assert!(
        manifest["git_revision"]
            .as_str()
            .is_some_and(|s| !s.is_empty())
    );
    assert!(manifest["wall_s"].as_f64().is_some_and(|w| w > 0.0));
    let resolved = std::fs::read_to_string(run_a.join("config.resolved.toml")).expect("resolved");
    assert!(
        resolved.contains("clip_eps"),
        "the resolved config lists defaults too"
    );
}

#[test]
fn resume_continues_from_checkpoint() {
    let out = tmp("resume");
    let o = run_config("configs/smoke.toml", &out, &["train.total_env_steps=1024"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let o = run_with_flags("configs/smoke.toml", &out, &["--allow-budget-change"]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let manifest: serde_json::Value = serde_json::from_slice(
        &std::fs::read(out.join("smoke/seed_0/manifest.json")).expect("manifest"),
    )
    .expect("json");
    assert_eq!(manifest["resumed_from_step"], 1024);
    let rows = metrics_without_wall_clock(&out.join("smoke/seed_0/metrics.csv"));
    let steps: Vec<&str> = rows[1..].iter().map(|r| r[0].as_str()).collect();
    assert_eq!(steps, ["512", "1024", "1536", "2048"]);
}

#[test]
fn a_finished_run_started_again_is_left_as_it_is() {
    let out = tmp("finished");
    let o = run_config("configs/smoke.toml", &out, &[]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let run = out.join("smoke/seed_0");
    let read = |f: &str| std::fs::read(run.join(f)).expect("output file");
    let before = [read("metrics.csv"), read("manifest.json")];
    let o = run_config("configs/smoke.toml", &out, &[]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert_eq!([read("metrics.csv"), read("manifest.json")], before);
    let summary = std::fs::read_to_string(out.join("smoke/summary.csv")).expect("summary");
    let manifest: serde_json::Value = serde_json::from_slice(&before[1]).expect("json");
    let eval = manifest["final_eval_return_mean"]
        .as_f64()
        .expect("final eval");
    assert!(
        summary.contains(&format!(",finished,{eval},")),
        "the summary repeats the finished run's evaluation: {summary}"
    );
    // As committed (`policy/` kept, `checkpoint/` git-ignored): still finished, not trained again from zero.
    std::fs::remove_dir_all(run.join("checkpoint")).expect("remove checkpoint");
    let o = run_config("configs/smoke.toml", &out, &[]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert_eq!([read("metrics.csv"), read("manifest.json")], before);
    // A larger budget cannot be reached without the checkpoint: refused, nothing rewritten.
    let o = run_with_flags(
        "configs/smoke.toml",
        &out,
        &[
            "--set",
            "train.total_env_steps=4096",
            "--allow-budget-change",
        ],
    );
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(
        text(&o).contains("train.total_env_steps") && text(&o).contains("without its checkpoint"),
        "{}",
        text(&o)
    );
    assert_eq!([read("metrics.csv"), read("manifest.json")], before);
}

#[test]
fn list_names_env_algorithm_and_estimator() {
    let o = run(&["list"]);
    assert_eq!(o.status.code(), Some(0));
    let t = text(&o);
    assert!(
        t.contains("pendulum") && t.contains("ppo") && t.contains("gae"),
        "{t}"
    );
}

#[test]
fn ppo_runs_on_the_underarm_catch_task() {
    let out = tmp("underarm");
    let o = run_config("configs/catch_underarm_ppo_smoke.toml", &out, &[]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let rows = metrics_without_wall_clock(&out.join("catch_underarm_ppo_smoke/seed_0/metrics.csv"));
    assert!(rows.len() >= 2, "at least one metrics row");
    let last = rows.last().expect("row");
    let step: u64 = last[0].parse().expect("step");
    assert!(step >= 4096, "trained for the whole budget, got {step}");
    let eval = &rows[0]
        .iter()
        .position(|h| h == "eval_return_mean")
        .expect("column");
    let value: f64 = last[*eval].parse().expect("final evaluation present");
    assert!(
        value.is_finite() && value >= 0.0,
        "catch rewards are non-negative: {value}"
    );
}

#[test]
fn render_writes_three_views_and_an_episode_gif_without_leftovers() {
    let out = tmp("render");
    let o = run(&[
        "render",
        "configs/catch_underarm_ppo_smoke.toml",
        "--out",
        out.to_str().expect("path"),
        "--size",
        "160",
        "--gif-steps",
        "3",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let mut names: Vec<String> = std::fs::read_dir(&out)
        .expect("render folder")
        .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(
        names,
        [
            "underarm_episode.gif",
            "underarm_front.png",
            "underarm_side.png",
            "underarm_top.png"
        ],
        "exactly the images, no temporary files"
    );
    let head = |n: &str| std::fs::read(out.join(n)).expect("image")[..4].to_vec();
    assert_eq!(head("underarm_side.png"), b"\x89PNG");
    assert_eq!(head("underarm_episode.gif"), b"GIF8");
}
