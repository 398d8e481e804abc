//! The task table: ids, the authors' poses reproduce the §6.0 palm positions, the two derived poses, and the
//! `[env.catch]` config (TOML, unknown keys, validation, overrides).

#![allow(clippy::approx_constant)] // the authors' 3.14 / 3.1415 are not π

use ltc_envs::catch::{CatchConfig, DriftPoint, HandPose, Task};
use ltc_envs::{EnvConfig, env_entries};
use rapier3d::math::{Rotation, Vector};

fn close(a: Vector, b: [f32; 3], tol: f32) -> bool {
    a.distance(Vector::from_array(b)) < tol
}

#[test]
fn ids_round_trip_and_are_registered() {
    let ids: Vec<&str> = Task::ALL.iter().map(|t| t.id()).collect();
    assert_eq!(
        ids,
        [
            "overarm",
            "overarm2abreast",
            "under2overarm",
            "abreast",
            "underarm",
            "overarmout45",
            "abreastin45",
            "overarmrightleft45"
        ]
    );
    for t in Task::ALL {
        assert_eq!(Task::from_id(t.id()), Some(t));
        assert!(env_entries().iter().any(|e| e.id == t.id()));
        // The task is named by `env.id` only; `[env.catch]` has no `task` key.
        let toml = format!("task = \"{}\"", t.id());
        assert!(toml::from_str::<CatchConfig>(&toml).is_err());
    }
    assert_eq!(Task::from_id("catch"), None);
}

#[test]
fn authors_poses_put_the_palms_where_the_facts_say() {
    // bidexhands-facts §6.0: world palm positions with joints at 0 (±3 mm: the facts round to mm). The Abreast catcher
    // is at y = −1.12 in DexCatch (the facts give −1.154 for Bi-DexHands, whose catcher is at −1.15).
    let cases: [(Task, [f32; 3], [f32; 3]); 5] = [
        (
            Task::Abreast,
            [-0.29, -0.546, 0.491],
            [-0.29, -1.124, 0.491],
        ),
        (Task::Overarm, [0.0, 0.039, 0.788], [0.0, -0.639, 0.788]),
        (
            Task::Under2Overarm,
            [0.0, -0.29, 0.49],
            [0.0, -0.939, 0.788],
        ),
        (
            Task::Overarm2Abreast,
            [0.0, 0.039, 0.788],
            [-0.29, -0.754, 0.491],
        ),
        (
            Task::Overarmout45,
            [0.0, 0.229, 0.678],
            [0.0, -0.529, 0.678],
        ),
    ];
    for (task, thrower, catcher) in cases {
        let p = task.params();
        assert!(
            close(p.thrower.palm(), thrower, 3e-3),
            "{}: thrower palm {:?}",
            task.id(),
            p.thrower.palm()
        );
        assert!(
            close(p.catcher.palm(), catcher, 3e-3),
            "{}: catcher palm {:?}",
            task.id(),
            p.catcher.palm()
        );
    }
    let u = Task::Underarm.params();
    assert!(close(u.catcher.palm(), [0.0, -0.86, 0.49], 3e-3));
    assert!(
        close(u.object_start, [0.0, -0.42, 0.54], 1e-6) && close(u.goal, [0.0, -0.79, 0.50], 1e-6)
    );
}

#[test]
fn derived_poses_turn_the_parent_hands_about_their_palms() {
    let turn_z = Rotation::from_rotation_z(std::f32::consts::FRAC_PI_4);
    for (task, parent, axis) in [
        (Task::Abreastin45, Task::Abreast, 'z'),
        (Task::Overarmrightleft45, Task::Overarm, 'y'),
    ] {
        let (d, p) = (task.params(), parent.params());
        assert!(
            d.thrower.palm().distance(p.thrower.palm()) < 1e-5,
            "{}: palm moved",
            task.id()
        );
        assert!(d.catcher.palm().distance(p.catcher.palm()) < 1e-5);
        let turn = |a: f32| {
            if axis == 'z' {
                Rotation::from_rotation_z(a)
            } else {
                Rotation::from_rotation_y(a)
            }
        };
        let q = d.thrower.rot * p.thrower.rot.inverse();
        assert!(
            q.angle_between(turn(std::f32::consts::FRAC_PI_4)) < 1e-3,
            "{}: thrower turn",
            task.id()
        );
        let q = d.catcher.rot * p.catcher.rot.inverse();
        assert!(
            q.angle_between(turn(-std::f32::consts::FRAC_PI_4)) < 1e-3,
            "{}: catcher turn",
            task.id()
        );
        // The object keeps its distance to the thrower's palm, the goal to the catcher's.
        let dist = |a: Vector, b: Vector| a.distance(b);
        assert!(
            (dist(d.object_start, d.thrower.palm()) - dist(p.object_start, p.thrower.palm())).abs()
                < 1e-5
        );
        assert!((dist(d.goal, d.catcher.palm()) - dist(p.goal, p.catcher.palm())).abs() < 1e-5);
        eprintln!(
            "{}: thrower {:?} catcher {:?} object {:?} goal {:?}",
            task.id(),
            d.thrower.pos,
            d.catcher.pos,
            d.object_start,
            d.goal
        );
    }
    // The numbers documented in `catch::task`.
    let a = Task::Abreastin45.params();
    assert!(
        close(a.thrower.pos, [-0.0824, -0.3439, 0.5], 2e-4),
        "{:?}",
        a.thrower.pos
    );
    assert!(
        close(a.catcher.pos, [-0.0821, -1.3262, 0.5], 2e-4),
        "{:?}",
        a.catcher.pos
    );
    assert!(
        close(a.object_start, [-0.3723, -0.6904, 0.54], 2e-4),
        "{:?}",
        a.object_start
    );
    assert!(
        close(a.goal, [-0.3932, -1.0575, 0.45], 2e-4),
        "{:?}",
        a.goal
    );
    let expected = HandPose::euler_zyx([0.0; 3], 0.0, 0.3925, -1.57 + std::f32::consts::FRAC_PI_4);
    assert!(a.thrower.rot.angle_between(expected.rot) < 1e-3);
    assert!(
        a.thrower
            .rot
            .angle_between(turn_z * Task::Abreast.params().thrower.rot)
            < 1e-3
    );
    let o = Task::Overarmrightleft45.params();
    let euler_t = HandPose::euler_zyx([0.0; 3], 1.67, 3.14 + std::f32::consts::FRAC_PI_4, 0.0);
    let euler_c = HandPose::euler_zyx([0.0; 3], 1.67, 3.14 + std::f32::consts::FRAC_PI_4, 3.1415);
    assert!(
        o.thrower.rot.angle_between(euler_t.rot) < 1e-3
            && o.catcher.rot.angle_between(euler_c.rot) < 1e-3
    );
    assert!(
        close(o.thrower.pos, [-0.2035, 0.0, 0.5839], 2e-4),
        "{:?}",
        o.thrower.pos
    );
    assert!(
        close(o.catcher.pos, [0.2035, -0.6, 0.5839], 2e-4),
        "{:?}",
        o.catcher.pos
    );
    assert!(
        close(o.object_start, [0.1359, 0.05, 0.9233], 2e-4),
        "{:?}",
        o.object_start
    );
    assert!(
        close(o.goal, [-0.1218, -0.62, 0.9092], 2e-4),
        "{:?}",
        o.goal
    );
}

#[test]
fn per_task_constants_follow_the_authors_table() {
    for t in Task::ALL {
        let p = t.params();
        let k = if matches!(t, Task::Overarm | Task::Under2Overarm | Task::Overarmout45) {
            0.1
        } else {
            0.2
        };
        assert_eq!(p.reward_k, k, "{}", t.id());
        assert_eq!(
            p.return_threshold,
            if t == Task::Under2Overarm { 20.0 } else { 15.0 }
        );
    }
    let a = Task::Abreast.params().reset;
    assert_eq!(a.z_min, 0.2);
    assert_eq!(a.thrower_drift.map(|d| d.point), Some(DriftPoint::Palm));
    let u = Task::Underarm.params().reset;
    assert_eq!(
        (u.z_min, u.z_max, u.dx_max, u.y_range),
        (0.1, Some(1.5), Some(0.3), Some([-1.2, -0.35]))
    );
    assert_eq!(u.catcher_drift.map(|d| d.max_dist), Some(0.2));
    assert_eq!(Task::Overarmout45.params().bonus_tolerance, Some(0.01));
    assert_eq!(Task::Overarm.params().bonus_tolerance, None);
}

#[test]
fn config_parses_validates_and_overrides() {
    let mut c: CatchConfig = toml::from_str(
        "episode_length = 50\n[reward]\nk = 0.3\n[reset]\nthrower_drift = 0.15\n[physics]\nsubsteps = 1",
    )
    .expect("parse");
    c.task = Task::Abreast;
    c.validate().expect("valid");
    let p = c.resolved();
    assert_eq!((p.reward_k, p.dist_scale), (0.3, 50.0));
    assert_eq!(p.reset.thrower_drift.map(|d| d.max_dist), Some(0.15));
    assert_eq!(c.physics.substeps, 1);
    let e = toml::from_str::<CatchConfig>("[reward]\nkk = 1")
        .expect_err("unknown key")
        .to_string();
    assert!(e.contains("kk"), "{e}");
    let bad = CatchConfig {
        episode_length: 0,
        ..CatchConfig::default()
    };
    assert_eq!(
        bad.validate().expect_err("rejected").key,
        "env.catch.episode_length"
    );
    let mut bad = CatchConfig::default();
    bad.reward.k = Some(f32::NAN);
    assert_eq!(
        bad.validate().expect_err("rejected").key,
        "env.catch.reward.k"
    );
    // The broad phase needs a positive margin (a zero one would miss new pairs), the prediction distance a finite one.
    let mut bad = CatchConfig::default();
    bad.physics.broad_phase_margin = 0.0;
    assert_eq!(
        bad.validate().expect_err("rejected").key,
        "env.catch.physics.broad_phase_margin"
    );
    let mut bad = CatchConfig::default();
    bad.physics.prediction_distance = f32::INFINITY;
    assert_eq!(
        bad.validate().expect_err("rejected").key,
        "env.catch.physics.prediction_distance"
    );
    let c: CatchConfig =
        toml::from_str("[physics]\nprediction_distance = 0.002\nbroad_phase_margin = 0.01")
            .expect("parse");
    c.validate().expect("valid");
    let mut world = rapier3d::pipeline::PhysicsWorld::new();
    c.physics.solver().apply(&mut world);
    assert_eq!(world.integration_parameters.prediction_distance(), 0.002);
    assert_eq!(world.broad_phase.change_detection_margin, Some(0.01));
    let env: EnvConfig =
        toml::from_str("id = \"overarm\"\n[catch]\nepisode_length = 80").expect("env table");
    env.validate().expect("valid env");
    let env: EnvConfig = toml::from_str("id = \"overarm3\"").expect("env table");
    assert!(
        env.validate()
            .expect_err("unknown")
            .message
            .contains("overarmrightleft45")
    );
}
