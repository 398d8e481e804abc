//! The disturbance in the env: off, runs are those of an env without it; on, the observed values move within the
//! paper's bounds while physics, resets and reward stay those of the undisturbed env; the hands' start poses move
//! within ±5° and ±5 cm; the same seed gives the same run.

use std::ops::Range;

use ltc_core::{Env, RngState, StepOutcome, rng_for};
use rand::RngExt;
use rapier3d::math::{Pose, Rotation};

use super::{disturb_hand_poses, disturb_observation};
use crate::catch::{
    ACT_DIM, CatchConfig, CatchEnv, OBS_DIM, ObsState, Task, layout, quat_mul_conj, shared_assets,
    write_observation,
};
use crate::hand::HandConfig;
use crate::objects::{DisturbanceConfig, ObjectsConfig, ObservationDisturbance, env_mass_inertia};

const STEPS: usize = 300;
const EPS: f32 = 1e-5;

/// Env `index` of 9 of `task` (run seed 0, reset seed `index`, like `build_catch_env`) with `[objects.disturbance] = dist`.
fn env(task: Task, index: usize, dist: DisturbanceConfig) -> CatchEnv {
    let hand = HandConfig::default();
    let (model, catalog) = shared_assets(&hand, &ObjectsConfig::default()).expect("assets");
    let objects = ObjectsConfig {
        disturbance: dist,
        ..ObjectsConfig::default()
    };
    let object = &catalog.objects()[catalog.selected()[index % 9]];
    let cfg = CatchConfig::for_task(task);
    let fixed = env_mass_inertia(&objects.randomization, 0, index, 9);
    CatchEnv::new(&cfg, &model, &hand, object, &objects, fixed, index as u64).expect("catch env")
}

fn on() -> DisturbanceConfig {
    DisturbanceConfig {
        enabled: true,
        ..DisturbanceConfig::default()
    }
}

fn observation_only() -> DisturbanceConfig {
    DisturbanceConfig {
        hand_rotation_deg: 0.0,
        hand_distance_m: 0.0,
        ..on()
    }
}

/// Steps `e` with `action`, resetting (unseeded) at the end of an episode; the observation lands in `obs`.
fn step(e: &mut CatchEnv, action: &[f32], obs: &mut [f32]) -> StepOutcome {
    let out = e.step(action, obs).expect("step");
    if out.terminated || out.truncated {
        e.reset(None, obs).expect("reset");
    }
    out
}

fn actions(rng: &mut ltc_core::SeedStream) -> Vec<f32> {
    (0..ACT_DIM).map(|_| rng.random_range(-1.0..=1.0)).collect()
}

fn group(name: &str) -> Range<usize> {
    layout(true)
        .into_iter()
        .find(|g| g.name == name)
        .map(|g| g.range)
        .expect("layout group")
}

fn quat(o: &[f32]) -> Rotation {
    Rotation::from_xyzw(o[0], o[1], o[2], o[3])
}

/// The rotation vector of `a · b⁻¹` (world frame), degrees.
fn turn_deg(a: Rotation, b: Rotation) -> [f32; 3] {
    let mut rel = a * b.inverse();
    if rel.w < 0.0 {
        rel = -rel;
    }
    rel.to_scaled_axis().to_array().map(f32::to_degrees)
}

fn bits(o: &[f32]) -> Vec<u32> {
    o.iter().map(|v| v.to_bits()).collect()
}

#[test]
fn disturb_disabled_runs_are_those_without_the_section() {
    let wild = DisturbanceConfig {
        enabled: false,
        hand_rotation_deg: 90.0,
        hand_distance_m: 0.5,
        object_position_m: 0.9,
        object_orientation_deg: 170.0,
        goal_position_m: 0.9,
        goal_orientation_deg: 170.0,
        object_velocity_fraction: 0.9,
    };
    for task in [Task::Overarm, Task::Underarm] {
        let mut a = env(task, 3, DisturbanceConfig::default());
        let mut b = env(task, 3, wild.clone());
        assert!(a.disturbance.is_none() && b.disturbance.is_none());
        let (mut oa, mut ob, mut truth) =
            (vec![0.0; OBS_DIM], vec![0.0; OBS_DIM], vec![0.0; OBS_DIM]);
        a.reset(Some(11), &mut oa).expect("reset");
        b.reset(Some(11), &mut ob).expect("reset");
        assert_eq!(bits(&oa), bits(&ob));
        let mut rng = rng_for(1, "test", 0);
        for t in 0..STEPS {
            let act = actions(&mut rng);
            let out_a = a.step(&act, &mut oa).expect("step");
            let out_b = b.step(&act, &mut ob).expect("step");
            // The disturbance path bypassed: the observation of the true state, written directly.
            write_observation(&a.obs_state(false).expect("state"), &mut truth);
            assert_eq!(bits(&oa), bits(&ob), "{task:?} step {t}");
            assert_eq!(bits(&oa), bits(&truth), "{task:?} step {t}");
            assert_eq!(out_a.reward.to_bits(), out_b.reward.to_bits());
            assert_eq!(RngState::of(&a.rng), RngState::of(&b.rng));
            if out_a.terminated || out_a.truncated {
                a.reset(None, &mut oa).expect("reset");
                b.reset(None, &mut ob).expect("reset");
                assert_eq!(bits(&oa), bits(&ob));
            }
        }
    }
}

/// Largest per-axis deviations seen, to show the noise is really there.
#[derive(Default)]
struct Seen {
    pos: f32,
    rot_deg: f32,
    vel: f32,
}

/// Checks the object and goal slots of the disturbed observation `o` against the true one `t`.
fn check_noisy(o: &[f32], t: &[f32], seen: &mut Seen) {
    let (pose, goal) = (group("object_pose"), group("goal_pose"));
    for r in [&pose, &goal] {
        for i in r.start..r.start + 3 {
            let d = (o[i] - t[i]).abs();
            assert!(d <= 0.05 + EPS, "position slot {i}: {} vs {}", o[i], t[i]);
            seen.pos = seen.pos.max(d);
        }
        let axes = turn_deg(quat(&o[r.start + 3..r.end]), quat(&t[r.start + 3..r.end]));
        let norm = axes.iter().map(|a| a * a).sum::<f32>().sqrt();
        assert!(axes.iter().all(|a| a.abs() <= 20.0 + 1e-2), "{axes:?}");
        assert!(norm <= 20.0 * 3f32.sqrt() + 1e-2, "{norm}");
        seen.rot_deg = seen
            .rot_deg
            .max(axes.iter().fold(0.0, |m, a| m.max(a.abs())));
    }
    for i in group("object_linvel").chain(group("object_angvel")) {
        let (lo, hi) = (0.8 * t[i], 1.2 * t[i]);
        let (lo, hi) = (lo.min(hi).clamp(-5.0, 5.0), lo.max(hi).clamp(-5.0, 5.0));
        assert!(
            o[i] >= lo - EPS && o[i] <= hi + EPS,
            "velocity slot {i}: {} vs {}",
            o[i],
            t[i]
        );
        if t[i].abs() > 1e-2 && t[i].abs() < 4.0 {
            let ratio = o[i] / t[i];
            assert!((0.8 - EPS..=1.2 + EPS).contains(&ratio), "ratio {ratio}");
            seen.vel = seen.vel.max((ratio - 1.0).abs());
        }
    }
    let q = group("object_goal_quat_diff");
    let diff = quat_mul_conj(
        o[pose.start + 3..pose.end].try_into().expect("4"),
        o[goal.start + 3..goal.end].try_into().expect("4"),
    );
    assert_eq!(
        bits(&o[q]),
        bits(&diff),
        "the quat diff is of the observed quats"
    );
}

#[test]
fn disturb_observation_noise_is_bounded_and_leaves_physics_and_reward_alone() {
    let noisy_slots: Vec<usize> = ["object_pose", "object_linvel", "object_angvel", "goal_pose"]
        .into_iter()
        .chain(["object_goal_quat_diff"])
        .flat_map(group)
        .collect();
    for task in [Task::Overarm, Task::Underarm] {
        let mut a = env(task, 4, observation_only());
        let mut b = env(task, 4, DisturbanceConfig::default());
        let (mut oa, mut ob) = (vec![0.0; OBS_DIM], vec![0.0; OBS_DIM]);
        a.reset(Some(5), &mut oa).expect("reset");
        b.reset(Some(5), &mut ob).expect("reset");
        let mut seen = Seen::default();
        check_noisy(&oa, &ob, &mut seen);
        let mut rng = rng_for(2, "test", 0);
        for t in 0..STEPS {
            let act = actions(&mut rng);
            let out_a = step(&mut a, &act, &mut oa);
            let out_b = step(&mut b, &act, &mut ob);
            assert_eq!(out_a.reward.to_bits(), out_b.reward.to_bits(), "step {t}");
            assert_eq!(
                (out_a.terminated, out_a.truncated),
                (out_b.terminated, out_b.truncated)
            );
            assert_eq!(out_a.info.scalars, out_b.info.scalars);
            let (sa, sb) = (a.object_state().expect("a"), b.object_state().expect("b"));
            assert_eq!(
                format!("{sa:?}"),
                format!("{sb:?}"),
                "object state, step {t}"
            );
            for h in 0..2 {
                let pa = a.hands[h].base_pose(&a.world.bodies).expect("pose");
                let pb = b.hands[h].base_pose(&b.world.bodies).expect("pose");
                assert_eq!(format!("{pa:?}"), format!("{pb:?}"), "hand {h}, step {t}");
            }
            assert_eq!(RngState::of(&a.rng), RngState::of(&b.rng), "main stream");
            for i in (0..OBS_DIM).filter(|i| !noisy_slots.contains(i)) {
                assert_eq!(oa[i].to_bits(), ob[i].to_bits(), "slot {i}, step {t}");
            }
            check_noisy(&oa, &ob, &mut seen);
        }
        assert!(seen.pos > 0.04, "position noise too small: {}", seen.pos);
        assert!(
            seen.rot_deg > 15.0,
            "rotation noise too small: {}",
            seen.rot_deg
        );
        assert!(seen.vel > 0.15, "velocity noise too small: {}", seen.vel);
    }
}

fn hand_poses(e: &CatchEnv) -> [Pose; 2] {
    [0, 1].map(|h| e.hands[h].base_pose(&e.world.bodies).expect("pose"))
}

#[test]
fn disturb_hand_terms_move_the_start_poses_within_bounds_once_per_episode() {
    let (mut max_deg, mut max_dist) = (0.0_f32, 0.0_f32);
    let mut obs = vec![0.0; OBS_DIM];
    for task in [Task::Overarm, Task::Abreast, Task::Overarmrightleft45] {
        let mut a = env(task, 1, on());
        let mut b = env(task, 1, DisturbanceConfig::default());
        for seed in 0..12 {
            a.reset(Some(seed), &mut obs).expect("reset");
            b.reset(Some(seed), &mut obs).expect("reset");
            assert_eq!(
                a.object_params(),
                b.object_params(),
                "main stream untouched"
            );
            let (pa, pb) = (hand_poses(&a), hand_poses(&b));
            for h in 0..2 {
                let axes = turn_deg(pa[h].rotation, pb[h].rotation);
                assert!(axes.iter().all(|x| x.abs() <= 5.0 + 1e-3), "{axes:?}");
                max_deg = max_deg.max(axes.iter().fold(0.0, |m, x| m.max(x.abs())));
            }
            let (da, db) = (
                pa[1].translation.distance(pa[0].translation),
                pb[1].translation.distance(pb[0].translation),
            );
            let change = da - db;
            assert!(change.abs() <= 0.05 + EPS, "distance change {change}");
            let expected = a.disturbance.as_ref().expect("on").episode.hand_distance;
            assert!((change - expected).abs() < EPS, "{change} vs {expected}");
            max_dist = max_dist.max(change.abs());
            let moved = [0, 1].map(|h| pa[h].translation - pb[h].translation);
            assert!(
                (moved[0] + moved[1]).length() < EPS,
                "split evenly: {moved:?}"
            );
            let axis = (pb[1].translation - pb[0].translation).normalize();
            assert!(
                moved[1].cross(axis).length() < EPS,
                "along the line joining the hands"
            );
        }
        let episode = a.disturbance.as_ref().expect("on").episode;
        let mut rng = rng_for(3, "test", 0);
        for _ in 0..5 {
            let first = a.disturbance.as_ref().expect("on").observed;
            a.step(&actions(&mut rng), &mut obs).expect("step");
            let d = a.disturbance.as_ref().expect("on");
            assert_eq!(d.episode, episode, "hand terms drawn once per episode");
            assert_ne!(d.observed, first, "observation terms drawn every step");
        }
    }
    assert!(
        max_deg > 3.0 && max_dist > 0.03,
        "{max_deg} deg, {max_dist} m"
    );
}

#[test]
fn disturb_same_seed_gives_the_same_run() {
    let run = |seed: u64| {
        let mut e = env(Task::Underarm, 2, on());
        let mut obs = vec![0.0; OBS_DIM];
        e.reset(Some(seed), &mut obs).expect("reset");
        let mut all = bits(&obs);
        let mut rng = rng_for(4, "test", 0);
        for _ in 0..120 {
            let out = step(&mut e, &actions(&mut rng), &mut obs);
            all.extend(bits(&obs));
            all.push(out.reward.to_bits());
        }
        // Reseeding replays the episode, noise included.
        let mut again = vec![0.0; OBS_DIM];
        e.reset(Some(seed), &mut again).expect("reset");
        assert_eq!(bits(&again), all[..OBS_DIM].to_vec());
        all
    };
    assert_eq!(run(9), run(9));
    assert_ne!(run(9), run(10));
}

#[test]
fn disturb_pure_functions_apply_exactly_the_draw() {
    let d = ObservationDisturbance {
        hand_rotation: [[0.05, 0.0, -0.05], [0.0, 0.08, 0.0]],
        hand_distance: -0.04,
        object_position: [0.01, -0.02, 0.03],
        object_rotation: [0.0, 0.0, 0.3],
        goal_position: [-0.05, 0.0, 0.05],
        goal_rotation: [0.3, 0.0, 0.0],
        object_velocity_scale: [0.8, 1.0, 1.2],
        object_angvel_scale: [1.1, 0.9, 1.0],
    };
    let mut s = ObsState {
        object_pos: [0.0, -0.4, 0.5],
        object_quat: Rotation::from_rotation_x(0.4).to_array(),
        object_linvel: [1.0, -2.0, 3.0],
        object_angvel: [-4.0, 5.0, 6.0],
        goal_pos: [0.0, -0.8, 0.5],
        goal_quat: Rotation::IDENTITY.to_array(),
        ..ObsState::default()
    };
    let hands = s.hands;
    disturb_observation(&mut s, &d);
    let close = |a: [f32; 3], b: [f32; 3]| a.iter().zip(b).all(|(x, y)| (x - y).abs() < EPS);
    assert!(
        close(s.object_pos, [0.01, -0.42, 0.53]),
        "{:?}",
        s.object_pos
    );
    assert!(
        close(s.object_linvel, [0.8, -2.0, 3.6]),
        "{:?}",
        s.object_linvel
    );
    assert!(
        close(s.object_angvel, [-4.4, 4.5, 6.0]),
        "{:?}",
        s.object_angvel
    );
    assert!(close(s.goal_pos, [-0.05, -0.8, 0.55]), "{:?}", s.goal_pos);
    let q = quat(&s.object_quat);
    let want = Rotation::from_rotation_z(0.3) * Rotation::from_rotation_x(0.4);
    assert!(q.angle_between(want) < 1e-5);
    assert!(quat(&s.goal_quat).angle_between(Rotation::from_rotation_x(0.3)) < 1e-5);
    assert_eq!(s.hands, hands);
    assert_eq!(
        {
            let mut n = s;
            disturb_observation(&mut n, &ObservationDisturbance::NONE);
            n
        },
        s
    );

    let poses = Task::Overarm.params();
    let moved = disturb_hand_poses([poses.thrower, poses.catcher], &d).expect("poses");
    assert!((moved[1].pos.distance(moved[0].pos) - 0.56).abs() < EPS);
    assert!(moved[0].rot.angle_between(poses.thrower.rot) <= 0.05 * 2f32.sqrt() + EPS);
    let coincident = disturb_hand_poses([poses.thrower; 2], &ObservationDisturbance::NONE);
    assert!(coincident.is_err(), "coincident hands are an error");
    let crossed = ObservationDisturbance {
        hand_distance: -0.7,
        ..ObservationDisturbance::NONE
    };
    assert!(disturb_hand_poses([poses.thrower, poses.catcher], &crossed).is_err());
}
