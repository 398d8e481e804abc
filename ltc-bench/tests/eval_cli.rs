//! `ltc-bench eval` (a finished run without its checkpoint, the reference policies, bad input) and `ltc-bench
//! bench train`, end to end; and the final evaluation as the last row of `metrics.csv`.

mod common;

use std::path::{Path, PathBuf};
use std::process::Output;

use common::{run, run_config, text, tmp};

fn json_line(o: &Output) -> serde_json::Value {
    assert_eq!(o.status.code(), Some(0), "{}", text(o));
    let out = String::from_utf8_lossy(&o.stdout);
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines.len(), 1, "one JSON line: {out}");
    serde_json::from_str(lines[0]).expect("JSON")
}

/// A smoke run (Pendulum, 2 envs × 256 steps per update) with a budget of `total` steps; returns its folder.
fn smoke_run(name: &str, total: u64) -> PathBuf {
    let out = tmp(name);
    let o = run_config(
        "configs/smoke.toml",
        &out,
        &[&format!("train.total_env_steps={total}")],
    );
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    out.join("smoke/seed_0")
}

/// `eval` of the random policy on Underarm's apple, `episodes` episodes on 2 envs, then `extra`.
fn random_apple<'a>(episodes: &'a str, extra: &[&'a str]) -> Vec<&'a str> {
    let mut a = vec![
        "eval",
        "--policy",
        "random",
        "--task",
        "underarm",
        "--object",
        "apple",
        "--episodes",
        episodes,
        "--envs",
        "2",
    ];
    a.extend_from_slice(extra);
    a
}

fn last_row(metrics: &Path) -> Vec<(String, String)> {
    let mut rd = csv::Reader::from_path(metrics).expect("metrics.csv");
    let h: Vec<String> = rd
        .headers()
        .expect("header")
        .iter()
        .map(str::to_owned)
        .collect();
    let last = rd.records().last().expect("a row").expect("row");
    h.into_iter().zip(last.iter().map(str::to_owned)).collect()
}

fn cell<'a>(row: &'a [(String, String)], name: &str) -> &'a str {
    &row.iter()
        .find(|(k, _)| k == name)
        .unwrap_or_else(|| panic!("no {name}"))
        .1
}

#[test]
fn a_finished_run_evaluates_without_its_checkpoint() {
    // 1800 steps: updates at 512, 1024 and 1536, then 264 more steps; the final evaluation follows them.
    let dir = smoke_run("run", 1800);
    let row = last_row(&dir.join("metrics.csv"));
    assert_eq!(
        (cell(&row, "step"), cell(&row, "eval_final")),
        ("1800", "1")
    );
    let manifest: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("manifest.json")).expect("manifest"))
            .expect("json");
    let final_eval: f64 = cell(&row, "eval_return_mean").parse().expect("final eval");
    assert_eq!(
        manifest["final_eval_return_mean"].as_f64(),
        Some(final_eval)
    );
    assert_eq!(
        cell(&row, "eval_success_return"),
        "",
        "pendulum reports no success: blank, not 0"
    );
    assert!(
        dir.join("policy/model.safetensors").exists() && dir.join("policy/agent.json").exists()
    );
    assert!(
        !dir.join("policy/optim.safetensors").exists(),
        "the policy holds no optimiser state"
    );
    std::fs::remove_dir_all(dir.join("checkpoint")).expect("remove checkpoint");
    let d = dir.to_str().expect("path");
    let a = json_line(&run(&["eval", d, "--episodes", "4"]));
    assert_eq!(a["episodes"], 4);
    assert!(a["return_mean"].as_f64().is_some_and(f64::is_finite), "{a}");
    assert!(
        a["success_rate"].is_null() && a["goal_dist_mean"].is_null(),
        "{a}"
    );
    assert_eq!(a["episode_length_mean"], 200.0);
    assert_eq!(a["per_object"], serde_json::json!([]));
    assert_eq!(
        a,
        json_line(&run(&["eval", d, "--episodes", "4"])),
        "deterministic"
    );
    let zero = json_line(&run(&[
        "eval",
        "--policy",
        "zero",
        "--task",
        "pendulum",
        "--episodes",
        "4",
    ]));
    assert_ne!(
        a["return_mean"], zero["return_mean"],
        "the trained policy is not the zero policy"
    );
    for bad in [
        vec!["eval", "/nonexistent/run", "--episodes", "2"],
        vec!["eval", d, "--split", "test"],
        vec!["eval", d, "--episodes", "0"],
        vec!["eval", "--policy", "zero", "--task", "cartpole"],
        vec![
            "eval", "--policy", "zero", "--task", "underarm", "--object", "anvil",
        ],
        vec![
            "eval",
            "--policy",
            "zero",
            "--task",
            "underarm",
            "--split",
            "validation",
        ],
        vec!["eval", "--policy", "zero"],
    ] {
        let o = run(&bad);
        assert_eq!(o.status.code(), Some(2), "{bad:?}: {}", text(&o));
    }
    let _ = std::fs::remove_dir_all(dir.join("../.."));
}

#[test]
fn a_run_without_its_policy_evaluates_from_its_checkpoint() {
    // A finished run's last checkpoint holds the weights of its final policy: the same evaluation either way.
    let dir = smoke_run("ckpt", 1800);
    let d = dir.to_str().expect("path");
    let from_policy = json_line(&run(&["eval", d, "--episodes", "4"]));
    let from_ckpt = json_line(&run(&["eval", d, "--episodes", "4", "--checkpoint"]));
    assert_eq!(from_ckpt["return_mean"], from_policy["return_mean"]);
    assert!(
        from_ckpt["policy"]
            .as_str()
            .is_some_and(|p| p.ends_with("checkpoint")),
        "{from_ckpt}"
    );
    // A stopped run has no policy/: the plain evaluation names the folder and the flag; the checkpoint's works.
    std::fs::remove_dir_all(dir.join("policy")).expect("remove policy");
    let o = run(&["eval", d, "--episodes", "4"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(
        text(&o).contains("policy") && text(&o).contains("--checkpoint"),
        "{}",
        text(&o)
    );
    let again = json_line(&run(&["eval", d, "--episodes", "4", "--checkpoint"]));
    assert_eq!(again["return_mean"], from_policy["return_mean"]);
    std::fs::remove_dir_all(dir.join("checkpoint")).expect("remove checkpoint");
    let o = run(&["eval", d, "--checkpoint"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    assert!(text(&o).contains("no checkpoint folder"), "{}", text(&o));
    let o = run(&["eval", d, "--checkpoint", "--protocol"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
    let _ = std::fs::remove_dir_all(dir.join("../.."));
}

#[test]
fn reference_policies_give_the_floors() {
    let zero = json_line(&run(&[
        "eval",
        "--policy",
        "zero",
        "--task",
        "pendulum",
        "--episodes",
        "3",
    ]));
    let random = json_line(&run(&[
        "eval",
        "--policy",
        "random",
        "--task",
        "pendulum",
        "--episodes",
        "3",
    ]));
    assert_eq!(zero["episodes"], 3);
    assert_ne!(zero["return_mean"], random["return_mean"]);
    let catch = json_line(&run(&[
        "eval",
        "--policy",
        "zero",
        "--task",
        "underarm",
        "--object",
        "apple",
        "--episodes",
        "1",
    ]));
    assert!(catch["success_rate"].as_f64().is_some(), "{catch}");
    assert!(
        catch["goal_dist_mean"].as_f64().is_some_and(|d| d > 0.0),
        "{catch}"
    );
    assert_eq!(catch["per_object"][0]["object"], "apple");
    assert_eq!(catch["per_object"][0]["episodes"], 1);
}

#[test]
fn episodes_csv_writes_one_row_per_episode_with_its_last_scalars() {
    let dir = tmp("episodes_csv");
    std::fs::create_dir_all(&dir).expect("dir");
    let path = dir.join("episodes.csv");
    let p = path.to_str().expect("path");
    let summary = json_line(&run(&random_apple("4", &["--episodes-csv", p])));
    let mut rd = csv::Reader::from_path(&path).expect("episodes.csv");
    let header: Vec<String> = rd
        .headers()
        .expect("header")
        .iter()
        .map(str::to_owned)
        .collect();
    for name in [
        "env",
        "object",
        "return",
        "length",
        "terminated",
        "flight_steps",
        "success_caught",
    ] {
        assert!(header.iter().any(|h| h == name), "{name} in {header:?}");
    }
    let rows: Vec<csv::StringRecord> = rd.records().map(|r| r.expect("row")).collect();
    assert_eq!(rows.len(), 4);
    let col = |name: &str| header.iter().position(|h| h == name).expect(name);
    let mean: f64 = rows
        .iter()
        .map(|r| r[col("return")].parse::<f64>().expect("return"))
        .sum::<f64>()
        / 4.0;
    let reported = summary["return_mean"].as_f64().expect("return_mean");
    assert!((mean - reported).abs() < 1e-9, "{mean} vs {reported}");
    assert_eq!(
        rows.iter()
            .map(|r| r[col("env")].to_owned())
            .collect::<Vec<_>>(),
        ["0", "0", "1", "1"],
        "env by env"
    );
    assert!(rows.iter().all(|r| &r[col("object")] == "apple"));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bench_train_reports_throughput_and_time_shares() {
    let v = json_line(&run(&[
        "bench",
        "train",
        "--task",
        "pendulum",
        "--seconds",
        "0.05",
        "--envs",
        "4",
        "--threads",
        "1",
        "--hidden",
        "8",
        "--num-steps",
        "4",
        "--epochs",
        "1",
        "--minibatches",
        "1",
    ]));
    assert!(
        v["env_steps_per_s"].as_f64().is_some_and(|s| s > 0.0),
        "{v}"
    );
    assert!(v["updates"].as_u64().is_some_and(|u| u >= 1));
    let shares: Vec<f64> = ["share_env", "share_act", "share_update"]
        .iter()
        .map(|k| v[k].as_f64().expect("share"))
        .collect();
    assert!(
        shares.iter().all(|&s| s > 0.0) && shares.iter().sum::<f64>() <= 1.0,
        "{v}"
    );
    let o = run(&["bench", "train", "--task", "nosuch", "--seconds", "0.05"]);
    assert_eq!(o.status.code(), Some(2), "{}", text(&o));
}

#[test]
fn bench_train_from_a_config_times_one_and_two_thread_products() {
    let o = run(&[
        "bench",
        "train",
        "--config",
        "configs/pendulum_trpo.toml",
        "--threads",
        "2",
        "--seconds",
        "0.05",
    ]);
    assert_eq!(o.status.code(), Some(0), "{}", text(&o));
    let lines: Vec<serde_json::Value> = String::from_utf8_lossy(&o.stdout)
        .lines()
        .map(|l| serde_json::from_str(l).expect("JSON"))
        .collect();
    assert_eq!(lines.len(), 2, "{lines:?}");
    for (line, threads) in lines.iter().zip([1, 2]) {
        assert_eq!(line["algo"], "trpo");
        assert_eq!(line["matmul_threads"], threads);
        assert_eq!(line["envs"], 2, "train.num_envs from the config");
        assert!(
            line["ratio_vs_one_thread_products"]
                .as_f64()
                .is_some_and(|r| r > 0.0)
        );
    }
    let o = run(&[
        "bench",
        "train",
        "--config",
        "configs/pendulum_trpo.toml",
        "--task",
        "underarm",
    ]);
    assert_eq!(
        o.status.code(),
        Some(2),
        "--config and --task conflict: {}",
        text(&o)
    );
}

#[test]
fn action_stats_tally_each_hands_groups_against_the_bounds() {
    assert!(
        json_line(&run(&random_apple("2", &[])))
            .get("actions")
            .is_none(),
        "only with --action-stats"
    );
    let j = json_line(&run(&random_apple("2", &["--action-stats"])));
    let groups = j["actions"].as_array().expect("actions");
    let names: Vec<&str> = groups
        .iter()
        .map(|g| g["group"].as_str().expect("group"))
        .collect();
    assert_eq!(
        names,
        [
            "hand0.base_force",
            "hand0.base_torque",
            "hand0.joint_targets",
            "hand1.base_force",
            "hand1.base_torque",
            "hand1.joint_targets"
        ]
    );
    for g in groups {
        // Uniform in [-1, 1]: never outside, mean magnitude 1/2.
        assert_eq!(g["outside_bounds"], 0.0, "{g}");
        let m = g["mean_abs"].as_f64().expect("mean_abs");
        assert!((0.4..0.6).contains(&m), "{g}");
        let width = g["range"][1].as_u64().expect("end") - g["range"][0].as_u64().expect("start");
        assert_eq!(
            g["index_mean"].as_array().expect("index_mean").len() as u64,
            width
        );
    }
}
