//! The downstream estimator: its formula on a hand-computed rollout, and an experiment selecting it by name through
//! the crate's own `ltc-bench-mc` binary.

use std::process::Command;

use ltc_core::{AdvantageEstimator, RolloutView};
use ltc_downstream_check::estimator::{MonteCarlo, NAME};

#[test]
fn monte_carlo_returns_on_a_hand_computed_rollout() {
    // One env, four steps: terminal at t = 1, then a rollout end at t = 3 bootstrapping from V = 10.
    let rewards = [1.0, 2.0, 3.0, 4.0];
    let values = [0.5, 0.25, 1.0, 2.0];
    let next_values = [0.0, 99.0, 0.0, 10.0];
    let terminated = [false, true, false, false];
    let truncated = [false; 4];
    let view = RolloutView {
        num_steps: 4,
        num_envs: 1,
        rewards: &rewards,
        values: &values,
        next_values: &next_values,
        terminated: &terminated,
        truncated: &truncated,
        extras: &[],
    };
    let a = MonteCarlo { gamma: 0.5 }.estimate(&view).expect("estimate");
    // G_3 = 4 + 0.5·10 = 9, G_2 = 3 + 0.5·9 = 7.5, G_1 = 2 (terminal), G_0 = 1 + 0.5·2 = 2.
    assert_eq!(a.returns, vec![2.0, 2.0, 7.5, 9.0]);
    assert_eq!(a.advantages, vec![1.5, 1.75, 6.5, 7.0]);
}

#[test]
fn an_experiment_selects_it_by_name() {
    let bin = env!("CARGO_BIN_EXE_ltc-bench-mc");
    let list = Command::new(bin).arg("list").output().expect("list");
    assert!(String::from_utf8_lossy(&list.stdout).contains(NAME));
    let out = std::env::temp_dir().join(format!("ltc-downstream-mc-{}", std::process::id()));
    let config = concat!(env!("CARGO_MANIFEST_DIR"), "/pendulum_mc.toml");
    let run = Command::new(bin)
        .args(["run", config, "--out"])
        .arg(&out)
        .output()
        .expect("run");
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let dir = out.join("pendulum_ppo_mc/seed_0");
    let resolved = std::fs::read_to_string(dir.join("config.resolved.toml")).expect("resolved");
    assert!(resolved.contains("advantage_estimator = \"monte_carlo\""), "{resolved}");
    let metrics = std::fs::read_to_string(dir.join("metrics.csv")).expect("metrics");
    assert!(metrics.lines().count() >= 3, "{metrics}");
    std::fs::remove_dir_all(&out).ok();
}
