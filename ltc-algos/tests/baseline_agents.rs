//! TRPO, SAC and DDPG on Pendulum: same seed → identical runs, save/load continues bit-identically (SAC and DDPG
//! with the replay buffer), warm-up then updates with fixed statistics keys, actions within bounds, oversized
//! replay rejected, TRPO's accepted steps within the KL bound.

use ltc_algos::{AlgoConfig, RunHooks, RunSettings, build_agent, train};
use ltc_core::{ActMode, Agent, MemoryRecorder, Transition, Value, VecEnv};
use ltc_envs::EnvConfig;

fn vec_env(n: usize) -> VecEnv {
    let cfg = EnvConfig::default();
    VecEnv::new(
        (0..n).map(|i| cfg.build(0, i, n).expect("env")).collect(),
        false,
    )
    .expect("vec env")
}

fn ddpg(hidden: usize) -> AlgoConfig {
    let mut a = AlgoConfig {
        name: "ddpg".into(),
        ..AlgoConfig::default()
    };
    a.ddpg.buffer_size = 10_000;
    a.ddpg.learning_starts = 100;
    a.ddpg.batch_size = 64;
    a.ddpg.hidden = vec![hidden, hidden];
    a
}

fn sac(hidden: usize) -> AlgoConfig {
    let mut a = AlgoConfig {
        name: "sac".into(),
        ..AlgoConfig::default()
    };
    a.sac.buffer_size = 10_000;
    a.sac.batch_size = 64;
    a.sac.hidden = vec![hidden, hidden];
    a
}

fn trpo(hidden: usize) -> AlgoConfig {
    let mut a = AlgoConfig {
        name: "trpo".into(),
        ..AlgoConfig::default()
    };
    a.trpo.num_steps = 25;
    a.trpo.batch_size = 16;
    a.trpo.n_critic_updates = 2;
    a.trpo.actor_hidden = vec![hidden, hidden];
    a.trpo.critic_hidden = vec![hidden, hidden];
    a
}

fn rows(cfg: &AlgoConfig, seed: u64, total: u64) -> Vec<Vec<(String, Value)>> {
    let (mut env, mut eval_env) = (vec_env(1), vec_env(2));
    let mut agent = build_agent(cfg, env.spec(), 1, seed).expect("agent");
    let mut rec = MemoryRecorder::default();
    let settings = RunSettings {
        total_env_steps: total,
        eval_every_steps: 0,
        checkpoint_every_steps: 0,
        log_every_steps: 100,
        eval_episodes: 2,
        eval_deterministic: true,
        reset_at_checkpoints: false,
        keep_checkpoints: 1,
    };
    let hooks = RunHooks {
        recorder: &mut rec,
        checkpoint_dir: None,
        progress: &mut |_| {},
    };
    train(
        agent.as_mut(),
        &mut env,
        &mut eval_env,
        &settings,
        seed,
        Default::default(),
        hooks,
    )
    .expect("train");
    rec.rows
        .iter()
        .map(|r| {
            r.iter()
                .filter(|(k, _)| k != "wall_s" && k != "env_steps_per_s")
                .cloned()
                .collect()
        })
        .collect()
}

#[test]
fn same_seed_gives_identical_runs_and_another_seed_differs() {
    for cfg in [sac(16), ddpg(16), trpo(16)] {
        let a = rows(&cfg, 1, 400);
        assert!(a.len() >= 3, "{}", a.len());
        assert_eq!(a, rows(&cfg, 1, 400), "{}", cfg.name);
        assert_ne!(a, rows(&cfg, 2, 400), "{}", cfg.name);
    }
}

/// Steps `agent` on `env` for `steps` vector steps, updating whenever it is ready; returns its update statistics.
fn drive(agent: &mut dyn Agent, env: &mut VecEnv, steps: usize) -> Vec<Vec<(&'static str, f64)>> {
    let mut stats = Vec::new();
    for _ in 0..steps {
        let obs = env.obs().to_vec();
        let act = agent.act(&obs, ActMode::Explore).expect("act");
        let s = env.step(&act).expect("step").clone();
        agent
            .observe(&Transition {
                obs: &obs,
                actions: &act,
                rewards: &s.rewards,
                terminated: &s.terminated,
                truncated: &s.truncated,
                final_obs: &s.final_obs,
                next_obs: env.obs(),
            })
            .expect("observe");
        if agent.ready() {
            stats.push(agent.update().expect("update"));
        }
    }
    stats
}

#[test]
fn save_and_load_continue_bit_identically() {
    for (cfg, updates) in [(sac(16), 50), (ddpg(16), 50), (trpo(16), 2)] {
        continue_after_load(&cfg, updates);
    }
}

/// Drives an agent 250 steps, saves it, loads it into an agent of another seed, and checks that both continue
/// with the same `updates` updates and the same actions.
fn continue_after_load(cfg: &AlgoConfig, updates: usize) {
    let cfg = cfg.clone();
    let dir = std::env::temp_dir().join(format!("ltc-{}-save-{}", cfg.name, std::process::id()));
    let mut env = vec_env(1);
    let mut a = build_agent(&cfg, env.spec(), 1, 3).expect("agent");
    env.reset(5).expect("reset");
    drive(a.as_mut(), &mut env, 250);
    a.save(&dir).expect("save");
    let mut b = build_agent(&cfg, env.spec(), 1, 8).expect("agent");
    b.load(&dir).expect("load");
    let (mut ea, mut eb) = (vec_env(1), vec_env(1));
    ea.reset(9).expect("reset");
    eb.reset(9).expect("reset");
    let sa = drive(a.as_mut(), &mut ea, 50);
    let sb = drive(b.as_mut(), &mut eb, 50);
    assert_eq!(sa.len(), updates, "{}", cfg.name);
    assert_eq!(sa, sb, "{}", cfg.name);
    let obs = ea.obs().to_vec();
    assert_eq!(
        a.act(&obs, ActMode::Deterministic).expect("a"),
        b.act(&obs, ActMode::Deterministic).expect("b")
    );
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn warm_up_is_uniform_then_the_policy_acts_within_bounds() {
    let cfg = sac(16);
    let mut env = vec_env(1);
    let mut agent = build_agent(&cfg, env.spec(), 1, 0).expect("agent");
    env.reset(0).expect("reset");
    let stats = drive(agent.as_mut(), &mut env, 150);
    // 100 warm-up steps, then one update per step.
    assert_eq!(stats.len(), 51);
    let keys: Vec<&str> = stats[0].iter().map(|(k, _)| *k).collect();
    assert_eq!(
        keys,
        [
            "actor_loss",
            "critic_loss",
            "ent_coef",
            "ent_coef_loss",
            "q_mean",
            "log_prob_mean"
        ]
    );
    let obs = env.obs().to_vec();
    for mode in [ActMode::Explore, ActMode::Deterministic] {
        let a = agent.act(&obs, mode).expect("act");
        assert!(a.iter().all(|x| (-2.0..=2.0).contains(x)), "{a:?}");
    }
}

#[test]
fn sac_and_ddpg_warm_up_until_their_replay_holds_learning_starts() {
    for cfg in [sac(16), ddpg(16)] {
        let mut env = vec_env(1);
        let mut agent = build_agent(&cfg, env.spec(), 1, 0).expect("agent");
        env.reset(0).expect("reset");
        assert!(agent.warming_up(), "{}: empty replay", cfg.name);
        drive(agent.as_mut(), &mut env, 99);
        assert!(agent.warming_up(), "{}: 99 of 100", cfg.name);
        drive(agent.as_mut(), &mut env, 1);
        assert!(!agent.warming_up(), "{}: 100 stored", cfg.name);
    }
}

#[test]
fn a_replay_buffer_that_does_not_fit_is_rejected_naming_the_key() {
    let (mut s, mut d) = (sac(16), ddpg(16));
    s.sac.buffer_size = usize::MAX / 1024;
    d.ddpg.buffer_size = usize::MAX / 1024;
    let env = vec_env(1);
    for cfg in [s, d] {
        let Err(err) = build_agent(&cfg, env.spec(), 1, 0) else {
            panic!("a replay of that size should not fit");
        };
        let key = format!("algo.{}.buffer_size", cfg.name);
        assert!(err.to_string().contains(&key), "{err}");
    }
}

#[test]
fn ddpg_warms_up_then_updates_every_step_within_bounds() {
    let mut env = vec_env(1);
    let mut agent = build_agent(&ddpg(16), env.spec(), 1, 0).expect("agent");
    env.reset(0).expect("reset");
    let stats = drive(agent.as_mut(), &mut env, 150);
    assert_eq!(stats.len(), 51);
    let keys: Vec<&str> = stats[0].iter().map(|(k, _)| *k).collect();
    assert_eq!(keys, ["actor_loss", "critic_loss", "q_mean"]);
    let obs = env.obs().to_vec();
    for mode in [ActMode::Explore, ActMode::Deterministic] {
        let a = agent.act(&obs, mode).expect("act");
        assert!(a.iter().all(|x| (-2.0..=2.0).contains(x)), "{a:?}");
    }
}

#[test]
fn trpo_steps_stay_in_the_trust_region_and_the_value_fit_improves() {
    let mut cfg = trpo(64);
    cfg.trpo.num_steps = 512;
    cfg.trpo.batch_size = 128;
    cfg.trpo.n_critic_updates = 10;
    cfg.trpo.gamma = 0.9;
    let mut env = vec_env(2);
    let mut agent = build_agent(&cfg, env.spec(), 2, 0).expect("agent");
    env.reset(1).expect("reset");
    let stats = drive(agent.as_mut(), &mut env, 512 * 24);
    assert_eq!(stats.len(), 24);
    let get = |s: &[(&str, f64)], k: &str| s.iter().find(|(n, _)| *n == k).expect(k).1;
    let mut accepted = 0;
    for s in &stats {
        let (kl, ok) = (get(s, "kl_divergence"), get(s, "line_search_success"));
        assert!(ok == 0.0 || ok == 1.0, "{ok}");
        if ok == 1.0 {
            accepted += 1;
            assert!(kl > 0.0 && kl < cfg.trpo.target_kl as f64, "{kl}");
        } else {
            assert_eq!(kl, 0.0);
        }
    }
    assert!(accepted >= 20, "{accepted} of 24 steps accepted");
    // 24 updates (12k steps per env pair) move the value loss down from its start.
    let first = get(&stats[0], "value_loss");
    let last = get(&stats[23], "value_loss");
    assert!(last < first, "value loss {first} → {last}");
}
