//! The object's origin is the model's own origin, the point the authors' start and goal poses refer to: on
//! Underarm an object lying on the catcher's palm has its origin within the success distance (3 cm) of the goal.
//! Two ignored tests hold the full object × task checks (no overlap with the thrower at the start pose;
//! resting within 3 cm of the goal on every task), which the authors' poses do not meet.

use ltc_envs::catch::{CatchConfig, CatchEnv, Task, build_catch_env};
use ltc_envs::hand::HandConfig;
use ltc_envs::objects::{ObjectsConfig, RandomizationConfig, SplitSelection};
use rapier3d::math::{Pose, Rotation, Vector};
use rapier3d::parry::query::{self, ShapeCastOptions};
use rapier3d::parry::shape::Shape;

/// All 20 objects, at scale 1, at the nominal start pose (no position noise, identity orientation).
fn objects() -> ObjectsConfig {
    ObjectsConfig {
        split: SplitSelection::All,
        randomization: RandomizationConfig {
            scale: [1.0, 1.0],
            position_noise: 0.0,
            random_orientation: false,
            ..RandomizationConfig::default()
        },
        ..ObjectsConfig::default()
    }
}

fn env(task: Task, index: usize) -> CatchEnv {
    build_catch_env(
        &CatchConfig::for_task(task),
        &HandConfig::default(),
        &objects(),
        index,
        20,
    )
    .expect("build")
}

/// Smallest distance between `shape` at `pose` and the colliders of hand `hand` (0 when they overlap).
fn distance_to_hand(e: &CatchEnv, hand: usize, shape: &dyn Shape, pose: &Pose) -> f32 {
    let w = e.world();
    e.hands()[hand]
        .colliders()
        .iter()
        .map(|&h| {
            let c = &w.colliders[h];
            query::distance(pose, shape, c.position(), c.shape())
                .expect("supported shapes")
                .distance
        })
        .fold(f32::INFINITY, |a, b| a.min(b))
}

/// Every object × task at the nominal start pose. Not met by the authors' poses (nearly every object overlaps the
/// thrower's fingers on Overarm, Overarm2Abreast and Overarmrightleft45; the bulky ones on the others); run with
/// `--ignored` to list them.
#[test]
#[ignore = "the authors' start poses overlap the thrower for many objects; see the doc comment"]
fn no_object_overlaps_the_thrower_at_its_start_pose() {
    let mut overlaps = Vec::new();
    for task in Task::ALL {
        for index in 0..20 {
            let e = env(task, index);
            let (pos, rot, _, _) = e.object_state().expect("object");
            assert_eq!(pos, e.params().object_start, "nominal start");
            let shape = e.object().scaled_shape(1.0);
            let d = distance_to_hand(&e, 0, shape.as_ref(), &Pose::from_parts(pos, rot));
            if d <= 0.0 {
                overlaps.push(format!("{} / {}", task.id(), e.object().name));
            }
        }
    }
    assert!(overlaps.is_empty(), "overlapping the thrower: {overlaps:?}");
}

/// The orientation that lays the object on the catcher's palm on its largest face: its smallest bounding-box axis
/// along the palm normal.
fn lying_on_palm(catcher: Rotation, extents: [f32; 3]) -> Rotation {
    let axis = (0..3)
        .min_by(|&a, &b| extents[a].total_cmp(&extents[b]).then(b.cmp(&a)))
        .expect("three axes");
    let to_z = match axis {
        0 => Rotation::from_rotation_y(-std::f32::consts::FRAC_PI_2),
        1 => Rotation::from_rotation_x(std::f32::consts::FRAC_PI_2),
        _ => Rotation::IDENTITY,
    };
    catcher * to_z
}

/// Distance from the goal of the object's origin when it lies on the catcher's palm: lowered along the palm normal
/// from 15 cm above the goal until it touches the catcher.
fn resting_distance(e: &CatchEnv) -> f32 {
    let p = e.params();
    let normal = p.catcher.rot * Vector::Z;
    let rot = lying_on_palm(p.catcher.rot, e.object().extents);
    let shape = e.object().scaled_shape(1.0);
    let start = Pose::from_parts(p.goal + normal * 0.15, rot);
    let w = e.world();
    let toi = e.hands()[1]
        .colliders()
        .iter()
        .filter_map(|&h| {
            let c = &w.colliders[h];
            query::cast_shapes(
                &start,
                -normal,
                shape.as_ref(),
                c.position(),
                Vector::ZERO,
                c.shape(),
                ShapeCastOptions::with_max_time_of_impact(0.3),
            )
            .expect("supported shapes")
            .map(|hit| hit.time_of_impact)
        })
        .fold(f32::INFINITY, |a, b| a.min(b));
    assert!(
        toi.is_finite() && toi > 0.0,
        "{}: toi {toi}",
        e.object().name
    );
    (start.translation - normal * toi).distance(p.goal)
}

/// On Underarm (the catcher palm up, the goal on its palm) every object that is thin enough lies with its origin
/// within the success distance of the goal; measured about its bounding-box centre (the old convention) the apple
/// and the other fruits were 4 cm or more away.
#[test]
fn on_underarm_an_object_resting_on_the_palm_is_within_the_success_distance() {
    let fit = [
        "apple",
        "banana",
        "poker",
        "pear",
        "peach",
        "sugar",
        "pen",
        "stapler",
        "strawberry",
        "lemon",
        "orange",
        "plate",
        "fork",
        "remote",
    ];
    let mut far = Vec::new();
    for index in 0..20 {
        let e = env(Task::Underarm, index);
        if !fit.contains(&e.object().name.as_str()) {
            continue;
        }
        let d = resting_distance(&e);
        if d > e.config().success.distance_tolerance {
            far.push(format!("{}: {d:.3} m", e.object().name));
        }
    }
    assert!(far.is_empty(), "{far:?}");
}

/// Every object × task (the full check). Not met by the authors' poses: the Overarm-family start
/// (0, 0.05, 0.98) overlaps the thrower's fingers for nearly every object, the Abreast-family goals lie 5–10 cm from
/// the catcher's palm surface, and the bulky objects (mug, cup, bowl, pie, washer) rest with their origin more than
/// 3 cm above any palm. Run with `--ignored` to list the failures.
#[test]
#[ignore = "the authors' start and goal poses do not meet it for every object; see the doc comment"]
fn every_object_rests_within_the_success_distance_on_every_task() {
    let mut far = Vec::new();
    for task in Task::ALL {
        for index in 0..20 {
            let e = env(task, index);
            let d = resting_distance(&e);
            if d > e.config().success.distance_tolerance {
                far.push(format!("{} / {}: {d:.3} m", task.id(), e.object().name));
            }
        }
    }
    assert!(
        far.is_empty(),
        "resting origin further than 3 cm from the goal: {far:#?}"
    );
}
