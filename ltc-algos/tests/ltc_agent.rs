//! The LTC agent on Pendulum: β = (1, 0, 0) is exactly PPO, the Lyapunov critic trains and reports its risk, the k
//! schedule follows the budget, save/load continues bit-identically, bad combinations are rejected, and a
//! downstream estimator registers and runs by name.

use ltc_algos::{
    AlgoConfig, RunHooks, RunSettings, build_agent, estimator_entries, register_estimator, train,
};
use ltc_core::{
    AdvantageEstimator, Advantages, CoreResult, EstimatorEntry, EstimatorParams, MemoryRecorder,
    Record, RolloutView, Value, VecEnv,
};
use ltc_envs::EnvConfig;

fn vec_env(n: usize) -> VecEnv {
    let cfg = EnvConfig::default();
    VecEnv::new(
        (0..n).map(|i| cfg.build(0, i, n).expect("env")).collect(),
        false,
    )
    .expect("vec env")
}

fn algo(name: &str, estimator: &str, betas: [f32; 3]) -> AlgoConfig {
    let mut a = AlgoConfig {
        name: name.into(),
        ..AlgoConfig::default()
    };
    a.ppo.num_steps = 64;
    a.ppo.num_epochs = 2;
    a.ppo.num_minibatches = 4;
    a.ppo.actor_hidden = vec![16, 16];
    a.ppo.critic_hidden = vec![16, 16];
    a.ppo.advantage_estimator = estimator.into();
    if name == "ltc" {
        // Only LTC reads [algo.ltc]; set for another algorithm it is refused.
        [a.ltc.beta1, a.ltc.beta2, a.ltc.beta3] = betas;
        a.ltc.lyapunov.hidden = vec![16, 16];
    }
    a
}

fn settings(total: u64) -> RunSettings {
    RunSettings {
        total_env_steps: total,
        eval_every_steps: 0,
        checkpoint_every_steps: 0,
        log_every_steps: 1,
        eval_episodes: 2,
        eval_deterministic: true,
        reset_at_checkpoints: false,
        keep_checkpoints: 1,
    }
}

/// Metrics rows of a short run, without the wall-clock columns.
fn run(cfg: &AlgoConfig, seed: u64, total: u64) -> Vec<Vec<(String, Value)>> {
    let (mut env, mut eval_env) = (vec_env(2), vec_env(2));
    let mut agent = build_agent(cfg, env.spec(), 2, seed).expect("agent");
    let mut rec = MemoryRecorder::default();
    let hooks = RunHooks {
        recorder: &mut rec,
        checkpoint_dir: None,
        progress: &mut |_| {},
    };
    train(
        agent.as_mut(),
        &mut env,
        &mut eval_env,
        &settings(total),
        seed,
        Default::default(),
        hooks,
    )
    .expect("train");
    strip(&rec.rows)
}

fn strip(rows: &[Record]) -> Vec<Vec<(String, Value)>> {
    rows.iter()
        .map(|r| {
            r.iter()
                .filter(|(k, _)| k != "wall_s" && k != "env_steps_per_s")
                .cloned()
                .collect()
        })
        .collect()
}

fn column(rows: &[Vec<(String, Value)>], key: &str) -> Vec<f64> {
    rows.iter()
        .filter_map(|r| r.iter().find(|(k, _)| k == key))
        .filter_map(|(_, v)| match v {
            Value::Float(x) => Some(*x),
            _ => None,
        })
        .collect()
}

#[test]
fn hybrid_with_gae_weight_one_is_exactly_ppo() {
    let ppo = run(&algo("ppo", "gae", [0.8, 0.1, 0.1]), 3, 512);
    let ltc = run(&algo("ltc", "hybrid", [1.0, 0.0, 0.0]), 3, 512);
    let cut = |rows: Vec<Vec<(String, Value)>>| -> Vec<Vec<(String, Value)>> {
        rows.into_iter()
            .map(|r| {
                r.into_iter()
                    .filter(|(k, _)| !k.starts_with("lyapunov_") && !k.starts_with("adv_"))
                    .collect()
            })
            .collect()
    };
    assert!(!ppo.is_empty());
    assert_eq!(cut(ppo), cut(ltc));
}

#[test]
fn lyapunov_critic_trains_and_k_follows_the_budget() {
    let rows = run(&algo("ltc", "hybrid", [0.8, 0.1, 0.1]), 1, 1024);
    let k = column(&rows, "lyapunov_k");
    let risk = column(&rows, "lyapunov_risk");
    assert_eq!(k.len(), rows.len(), "every row carries k");
    assert!(risk.iter().all(|r| r.is_finite() && *r >= 0.0), "{risk:?}");
    // Updates happen at 128, 256, …, 1024 steps of 1024: k = 0.1 + 0.9 · progress.
    let first = k[0];
    assert!((first - (0.1 + 0.9 * 128.0 / 1024.0)).abs() < 1e-6, "{k:?}");
    assert!(k.windows(2).all(|w| w[1] >= w[0]), "{k:?}");
    // With A_L in the mix the run differs from PPO's.
    let ppo = run(&algo("ppo", "gae", [0.8, 0.1, 0.1]), 1, 1024);
    assert_ne!(column(&ppo, "policy_loss"), column(&rows, "policy_loss"));
    // Every row reports the parts' spreads, and the mix is not A_GAE's ranking exactly.
    let spread = column(&rows, "adv_lyapunov_std");
    assert_eq!(spread.len(), rows.len());
    assert!(
        spread.iter().all(|s| s.is_finite() && *s > 0.0),
        "{spread:?}"
    );
    let corr = column(&rows, "adv_mix_gae_corr");
    assert!(corr.iter().all(|c| (-1.0..1.0).contains(c)), "{corr:?}");
}

#[test]
fn gae_std_part_scale_changes_the_run_and_is_rejected_when_unknown() {
    let raw = algo("ltc", "hybrid", [0.8, 0.1, 0.1]);
    let mut scaled = raw.clone();
    scaled.ltc.part_scale = ltc_algos::ltc::PartScale::GaeStd;
    let (a, b) = (run(&raw, 1, 512), run(&scaled, 1, 512));
    assert_ne!(column(&a, "policy_loss"), column(&b, "policy_loss"));
    // The raw statistics do not depend on the scaling, only the mix does (first update: the same rollout).
    assert_eq!(column(&a, "adv_gae_std")[0], column(&b, "adv_gae_std")[0]);
    assert_ne!(
        column(&a, "adv_mix_gae_corr")[0],
        column(&b, "adv_mix_gae_corr")[0]
    );
    let err = serde_json::from_str::<ltc_algos::ltc::LtcConfig>(r#"{"part_scale": "gae"}"#)
        .expect_err("unknown");
    assert!(
        err.to_string().contains("raw") && err.to_string().contains("gae_std"),
        "{err}"
    );
}

#[test]
fn save_and_load_continue_bit_identically() {
    let plain = algo("ltc", "hybrid", [0.6, 0.2, 0.2]);
    let mut normalized = plain.clone();
    normalized.ppo.normalization = true;
    for cfg in [plain, normalized] {
        continue_after_load(&cfg);
    }
}

fn continue_after_load(cfg: &AlgoConfig) {
    let cfg = cfg.clone();
    let dir = std::env::temp_dir().join(format!(
        "ltc-agent-save-{}-{}",
        std::process::id(),
        cfg.ppo.normalization
    ));
    let mut env = vec_env(2);
    let mut a = build_agent(&cfg, env.spec(), 2, 4).expect("agent");
    let mut b = build_agent(&cfg, env.spec(), 2, 9).expect("agent");
    // One update's worth of data through `a`, then a checkpoint, then the same data through both.
    let drive = |agent: &mut dyn ltc_core::Agent, env: &mut VecEnv| {
        env.reset(11).expect("reset");
        let mut stats = Vec::new();
        while !agent.ready() {
            let obs = env.obs().to_vec();
            let act = agent.act(&obs, ltc_core::ActMode::Explore).expect("act");
            let step = env.step(&act).expect("step").clone();
            agent
                .observe(&ltc_core::Transition {
                    obs: &obs,
                    actions: &act,
                    rewards: &step.rewards,
                    terminated: &step.terminated,
                    truncated: &step.truncated,
                    final_obs: &step.final_obs,
                    next_obs: env.obs(),
                })
                .expect("observe");
        }
        agent.set_progress(300, 1000);
        stats.push(agent.update().expect("update"));
        stats
    };
    drive(a.as_mut(), &mut env);
    a.save(&dir).expect("save");
    b.load(&dir).expect("load");
    let sa = drive(a.as_mut(), &mut env);
    let sb = drive(b.as_mut(), &mut env);
    assert_eq!(sa, sb);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn estimators_that_need_ltc_are_rejected_for_ppo_and_gae_for_ltc() {
    let err = algo("ppo", "hybrid", [0.8, 0.1, 0.1])
        .validate()
        .expect_err("ppo + hybrid");
    assert!(err.to_string().contains("beta1"), "{err}");
    let err = algo("ltc", "gae", [0.8, 0.1, 0.1])
        .validate()
        .expect_err("ltc + gae");
    assert!(err.to_string().contains("hybrid"), "{err}");
    let err = algo("ltc", "hybrid", [0.8, 0.3, 0.1])
        .validate()
        .expect_err("betas sum to 1.2");
    assert!(err.to_string().contains("algo.ltc.beta2 = 0.3"), "{err}");
}

/// A downstream estimator: Monte-Carlo returns (λ = 1) minus the value, bootstrapping at truncation.
struct MonteCarlo {
    gamma: f32,
}

impl AdvantageEstimator for MonteCarlo {
    fn name(&self) -> &str {
        "test_monte_carlo"
    }
    fn estimate(&self, view: &RolloutView<'_>) -> CoreResult<Advantages> {
        ltc_core::gae(view, self.gamma, 1.0)
    }
}

fn build_mc(p: &EstimatorParams) -> CoreResult<Box<dyn AdvantageEstimator>> {
    Ok(Box::new(MonteCarlo { gamma: p.gamma }))
}

#[test]
fn a_registered_estimator_is_selected_by_name() {
    let entry = EstimatorEntry {
        name: "test_monte_carlo",
        description: "Monte-Carlo returns",
        build: build_mc,
    };
    register_estimator(entry).expect("register");
    assert!(register_estimator(entry).is_err(), "a name is taken once");
    assert!(
        estimator_entries()
            .iter()
            .any(|e| e.name == "test_monte_carlo")
    );
    let rows = run(&algo("ppo", "test_monte_carlo", [0.8, 0.1, 0.1]), 2, 256);
    let gae = run(&algo("ppo", "gae", [0.8, 0.1, 0.1]), 2, 256);
    assert_eq!(rows.len(), gae.len());
    assert_ne!(column(&rows, "policy_loss"), column(&gae, "policy_loss"));
}
