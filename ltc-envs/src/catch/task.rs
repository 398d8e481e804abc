//! The eight throw-catch tasks and their per-task constants (bidexhands-facts §7.2, §7.3, §2, §3b).
//!
//! Poses are Bi-DexHands actor poses (§6.0): the position of the actor origin and `from_euler_zyx(roll, pitch, yaw)`,
//! i.e. `R = Rz(yaw)·Ry(pitch)·Rx(roll)`. Hand 0 (`thrower`) is the authors' `hand` actor, hand 1 (`catcher`) their
//! `another_hand`.
//!
//! # The two derived poses
//! The authors' files lack Abreastin45 and Overarmrightleft45; the paper's appendix describes them as rotations in
//! the world ("reference") frame: Abreastin45 = the Abreast hands turned +45° (thrower) / −45° (catcher) about z;
//! Overarmrightleft45 = the Overarm hands turned +45° / −45° about y. Turning about the actor origin would make the
//! Abreastin45 fingers interpenetrate (the roots are 0.57 m apart and each hand reaches 0.48 m), so both derived tasks
//! turn each hand **about its palm centre** (actor-frame point [`PALM_IN_ACTOR`], §6.0 FK): the palms stay where
//! they were, and the object start (resp. goal) turns with the thrower (resp. catcher) about the same pivot.
//! Resulting numbers (m, rad; checked by `tests/catch_task.rs`):
//! - Abreastin45: thrower actor (−0.0824, −0.3439, 0.5), euler zyx (0, 0.3925, −0.7846); catcher (−0.0821, −1.3262,
//!   0.5), euler (0, −0.3925, −2.3554); object (−0.3723, −0.6904, 0.54); goal (−0.3932, −1.0575, 0.45).
//! - Overarmrightleft45: thrower actor (−0.2035, 0, 0.5839), euler (1.67, 3.9254, 0); catcher (0.2035, −0.6,
//!   0.5839), euler (1.67, 3.9254, 3.1415); object (0.1359, 0.05, 0.9233); goal (−0.1218, −0.62, 0.9092).
//!
//! The derived tasks keep their parent's reset rules, with the palm/root references moved to the new start poses
//! and, for Overarmrightleft45, the `|x_obj − x_goal|` limit widened from 0.2 to 0.4 m (the start is 0.26 m from the
//! goal in x).

// The authors' angles 3.14 and 3.1415 are kept as written (they are not π, and the poses depend on it).
#![allow(clippy::approx_constant)]

use std::f32::consts::FRAC_PI_4;

use rapier3d::math::{Pose, Rotation, Vector};
use serde::{Deserialize, Serialize};

use super::reset::{DriftPoint, DriftRule, LowNearGoal, ResetRules};

/// The palm body origin in the actor frame with all joints at 0 (bidexhands-facts §6.0), metres.
pub const PALM_IN_ACTOR: [f32; 3] = [0.0, -0.29, -0.01];

/// One of the eight throw-catch tasks.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum Task {
    /// Both hands vertical, palms facing each other (the hardest paper task).
    Overarm,
    /// Vertical thrower, abreast (sideways, tilted) catcher.
    Overarm2Abreast,
    /// Palm-up thrower, vertical catcher.
    Under2Overarm,
    /// Both hands side by side, fingers along −x, tilted ±22.5° towards each other.
    Abreast,
    /// Both hands palm up, facing each other (the easiest paper task).
    #[default]
    Underarm,
    /// Overarm with the thrower turned −45° and the catcher +45° about x (the authors' numbers).
    Overarmout45,
    /// Abreast with the thrower turned +45° and the catcher −45° about z (derived, see the module doc).
    Abreastin45,
    /// Overarm with the thrower turned +45° and the catcher −45° about y (derived, see the module doc).
    Overarmrightleft45,
}

/// A hand's start pose: actor origin and orientation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HandPose {
    /// Actor origin, metres (world = env frame).
    pub pos: Vector,
    /// Actor orientation.
    pub rot: Rotation,
}

impl HandPose {
    /// A pose from a position and `from_euler_zyx(roll, pitch, yaw)` = `Rz(yaw)·Ry(pitch)·Rx(roll)`.
    pub fn euler_zyx(pos: [f32; 3], roll: f32, pitch: f32, yaw: f32) -> Self {
        let rot = Rotation::from_rotation_z(yaw)
            * Rotation::from_rotation_y(pitch)
            * Rotation::from_rotation_x(roll);
        Self {
            pos: Vector::from_array(pos),
            rot,
        }
    }

    /// The pose as a rapier pose.
    pub fn pose(&self) -> Pose {
        Pose::from_parts(self.pos, self.rot)
    }

    /// The palm centre in the world with all joints at 0.
    pub fn palm(&self) -> Vector {
        self.pos + self.rot * Vector::from_array(PALM_IN_ACTOR)
    }

    /// This pose turned by `turn` (a world-frame rotation) about its palm centre.
    pub fn turned_about_palm(&self, turn: Rotation) -> Self {
        let palm = self.palm();
        let rot = turn * self.rot;
        Self {
            pos: palm - rot * Vector::from_array(PALM_IN_ACTOR),
            rot,
        }
    }
}

/// Everything that differs between tasks (defaults; the config may override the scalar constants).
#[derive(Debug, Clone, PartialEq)]
pub struct TaskParams {
    /// Start pose of hand 0 (the thrower).
    pub thrower: HandPose,
    /// Start pose of hand 1 (the catcher).
    pub catcher: HandPose,
    /// Nominal object start position (before start noise), metres.
    pub object_start: Vector,
    /// Goal position (fixed per task), metres.
    pub goal: Vector,
    /// Exponent coefficient k of the pose reward `exp(−k·(dist_scale·d + rot_dist))` (§7.3).
    pub reward_k: f32,
    /// Distance scale of the pose reward (not given by the paper; see [`Task::params`] for the per-task choice).
    pub dist_scale: f32,
    /// Base force scale: `F = a · dt · transition_scale · 1e5` N (§3b).
    pub transition_scale: f32,
    /// Base torque scale: `τ = a · dt · orientation_scale · 1e3` N·m (§3b).
    pub orientation_scale: f32,
    /// Object–goal distance at or below which the success bonus is added (the authors' `goal_resets`); `None`:
    /// never (the authors' `goal_dist ≤ 0`).
    pub bonus_tolerance: Option<f32>,
    /// Episode-return threshold of the paper's success metric (15; 20 for Under2Overarm).
    pub return_threshold: f32,
    /// Reset rules (§7.3).
    pub reset: ResetRules,
}

impl TaskParams {
    /// Every constant of the resolved task, named (`dist_scale`, `reset.z_min`, `goal`, …) and written as Rust's
    /// `Debug` prints it (f32 in its shortest round-trip form). A run records them (`manifest.json`) so that a
    /// resume can refuse a binary whose task constants changed, including those a config leaves unset.
    pub fn named_constants(&self) -> Vec<(&'static str, String)> {
        let r = &self.reset;
        vec![
            ("thrower.pos", format!("{:?}", self.thrower.pos)),
            ("thrower.rot", format!("{:?}", self.thrower.rot)),
            ("catcher.pos", format!("{:?}", self.catcher.pos)),
            ("catcher.rot", format!("{:?}", self.catcher.rot)),
            ("object_start", format!("{:?}", self.object_start)),
            ("goal", format!("{:?}", self.goal)),
            ("reward_k", format!("{:?}", self.reward_k)),
            ("dist_scale", format!("{:?}", self.dist_scale)),
            ("transition_scale", format!("{:?}", self.transition_scale)),
            ("orientation_scale", format!("{:?}", self.orientation_scale)),
            ("bonus_tolerance", format!("{:?}", self.bonus_tolerance)),
            ("return_threshold", format!("{:?}", self.return_threshold)),
            ("reset.z_min", format!("{:?}", r.z_min)),
            ("reset.z_max", format!("{:?}", r.z_max)),
            ("reset.dx_max", format!("{:?}", r.dx_max)),
            ("reset.y_range", format!("{:?}", r.y_range)),
            ("reset.thrower_drift", format!("{:?}", r.thrower_drift)),
            ("reset.catcher_drift", format!("{:?}", r.catcher_drift)),
            ("reset.low_near_goal", format!("{:?}", r.low_near_goal)),
        ]
    }
}

const VERTICAL: f32 = 1.57 + 0.1;
const YAW_PI: f32 = 3.1415;

fn drift(point: DriftPoint, reference: Vector, max_dist: f32) -> Option<DriftRule> {
    Some(DriftRule {
        point,
        reference,
        max_dist,
    })
}

impl Task {
    /// All tasks, in the paper's order (five paper tasks, then the three added ones).
    pub const ALL: [Task; 8] = [
        Task::Overarm,
        Task::Overarm2Abreast,
        Task::Under2Overarm,
        Task::Abreast,
        Task::Underarm,
        Task::Overarmout45,
        Task::Abreastin45,
        Task::Overarmrightleft45,
    ];

    /// The id used in configs and on the command line.
    pub fn id(self) -> &'static str {
        match self {
            Task::Overarm => "overarm",
            Task::Overarm2Abreast => "overarm2abreast",
            Task::Under2Overarm => "under2overarm",
            Task::Abreast => "abreast",
            Task::Underarm => "underarm",
            Task::Overarmout45 => "overarmout45",
            Task::Abreastin45 => "abreastin45",
            Task::Overarmrightleft45 => "overarmrightleft45",
        }
    }

    /// The task with id `id`, if any.
    pub fn from_id(id: &str) -> Option<Task> {
        Task::ALL.into_iter().find(|t| t.id() == id)
    }

    /// All ids, comma separated (for error messages).
    pub fn allowed_ids() -> String {
        Task::ALL.map(|t| t.id()).join(", ")
    }

    /// One line for `ltc-bench list`.
    pub fn description(self) -> &'static str {
        match self {
            Task::Overarm => "DexCatch Overarm: both hands vertical (424 obs, 52 actions)",
            Task::Overarm2Abreast => {
                "DexCatch Overarm2Abreast: vertical thrower, abreast catcher (424 obs, 52 actions)"
            }
            Task::Under2Overarm => {
                "DexCatch Under2Overarm: palm-up thrower, vertical catcher (424 obs, 52 actions)"
            }
            Task::Abreast => {
                "DexCatch Abreast: hands side by side, fingers along -x (424 obs, 52 actions)"
            }
            Task::Underarm => "DexCatch Underarm: both hands palm up (424 obs, 52 actions)",
            Task::Overarmout45 => {
                "DexCatch Overarmout45: Overarm turned -45/+45 deg about x (424 obs, 52 actions)"
            }
            Task::Abreastin45 => {
                "DexCatch Abreastin45: Abreast turned +45/-45 deg about z (424 obs, 52 actions)"
            }
            Task::Overarmrightleft45 => {
                "DexCatch Overarmrightleft45: Overarm turned +45/-45 deg about y (424 obs, 52 actions)"
            }
        }
    }

    /// The task's constants (bidexhands-facts §7.2/§7.3; scales from the Bi-DexHands yaml of the parent task, §2).
    ///
    /// # `dist_scale`
    /// The paper gives neither the DexCatch yaml nor `dist_scale`. Each task takes its Bi-DexHands family's value
    /// (20 with a vertical thrower, like CatchOver2Underarm; 50 otherwise) unless that lets the success threshold be
    /// met without a throw. The rule: an episode in which the thrower just holds the object at its start pose must
    /// earn at most half the threshold even with a perfect orientation (`exp(−k·dist_scale·d)` per step, d the
    /// start–goal distance); and an object held halfway between start and goal for two thirds of the episode
    /// (`67·exp(−k·dist_scale·d/2)`, perfect orientation: an object kept in mid-air between the hands, which the
    /// replayed frames of PPO's 1M-step Overarm policy at dist_scale 40 showed, a hand-over by its look; no contact
    /// record of it was kept) must stay below the threshold. Where the family
    /// value fails either, the next multiple of 10 that passes both is used:
    /// - Overarm: 50 (k 0.1, d 0.67 m: holding earned 25.6 ≥ 15 at 20; halfway 17.5 at 40, 12.5 at 50);
    /// - Overarmout45: 40 (k 0.1, d 0.96 m: holding 14.5 at 20; halfway 15.9 at 30, 9.8 at 40);
    /// - Overarmrightleft45: 30 (k 0.2, d 0.72 m: halfway 15.9 at 20, 7.7 at 30);
    /// - every other task keeps its family's value (halfway: Overarm2Abreast 8.1, Under2Overarm 14.6 of 20,
    ///   Abreast 3.9, Underarm 10.6, Abreastin45 10.2).
    ///
    /// An object resting within 1 cm of the goal for the last third of an episode, in the worst orientation, still
    /// clears the threshold on every task (≥ 15.9), and zero actions stay far below it (≤ 7.9).
    /// `tests/catch_success.rs` checks all three on every task.
    pub fn params(self) -> TaskParams {
        match self {
            Task::Overarm => overarm(),
            Task::Overarm2Abreast => overarm2abreast(),
            Task::Under2Overarm => under2overarm(),
            Task::Abreast => abreast(),
            Task::Underarm => underarm(),
            Task::Overarmout45 => overarmout45(),
            Task::Abreastin45 => abreastin45(),
            Task::Overarmrightleft45 => overarmrightleft45(),
        }
    }
}

/// Scales of the Bi-DexHands task each DexCatch task descends from (the DexCatch yaml is not available):
/// vertical thrower → CatchOver2Underarm (dist 20, 0.1, 2); palm-up thrower → CatchUnderarm (dist 50, 0.05, 0.5);
/// abreast → CatchAbreast (dist 50, 0.5, 1). Under2Overarm, a palm-up thrower with a vertical catcher, takes
/// CatchOver2Underarm's force and torque scales (`under2overarm`).
#[derive(Clone, Copy)]
enum Family {
    Vertical,
    PalmUp,
    Abreast,
}

fn base(
    family: Family,
    thrower: HandPose,
    catcher: HandPose,
    object: [f32; 3],
    goal: [f32; 3],
) -> TaskParams {
    let (dist_scale, transition_scale, orientation_scale) = match family {
        Family::Vertical => (20.0, 0.1, 2.0),
        Family::PalmUp => (50.0, 0.05, 0.5),
        Family::Abreast => (50.0, 0.5, 1.0),
    };
    TaskParams {
        thrower,
        catcher,
        object_start: Vector::from_array(object),
        goal: Vector::from_array(goal),
        reward_k: 0.2,
        dist_scale,
        transition_scale,
        orientation_scale,
        bonus_tolerance: None,
        return_threshold: 15.0,
        reset: ResetRules::default(),
    }
}

fn overarm() -> TaskParams {
    let thrower = HandPose::euler_zyx([0.0, 0.0, 0.5], VERTICAL, 3.14, 0.0);
    let catcher = HandPose::euler_zyx([0.0, -0.6, 0.5], VERTICAL, 3.14, YAW_PI);
    let mut p = base(
        Family::Vertical,
        thrower,
        catcher,
        [0.0, 0.05, 0.98],
        [0.0, -0.62, 0.96],
    );
    p.reward_k = 0.1;
    // Family value 20 would let holding the object, 40 a mid-air hand-over, score over the threshold (`Task::params`).
    p.dist_scale = 50.0;
    p.reset = ResetRules {
        z_min: 0.8,
        z_max: Some(1.5),
        dx_max: Some(0.2),
        y_range: Some([-0.9, 0.1]),
        thrower_drift: drift(DriftPoint::Root, thrower.pos, 0.1),
        ..ResetRules::default()
    };
    p
}

fn overarm2abreast() -> TaskParams {
    let thrower = HandPose::euler_zyx([0.0, 0.0, 0.5], VERTICAL, 3.14, 0.0);
    let catcher = HandPose::euler_zyx([0.0, -0.75, 0.5], 0.0, -0.3925, -1.57);
    let mut p = base(
        Family::Vertical,
        thrower,
        catcher,
        [0.0, 0.05, 0.98],
        [-0.41, -0.77, 0.45],
    );
    p.reset = ResetRules {
        z_min: 0.3,
        thrower_drift: drift(DriftPoint::Root, thrower.pos, 0.1),
        ..ResetRules::default()
    };
    p
}

fn under2overarm() -> TaskParams {
    let thrower = HandPose::euler_zyx([0.0, 0.0, 0.5], 0.0, 0.0, 0.0);
    let catcher = HandPose::euler_zyx([0.0, -0.9, 0.5], VERTICAL, 3.14, YAW_PI);
    let mut p = base(
        Family::PalmUp,
        thrower,
        catcher,
        [-0.01, -0.48, 0.56],
        [0.0, -0.95, 0.95],
    );
    p.reward_k = 0.1;
    p.return_threshold = 20.0;
    // CatchOver2Underarm's hand pair with the roles swapped: its base force and torque scales (bidexhands-facts
    // §2.3), not the palm-up family's (0.05, 0.5), under which the thrower cannot put the object near the goal
    // (`examples/throw_reach.rs`: 0.44–0.52 m at best, every other task 0.001–0.12 m) and PPO did not learn the task
    // in 10M env steps (results/catch_ppo/README.md). dist_scale stays the palm-up thrower's 50.
    p.transition_scale = 0.1;
    p.orientation_scale = 2.0;
    p.reset = ResetRules {
        z_min: 0.2,
        z_max: Some(1.5),
        dx_max: Some(0.2),
        y_range: Some([-1.2, -0.35]),
        thrower_drift: drift(DriftPoint::Root, thrower.pos, 0.4),
        low_near_goal: Some(LowNearGoal { dy: 0.15, z: 0.8 }),
        ..ResetRules::default()
    };
    p
}

fn abreast() -> TaskParams {
    let thrower = HandPose::euler_zyx([0.0, -0.55, 0.5], 0.0, 0.3925, -1.57);
    let catcher = HandPose::euler_zyx([0.0, -1.12, 0.5], 0.0, -0.3925, -1.57);
    let mut p = base(
        Family::Abreast,
        thrower,
        catcher,
        [-0.45, -0.59, 0.54],
        [-0.41, -1.15, 0.45],
    );
    p.reset = ResetRules {
        z_min: 0.2,
        thrower_drift: drift(DriftPoint::Palm, Vector::new(-0.3, -0.55, 0.5), 0.1),
        ..ResetRules::default()
    };
    p
}

fn underarm() -> TaskParams {
    let thrower = HandPose::euler_zyx([0.0, 0.0, 0.5], 0.0, 0.0, 0.0);
    let catcher = HandPose::euler_zyx([0.0, -1.15, 0.5], 0.0, 0.0, YAW_PI);
    let mut p = base(
        Family::PalmUp,
        thrower,
        catcher,
        [0.0, -0.42, 0.54],
        [0.0, -0.79, 0.50],
    );
    p.reset = ResetRules {
        z_min: 0.1,
        z_max: Some(1.5),
        dx_max: Some(0.3),
        y_range: Some([-1.2, -0.35]),
        thrower_drift: drift(DriftPoint::Root, thrower.pos, 0.2),
        catcher_drift: drift(DriftPoint::Root, catcher.pos, 0.2),
        ..ResetRules::default()
    };
    p
}

fn overarmout45() -> TaskParams {
    let thrower = HandPose::euler_zyx([0.0, 0.0, 0.5], VERTICAL + 0.775, 3.14, 0.0);
    let catcher = HandPose::euler_zyx([0.0, -0.3, 0.5], VERTICAL + 0.775, 3.14, YAW_PI);
    let mut p = base(
        Family::Vertical,
        thrower,
        catcher,
        [-0.01, 0.34, 0.83],
        [0.0, -0.62, 0.82],
    );
    p.reward_k = 0.1;
    // Family value 20: holding the object scores just under the threshold; 30: a mid-air hand-over over it
    // (`Task::params`).
    p.dist_scale = 40.0;
    p.bonus_tolerance = Some(0.01);
    p.reset = ResetRules {
        z_min: 0.6,
        z_max: Some(1.4),
        dx_max: Some(0.2),
        y_range: Some([-1.2, 0.4]),
        thrower_drift: drift(DriftPoint::Root, thrower.pos, 0.4),
        catcher_drift: drift(DriftPoint::Root, catcher.pos, 0.4),
        ..ResetRules::default()
    };
    p
}

/// Turns a task's hands about their palms by `thrower_turn` / `catcher_turn`; the object start turns with the
/// thrower, the goal with the catcher (module doc).
fn turned(mut p: TaskParams, thrower_turn: Rotation, catcher_turn: Rotation) -> TaskParams {
    let (tp, cp) = (p.thrower.palm(), p.catcher.palm());
    p.thrower = p.thrower.turned_about_palm(thrower_turn);
    p.catcher = p.catcher.turned_about_palm(catcher_turn);
    p.object_start = tp + thrower_turn * (p.object_start - tp);
    p.goal = cp + catcher_turn * (p.goal - cp);
    p
}

fn abreastin45() -> TaskParams {
    let mut p = turned(
        abreast(),
        Rotation::from_rotation_z(FRAC_PI_4),
        Rotation::from_rotation_z(-FRAC_PI_4),
    );
    // The palms did not move: Abreast's palm reference (−0.3, −0.55, 0.5) still applies.
    p.reset.thrower_drift = drift(DriftPoint::Palm, Vector::new(-0.3, -0.55, 0.5), 0.1);
    p
}

fn overarmrightleft45() -> TaskParams {
    let mut p = turned(
        overarm(),
        Rotation::from_rotation_y(FRAC_PI_4),
        Rotation::from_rotation_y(-FRAC_PI_4),
    );
    p.reward_k = 0.2;
    // With k = 0.2 the family value 20 keeps holding below the threshold, but not a mid-air hand-over
    // (`Task::params`).
    p.dist_scale = 30.0;
    p.reset.thrower_drift = drift(DriftPoint::Root, p.thrower.pos, 0.1);
    p.reset.dx_max = Some(0.4);
    p
}
