//! The 424-value observation (bidexhands-facts §3, then the paper's 2 shape-feature values) as a pure function of a
//! plain state, and its layout table of named groups.

use std::f32::consts::TAU;
use std::ops::Range;

use ltc_core::{Equilibrium, ObsFill, ObsGroup};

/// Control period (s): 60 Hz.
pub const CONTROL_DT: f32 = 1.0 / 60.0;
/// Base force per unit action and unit `transition_scale`, before `dt` (§3b): `F = a·dt·s·1e5`.
pub const FORCE_UNIT: f32 = 1e5;
/// Base torque per unit action and unit `orientation_scale`, before `dt`: `τ = a·dt·s·1e3`.
pub const TORQUE_UNIT: f32 = 1e3;
/// Joints per hand.
pub const HAND_JOINTS: usize = 24;
/// Fingertips per hand.
pub const HAND_TIPS: usize = 5;
/// Actions per hand: base force 3, base torque 3, 20 joint targets (§3b).
pub const HAND_ACTIONS: usize = 26;
/// Actions of the two hands.
pub const ACT_DIM: usize = 2 * HAND_ACTIONS;
/// Values per hand block (§3).
pub const HAND_OBS: usize = 199;
/// The Bi-DexHands full state (§3).
pub const BASE_OBS: usize = 422;
/// With the 2 shape-feature values.
pub const OBS_DIM: usize = BASE_OBS + 2;
/// Every value is clipped to `[−OBS_CLIP, OBS_CLIP]` (Bi-DexHands `clip_observations`).
pub const OBS_CLIP: f32 = 5.0;
/// Scale of joint velocities (`vel_obs_scale`).
pub const VEL_SCALE: f32 = 0.2;
/// Scale of joint forces and fingertip force-torques (`force_torque_obs_scale`).
pub const FORCE_SCALE: f32 = 10.0;
/// Scale of the object's angular velocity.
pub const OBJECT_ANGVEL_SCALE: f32 = 0.2;

/// State of one fingertip (distal link origin), world frame; quaternion stored x, y, z, w.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TipObs {
    /// Position, m.
    pub pos: [f32; 3],
    /// Orientation (x, y, z, w).
    pub quat: [f32; 4],
    /// Linear velocity, m/s.
    pub linvel: [f32; 3],
    /// Angular velocity, rad/s.
    pub angvel: [f32; 3],
}

/// What one hand contributes to the observation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HandObs {
    /// Joint positions, rad (§6.2 order).
    pub dof_pos: [f32; HAND_JOINTS],
    /// Joint limits `[lower, upper]`, rad (for the unscaling).
    pub dof_limits: [[f32; 2]; HAND_JOINTS],
    /// Joint velocities, rad/s.
    pub dof_vel: [f32; HAND_JOINTS],
    /// Joint efforts, N·m.
    pub dof_force: [f32; HAND_JOINTS],
    /// Fingertip states (ff, mf, rf, lf, th).
    pub tips: [TipObs; HAND_TIPS],
    /// Fingertip contact force-torques `[fx, fy, fz, tx, ty, tz]` (N, N·m).
    pub tip_wrench: [[f32; 6]; HAND_TIPS],
    /// Actor root position, m.
    pub root_pos: [f32; 3],
    /// Actor root orientation (x, y, z, w).
    pub root_quat: [f32; 4],
    /// This hand's last 26 actions (after clipping to [−1, 1]).
    pub last_actions: [f32; HAND_ACTIONS],
}

impl Default for HandObs {
    fn default() -> Self {
        Self {
            dof_pos: [0.0; HAND_JOINTS],
            dof_limits: [[-1.0, 1.0]; HAND_JOINTS],
            dof_vel: [0.0; HAND_JOINTS],
            dof_force: [0.0; HAND_JOINTS],
            tips: [TipObs::default(); HAND_TIPS],
            tip_wrench: [[0.0; 6]; HAND_TIPS],
            root_pos: [0.0; 3],
            root_quat: [0.0, 0.0, 0.0, 1.0],
            last_actions: [0.0; HAND_ACTIONS],
        }
    }
}

/// Everything the observation is computed from.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ObsState {
    /// Hand 0 (thrower) and hand 1 (catcher).
    pub hands: [HandObs; 2],
    /// Object position, m.
    pub object_pos: [f32; 3],
    /// Object orientation (x, y, z, w).
    pub object_quat: [f32; 4],
    /// Object linear velocity, m/s.
    pub object_linvel: [f32; 3],
    /// Object angular velocity, rad/s.
    pub object_angvel: [f32; 3],
    /// Goal position, m.
    pub goal_pos: [f32; 3],
    /// Goal orientation (x, y, z, w).
    pub goal_quat: [f32; 4],
    /// The object's 2-D shape feature (zeros when switched off).
    pub shape_feature: [f32; 2],
}

/// `(2q − upper − lower)/(upper − lower)`: maps `[lower, upper]` to `[−1, 1]` (IsaacGym `unscale`).
pub fn unscale(q: f32, lower: f32, upper: f32) -> f32 {
    let span = upper - lower;
    if span.abs() < 1e-12 {
        0.0
    } else {
        (2.0 * q - upper - lower) / span
    }
}

/// IsaacGym `get_euler_xyz` of a quaternion (x, y, z, w): roll, pitch, yaw, each wrapped to `[0, 2π)`.
pub fn euler_xyz(q: [f32; 4]) -> [f32; 3] {
    let [x, y, z, w] = q;
    let roll = (2.0 * (w * x + y * z)).atan2(1.0 - 2.0 * (x * x + y * y));
    let sinp = 2.0 * (w * y - z * x);
    let pitch = if sinp.abs() >= 1.0 {
        std::f32::consts::FRAC_PI_2.copysign(sinp)
    } else {
        sinp.asin()
    };
    let yaw = (2.0 * (w * z + x * y)).atan2(1.0 - 2.0 * (y * y + z * z));
    [roll, pitch, yaw].map(|a| {
        let r = a.rem_euclid(TAU);
        if r >= TAU { 0.0 } else { r }
    })
}

/// `a ⊗ conj(b)` for quaternions stored (x, y, z, w).
pub fn quat_mul_conj(a: [f32; 4], b: [f32; 4]) -> [f32; 4] {
    let [ax, ay, az, aw] = a;
    let [bx, by, bz, bw] = [-b[0], -b[1], -b[2], b[3]];
    [
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
        aw * bw - ax * bx - ay * by - az * bz,
    ]
}

struct Writer<'a> {
    out: &'a mut [f32],
    at: usize,
}

impl Writer<'_> {
    fn put(&mut self, values: impl IntoIterator<Item = f32>) {
        for v in values {
            self.out[self.at] = v;
            self.at += 1;
        }
    }
}

fn write_hand(w: &mut Writer<'_>, h: &HandObs) {
    w.put(
        h.dof_pos
            .iter()
            .zip(&h.dof_limits)
            .map(|(&q, l)| unscale(q, l[0], l[1])),
    );
    w.put(h.dof_vel.iter().map(|v| v * VEL_SCALE));
    w.put(h.dof_force.iter().map(|f| f * FORCE_SCALE));
    for t in &h.tips {
        w.put(
            t.pos
                .into_iter()
                .chain(t.quat)
                .chain(t.linvel)
                .chain(t.angvel),
        );
    }
    w.put(h.tip_wrench.iter().flatten().map(|f| f * FORCE_SCALE));
    w.put(h.root_pos);
    w.put(euler_xyz(h.root_quat));
    w.put(h.last_actions);
}

/// Writes the observation of `s` into `out` (length [`OBS_DIM`], or [`BASE_OBS`] to leave out the shape
/// feature), in the order and scaling of §3, without clipping. A non-finite input stays non-finite (the env reports
/// it as an error; nothing is replaced).
///
/// # Panics
/// If `out` is shorter than [`BASE_OBS`].
pub fn write_raw_observation(s: &ObsState, out: &mut [f32]) {
    let mut w = Writer { out, at: 0 };
    for h in &s.hands {
        write_hand(&mut w, h);
    }
    w.put(s.object_pos.into_iter().chain(s.object_quat));
    w.put(s.object_linvel);
    w.put(s.object_angvel.map(|v| v * OBJECT_ANGVEL_SCALE));
    w.put(s.goal_pos.into_iter().chain(s.goal_quat));
    w.put(quat_mul_conj(s.object_quat, s.goal_quat));
    if w.out.len() >= OBS_DIM {
        w.put(s.shape_feature);
    }
}

/// Clips every value to ±[`OBS_CLIP`] (Bi-DexHands `clip_observations`); NaN stays NaN.
pub fn clip_observation(out: &mut [f32]) {
    for v in out.iter_mut() {
        *v = v.clamp(-OBS_CLIP, OBS_CLIP);
    }
}

/// [`write_raw_observation`] then [`clip_observation`]: the observation the agent sees.
///
/// # Panics
/// If `out` is shorter than [`BASE_OBS`].
pub fn write_observation(s: &ObsState, out: &mut [f32]) {
    write_raw_observation(s, out);
    clip_observation(out);
}

/// One row of the layout table.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LayoutRow {
    /// Group name.
    pub name: &'static str,
    /// Length.
    pub len: usize,
    /// Scaling (free text).
    pub scaling: &'static str,
}

const HAND_ROWS: [LayoutRow; 8] = [
    LayoutRow {
        name: "dof_pos",
        len: 24,
        scaling: "unscaled to [-1, 1]: (2q - upper - lower)/(upper - lower)",
    },
    LayoutRow {
        name: "dof_vel",
        len: 24,
        scaling: "x 0.2 (rad/s)",
    },
    LayoutRow {
        name: "dof_force",
        len: 24,
        scaling: "x 10 (N m, servo effort)",
    },
    LayoutRow {
        name: "fingertip_states",
        len: 65,
        scaling: "5 x [pos 3, quat xyzw 4, linvel 3, angvel 3], world, raw (ff, mf, rf, lf, th distal origins)",
    },
    LayoutRow {
        name: "fingertip_force_torque",
        len: 30,
        scaling: "5 x [f 3, t 3] x 10 (distal link frame)",
    },
    LayoutRow {
        name: "root_pos",
        len: 3,
        scaling: "raw (m, world)",
    },
    LayoutRow {
        name: "root_euler_xyz",
        len: 3,
        scaling: "roll, pitch, yaw each in [0, 2pi)",
    },
    LayoutRow {
        name: "last_actions",
        len: 26,
        scaling: "raw, clipped to [-1, 1]",
    },
];

const OBJECT_ROWS: [LayoutRow; 5] = [
    LayoutRow {
        name: "object_pose",
        len: 7,
        scaling: "pos 3 (m) + quat xyzw 4, raw",
    },
    LayoutRow {
        name: "object_linvel",
        len: 3,
        scaling: "raw (m/s)",
    },
    LayoutRow {
        name: "object_angvel",
        len: 3,
        scaling: "x 0.2 (rad/s)",
    },
    LayoutRow {
        name: "goal_pose",
        len: 7,
        scaling: "pos 3 (m) + quat xyzw 4, raw",
    },
    LayoutRow {
        name: "object_goal_quat_diff",
        len: 4,
        scaling: "q_obj * conj(q_goal), xyzw",
    },
];

/// The observation layout: named groups covering `0..dim` in order (`dim` = [`OBS_DIM`] or [`BASE_OBS`]). Every
/// value is clipped to ±5 after scaling.
pub fn layout(with_shape_feature: bool) -> Vec<ObsGroup> {
    let mut groups = Vec::new();
    let mut at = 0;
    let mut push = |prefix: &str, r: &LayoutRow| {
        let range: Range<usize> = at..at + r.len;
        at += r.len;
        groups.push(ObsGroup {
            name: format!("{prefix}{}", r.name),
            range,
            scaling: r.scaling.to_string(),
        });
    };
    for prefix in ["hand0.", "hand1."] {
        HAND_ROWS.iter().for_each(|r| push(prefix, r));
    }
    OBJECT_ROWS.iter().for_each(|r| push("", r));
    if with_shape_feature {
        push(
            "",
            &LayoutRow {
                name: "shape_feature",
                len: 2,
                scaling: "raw (object's 2-D point-cloud feature)",
            },
        );
    }
    groups
}

/// The equilibrium observation s* of the catch tasks (LTC's Lyapunov critic): the current observation with the
/// object at the goal pose and at rest — object pose := goal pose, linear and angular velocity := 0, object-to-goal
/// rotation := identity. The hands' values (joints, fingertips, roots, last actions) and the shape feature stay
/// as they are: s* is "this state, with the catch completed".
pub fn equilibrium(with_shape_feature: bool) -> Equilibrium {
    let groups = layout(with_shape_feature);
    let range = |name: &str| {
        groups
            .iter()
            .find(|g| g.name == name)
            .map(|g| g.range.clone())
            .unwrap_or(0..0)
    };
    let (pose, goal) = (range("object_pose"), range("goal_pose"));
    let mut fills: Vec<(usize, ObsFill)> =
        pose.zip(goal).map(|(i, j)| (i, ObsFill::Copy(j))).collect();
    for i in range("object_linvel").chain(range("object_angvel")) {
        fills.push((i, ObsFill::Const(0.0)));
    }
    let quat = range("object_goal_quat_diff");
    for (k, i) in quat.enumerate() {
        fills.push((i, ObsFill::Const(if k == 3 { 1.0 } else { 0.0 })));
    }
    Equilibrium {
        fills,
        description: "the current observation with the object at the goal pose, at rest (object pose := goal pose, \
                      velocities := 0, object-goal rotation := identity)"
            .into(),
    }
}

/// The action layout: `(name, index range, mapping)` per block (§3b).
pub fn action_layout() -> Vec<(String, Range<usize>, &'static str)> {
    let mut out = Vec::new();
    for h in 0..2 {
        let o = h * HAND_ACTIONS;
        out.push((
            format!("hand{h}.base_force"),
            o..o + 3,
            "F = a * dt * transition_scale * 1e5 N, world, on the forearm",
        ));
        out.push((
            format!("hand{h}.base_torque"),
            o + 3..o + 6,
            "tau = a * dt * orientation_scale * 1e3 N m, world",
        ));
        out.push((
            format!("hand{h}.joint_targets"),
            o + 6..o + 26,
            "target = lower + (a + 1)/2 * (upper - lower) over each actuator's ctrlrange (absolute PD target)",
        ));
    }
    out
}
