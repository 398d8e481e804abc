//! Per-task reset (termination) rules of the authors' code (bidexhands-facts §7.3) as pure predicates over a plain
//! state. The time limit is not a rule here: the env truncates at `episode_length`.

use rapier3d::math::Vector;

/// Which point of a hand a drift rule watches.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DriftPoint {
    /// The actor root (base) position.
    Root,
    /// The palm body origin (the authors' Abreast rule, rigid body 3).
    Palm,
}

/// "Reset when the hand's point is further than `max_dist` from `reference`."
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DriftRule {
    /// Which point is watched.
    pub point: DriftPoint,
    /// Reference position, metres.
    pub reference: Vector,
    /// Largest allowed distance, metres.
    pub max_dist: f32,
}

/// Under2Overarm's combined rule: reset when the object is within `dy` of the goal in y (`y_obj − y_goal ≤ dy`) and
/// at or below height `z` (it reached the catcher but fell below it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LowNearGoal {
    /// Distance in y from the goal, metres.
    pub dy: f32,
    /// Height, metres.
    pub z: f32,
}

/// The reset rules of one task. `None` disables a rule.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ResetRules {
    /// Reset when the object's z is at or below this (m).
    pub z_min: f32,
    /// Reset when the object's z is at or above this (m).
    pub z_max: Option<f32>,
    /// Reset when `|x_obj − x_goal|` is at or above this (m).
    pub dx_max: Option<f32>,
    /// Reset when the object's y is at or below `[0]` or at or above `[1]` (m).
    pub y_range: Option<[f32; 2]>,
    /// Drift rule of hand 0 (thrower).
    pub thrower_drift: Option<DriftRule>,
    /// Drift rule of hand 1 (catcher).
    pub catcher_drift: Option<DriftRule>,
    /// Under2Overarm's combined rule.
    pub low_near_goal: Option<LowNearGoal>,
}

impl Default for ResetRules {
    /// Only the Bi-DexHands floor rule (z ≤ 0.2 m).
    fn default() -> Self {
        Self {
            z_min: 0.2,
            z_max: None,
            dx_max: None,
            y_range: None,
            thrower_drift: None,
            catcher_drift: None,
            low_near_goal: None,
        }
    }
}

/// The plain state the rules read (world = env frame, metres).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ResetState {
    /// Object position.
    pub object: Vector,
    /// Goal position.
    pub goal: Vector,
    /// Root (actor) positions of hand 0 and hand 1.
    pub roots: [Vector; 2],
    /// Palm body positions of hand 0 and hand 1.
    pub palms: [Vector; 2],
}

/// Why an episode was reset before its time limit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ResetCause {
    /// Object at or below `z_min`.
    ObjectLow,
    /// Object at or above `z_max`.
    ObjectHigh,
    /// `|x_obj − x_goal| ≥ dx_max`.
    ObjectSideways,
    /// Object outside `y_range`.
    ObjectOutOfRangeY,
    /// Hand 0 drifted.
    ThrowerDrift,
    /// Hand 1 drifted.
    CatcherDrift,
    /// Under2Overarm: reached the catcher's y but below its height.
    LowNearGoal,
}

impl ResetCause {
    /// A short name for logs and `StepInfo` scalars.
    pub fn name(self) -> &'static str {
        match self {
            ResetCause::ObjectLow => "object_low",
            ResetCause::ObjectHigh => "object_high",
            ResetCause::ObjectSideways => "object_sideways",
            ResetCause::ObjectOutOfRangeY => "object_out_of_range_y",
            ResetCause::ThrowerDrift => "thrower_drift",
            ResetCause::CatcherDrift => "catcher_drift",
            ResetCause::LowNearGoal => "low_near_goal",
        }
    }

    /// A stable code (1..=7) for numeric diagnostics; 0 means no reset.
    pub fn code(self) -> u8 {
        match self {
            ResetCause::ObjectLow => 1,
            ResetCause::ObjectHigh => 2,
            ResetCause::ObjectSideways => 3,
            ResetCause::ObjectOutOfRangeY => 4,
            ResetCause::ThrowerDrift => 5,
            ResetCause::CatcherDrift => 6,
            ResetCause::LowNearGoal => 7,
        }
    }
}

fn drifted(rule: Option<DriftRule>, root: Vector, palm: Vector) -> bool {
    rule.is_some_and(|r| {
        let p = match r.point {
            DriftPoint::Root => root,
            DriftPoint::Palm => palm,
        };
        p.distance(r.reference) > r.max_dist
    })
}

/// The first rule that fires on `s` (in the order of [`ResetCause`]), or `None`. A non-finite object position
/// counts as [`ResetCause::ObjectLow`].
pub fn check_reset(rules: &ResetRules, s: &ResetState) -> Option<ResetCause> {
    let o = s.object;
    if !o.is_finite() || o.z <= rules.z_min {
        return Some(ResetCause::ObjectLow);
    }
    if rules.z_max.is_some_and(|z| o.z >= z) {
        return Some(ResetCause::ObjectHigh);
    }
    if rules.dx_max.is_some_and(|d| (o.x - s.goal.x).abs() >= d) {
        return Some(ResetCause::ObjectSideways);
    }
    if rules.y_range.is_some_and(|[lo, hi]| o.y <= lo || o.y >= hi) {
        return Some(ResetCause::ObjectOutOfRangeY);
    }
    if drifted(rules.thrower_drift, s.roots[0], s.palms[0]) {
        return Some(ResetCause::ThrowerDrift);
    }
    if drifted(rules.catcher_drift, s.roots[1], s.palms[1]) {
        return Some(ResetCause::CatcherDrift);
    }
    if rules
        .low_near_goal
        .is_some_and(|r| o.y - s.goal.y <= r.dy && o.z <= r.z)
    {
        return Some(ResetCause::LowNearGoal);
    }
    None
}
