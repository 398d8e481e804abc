//! `success_caught` and its contact scalars on the real env: an object resting on the thrower touches it and has
//! not flown; the same object lifted above the catcher and let fall flies, lands on the catcher and, resting there
//! at the time limit with the return threshold reached, counts as caught; an object held on the thrower never does.

use ltc_core::{Env, StepOutcome};
use ltc_envs::catch::{ACT_DIM, CatchConfig, CatchEnv, Task, build_catch_env};
use ltc_envs::hand::HandConfig;
use ltc_envs::objects::ObjectsConfig;
use rapier3d::math::Vector;

fn underarm(index: usize) -> CatchEnv {
    let mut cfg = CatchConfig::for_task(Task::Underarm);
    // Only the time limit ends an episode: the test moves the object by hand. The object rolls off the open
    // catcher at ~step 30, so the episode ends at 20.
    cfg.episode_length = 20;
    cfg.reset.z_min = Some(-1.0);
    cfg.reset.thrower_drift = Some(10.0);
    cfg.reset.catcher_drift = Some(10.0);
    cfg.reset.dx_max = Some(10.0);
    // Reached by a few steps at the goal in any orientation: the flight condition is what is tested.
    cfg.success.return_threshold = Some(1.0);
    build_catch_env(
        &cfg,
        &HandConfig::default(),
        &ObjectsConfig::default(),
        0,
        index,
        9,
    )
    .expect("build")
}

fn scalar(out: &StepOutcome, name: &str) -> f64 {
    out.info
        .scalar(name)
        .unwrap_or_else(|| panic!("no scalar {name}"))
}

/// The actions that hold both hands' joints at their start pose (all joints 0) with no base wrench.
fn hold_start_joints(e: &CatchEnv) -> [f32; ACT_DIM] {
    let mut a = [0.0; ACT_DIM];
    for (i, hand) in e.hands().iter().enumerate() {
        for (k, s) in hand.actuators().iter().enumerate() {
            a[26 * i + 6 + k] =
                (2.0 * (0.0 - s.lower) / (s.upper - s.lower) - 1.0).clamp(-1.0, 1.0);
        }
    }
    a
}

#[test]
fn an_object_dropped_onto_the_catcher_flies_and_counts_as_caught() {
    let mut e = underarm(0);
    let mut obs = vec![0.0; e.spec().obs_dim];
    e.reset(Some(3), &mut obs).expect("reset");
    let start = e.object_state().expect("object").0;
    let a = hold_start_joints(&e);
    let mut out = e.step(&a, &mut obs).expect("step");
    for _ in 0..4 {
        out = e.step(&a, &mut obs).expect("step");
    }
    assert_eq!(scalar(&out, "touch_thrower"), 1.0, "resting on the thrower");
    assert_eq!(scalar(&out, "touch_catcher"), 0.0);
    assert_eq!(scalar(&out, "flight_steps"), 0.0);
    assert_eq!(scalar(&out, "catcher_touched"), 0.0);
    // Lifted 12 cm above the goal along the catcher's palm normal and let fall: ~7 control steps in the air, then
    // it rests on the open palm.
    let palm = e.palm_bodies()[1];
    let n = *e.world().bodies[palm].rotation() * Vector::NEG_Y;
    let rot = e.object_state().expect("object").1;
    e.place_object(e.params().goal + n * 0.12, rot, Vector::ZERO, Vector::ZERO);
    for t in 5..20 {
        out = e.step(&a, &mut obs).expect("step");
        assert!(
            !out.terminated,
            "step {t}: reset cause {}",
            scalar(&out, "reset_cause")
        );
        assert_eq!(out.truncated, t == 19);
        if t < 19 {
            assert_eq!(scalar(&out, "success_caught"), 0.0, "only the last step");
        }
    }
    let flight = scalar(&out, "flight_steps");
    assert!((6.0..=12.0).contains(&flight), "flight of {flight} steps");
    assert_eq!(scalar(&out, "touch_catcher"), 1.0, "landed on the catcher");
    assert_eq!(scalar(&out, "touch_thrower"), 0.0);
    assert_eq!(scalar(&out, "success_return"), 1.0, "rested near the goal");
    assert_eq!(scalar(&out, "success_caught"), 1.0);
    // It met the catcher at the goal: the whole way from its start.
    assert_eq!(scalar(&out, "catcher_touched"), 1.0);
    assert_eq!(scalar(&out, "steps_since_catcher"), 0.0, "resting on it");
    let at_goal = scalar(&out, "catch_goal_dist");
    assert!(
        at_goal < 0.08,
        "first met the catcher {at_goal} m from the goal"
    );
    let travel = scalar(&out, "catch_travel");
    let whole_way = f64::from((e.params().goal - start).length());
    assert!(
        (travel - whole_way).abs() <= at_goal + 0.01,
        "travelled {travel} m of {whole_way}"
    );
}

#[test]
fn an_object_held_on_the_thrower_never_counts_as_caught() {
    let mut cfg = CatchConfig::for_task(Task::Underarm);
    // A threshold that holding alone reaches, so that only the flight condition can say no.
    cfg.success.return_threshold = Some(0.2);
    cfg.episode_length = 20;
    let mut e = build_catch_env(
        &cfg,
        &HandConfig::default(),
        &ObjectsConfig::default(),
        0,
        0,
        9,
    )
    .expect("build");
    let mut obs = vec![0.0; e.spec().obs_dim];
    e.reset(Some(3), &mut obs).expect("reset");
    let a = hold_start_joints(&e);
    for t in 0..20 {
        let out = e.step(&a, &mut obs).expect("step");
        // Placed clear of the palm at the start, the object lands on it within a few steps.
        if t >= 5 {
            assert_eq!(scalar(&out, "touch_thrower"), 1.0, "step {t}");
        }
        assert_eq!(scalar(&out, "flight_steps"), 0.0, "step {t}");
        assert_eq!(scalar(&out, "success_caught"), 0.0, "step {t}");
        assert_eq!(scalar(&out, "catcher_touched"), 0.0, "step {t}");
        assert_eq!(scalar(&out, "catch_travel"), 0.0, "step {t}");
        assert_eq!(scalar(&out, "steps_since_catcher"), 0.0, "step {t}");
        if t == 19 {
            assert!(out.truncated, "ran to the time limit");
            assert_eq!(
                scalar(&out, "success_return"),
                1.0,
                "return {}",
                scalar(&out, "episode_return")
            );
        }
    }
}
