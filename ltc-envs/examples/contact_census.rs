//! Per-object cost of a catch env step: steps one env per object with random actions and prints µs per step, the
//! object's active contact pairs and solver contact points per step, the reset time and the hulls' vertex counts.
//!
//! `cargo run --release -p ltc-envs --example contact_census -- [TASK] [ENVS] [SUBSTEPS] [ITERS] [ONLY] [CCD] [PER_SUBSTEP] [IMPLICIT_CORIOLIS]`
//! (defaults: `underarm`, 20 envs over the train objects, the config's physics; `ONLY` an env index or `x` for all;
//! `CCD`, `PER_SUBSTEP`, `IMPLICIT_CORIOLIS` 1 or 0). The last column is a fingerprint of every observation of the run (FNV-1a over the
//! bits): a speed change that claims to be exact must leave it unchanged.

// A diagnostic binary: its output is the point.
#![allow(clippy::print_stdout, clippy::print_stderr)]

use ltc_core::Env;
use ltc_envs::catch::{CatchConfig, CatchEnv, Task, build_catch_env};
use ltc_envs::hand::HandConfig;
use ltc_envs::objects::ObjectsConfig;
use rand::{RngExt, SeedableRng};

fn arg(k: usize) -> Option<String> {
    std::env::args().nth(k)
}

fn main() {
    let id = arg(1).unwrap_or_else(|| "underarm".into());
    let Some(task) = Task::from_id(&id) else {
        eprintln!("unknown task {id}; allowed: {}", Task::allowed_ids());
        std::process::exit(2);
    };
    let count: usize = arg(2).and_then(|s| s.parse().ok()).unwrap_or(20);
    let mut cfg = CatchConfig::for_task(task);
    let p = &mut cfg.physics;
    p.substeps = arg(3).and_then(|s| s.parse().ok()).unwrap_or(p.substeps);
    p.num_solver_iterations = arg(4)
        .and_then(|s| s.parse().ok())
        .unwrap_or(p.num_solver_iterations);
    let only: Option<usize> = arg(5).and_then(|s| s.parse().ok());
    p.object_ccd = arg(6).map_or(p.object_ccd, |s| s == "1");
    p.multibody_dynamics_per_substep =
        arg(7).map_or(p.multibody_dynamics_per_substep, |s| s == "1");
    p.implicit_coriolis = arg(8).map_or(p.implicit_coriolis, |s| s == "1");
    let mut total = (0.0, 0);
    for index in (0..count).filter(|i| only.is_none_or(|o| o == *i)) {
        let mut env = build_catch_env(
            &cfg,
            &HandConfig::default(),
            &ObjectsConfig::default(),
            0,
            index,
            count,
        )
        .expect("build the catch env");
        let (us, pairs, points, resets, fingerprint) = random_steps(&mut env, 1500);
        let reset_us = time_resets(&mut env, 300);
        total = (total.0 + us, total.1 + 1);
        let w = env.world();
        // Vertices per hull piece; `capsule` for a capsule piece.
        let pieces: Vec<String> = w.bodies[env.object_body()]
            .colliders()
            .iter()
            .map(|&c| {
                let shape = w.colliders[c].shape();
                match ltc_envs::objects::polyhedron_of(shape) {
                    Some(h) => h.points().len().to_string(),
                    None if shape.as_capsule().is_some() => "capsule".into(),
                    None => "other".into(),
                }
            })
            .collect();
        println!(
            "{index:>2} {:<12} {us:>6.1} us/step  object pairs {pairs:>4.1} points {points:>5.1}  resets {resets:>3} ({reset_us:.1} us each)  pieces [{}]  obs {fingerprint:016x}",
            env.object().name,
            pieces.join(", ")
        );
    }
    println!("mean {:.1} us/step", total.0 / total.1.max(1) as f64);
}

/// Steps `n` random actions (resetting finished episodes); returns µs per step, the object's active contact pairs
/// and solver contact points per step, the number of resets and the observations' fingerprint.
fn random_steps(env: &mut CatchEnv, n: usize) -> (f64, f64, f64, usize, u64) {
    let mut obs = vec![0.0; env.spec().obs_dim];
    env.reset(Some(0), &mut obs).expect("reset");
    let mut rng = rand::rngs::StdRng::seed_from_u64(1);
    let obj = env.object_body();
    let (mut pairs, mut points, mut resets) = (0usize, 0usize, 0usize);
    let mut elapsed = std::time::Duration::ZERO;
    let mut fingerprint = 0xcbf2_9ce4_8422_2325_u64;
    for _ in 0..n {
        let a: Vec<f32> = (0..52).map(|_| rng.random_range(-1.0..1.0)).collect();
        let t = std::time::Instant::now();
        let out = env.step(&a, &mut obs).expect("step");
        if out.terminated || out.truncated {
            env.reset(None, &mut obs).expect("reset");
            resets += 1;
        }
        elapsed += t.elapsed();
        for x in &obs {
            fingerprint = (fingerprint ^ u64::from(x.to_bits())).wrapping_mul(0x0100_0000_01b3);
        }
        let w = env.world();
        for p in w.narrow_phase.contact_pairs() {
            let touches =
                |c: rapier3d::geometry::ColliderHandle| w.colliders[c].parent() == Some(obj);
            if p.has_any_active_contact() && (touches(p.collider1) || touches(p.collider2)) {
                pairs += 1;
                points += p
                    .manifolds()
                    .iter()
                    .map(|m| m.data.solver_contacts.len())
                    .sum::<usize>();
            }
        }
    }
    let f = n as f64;
    (
        elapsed.as_secs_f64() / f * 1e6,
        pairs as f64 / f,
        points as f64 / f,
        resets,
        fingerprint,
    )
}

/// µs per reset, over `n` resets.
fn time_resets(env: &mut CatchEnv, n: usize) -> f64 {
    let mut obs = vec![0.0; env.spec().obs_dim];
    let t = std::time::Instant::now();
    for _ in 0..n {
        env.reset(None, &mut obs).expect("reset");
    }
    t.elapsed().as_secs_f64() / n as f64 * 1e6
}
