//! The catch reward as pure functions (paper Table "Reward design", realised as in the authors' code,
//! bidexhands-facts §5 and §7.3):
//!
//! `r = exp(−k·(dist_scale·‖p_goal − p_obj‖ + rot_dist)) − w·Σa² + c1·[d ≤ bonus_tol] − c2·[failed]`
//!
//! with `rot_dist = 2·asin(min(‖(q_obj ⊗ q_goal*)_xyz‖, 1))`.

use rapier3d::math::{Rotation, Vector};

/// `q_obj ⊗ conj(q_goal)` (the observation's last quaternion, §3).
pub fn quat_diff(q_obj: Rotation, q_goal: Rotation) -> Rotation {
    q_obj * q_goal.conjugate()
}

/// Rotation distance in radians: `2·asin(min(‖(q_obj ⊗ q_goal*)_xyz‖, 1))`, in [0, π].
pub fn rot_dist(q_obj: Rotation, q_goal: Rotation) -> f32 {
    let d = quat_diff(q_obj, q_goal);
    let n = (d.x * d.x + d.y * d.y + d.z * d.z).sqrt();
    2.0 * n.min(1.0).asin()
}

/// The per-step pose reward `exp(−k·(dist_scale·dist + rot_dist))`, in (0, 1].
pub fn pose_reward(dist: f32, rot_dist: f32, k: f32, dist_scale: f32) -> f32 {
    (-k * (dist_scale * dist + rot_dist)).exp()
}

/// The action-smoothness penalty `weight · Σ a²` (returned as a positive number to subtract).
pub fn action_penalty(actions: &[f32], weight: f32) -> f32 {
    weight * actions.iter().map(|a| a * a).sum::<f32>()
}

/// The constants of one task's reward.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RewardParams {
    /// Exponent coefficient k.
    pub k: f32,
    /// Distance scale.
    pub dist_scale: f32,
    /// Weight w of `Σa²`.
    pub action_penalty: f32,
    /// Success bonus c1.
    pub success_bonus: f32,
    /// Distance at or below which c1 is added; `None`: never.
    pub bonus_tolerance: Option<f32>,
    /// Fall penalty c2, subtracted on the step a reset rule fires.
    pub fall_penalty: f32,
}

/// What one step's reward is computed from.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RewardInputs<'a> {
    /// Object position.
    pub object_pos: Vector,
    /// Object orientation.
    pub object_rot: Rotation,
    /// Goal position.
    pub goal_pos: Vector,
    /// Goal orientation.
    pub goal_rot: Rotation,
    /// The (clipped) actions of this step, all 52.
    pub actions: &'a [f32],
    /// A reset rule fired on this step (object fell, left the box, or a hand drifted).
    pub failed: bool,
}

/// The reward terms of one step; `total = pose − action_penalty + success_bonus − fall_penalty`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RewardTerms {
    /// Object–goal distance, metres.
    pub goal_dist: f32,
    /// Rotation distance, radians.
    pub rot_dist: f32,
    /// `exp(−k·(dist_scale·d + rot_dist))` (r_p and r_o of the paper, realised as one exponential).
    pub pose: f32,
    /// `w·Σa²` (r_a, subtracted).
    pub action_penalty: f32,
    /// c1 when within the bonus tolerance, else 0 (r_succ).
    pub success_bonus: f32,
    /// c2 when a reset rule fired, else 0 (r_fall, subtracted).
    pub fall_penalty: f32,
    /// The reward.
    pub total: f32,
}

/// Computes every term of one step's reward.
pub fn reward_terms(x: &RewardInputs<'_>, p: &RewardParams) -> RewardTerms {
    let goal_dist = x.object_pos.distance(x.goal_pos);
    let rot = rot_dist(x.object_rot, x.goal_rot);
    let pose = pose_reward(goal_dist, rot, p.k, p.dist_scale);
    let action_penalty = action_penalty(x.actions, p.action_penalty);
    let success_bonus = if p.bonus_tolerance.is_some_and(|t| goal_dist <= t) {
        p.success_bonus
    } else {
        0.0
    };
    let fall_penalty = if x.failed { p.fall_penalty } else { 0.0 };
    let total = pose - action_penalty + success_bonus - fall_penalty;
    RewardTerms {
        goal_dist,
        rot_dist: rot,
        pose,
        action_penalty,
        success_bonus,
        fall_penalty,
        total,
    }
}
