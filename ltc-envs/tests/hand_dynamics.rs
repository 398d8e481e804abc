//! Hand dynamics: motors, limits, tendon coupling, holding still, contact force sensing, the free base.

use ltc_envs::hand::{BaseMode, HandConfig, HandModel, HandScene, NUM_ACTUATORS, SceneKind};
use rapier3d::prelude::*;

fn scene(base: BaseMode) -> HandScene {
    let model = HandModel::embedded().expect("embedded hand loads");
    let cfg = HandConfig {
        base,
        ..HandConfig::default()
    };
    HandScene::new(&model, &cfg, SceneKind::OneHand).expect("scene")
}

fn q(s: &HandScene) -> [f32; 24] {
    s.hands[0]
        .joint_positions(&s.world.multibody_joints)
        .expect("q")
}

fn act(s: &mut HandScene, a: &[f32]) {
    let HandScene { world, hands, .. } = s;
    hands[0]
        .set_actions(a, &mut world.bodies, &mut world.multibody_joints)
        .expect("actions");
}

#[test]
fn joint_limits_are_never_exceeded() {
    let mut s = scene(BaseMode::Free);
    let mut rng = HandScene::rng(7);
    let limits = s.hands[0].joint_limits().to_vec();
    let mut worst = 0.0_f32;
    for step in 0..600 {
        if step % 20 == 0 {
            // Alternate random targets with the extremes of every range.
            if step % 60 == 40 {
                act(
                    &mut s,
                    &[if step % 120 == 40 { 1.0 } else { -1.0 }; NUM_ACTUATORS],
                );
            } else {
                s.random_targets(&mut rng).expect("targets");
            }
        }
        s.step();
        for (j, (x, l)) in q(&s).iter().zip(&limits).enumerate() {
            assert!(x.is_finite());
            let v = (l[0] - x).max(x - l[1]);
            if v > worst {
                worst = v;
                eprintln!("step {step}: joint {j} at {x}, range {l:?}");
            }
        }
    }
    eprintln!("largest limit violation {:.4} rad", worst.max(0.0));
    assert!(worst < 0.005, "a joint left its range by {worst} rad");
}

#[test]
fn each_motor_reaches_its_target_within_bounded_steps() {
    let mut s = scene(BaseMode::Fixed);
    let specs = s.hands[0].actuators().to_vec();
    for a in [-0.5_f32, 0.5] {
        act(&mut s, &[a; NUM_ACTUATORS]);
        let targets = s.hands[0].joint_targets().to_vec();
        let mut reached = [usize::MAX; NUM_ACTUATORS];
        for step in 1..=120 {
            s.step();
            let q = q(&s);
            for (k, sp) in specs.iter().enumerate() {
                if reached[k] == usize::MAX && (q[sp.joint] - targets[k]).abs() < 0.01 {
                    reached[k] = step;
                }
            }
        }
        let q = q(&s);
        for (k, sp) in specs.iter().enumerate() {
            assert!(
                reached[k] <= 90,
                "{} did not reach {} within 90 steps (q = {})",
                sp.name,
                targets[k],
                q[sp.joint]
            );
            assert!(
                (q[sp.joint] - targets[k]).abs() < 0.005,
                "{}: final error {}",
                sp.name,
                q[sp.joint] - targets[k]
            );
        }
        eprintln!("a = {a}: steps to 0.01 rad: {reached:?}");
    }
}

#[test]
fn coupled_distal_joints_track_1_142_times_the_middle_joint() {
    let mut s = scene(BaseMode::Free);
    // Middle-joint (J1) actuators are actions 4, 7, 10, 14; command 0.3, 0.6, 0.9, 1.2 rad.
    let mut a = [0.0_f32; NUM_ACTUATORS];
    for (i, &k) in [4usize, 7, 10, 14].iter().enumerate() {
        a[k] = 2.0 * (0.3 * (i + 1) as f32) / 1.571 - 1.0;
    }
    act(&mut s, &a);
    let mut worst = 0.0_f32;
    for step in 0..120 {
        s.step();
        let q = q(&s);
        for (j1, j0) in [(4usize, 5usize), (8, 9), (12, 13), (17, 18)] {
            if step > 5 {
                worst = worst.max((q[j0] - 1.1418 * q[j1]).abs());
            }
        }
    }
    let q = q(&s);
    for (i, j1) in [4usize, 8, 12, 17].iter().enumerate() {
        assert!(
            (q[*j1] - 0.3 * (i + 1) as f32).abs() < 0.02,
            "J1 {} at {}",
            j1,
            q[*j1]
        );
    }
    eprintln!("largest |q(J0) - 1.1418 q(J1)| during the motion: {worst:.5} rad");
    assert!(worst < 0.01, "coupling error {worst} rad");
}

#[test]
fn a_held_pose_does_not_drift_or_jitter_for_10_seconds() {
    let mut s = scene(BaseMode::Free);
    act(&mut s, &[0.2; NUM_ACTUATORS]);
    for _ in 0..120 {
        s.step();
    }
    let q0 = q(&s);
    let b0 = s.hands[0].base_pose(&s.world.bodies).expect("pose");
    let (mut dq, mut vmax) = (0.0_f32, 0.0_f32);
    for _ in 0..600 {
        let HandScene { world, hands, .. } = &mut s;
        hands[0]
            .set_base_wrench(&mut world.bodies, Vector::ZERO, Vector::ZERO)
            .expect("wrench");
        s.step();
        let q = q(&s);
        let v = s.hands[0]
            .joint_velocities(&s.world.multibody_joints)
            .expect("v");
        assert!(
            q.iter().chain(v.iter()).all(|x| x.is_finite()),
            "NaN in the joint state"
        );
        dq = q.iter().zip(&q0).fold(dq, |m, (a, b)| m.max((a - b).abs()));
        vmax = v.iter().fold(vmax, |m, x| m.max(x.abs()));
        let tips = s.hands[0].fingertip_states(&s.world.bodies).expect("tips");
        assert!(
            tips.iter()
                .all(|t| t.pos.is_finite() && t.linvel.is_finite()),
            "NaN in fingertip states"
        );
    }
    let b1 = s.hands[0].base_pose(&s.world.bodies).expect("pose");
    let drift = (b1.translation - b0.translation).length();
    eprintln!(
        "10 s hold: max joint change {dq:.2e} rad, max joint speed {vmax:.2e} rad/s, base drift {drift:.2e} m"
    );
    assert!(dq < 1e-3, "joints drifted by {dq} rad");
    assert!(vmax < 1e-2, "joints jitter at {vmax} rad/s");
    assert!(drift < 1e-3, "base drifted by {drift} m");
}

#[test]
fn a_ball_resting_in_the_palm_weighs_on_the_hand() {
    let mut s = scene(BaseMode::Fixed);
    // Cup the fingers (J2 0.9 rad, J1 0.5 rad) so the ball cannot roll off the slightly tilting palm.
    let mut a = [0.0_f32; NUM_ACTUATORS];
    for k in [3usize, 6, 9, 13] {
        a[k] = 2.0 * 0.9 / 1.571 - 1.0;
    }
    for k in [4usize, 7, 10, 14] {
        a[k] = 2.0 * 0.5 / 1.571 - 1.0;
    }
    act(&mut s, &a);
    for _ in 0..60 {
        s.step();
    }
    let (mass, radius) = (0.05_f32, 0.02_f32);
    // Palm centre: base (0, 0, 0.5), palm body 0.29 m along -y, palm box top at z = 0.5 - 0.01 + 0.0111.
    let start = Vector::new(-0.01, -0.33, 0.5 + 0.0011 + radius + 0.02);
    let (ball, _) = s.world.insert(
        RigidBodyBuilder::dynamic().translation(start),
        ColliderBuilder::ball(radius).mass(mass).friction(1.0),
    );
    for _ in 0..150 {
        s.step();
    }
    let dt = s.physics_dt();
    let mut fz = Vec::new();
    for _ in 0..30 {
        s.step();
        let w = s.hands[0]
            .contact_wrench(
                &s.world.narrow_phase,
                &s.world.bodies,
                &s.world.colliders,
                dt,
            )
            .expect("w");
        fz.push(w.force);
    }
    let mean = fz.iter().fold(Vector::ZERO, |a, f| a + *f) / fz.len() as f32;
    let weight = mass * 9.81;
    let rb = &s.world.bodies[ball];
    eprintln!(
        "ball at {:?}, speed {:.2e}; mean contact force on the hand {mean:?} (weight {weight:.4} N)",
        rb.translation(),
        rb.linvel().length()
    );
    assert!(rb.linvel().length() < 0.01, "ball is not at rest");
    assert!(
        (-mean.z - weight).abs() < 0.05 * weight,
        "vertical contact force {} vs weight {weight}",
        -mean.z
    );
    assert!(
        mean.x.abs() < 0.05 * weight && mean.y.abs() < 0.05 * weight,
        "sideways force {mean:?}"
    );
}

#[test]
fn the_free_base_moves_along_the_force_and_stops_after_it() {
    let mut s = scene(BaseMode::Free);
    let p0 = s.hands[0]
        .base_pose(&s.world.bodies)
        .expect("pose")
        .translation;
    let force = Vector::new(30.0, -20.0, 10.0);
    for _ in 0..30 {
        let HandScene { world, hands, .. } = &mut s;
        hands[0]
            .set_base_wrench(&mut world.bodies, force, Vector::ZERO)
            .expect("wrench");
        s.step();
    }
    let p1 = s.hands[0]
        .base_pose(&s.world.bodies)
        .expect("pose")
        .translation;
    let d = p1 - p0;
    let cos = d.dot(force) / (d.length() * force.length());
    eprintln!("moved {d:?} ({:.4} m, cos to force {cos:.5})", d.length());
    assert!(d.length() > 0.005, "base barely moved: {d:?}");
    assert!(cos > 0.99, "base moved along {d:?}, force {force:?}");
    for _ in 0..30 {
        let HandScene { world, hands, .. } = &mut s;
        hands[0]
            .set_base_wrench(&mut world.bodies, Vector::ZERO, Vector::ZERO)
            .expect("wrench");
        s.step();
    }
    let p2 = s.hands[0]
        .base_pose(&s.world.bodies)
        .expect("pose")
        .translation;
    for _ in 0..60 {
        s.step();
    }
    let p3 = s.hands[0]
        .base_pose(&s.world.bodies)
        .expect("pose")
        .translation;
    let (v, w) = s.hands[0].base_velocity(&s.world.bodies).expect("vel");
    eprintln!(
        "coast after release {:.2e} m, then {:.2e} m in 1 s; v {:.2e}, w {:.2e}",
        (p2 - p1).length(),
        (p3 - p2).length(),
        v.length(),
        w.length()
    );
    assert!(
        (p3 - p2).length() < 1e-3,
        "base keeps moving after the force ends"
    );
    assert!(v.length() < 1e-3 && w.length() < 1e-2);
}

#[test]
fn reset_restores_pose_and_joints_without_rebuilding() {
    let mut s = scene(BaseMode::Free);
    let mut rng = HandScene::rng(3);
    let n_bodies = s.world.bodies.len();
    for _ in 0..30 {
        s.random_targets(&mut rng).expect("targets");
        let HandScene { world, hands, .. } = &mut s;
        hands[0]
            .set_base_wrench(
                &mut world.bodies,
                Vector::new(20.0, 0.0, 0.0),
                Vector::new(0.0, 0.0, 1.0),
            )
            .expect("w");
        s.step();
    }
    let mut q_reset = [0.0_f32; 24];
    q_reset[3] = 0.5;
    q_reset[4] = 0.4;
    let pose = Pose::from_translation(Vector::new(0.1, 0.2, 0.6));
    {
        let HandScene { world, hands, .. } = &mut s;
        hands[0]
            .reset(
                &q_reset,
                pose,
                &mut world.bodies,
                &mut world.multibody_joints,
            )
            .expect("reset");
    }
    assert_eq!(s.world.bodies.len(), n_bodies);
    let qr = q(&s);
    assert!((qr[3] - 0.5).abs() < 1e-5 && (qr[4] - 0.4).abs() < 1e-5);
    assert!(
        (qr[5] - 1.1418 * 0.4).abs() < 1e-4,
        "coupled J0 set on reset: {}",
        qr[5]
    );
    let b = s.hands[0].base_pose(&s.world.bodies).expect("pose");
    assert!((b.translation - pose.translation).length() < 1e-5);
    for _ in 0..60 {
        s.step();
    }
    let q2 = q(&s);
    let b2 = s.hands[0].base_pose(&s.world.bodies).expect("pose");
    assert!((q2[3] - 0.5).abs() < 5e-3, "held after reset: {}", q2[3]);
    assert!(
        (b2.translation - pose.translation).length() < 1e-3,
        "base held after reset"
    );
}

#[test]
fn a_bar_lying_on_the_fingertips_is_felt_by_the_fingertip_sensors() {
    let mut s = scene(BaseMode::Fixed);
    let mass = 0.02_f32;
    // Straight fingers, palm up: the distal capsules of ff, mf, rf span y = -0.455 .. -0.49 with their tops at z = 0.497.
    let start = Vector::new(-0.005, -0.469, 0.5 - 0.01 + 0.00705 + 0.004 + 0.003);
    let (bar, _) = s.world.insert(
        RigidBodyBuilder::dynamic().translation(start),
        ColliderBuilder::cuboid(0.035, 0.005, 0.004)
            .mass(mass)
            .friction(1.0),
    );
    for _ in 0..240 {
        s.step();
    }
    let dt = s.physics_dt();
    let (mut total, mut n) = (Vector::ZERO, 0);
    for _ in 0..30 {
        s.step();
        let ft = s.hands[0]
            .fingertip_wrenches(
                &s.world.narrow_phase,
                &s.world.bodies,
                &s.world.colliders,
                dt,
            )
            .expect("ft");
        let tips = s.hands[0].fingertip_states(&s.world.bodies).expect("tips");
        for (w, t) in ft.iter().zip(&tips) {
            total += t.quat * Vector::new(w[0], w[1], w[2]);
        }
        n += 1;
    }
    let mean = total / n as f32;
    let weight = mass * 9.81;
    let all = s.hands[0]
        .contact_wrench(
            &s.world.narrow_phase,
            &s.world.bodies,
            &s.world.colliders,
            dt,
        )
        .expect("w");
    let v = s.world.bodies[bar].linvel().length();
    eprintln!(
        "fingertip sensors summed in the world frame: {mean:?}; whole hand {:?}; bar weight {weight:.4} N, speed {v:.1e}",
        all.force
    );
    assert!(v < 1e-3, "bar is not at rest");
    assert!(
        (-mean.z - weight).abs() < 0.05 * weight,
        "fingertips feel {} N, bar weighs {weight} N",
        -mean.z
    );
}

#[test]
fn frictionloss_from_the_file_is_applied_only_when_configured() {
    let model = HandModel::embedded().expect("embedded hand loads");
    for (on, base) in [
        (true, BaseMode::Free),
        (false, BaseMode::Free),
        (true, BaseMode::Fixed),
    ] {
        let cfg = HandConfig {
            joint_frictionloss: on,
            base,
            ..HandConfig::default()
        };
        let s = HandScene::new(&model, &cfg, SceneKind::OneHand).expect("scene");
        let mb = s
            .world
            .multibody_joints
            .multibodies()
            .next()
            .expect("one multibody");
        let f: Vec<f32> = mb.frictions().iter().copied().collect();
        let root = if base == BaseMode::Free { 6 } else { 0 };
        assert_eq!(f.len(), root + 24);
        let n = f.iter().filter(|&&x| (x - 0.001).abs() < 1e-7).count();
        assert_eq!(
            n,
            if on { 24 } else { 0 },
            "frictionloss {on}, {base:?}: {f:?}"
        );
        assert!(
            f[..root].iter().all(|&x| x == 0.0),
            "no friction on the free root"
        );
    }
}
