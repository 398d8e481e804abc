//! How far and how fast can the thrower throw? A cross-entropy search over open-loop throws: the thrower holds
//! `PHASES` actions for `PHASE` control steps each, then zero actions; the catcher stays at zero actions. `reach`
//! scores a throw by the object's closest approach to the goal before a reset rule ends the episode (100 steps at
//! most); `speed` by the object's speed when it last left the thrower's hand. Printed per task and object: the
//! best throw's approach, launch speed, contact-free flight and episode return. A search finds throws, it does not
//! bound them from above: compare tasks with it (Underarm, which PPO learns here, is the control), not with physics.
//!
//! `cargo run --release -p ltc-envs --example throw_reach -- [reach|speed] [scales=T,O] [TASK...]` (default:
//! reach, the tasks' own base force and torque scales, underarm under2overarm)

// A diagnostic binary: its output is the point.
#![allow(clippy::print_stdout, clippy::print_stderr)]

use ltc_core::Env;
use ltc_envs::catch::{CatchConfig, CatchEnv, Task, build_catch_env};
use ltc_envs::hand::HandConfig;
use ltc_envs::objects::ObjectsConfig;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

/// Control steps each of the thrower's held actions lasts.
const PHASE: usize = 8;
/// Held thrower actions (26 values each) before the thrower goes to zero actions.
const PHASES: usize = 3;
const PARAMS: usize = 26 * PHASES;
const POP: usize = 128;
const ELITE: usize = 12;
const ITERS: usize = 50;

struct Outcome {
    best_dist: f32,
    launch_speed: f32,
    flight: usize,
    ret: f32,
}

fn rollout(env: &mut CatchEnv, params: &[f32], obs: &mut [f32]) -> Outcome {
    env.reset(Some(1), obs).expect("reset");
    let goal = env.params().goal;
    let mut action = [0.0f32; 52];
    let (mut best_dist, mut launch_speed, mut flight, mut ret) = (f32::MAX, 0.0, 0, 0.0);
    let mut was_touching = true;
    for k in 0..100 {
        let phase = k / PHASE;
        if phase < PHASES {
            action[..26].copy_from_slice(&params[26 * phase..26 * (phase + 1)]);
        } else {
            action[..26].fill(0.0);
        }
        let out = env.step(&action, obs).expect("step");
        ret += out.reward;
        let (p, _, v, _) = env.object_state().expect("object");
        best_dist = best_dist.min((p - goal).length());
        let touching = out.info.scalar("touch_thrower").expect("touch_thrower") > 0.5;
        if was_touching && !touching {
            launch_speed = v.length();
        }
        was_touching = touching;
        flight = flight.max(out.info.scalar("flight_steps").expect("flight_steps") as usize);
        if out.terminated || out.truncated {
            break;
        }
    }
    Outcome {
        best_dist,
        launch_speed,
        flight,
        ret,
    }
}

/// What the search optimises.
#[derive(Clone, Copy, PartialEq)]
enum Goal {
    /// The object's closest approach to the goal (smaller is better).
    Reach,
    /// The object's speed when it last left the thrower's hand (larger is better).
    Speed,
}

fn score(o: &Outcome, goal: Goal) -> f32 {
    match goal {
        Goal::Reach => o.best_dist,
        Goal::Speed => -o.launch_speed,
    }
}

fn search(task: Task, index: usize, goal: Goal, scales: Option<(f32, f32)>) {
    let mut cfg = CatchConfig::for_task(task);
    if let Some((t, o)) = scales {
        cfg.action.transition_scale = Some(t);
        cfg.action.orientation_scale = Some(o);
    }
    let mut env = build_catch_env(
        &cfg,
        &HandConfig::default(),
        &ObjectsConfig::default(),
        0,
        index,
        9,
    )
    .expect("build the catch env");
    let mut obs = vec![0.0; env.spec().obs_dim];
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let (mut mean, mut std) = (vec![0.0f32; PARAMS], vec![0.6f32; PARAMS]);
    let mut best: Option<(Vec<f32>, Outcome)> = None;
    for _ in 0..ITERS {
        let mut scored: Vec<(f32, Vec<f32>)> = (0..POP)
            .map(|_| {
                let x: Vec<f32> = (0..PARAMS)
                    .map(|i| {
                        let z: f32 = StandardNormal.sample(&mut rng);
                        (mean[i] + std[i] * z).clamp(-1.0, 1.0)
                    })
                    .collect();
                let o = rollout(&mut env, &x, &mut obs);
                let s = score(&o, goal);
                if best.as_ref().is_none_or(|(_, b)| s < score(b, goal)) {
                    best = Some((x.clone(), o));
                }
                (s, x)
            })
            .collect();
        scored.sort_by(|a, b| a.0.total_cmp(&b.0));
        for i in 0..PARAMS {
            let m = scored[..ELITE].iter().map(|(_, x)| x[i]).sum::<f32>() / ELITE as f32;
            let v = scored[..ELITE]
                .iter()
                .map(|(_, x)| (x[i] - m).powi(2))
                .sum::<f32>()
                / ELITE as f32;
            mean[i] = m;
            std[i] = v.sqrt().max(0.05);
        }
    }
    let (_, o) = best.expect("at least one rollout");
    let (start, target) = (env.params().object_start, env.params().goal);
    println!(
        "{:<14} {:<8} start–goal {:.3} m  best approach {:.3} m  launch {:.2} m/s  flight {:>2} steps  return {:.1}",
        task.id(),
        env.object().name,
        (target - start).length(),
        o.best_dist,
        o.launch_speed,
        o.flight,
        o.ret
    );
}

fn main() {
    let mut args: Vec<String> = std::env::args().skip(1).collect();
    let goal = if args.first().is_some_and(|a| a == "speed") {
        args.remove(0);
        Goal::Speed
    } else {
        if args.first().is_some_and(|a| a == "reach") {
            args.remove(0);
        }
        Goal::Reach
    };
    let mut scales = None;
    if let Some(i) = args.iter().position(|a| a.starts_with("scales=")) {
        let v: Vec<f32> = args.remove(i)["scales=".len()..]
            .split(',')
            .map(|x| x.parse().expect("scales=TRANSITION,ORIENTATION"))
            .collect();
        scales = Some((v[0], v[1]));
    }
    let names = if args.is_empty() {
        vec!["underarm".to_string(), "under2overarm".to_string()]
    } else {
        args
    };
    for name in names {
        let task = Task::from_id(&name).expect("a catch task id");
        // Env indices 0, 1, 2 of 9 get the first three training objects.
        for index in [0usize, 1, 2] {
            search(task, index, goal, scales);
        }
    }
}
