//! How the object behaves at zero actions under each step configuration: for Underarm (object on the palm),
//! Abreast and Overarm (vertical hands) and three objects, 1.5 s from the task's start, printed per
//! (physics steps × solver iterations, dynamics refreshed per iteration or held).
//!
//! `cargo run --release -p ltc-envs --example rest_probe`

// A diagnostic binary: its output is the point.
#![allow(clippy::print_stdout, clippy::print_stderr)]

use ltc_core::Env;
use ltc_envs::catch::{CatchConfig, Task, build_catch_env};
use ltc_envs::hand::HandConfig;
use ltc_envs::objects::ObjectsConfig;

fn main() {
    let configs = [
        (2, 1, true),
        (1, 2, false),
        (1, 2, true),
        (1, 1, true),
        (4, 1, true),
    ];
    for (substeps, iterations, per_substep) in configs {
        for task in [Task::Underarm, Task::Abreast, Task::Overarm] {
            let mut cfg = CatchConfig::for_task(task);
            cfg.physics.substeps = substeps;
            cfg.physics.num_solver_iterations = iterations;
            cfg.physics.multibody_dynamics_per_substep = per_substep;
            // Env indices 0, 3, 12 of 20 get the apple, the banana and the mug.
            for index in [0usize, 3, 12] {
                let mut env = build_catch_env(
                    &cfg,
                    &HandConfig::default(),
                    &ObjectsConfig::default(),
                    0,
                    index,
                    20,
                )
                .expect("build the catch env");
                let mut obs = vec![0.0; env.spec().obs_dim];
                env.reset(Some(1), &mut obs).expect("reset");
                let p0 = env.object_state().expect("object").0;
                let mut ended = None;
                for k in 0..90 {
                    let out = env.step(&[0.0; 52], &mut obs).expect("step");
                    if (out.terminated || out.truncated) && ended.is_none() {
                        ended = Some(k);
                    }
                }
                let (p, _, v, w) = env.object_state().expect("object");
                println!(
                    "{substeps}x{iterations} refreshed={per_substep:<5} {:<8} {:<7} moved {:.4} m  dz {:+.4} m  |v| {:.4} m/s  |w| {:.3} rad/s  reset rule at step {ended:?}",
                    task.id(),
                    env.object().name,
                    (p - p0).length(),
                    p.z - p0.z,
                    v.length(),
                    w.length()
                );
            }
        }
    }
}
