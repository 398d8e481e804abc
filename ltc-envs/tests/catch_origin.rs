//! `objects.origin` in the catch env, for every object × task. Under `model` (the authors' actor root): no object
//! overlaps a hand at the start pose, and an object resting on the catcher's palm is within the success distance of
//! the goal, except where no resting pose can be ([`out_of_reach`]). Under `bbox_centre` the env replays the runs
//! made before the key existed, bit for bit.

use ltc_core::{Env, rng_for};
use ltc_envs::catch::{ACT_DIM, CatchConfig, CatchEnv, Task, build_catch_env, pose_reward};
use ltc_envs::hand::HandConfig;
use ltc_envs::objects::{
    OBJECT_SPECS, ObjectOrigin, ObjectSource, ObjectsConfig, RandomizationConfig, SplitSelection,
};
use rand::RngExt;
use rapier3d::geometry::ColliderHandle;
use rapier3d::math::{Pose, Rotation, Vector};
use rapier3d::parry::query;
use rapier3d::parry::shape::Shape;

/// Overlap allowed at the start pose, metres: 0.01 mm, the contact query's rounding at these sizes (a moved object
/// starts `catch::START_CLEARANCE` = 1 mm clear of the hand it was moved out of).
const PENETRATION_TOLERANCE: f32 = 1e-5;

/// Control steps an object dropped onto the catcher's palm settles for (0.5 s; the load pushes the free, damped
/// catcher base down by a few mm meanwhile).
const SETTLE_STEPS: usize = 30;

/// The tasks whose goal lies behind the catcher's palm surface, 5.5–5.9 cm along its outward normal (the goal is
/// 4.4–4.75 cm behind the palm body's origin, whose surface is 1.1 cm in front of it): no resting object comes
/// within the success distance (measured: 50–100 mm).
const GOAL_BEHIND_PALM: [Task; 3] = [Task::Overarm2Abreast, Task::Abreast, Task::Abreastin45];

/// The objects whose model origin is 27.8 mm or more from every face of their bounding box (mug 41, cup 31, pie 30,
/// washer 28, bowl 28): on the palm-up catchers whose goal lies at or just below the palm surface (Underarm 1 mm,
/// Under2Overarm 6 mm) they rest 31–51 mm from it.
const DEEP_ORIGIN: [&str; 5] = ["mug", "cup", "pie", "washer", "bowl"];

/// Whether no resting pose brings `object`'s reference point within the success distance of `task`'s goal.
fn out_of_reach(task: Task, object: &str) -> bool {
    GOAL_BEHIND_PALM.contains(&task)
        || (matches!(task, Task::Underarm | Task::Under2Overarm) && DEEP_ORIGIN.contains(&object))
}

/// Every object at its nominal instance: scale 1, no start noise, the start orientation of the authors' poses
/// (identity), nominal friction; mass and inertia as the authors draw them.
fn objects(origin: ObjectOrigin) -> ObjectsConfig {
    ObjectsConfig {
        split: SplitSelection::All,
        origin,
        randomization: RandomizationConfig {
            scale: [1.0, 1.0],
            friction_scale: [1.0, 1.0],
            position_noise: 0.0,
            random_orientation: false,
            ..RandomizationConfig::default()
        },
        ..ObjectsConfig::default()
    }
}

/// Env `index` of 20 (object `OBJECT_SPECS[index]`) of `task`, reset with seed 0.
fn env(task: Task, index: usize, objects: &ObjectsConfig) -> CatchEnv {
    let cfg = CatchConfig::for_task(task);
    let mut e =
        build_catch_env(&cfg, &HandConfig::default(), objects, 0, index, 20).expect("build");
    let mut obs = vec![0.0; e.spec().obs_dim];
    e.reset(Some(0), &mut obs).expect("reset");
    assert_eq!(e.object().name, OBJECT_SPECS[index].name);
    e
}

/// The world pose of collider `c` from its parent body's current pose (a reset moves bodies, not colliders).
fn collider_pose(e: &CatchEnv, c: ColliderHandle) -> Pose {
    let w = e.world();
    let col = &w.colliders[c];
    match (col.parent(), col.position_wrt_parent()) {
        (Some(b), Some(local)) => *w.bodies[b].position() * *local,
        _ => *col.position(),
    }
}

/// A capsule as its segment and radius, any other shape as itself and 0: parry's GJK on two capsules' rounded
/// support maps is off by millimetres (7 mm for a banana piece against a finger here), on their segments exact.
fn core(shape: &dyn Shape) -> (&dyn Shape, f32) {
    match shape.as_capsule() {
        Some(c) => (&c.segment, c.radius),
        None => (shape, 0.0),
    }
}

/// The signed distance between the object (its colliders at pose `object` instead of the body's, when given) and
/// hand `hand`: negative = penetration depth. Distances beyond 5 cm read as 5 cm.
fn gap_to_hand(e: &CatchEnv, hand: usize, object: Option<Pose>) -> f32 {
    let w = e.world();
    let body = &w.bodies[e.object_body()];
    let mut gap = 0.05f32;
    for &oc in body.colliders() {
        let o = &w.colliders[oc];
        let po = match (object, o.position_wrt_parent()) {
            (Some(p), Some(local)) => p * *local,
            _ => collider_pose(e, oc),
        };
        let (oc, or) = core(o.shape());
        for &hc in e.hands()[hand].colliders() {
            let (hc_shape, hr) = core(w.colliders[hc].shape());
            let ph = collider_pose(e, hc);
            let c =
                query::contact(&po, oc, &ph, hc_shape, gap + or + hr).expect("supported shapes");
            if let Some(c) = c {
                gap = gap.min(c.dist - or - hr);
            }
        }
    }
    gap
}

/// The deepest overlap of the object with either hand (negative) or the smallest gap, metres.
fn start_gap(e: &CatchEnv) -> f32 {
    gap_to_hand(e, 0, None).min(gap_to_hand(e, 1, None))
}

/// At the nominal start (identity orientation, scale 1, no noise) and at randomized starts (3 resets each with the
/// default randomization: random orientation, scale, noise), no object overlaps a hand by more than
/// [`PENETRATION_TOLERANCE`]. An object that fits at the authors' start point stays exactly there; the others are
/// moved out along the thrower palm's normal (listed). Under `bbox_centre` the Overarm apple starts with the
/// thrower's fingertips 31 mm inside it (the defect).
#[test]
fn no_object_penetrates_a_hand_at_the_start_pose_of_any_task() {
    let nominal = objects(ObjectOrigin::Model);
    let randomized = ObjectsConfig {
        randomization: RandomizationConfig::default(),
        ..nominal.clone()
    };
    let (mut moved, mut bad) = (Vec::new(), Vec::new());
    for task in Task::ALL {
        for (index, spec) in OBJECT_SPECS.iter().enumerate() {
            let e = env(task, index, &nominal);
            let name = format!("{} {}", task.id(), spec.name);
            let lift = e
                .object_state()
                .expect("object")
                .0
                .distance(e.params().object_start);
            if lift > 0.0 {
                moved.push(format!("{name} {:.1} mm", lift * 1e3));
            }
            let gap = start_gap(&e);
            if gap < -PENETRATION_TOLERANCE {
                bad.push(format!("{name}: {:.2} mm", gap * 1e3));
            }
            let mut e = env(task, index, &randomized);
            let mut obs = vec![0.0; e.spec().obs_dim];
            for seed in 1..4 {
                e.reset(Some(seed), &mut obs).expect("reset");
                let gap = start_gap(&e);
                if gap < -PENETRATION_TOLERANCE {
                    bad.push(format!("{name} seed {seed}: {:.2} mm", gap * 1e3));
                }
            }
        }
    }
    eprintln!(
        "moved out of a hand at the nominal start ({}): {}",
        moved.len(),
        moved.join(", ")
    );
    assert!(bad.is_empty(), "overlapping a hand at the start: {bad:?}");
    let old = env(Task::Overarm, 0, &objects(ObjectOrigin::BboxCentre));
    let gap = start_gap(&old);
    assert!(
        gap < -0.02,
        "bbox_centre: the Overarm apple overlaps the thrower by {gap} m"
    );
}

/// The palm's outward normal (palm-local −y, bidexhands-facts §6.0) of hand `hand`.
fn palm_normal(e: &CatchEnv, hand: usize) -> Vector {
    let palm = e.palm_bodies()[hand];
    *e.world().bodies[palm].rotation() * Vector::NEG_Y
}

/// The six faces of a bounding box, as their outward axes in the object frame.
const FACES: [Vector; 6] = [
    Vector::X,
    Vector::NEG_X,
    Vector::Y,
    Vector::NEG_Y,
    Vector::Z,
    Vector::NEG_Z,
];

/// The actions that hold both hands' joints at their start pose (all joints 0) with no base wrench.
fn hold_start_joints(e: &CatchEnv) -> [f32; ACT_DIM] {
    let mut a = [0.0; ACT_DIM];
    for (i, hand) in e.hands().iter().enumerate() {
        for (k, s) in hand.actuators().iter().enumerate() {
            let act = (2.0 * (0.0 - s.lower) / (s.upper - s.lower) - 1.0).clamp(-1.0, 1.0);
            assert!(s.target_of(act).abs() < 1e-5, "joint start pose reachable");
            a[26 * i + 6 + k] = act;
        }
    }
    a
}

/// The object placed resting on the catcher's palm on `face`: its reference point on the palm normal through the
/// goal, the face of its bounding box with outward axis `face` towards the palm, lowered along the normal from 30 cm
/// out until it touches the hand (4 mm steps, then halved to 0.1 mm), the catcher at its start pose. Returns the
/// pose.
fn placed_on_palm(e: &CatchEnv, face: Vector) -> Pose {
    let n = palm_normal(e, 1);
    let rot = Rotation::from_rotation_arc(face, -n);
    let goal = e.params().goal;
    let clear = |t: f32| gap_to_hand(e, 1, Some(Pose::from_parts(goal + n * t, rot))) > 0.0;
    let (mut out, mut step) = (0.3f32, 4e-3f32);
    while out > -0.3 && clear(out - step) {
        out -= step;
    }
    while step > 1e-4 {
        step *= 0.5;
        if clear(out - step) {
            out -= step;
        }
    }
    Pose::from_parts(goal + n * out, rot)
}

/// The env's own success flag after dropping `index` onto the Underarm catcher: released 1 mm above its resting
/// pose on `face` ([`placed_on_palm`]) and settled for [`SETTLE_STEPS`] with both hands held at their start joints
/// and no base wrench; and the object's distance to the goal then.
fn dropped_on_underarm(objects: &ObjectsConfig, index: usize, face: Vector) -> (bool, f32) {
    let mut e = env(Task::Underarm, index, objects);
    let rest = placed_on_palm(&e, face);
    let up = palm_normal(&e, 1) * 1e-3;
    e.place_object(
        rest.translation + up,
        rest.rotation,
        Vector::ZERO,
        Vector::ZERO,
    );
    let a = hold_start_joints(&e);
    let mut obs = vec![0.0; e.spec().obs_dim];
    let mut flag = 0.0;
    for _ in 0..SETTLE_STEPS {
        let out = e.step(&a, &mut obs).expect("step");
        flag = out
            .info
            .scalar("success_distance")
            .expect("success_distance");
    }
    let d = e
        .object_state()
        .expect("object")
        .0
        .distance(e.params().goal);
    (flag == 1.0, d)
}

/// The control steps an object must rest at `d` from `task`'s goal, at rotation distance `rot`, for its pose reward
/// alone to reach the success threshold.
fn steps_at_rest(task: Task, d: f32, rot: f32) -> usize {
    let p = CatchConfig::for_task(task).resolved();
    let per_step = pose_reward(d, rot, p.reward_k, p.dist_scale);
    (p.return_threshold / per_step).ceil() as usize
}

/// Placed resting on the catcher's palm ([`placed_on_palm`]) on the most favourable of the six faces of its
/// bounding box, every object's reference point is within the success distance of the goal, except where
/// [`out_of_reach`] (beyond it for every face). Under `bbox_centre` the Underarm apple's is 38 mm from it (the
/// defect). The paper's metric (the return threshold) stays reachable everywhere: resting there in the goal's
/// orientation for two thirds of the episode clears it. The report gives the steps at rest it needs in the goal's
/// orientation and in the worst one (π away); on Abreast and Abreastin45, whose goal lies behind the palm, the worst
/// orientation needs 48–77 of the 100 steps (`docs/physics.md`).
#[test]
fn an_object_resting_on_the_catchers_palm_is_within_the_success_distance() {
    let cfg = objects(ObjectOrigin::Model);
    let tolerance = CatchConfig::default().success.distance_tolerance;
    let best = |e: &CatchEnv| {
        FACES
            .iter()
            .enumerate()
            .map(|(k, &f)| {
                (
                    placed_on_palm(e, f).translation.distance(e.params().goal),
                    k,
                )
            })
            .min_by(|a, b| a.0.total_cmp(&b.0))
            .expect("six faces")
    };
    let (mut report, mut bad) = (Vec::new(), Vec::new());
    for task in Task::ALL {
        for (index, spec) in OBJECT_SPECS.iter().enumerate() {
            let (d, k) = best(&env(task, index, &cfg));
            let (aligned, worst) = (
                steps_at_rest(task, d, 0.0),
                steps_at_rest(task, d, std::f32::consts::PI),
            );
            let row = format!(
                "{} {}: {:.1} mm (face {k}); steps at rest to reach the threshold: {aligned} aligned, {worst} worst",
                task.id(),
                spec.name,
                d * 1e3
            );
            let horizon = CatchConfig::for_task(task).episode_length;
            if (d < tolerance) == out_of_reach(task, spec.name) || aligned > 2 * horizon / 3 {
                bad.push(row.clone());
            }
            report.push(row);
        }
    }
    eprintln!("{}", report.join("\n"));
    assert!(
        bad.is_empty(),
        "against the {tolerance} m success distance or the return threshold: {bad:?}"
    );
    let (d, _) = best(&env(Task::Underarm, 0, &objects(ObjectOrigin::BboxCentre)));
    assert!(
        d > tolerance,
        "bbox_centre: the Underarm apple rests {d} m from the goal"
    );
    // Dropped for real (Underarm's palm faces up): the env's own success flag fires for the apple on its bottom.
    let (flag, d) = dropped_on_underarm(&cfg, 0, Vector::NEG_Z);
    assert!(flag, "model: the dropped apple settles {d} m from the goal");
    let (flag, d) = dropped_on_underarm(&objects(ObjectOrigin::BboxCentre), 0, Vector::NEG_Z);
    assert!(
        !flag,
        "bbox_centre: the dropped apple settles {d} m from the goal"
    );
}

/// FNV-1a of every observation and reward of a 40-step seeded random-action rollout of each selected object.
fn fingerprint(task: Task, objects: &ObjectsConfig) -> u64 {
    let mut cfg = CatchConfig::for_task(task);
    // The reward's dist_scale of these three tasks rose after the recording (`Task::params`, the mid-air
    // hand-over rule); the recorded value keeps the fingerprint a check of the geometry.
    cfg.reward.dist_scale = match task {
        Task::Overarm => Some(40.0),
        Task::Overarmout45 => Some(30.0),
        Task::Overarmrightleft45 => Some(20.0),
        _ => None,
    };
    // Under2Overarm's base force and torque scales rose after the recording too (`task.rs`, `under2overarm`).
    if task == Task::Under2Overarm {
        cfg.action.transition_scale = Some(0.05);
        cfg.action.orientation_scale = Some(0.5);
    }
    let n = objects.selected_names().len();
    let mut h = 0xcbf2_9ce4_8422_2325_u64;
    let mut fnv = |bits: u32| h = (h ^ u64::from(bits)).wrapping_mul(0x0100_0000_01b3);
    for index in 0..n {
        let mut e =
            build_catch_env(&cfg, &HandConfig::default(), objects, 3, index, n).expect("build");
        let mut obs = vec![0.0; e.spec().obs_dim];
        e.reset(Some(7 + index as u64), &mut obs).expect("reset");
        obs.iter().for_each(|x| fnv(x.to_bits()));
        let mut rng = rng_for(index as u64, "actions", 0);
        for _ in 0..40 {
            let a: Vec<f32> = (0..ACT_DIM).map(|_| rng.random_range(-1.0..1.0)).collect();
            let out = e.step(&a, &mut obs).expect("step");
            obs.iter().for_each(|x| fnv(x.to_bits()));
            fnv(out.reward.to_bits());
            if out.terminated || out.truncated {
                e.reset(None, &mut obs).expect("reset");
            }
        }
    }
    h
}

/// The fingerprints of [`fingerprint`] recorded at `d63a76a`, the revision before `objects.origin` (every object on
/// every task, embedded shapes; four objects from the mesh collection on two tasks). Bits on another CPU family or
/// libm may differ: re-record there at `d63a76a` before reading a mismatch as a change of the geometry.
const BEFORE_ORIGIN: [(Task, u64); 8] = [
    (Task::Overarm, 0x2bd4_8efd_ea99_ea6d),
    (Task::Overarm2Abreast, 0x7685_3943_3805_36f8),
    (Task::Under2Overarm, 0x4a7a_d875_26e7_90b3),
    (Task::Abreast, 0xc42a_0ee6_2392_675b),
    (Task::Underarm, 0x18f9_d1c0_c1a4_c9eb),
    (Task::Overarmout45, 0x3500_fce7_91a5_ed2d),
    (Task::Abreastin45, 0xbcbb_f8fe_6c4c_5e26),
    (Task::Overarmrightleft45, 0x5368_1fc8_6eda_00d6),
];
const BEFORE_ORIGIN_MESHES: [(Task, u64); 2] = [
    (Task::Underarm, 0xa1ae_cb61_aa47_821c),
    (Task::Overarm, 0xff23_dd88_4d1a_2e08),
];

#[test]
fn bbox_centre_replays_the_runs_made_before_the_key() {
    let embedded = ObjectsConfig {
        origin: ObjectOrigin::BboxCentre,
        split: SplitSelection::All,
        ..ObjectsConfig::default()
    };
    let got: Vec<(Task, u64)> = Task::ALL
        .iter()
        .map(|&t| (t, fingerprint(t, &embedded)))
        .collect();
    let meshes = ObjectsConfig {
        source: ObjectSource::Dir,
        dir: concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../shared/objects/pybullet-urdf-models"
        )
        .into(),
        only: vec![
            "apple".into(),
            "pear".into(),
            "bowl".into(),
            "scissors".into(),
        ],
        ..embedded.clone()
    };
    let got_meshes: Vec<(Task, u64)> = BEFORE_ORIGIN_MESHES
        .iter()
        .map(|&(t, _)| (t, fingerprint(t, &meshes)))
        .collect();
    eprintln!("{got:#018x?}\n{got_meshes:#018x?}");
    assert_eq!(got, BEFORE_ORIGIN);
    assert_eq!(got_meshes, BEFORE_ORIGIN_MESHES);
    // And `model` is another env (the apple moves 36 mm).
    let model = ObjectsConfig {
        origin: ObjectOrigin::Model,
        ..embedded
    };
    assert_ne!(fingerprint(Task::Underarm, &model), BEFORE_ORIGIN[4].1);
}
