//! Every algorithm on a catch task through the CLI (a smoke budget: it runs, writes its metrics and its policy), and
//! `render --policy` drawing a GIF of a trained run's deterministic episode.

mod common;

use std::path::PathBuf;

use common::{SMALL_CATCH as SMALL, run, run_with_flags, text};

fn smoke(config: &str, out: &PathBuf, extra: &[&str]) -> PathBuf {
    let flags = [SMALL, extra].concat();
    let o = run_with_flags(config, out, &flags);
    assert_eq!(o.status.code(), Some(0), "{config} {extra:?}: {}", text(&o));
    let name = std::fs::read_dir(out)
        .expect("out")
        .next()
        .expect("experiment")
        .expect("entry")
        .path();
    let dir = name.join("seed_0");
    let metrics = std::fs::read_to_string(dir.join("metrics.csv")).expect("metrics");
    assert!(metrics.lines().count() >= 3, "{metrics}");
    assert!(dir.join("policy").is_dir(), "{}", dir.display());
    dir
}

#[test]
fn ltc_trpo_sac_and_ddpg_run_on_underarm_and_a_policy_renders() {
    let base = std::env::temp_dir().join(format!("ltc-catch-agents-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&base);
    let ltc = smoke(
        "configs/catch_underarm_ablation_a.toml",
        &base.join("ltc"),
        &["--set", "train.total_env_steps=576"],
    );
    let metrics = std::fs::read_to_string(ltc.join("metrics.csv")).expect("metrics");
    assert!(
        metrics
            .lines()
            .next()
            .is_some_and(|h| h.contains("lyapunov_risk")),
        "{metrics}"
    );
    let trpo = [
        "--set",
        "train.total_env_steps=576",
        "--set",
        "algo.trpo.actor_hidden=[32, 32]",
        "--set",
        "algo.trpo.critic_hidden=[32, 32]",
        "--set",
        "algo.trpo.batch_size=36",
    ];
    let dir = smoke(
        "configs/catch_underarm_trpo.toml",
        &base.join("trpo"),
        &trpo,
    );
    let metrics = std::fs::read_to_string(dir.join("metrics.csv")).expect("metrics");
    assert!(
        metrics
            .lines()
            .next()
            .is_some_and(|h| h.contains("line_search_success")),
        "{metrics}"
    );
    for algo in ["sac", "ddpg"] {
        let extra = [
            "--set",
            "train.total_env_steps=1800",
            "--set",
            &format!("algo.{algo}.hidden=[32, 32]"),
            "--set",
            &format!("algo.{algo}.batch_size=32"),
            "--set",
            &format!("algo.{algo}.buffer_size=5000"),
            "--set",
            &format!("algo.{algo}.learning_starts=900"),
        ];
        let config = format!("configs/catch_underarm_{algo}.toml");
        smoke(&config, &base.join(algo), &extra);
    }
    let gif_dir = base.join("gif");
    let o = run(&[
        "render",
        ltc.join("config.resolved.toml").to_str().expect("path"),
        "--policy",
        ltc.to_str().expect("path"),
        "--out",
        gif_dir.to_str().expect("path"),
        "--gif-steps",
        "5",
        "--size",
        "200",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    assert!(gif_dir.join("underarm_episode.gif").is_file());
    // --policy without --gif-steps is bad input.
    let o = run(&[
        "render",
        ltc.join("config.resolved.toml").to_str().expect("path"),
        "--policy",
        ltc.to_str().expect("path"),
        "--out",
        gif_dir.to_str().expect("path"),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    std::fs::remove_dir_all(&base).ok();
}
