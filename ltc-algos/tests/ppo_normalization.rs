//! PPO with `algo.ppo.normalization = true` (the LTC paper's BatchNorm network, ablation c) on Pendulum-v1: updates
//! run with an honest ratio, the BatchNorm statistics move and are checkpointed, save/load is lossless, and the
//! config and checkpoint mismatches are clear errors.

use std::path::{Path, PathBuf};

use ltc_algos::nn::Activation;
use ltc_algos::nn::dense::load_tensors;
use ltc_algos::{AlgoConfig, RunHooks, RunSettings, build_agent, train};
use ltc_core::{ActMode, Agent, MemoryRecorder, Record, Value, VecEnv};
use ltc_envs::EnvConfig;

fn vec_env(n: usize) -> VecEnv {
    let cfg = EnvConfig::default();
    VecEnv::new(
        (0..n).map(|i| cfg.build(0, i, n).expect("env")).collect(),
        false,
    )
    .expect("vec env")
}

/// PPO on 4 pendulums, 64 steps per env per update, small normalised networks.
fn ppo(normalization: bool, epochs: usize, minibatches: usize) -> AlgoConfig {
    let mut a = AlgoConfig::default();
    let p = &mut a.ppo;
    (p.num_steps, p.num_epochs, p.num_minibatches) = (64, epochs, minibatches);
    p.lr_schedule = ltc_algos::ppo::LrSchedule::Fixed;
    p.learning_rate = 1e-3;
    p.actor_hidden = vec![32, 32, 16];
    p.critic_hidden = vec![32, 32, 16];
    p.activation = Activation::Elu;
    p.normalization = normalization;
    a
}

/// Trains `agent` for `total` env steps; returns the recorded rows.
fn run(agent: &mut dyn Agent, total: u64, seed: u64) -> Vec<Record> {
    let mut rec = MemoryRecorder::default();
    let hooks = RunHooks {
        recorder: &mut rec,
        checkpoint_dir: None,
        progress: &mut |_| {},
    };
    let s = RunSettings {
        total_env_steps: total,
        eval_every_steps: 0,
        checkpoint_every_steps: 0,
        log_every_steps: 1,
        eval_episodes: 2,
        eval_deterministic: true,
        reset_at_checkpoints: false,
        keep_checkpoints: 1,
    };
    let (mut env, mut eval_env) = (vec_env(4), vec_env(2));
    train(
        agent,
        &mut env,
        &mut eval_env,
        &s,
        seed,
        Default::default(),
        hooks,
    )
    .expect("train");
    rec.rows
}

fn metric(rows: &[Record], name: &str) -> Vec<f64> {
    rows.iter()
        .filter_map(|r| {
            r.iter().find_map(|(k, v)| match v {
                Value::Float(x) if k == name => Some(*x),
                _ => None,
            })
        })
        .collect()
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("ltc-ppo-norm-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

#[test]
fn the_first_step_of_each_update_has_ratio_one_and_batchnorm_statistics_move() {
    let spec = vec_env(1).spec().clone();
    // One epoch of one minibatch: the update's only step sees π_old recomputed in training mode with the same
    // weights, so the KL and the clipped fraction are exactly 0 (with the rollout's evaluation-mode log-probs
    // they are not).
    let mut agent = build_agent(&ppo(true, 1, 1), &spec, 4, 3).expect("agent");
    let rows = run(agent.as_mut(), 3 * 256, 3);
    assert_eq!(metric(&rows, "approx_kl"), [0.0; 3]);
    assert_eq!(metric(&rows, "clip_fraction"), [0.0; 3]);
    let losses = metric(&rows, "value_loss");
    assert!(losses.len() == 3 && losses.iter().all(|v| v.is_finite() && *v > 0.0));
    // The running statistics are in model.safetensors and have left PyTorch's initial 0 / 1.
    let dir = temp_dir("stats");
    agent.save(&dir).expect("save");
    let file = load_tensors(&dir.join("model.safetensors")).expect("file");
    for net in ["actor", "critic"] {
        for (i, dim) in [(1, 32), (4, 32), (7, 16)] {
            let mean = file
                .get(&format!("{net}.layers.{i}.running_mean"), &[dim])
                .expect("mean");
            let var = file
                .get(&format!("{net}.layers.{i}.running_var"), &[dim])
                .expect("var");
            assert!(mean.iter().all(|&m| m != 0.0), "{net} {i}: {mean:?}");
            assert!(
                var.iter().all(|&v| v > 0.0 && v != 1.0),
                "{net} {i}: {var:?}"
            );
        }
    }
    // Several epochs and minibatches: later steps see the earlier steps' changes, nothing else.
    let mut agent = build_agent(&ppo(true, 4, 4), &spec, 4, 3).expect("agent");
    let kl = metric(&run(agent.as_mut(), 2 * 256, 3), "approx_kl");
    assert!(
        kl.iter().all(|k| k.is_finite() && *k > 0.0 && *k < 0.1),
        "{kl:?}"
    );
    let _ = std::fs::remove_dir_all(dir);
}

fn files_equal(a: &Path, b: &Path) {
    for f in ["model.safetensors", "optim.safetensors", "agent.json"] {
        let (x, y) = (std::fs::read(a.join(f)), std::fs::read(b.join(f)));
        assert_eq!(x.expect("first"), y.expect("second"), "{f} differs");
    }
}

#[test]
fn save_then_load_is_lossless_and_mismatched_networks_are_errors() {
    let spec = vec_env(1).spec().clone();
    let mut agent = build_agent(&ppo(true, 2, 4), &spec, 4, 1).expect("agent");
    run(agent.as_mut(), 2 * 256, 1);
    let (first, second) = (temp_dir("a"), temp_dir("b"));
    agent.save(&first).expect("save");
    let mut loaded = build_agent(&ppo(true, 2, 4), &spec, 4, 2).expect("agent");
    let obs: Vec<f32> = (0..12).map(|i| ((i as f32) * 0.7).sin()).collect();
    let before = loaded.act(&obs, ActMode::Deterministic).expect("act");
    loaded.load(&first).expect("load");
    let want = agent.act(&obs, ActMode::Deterministic).expect("act");
    assert_eq!(loaded.act(&obs, ActMode::Deterministic).expect("act"), want);
    assert_ne!(before, want, "loading replaced the weights");
    // Saving the loaded agent writes the same bytes: weights, BatchNorm statistics, Adam moments, normaliser.
    loaded.save(&second).expect("save again");
    files_equal(&first, &second);
    // Both continue: the loaded agent trains on from the checkpoint.
    let rows = run(loaded.as_mut(), 2 * 256, 1);
    assert!(metric(&rows, "policy_loss").iter().all(|v| v.is_finite()));

    let mut plain = build_agent(&ppo(false, 2, 4), &spec, 4, 1).expect("agent");
    let err = plain
        .load(&first)
        .expect_err("a normalised policy into a plain agent");
    assert!(
        err.to_string()
            .contains("saved with BatchNorm layers (algo.ppo.normalization, algo.ppo.batch_norm), this agent has them without"),
        "{err}"
    );
    plain.save(&second).expect("save plain");
    let err = loaded
        .load(&second)
        .expect_err("a plain policy into a normalised agent");
    assert!(
        err.to_string()
            .contains("saved without BatchNorm layers (algo.ppo.normalization, algo.ppo.batch_norm), this agent has them with"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(first);
    let _ = std::fs::remove_dir_all(second);
}

#[test]
fn the_normalised_network_without_batch_norm_trains_saves_and_loads() {
    let spec = vec_env(1).spec().clone();
    let mut cfg = ppo(true, 2, 4);
    cfg.ppo.batch_norm = false;
    let mut agent = build_agent(&cfg, &spec, 4, 3).expect("agent");
    let rows = run(agent.as_mut(), 2 * 256, 3);
    assert!(metric(&rows, "policy_loss").iter().all(|v| v.is_finite()));
    let dir = temp_dir("no-bn");
    agent.save(&dir).expect("save");
    let text = std::fs::read(dir.join("model.safetensors")).expect("model file");
    assert!(
        !String::from_utf8_lossy(&text).contains("running_mean"),
        "no BatchNorm statistics saved"
    );
    let mut loaded = build_agent(&cfg, &spec, 4, 4).expect("agent");
    loaded.load(&dir).expect("load");
    let obs: Vec<f32> = (0..12).map(|i| ((i as f32) * 0.3).cos()).collect();
    assert_eq!(
        loaded.act(&obs, ActMode::Deterministic).expect("act"),
        agent.act(&obs, ActMode::Deterministic).expect("act")
    );
    let with_bn = build_agent(&ppo(true, 2, 4), &spec, 4, 3).expect("agent");
    let saved = temp_dir("with-bn");
    with_bn.save(&saved).expect("save");
    assert!(
        loaded.load(&saved).is_err(),
        "a BatchNorm policy does not load"
    );
    let mut plain = ppo(false, 2, 4);
    plain.ppo.batch_norm = false;
    assert_eq!(
        plain.validate().expect_err("needs normalization").key,
        "algo.ppo.batch_norm"
    );
    let _ = std::fs::remove_dir_all(dir);
    let _ = std::fs::remove_dir_all(saved);
}

#[test]
fn normalization_with_another_activation_is_rejected_by_name() {
    let spec = vec_env(1).spec().clone();
    let mut cfg = ppo(true, 1, 1);
    cfg.ppo.activation = Activation::Tanh;
    let err = build_agent(&cfg, &spec, 4, 0).err().expect("rejected");
    assert_eq!(err.key, "algo.ppo.activation");
    assert!(
        err.to_string().contains("tanh") && err.to_string().contains("elu"),
        "{err}"
    );
}
