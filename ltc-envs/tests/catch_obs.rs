//! The observation, index by index against bidexhands-facts §3: order, scalings, Euler angles, quaternion
//! difference, the ±5 clip, the shape feature, and the layout table.

use ltc_envs::catch::{
    BASE_OBS, HandObs, OBS_DIM, ObsState, TipObs, equilibrium, euler_xyz, layout, quat_mul_conj,
    write_observation, write_raw_observation,
};
use rapier3d::math::Rotation;

fn hand(k: f32) -> HandObs {
    let mut h = HandObs::default();
    for j in 0..24 {
        h.dof_limits[j] = [-1.0 - j as f32 * 0.01, 2.0];
        h.dof_pos[j] = 0.5;
        h.dof_vel[j] = k + j as f32 * 0.1;
        h.dof_force[j] = 0.01 * j as f32;
    }
    for (t, tip) in h.tips.iter_mut().enumerate() {
        let b = k + t as f32 * 0.01;
        *tip = TipObs {
            pos: [b, b + 0.1, b + 0.2],
            quat: [0.0, 0.0, 0.0, 1.0],
            linvel: [0.3; 3],
            angvel: [-0.3; 3],
        };
    }
    for (t, w) in h.tip_wrench.iter_mut().enumerate() {
        *w = [0.01 * t as f32, 0.0, 0.0, 0.0, 0.0, 0.02];
    }
    h.root_pos = [k, -k, 0.5];
    h.root_quat = Rotation::from_rotation_z(-1.5).to_array();
    for (i, a) in h.last_actions.iter_mut().enumerate() {
        *a = (i as f32 - 13.0) / 13.0;
    }
    h
}

fn state() -> ObsState {
    ObsState {
        hands: [hand(0.1), hand(0.2)],
        object_pos: [0.0, -0.4, 0.54],
        object_quat: Rotation::from_rotation_x(0.3).to_array(),
        object_linvel: [1.0, -7.0, 2.0],
        object_angvel: [10.0, -30.0, 1.0],
        goal_pos: [0.0, -0.79, 0.5],
        goal_quat: Rotation::from_rotation_y(0.2).to_array(),
        shape_feature: [0.25, -0.75],
    }
}

#[test]
fn every_index_has_the_value_and_scaling_of_the_facts() {
    let s = state();
    let mut o = vec![f32::NAN; OBS_DIM];
    write_observation(&s, &mut o);
    for (h, base) in [(0usize, 0usize), (1, 199)] {
        let hs = &s.hands[h];
        for j in 0..24 {
            let [lo, hi] = hs.dof_limits[j];
            assert!(
                (o[base + j] - (2.0 * 0.5 - hi - lo) / (hi - lo)).abs() < 1e-6,
                "dof_pos {j}"
            );
            assert!(
                (o[base + 24 + j] - 0.2 * hs.dof_vel[j]).abs() < 1e-6,
                "dof_vel {j}"
            );
            assert!(
                (o[base + 48 + j] - 10.0 * hs.dof_force[j]).abs() < 1e-5,
                "dof_force {j}"
            );
        }
        for t in 0..5 {
            let at = base + 72 + 13 * t;
            assert_eq!(&o[at..at + 3], &hs.tips[t].pos);
            assert_eq!(&o[at + 3..at + 7], &hs.tips[t].quat);
            assert_eq!(&o[at + 7..at + 10], &hs.tips[t].linvel);
            assert_eq!(&o[at + 10..at + 13], &hs.tips[t].angvel);
            let w = base + 137 + 6 * t;
            assert!(
                (o[w] - 10.0 * hs.tip_wrench[t][0]).abs() < 1e-6 && (o[w + 5] - 0.2).abs() < 1e-6
            );
        }
        assert_eq!(&o[base + 167..base + 170], &hs.root_pos);
        let e = &o[base + 170..base + 173];
        assert!(e[0].abs() < 1e-6 && e[1].abs() < 1e-6, "{e:?}");
        assert!(
            (e[2] - (std::f32::consts::TAU - 1.5)).abs() < 1e-5,
            "yaw wrapped to [0, 2pi): {}",
            e[2]
        );
        assert_eq!(&o[base + 173..base + 199], &hs.last_actions);
    }
    assert_eq!(
        &o[398..405],
        &[
            0.0,
            -0.4,
            0.54,
            s.object_quat[0],
            s.object_quat[1],
            s.object_quat[2],
            s.object_quat[3]
        ]
    );
    assert_eq!(&o[405..408], &[1.0, -5.0, 2.0], "linvel, clipped to ±5");
    assert_eq!(&o[408..411], &[2.0, -5.0, 0.2], "angvel × 0.2, clipped");
    assert_eq!(&o[411..414], &s.goal_pos);
    assert_eq!(&o[414..418], &s.goal_quat);
    let d = Rotation::from_array(s.object_quat) * Rotation::from_array(s.goal_quat).conjugate();
    for (k, v) in d.to_array().iter().enumerate() {
        assert!((o[418 + k] - v).abs() < 1e-6);
    }
    assert_eq!(&o[422..424], &[0.25, -0.75]);
    assert!(o.iter().all(|v| v.is_finite() && v.abs() <= 5.0));
}

#[test]
fn without_the_shape_feature_the_observation_is_the_422_of_bidexhands() {
    let mut short = vec![0.0; BASE_OBS];
    write_observation(&state(), &mut short);
    let mut long = vec![0.0; OBS_DIM];
    write_observation(&state(), &mut long);
    assert_eq!(&long[..BASE_OBS], &short[..]);
    let g = layout(false);
    assert_eq!(g.last().map(|g| g.range.end), Some(422));
}

#[test]
fn euler_angles_above_5_are_clipped_like_bidexhands() {
    // Bi-DexHands clips the whole observation to ±5, so a yaw of 2π − 0.5 = 5.78 rad is observed as 5.
    let mut s = state();
    s.hands[0].root_quat = Rotation::from_rotation_z(-0.5).to_array();
    let mut o = vec![0.0; OBS_DIM];
    write_observation(&s, &mut o);
    assert_eq!(o[172], 5.0);
}

#[test]
fn non_finite_values_are_not_replaced() {
    // The writer passes NaN and infinities through (the env turns them into an error); the clip keeps NaN as NaN.
    let mut s = state();
    s.object_linvel = [f32::NAN, f32::INFINITY, 1.0];
    let mut raw = vec![0.0; OBS_DIM];
    write_raw_observation(&s, &mut raw);
    assert!(raw[405].is_nan() && raw[406] == f32::INFINITY && raw[407] == 1.0);
    let mut o = vec![0.0; OBS_DIM];
    write_observation(&s, &mut o);
    assert!(o[405].is_nan() && o[406] == 5.0 && o[407] == 1.0);
}

#[test]
fn euler_and_quaternion_helpers_match_isaacgym() {
    let q = (Rotation::from_rotation_z(0.3)
        * Rotation::from_rotation_y(0.2)
        * Rotation::from_rotation_x(0.1))
    .to_array();
    let e = euler_xyz(q);
    assert!(
        (e[0] - 0.1).abs() < 1e-5 && (e[1] - 0.2).abs() < 1e-5 && (e[2] - 0.3).abs() < 1e-5,
        "{e:?}"
    );
    let e = euler_xyz(Rotation::from_rotation_x(-0.1).to_array());
    assert!((e[0] - (std::f32::consts::TAU - 0.1)).abs() < 1e-5);
    let (a, b) = (
        Rotation::from_rotation_x(0.7),
        Rotation::from_rotation_y(-0.4),
    );
    let m = quat_mul_conj(a.to_array(), b.to_array());
    let r = (a * b.conjugate()).to_array();
    assert!(m.iter().zip(r).all(|(x, y)| (x - y).abs() < 1e-6));
}

#[test]
fn layout_groups_cover_the_observation_in_order() {
    let g = layout(true);
    assert_eq!(g.len(), 8 * 2 + 5 + 1);
    let mut next = 0;
    for x in &g {
        assert_eq!(x.range.start, next, "{}", x.name);
        next = x.range.end;
    }
    assert_eq!(next, OBS_DIM);
    let find = |n: &str| {
        g.iter()
            .find(|x| x.name == n)
            .map(|x| x.range.clone())
            .expect(n)
    };
    assert_eq!(find("hand0.fingertip_states"), 72..137);
    assert_eq!(find("hand0.root_euler_xyz"), 170..173);
    assert_eq!(find("hand1.dof_pos"), 199..223);
    assert_eq!(find("hand1.last_actions"), 372..398);
    assert_eq!(find("object_pose"), 398..405);
    assert_eq!(find("object_goal_quat_diff"), 418..422);
    assert_eq!(find("shape_feature"), 422..424);
}

#[test]
fn the_equilibrium_puts_the_object_at_the_goal_at_rest_and_keeps_the_rest() {
    for shape in [true, false] {
        let groups = layout(shape);
        let dim = groups.last().map_or(0, |g| g.range.end);
        let range = |name: &str| {
            groups
                .iter()
                .find(|g| g.name == name)
                .map(|g| g.range.clone())
                .expect(name)
        };
        let obs: Vec<f32> = (0..dim).map(|i| 0.001 * i as f32 + 0.5).collect();
        let eq = equilibrium(shape).apply_rows(&obs, dim);
        let (pose, goal) = (range("object_pose"), range("goal_pose"));
        assert_eq!(
            eq[pose.clone()],
            obs[goal.clone()],
            "object pose := goal pose"
        );
        assert!(eq[range("object_linvel")].iter().all(|&v| v == 0.0));
        assert!(eq[range("object_angvel")].iter().all(|&v| v == 0.0));
        assert_eq!(eq[range("object_goal_quat_diff")], [0.0, 0.0, 0.0, 1.0]);
        let changed: usize = (0..dim).filter(|&i| eq[i] != obs[i]).count();
        assert_eq!(changed, 7 + 3 + 3 + 4, "only the object's 17 values change");
        assert_eq!(eq[goal.clone()], obs[goal], "the goal stays");
    }
}
