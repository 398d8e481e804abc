//! Pendulum-v1 against Gymnasium's golden trajectory, and the env checker.

use std::path::PathBuf;

use ltc_core::{Env, check_env};
use ltc_envs::{Pendulum, PendulumConfig};

fn golden_path() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../shared/reference/pendulum_v1_golden.csv")
}

#[test]
fn replays_gymnasium_golden_trajectory() {
    let path = golden_path();
    assert!(
        path.exists(),
        "this test needs {} (the shared reference folder beside the workspace)",
        path.display()
    );
    let mut rd = csv::Reader::from_path(&path).expect("open golden csv");
    let rows: Vec<Vec<f64>> = rd
        .records()
        .map(|r| {
            r.expect("row")
                .iter()
                .map(|v| v.parse::<f64>().unwrap_or(f64::NAN))
                .collect()
        })
        .collect();
    assert_eq!(rows.len(), 201);
    let mut env = Pendulum::new(PendulumConfig::default());
    env.set_state(0.860_555_661_424_686_3, -0.460_426_572_459_472_2);
    let mut obs = [0.0f32; 3];
    env.observe(&mut obs);
    for (t, row) in rows.iter().enumerate() {
        for k in 0..3 {
            assert!(
                (f64::from(obs[k]) - row[1 + k]).abs() < 1e-4,
                "t={t} obs[{k}] {} vs {}",
                obs[k],
                row[1 + k]
            );
        }
        if t == 200 {
            break;
        }
        let a = (2.0 * (0.1 * t as f64).sin()) as f32;
        assert!((f64::from(a) - row[4]).abs() < 1e-6, "action at t={t}");
        let out = env.step(&[a], &mut obs).expect("step");
        assert!(
            (f64::from(out.reward) - row[5]).abs() < 1e-4,
            "t={t} reward {} vs {}",
            out.reward,
            row[5]
        );
        assert_eq!(out.truncated, t == 199, "truncation at t={t}");
        assert!(!out.terminated);
    }
}

#[test]
fn pendulum_passes_check_env() {
    let mut env = Pendulum::new(PendulumConfig::default());
    let report = check_env(&mut env, 3, 3).expect("check_env");
    assert_eq!(report.episodes, 3);
    assert_eq!(report.truncated_at_horizon, 3);
    assert_eq!(report.steps, 600);
}

#[test]
fn reset_draws_gymnasium_ranges_and_is_seeded() {
    let mut env = Pendulum::new(PendulumConfig::default());
    let mut a = [0.0f32; 3];
    let mut b = [0.0f32; 3];
    env.reset(Some(11), &mut a).expect("reset");
    let s = env.state();
    env.reset(Some(11), &mut b).expect("reset");
    assert_eq!(a, b);
    assert!(s[0].abs() <= std::f64::consts::PI && s[1].abs() <= 1.0);
    env.reset(None, &mut b).expect("reset");
    assert_ne!(a, b, "an unseeded reset continues the stream");
}
