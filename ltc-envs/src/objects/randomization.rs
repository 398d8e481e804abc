//! Per-env, per-reset object randomization and the paper's observation disturbance. Randomness comes only from the
//! generator passed in (derive it from the run seed, e.g. `ltc_core::rng_for(seed, "objects", env_index)`).

use rand::{Rng, RngExt};
use rapier3d::math::{Rotation, Vector};
use rapier3d::parry::mass_properties::MassProperties;

use super::config::{DisturbanceConfig, InertiaMode, RandomizationConfig};

/// One draw of the physical parameters of an object instance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObjectParams {
    /// Mass, kg.
    pub mass: f32,
    /// Principal moments of inertia about the centre of mass, kg·m² (products of inertia zero).
    pub principal_inertia: [f32; 3],
    /// Use the shape's own (uniform-density) inertia scaled to `mass` instead of `principal_inertia`.
    pub inertia_from_shape: bool,
    /// Friction coefficient (base × multiplier).
    pub friction: f32,
    /// Uniform geometric scale multiplier.
    pub scale: f32,
    /// Start-position offset added to the task's nominal start position, metres.
    pub position_offset: [f32; 3],
    /// Start orientation as a unit quaternion `[x, y, z, w]`.
    pub orientation: [f32; 4],
}

impl ObjectParams {
    /// The nominal instance: mid-range mass and inertia, base friction, scale 1, no offset, identity orientation.
    pub fn nominal(cfg: &RandomizationConfig) -> Self {
        let mid = |r: [f32; 2]| 0.5 * (r[0] + r[1]);
        Self {
            mass: mid(cfg.mass),
            principal_inertia: [mid(cfg.principal_inertia); 3],
            inertia_from_shape: cfg.inertia_mode == InertiaMode::Shape,
            friction: cfg.base_friction * mid(cfg.friction_scale),
            scale: mid(cfg.scale),
            position_offset: [0.0; 3],
            orientation: [0.0, 0.0, 0.0, 1.0],
        }
    }

    /// Rapier mass properties of an instance whose scale-1 uniform-density properties are `nominal`: centre of mass
    /// scaled by `scale`; mass `mass`; inertia `principal_inertia` (axis-aligned), or with `inertia_from_shape`
    /// the nominal tensor scaled by `mass / nominal mass · scale²` in its own principal frame.
    pub fn mass_properties(&self, nominal: &MassProperties) -> MassProperties {
        let com = nominal.local_com * self.scale;
        if self.inertia_from_shape {
            let k = self.mass / nominal.mass().max(1e-12) * self.scale * self.scale;
            MassProperties::with_principal_inertia_frame(
                com,
                self.mass,
                nominal.principal_inertia() * k,
                nominal.principal_inertia_local_frame,
            )
        } else {
            MassProperties::new(com, self.mass, Vector::from_array(self.principal_inertia))
        }
    }

    /// The start orientation as a rapier rotation.
    pub fn rotation(&self) -> Rotation {
        let [x, y, z, w] = self.orientation;
        Rotation::from_xyzw(x, y, z, w)
    }
}

fn uniform(rng: &mut impl Rng, r: [f32; 2]) -> f32 {
    if r[1] > r[0] {
        rng.random_range(r[0]..=r[1])
    } else {
        r[0]
    }
}

fn symmetric(rng: &mut impl Rng, half_width: f32) -> f32 {
    if half_width > 0.0 {
        rng.random_range(-half_width..=half_width)
    } else {
        0.0
    }
}

/// Draws one instance's parameters: mass, each principal inertia, friction multiplier and scale uniformly in their
/// ranges; the start offset `U(-n, n)` per axis; the start orientation `Rx(u0·π)·Ry(u1·π)` with `u ~ U(-1, 1)`
/// (bidexhands-facts §2.6) when `random_orientation` is on. Always consumes the same number of draws.
pub fn sample_randomization(cfg: &RandomizationConfig, rng: &mut impl Rng) -> ObjectParams {
    let mass = uniform(rng, cfg.mass);
    let principal_inertia = [0; 3].map(|_| uniform(rng, cfg.principal_inertia));
    let friction = cfg.base_friction * uniform(rng, cfg.friction_scale);
    let scale = uniform(rng, cfg.scale);
    let position_offset = [0; 3].map(|_| symmetric(rng, cfg.position_noise));
    let (u0, u1): (f32, f32) = (rng.random_range(-1.0..=1.0), rng.random_range(-1.0..=1.0));
    let rotation = if cfg.random_orientation {
        Rotation::from_rotation_x(u0 * std::f32::consts::PI)
            * Rotation::from_rotation_y(u1 * std::f32::consts::PI)
    } else {
        Rotation::IDENTITY
    };
    ObjectParams {
        mass,
        principal_inertia,
        inertia_from_shape: cfg.inertia_mode == InertiaMode::Shape,
        friction,
        scale,
        position_offset,
        orientation: rotation.to_array(),
    }
}

/// One draw of the paper's disturbance (all zero, multipliers one, when disabled). Angles in radians; a rotation
/// "per axis" is the rotation vector (scaled axis, world frame) with these components, so each axis's share of the
/// rotation is bounded by its magnitude.
///
/// The hand terms change the physical setup (the catch env uses the draw at reset for the whole episode); the
/// object and goal terms are observation noise (the env draws anew for every observation and adds them to the
/// observed values only).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObservationDisturbance {
    /// Rotation vector of each hand's base pose offset, radians (`[thrower, catcher]`).
    pub hand_rotation: [[f32; 3]; 2],
    /// Change of the distance between the two hands, metres (split evenly between them).
    pub hand_distance: f32,
    /// Noise added to the observed object position, metres.
    pub object_position: [f32; 3],
    /// Rotation vector of the noise composed with the observed object orientation, radians.
    pub object_rotation: [f32; 3],
    /// Noise added to the observed goal position, metres.
    pub goal_position: [f32; 3],
    /// Rotation vector of the noise composed with the observed goal orientation, radians.
    pub goal_rotation: [f32; 3],
    /// Per-axis multiplier of the observed object linear velocity.
    pub object_velocity_scale: [f32; 3],
    /// Per-axis multiplier of the observed object angular velocity (drawn apart from the linear one).
    pub object_angvel_scale: [f32; 3],
}

impl ObservationDisturbance {
    /// No disturbance.
    pub const NONE: Self = Self {
        hand_rotation: [[0.0; 3]; 2],
        hand_distance: 0.0,
        object_position: [0.0; 3],
        object_rotation: [0.0; 3],
        goal_position: [0.0; 3],
        goal_rotation: [0.0; 3],
        object_velocity_scale: [1.0; 3],
        object_angvel_scale: [1.0; 3],
    };
}

/// Draws a disturbance from `cfg` (each component `U(-m, m)`, a zero magnitude draws nothing); returns
/// [`ObservationDisturbance::NONE`] without drawing when `cfg.enabled` is false.
pub fn sample_disturbance(cfg: &DisturbanceConfig, rng: &mut impl Rng) -> ObservationDisturbance {
    if !cfg.enabled {
        return ObservationDisturbance::NONE;
    }
    let deg = |d: f32| d.to_radians();
    let mut axes = |m: f32| [0; 3].map(|_| symmetric(rng, m));
    let hand_rotation = [
        axes(deg(cfg.hand_rotation_deg)),
        axes(deg(cfg.hand_rotation_deg)),
    ];
    let object_position = axes(cfg.object_position_m);
    let object_rotation = axes(deg(cfg.object_orientation_deg));
    let goal_rotation = axes(deg(cfg.goal_orientation_deg));
    let object_velocity_scale = axes(cfg.object_velocity_fraction).map(|d| 1.0 + d);
    let goal_position = axes(cfg.goal_position_m);
    let object_angvel_scale = axes(cfg.object_velocity_fraction).map(|d| 1.0 + d);
    let hand_distance = symmetric(rng, cfg.hand_distance_m);
    ObservationDisturbance {
        hand_rotation,
        hand_distance,
        object_position,
        object_rotation,
        goal_position,
        goal_rotation,
        object_velocity_scale,
        object_angvel_scale,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    #[test]
    fn disturbance_respects_magnitudes_and_switch() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        assert_eq!(
            sample_disturbance(&DisturbanceConfig::default(), &mut rng),
            ObservationDisturbance::NONE
        );
        let cfg = DisturbanceConfig {
            enabled: true,
            ..Default::default()
        };
        let mut max_obj_rot = 0.0_f32;
        for _ in 0..500 {
            let d = sample_disturbance(&cfg, &mut rng);
            assert!(
                d.hand_rotation
                    .iter()
                    .flatten()
                    .all(|a| a.abs() <= 5f32.to_radians() + 1e-6)
            );
            assert!(
                d.object_position.iter().all(|x| x.abs() <= 0.05) && d.hand_distance.abs() <= 0.05
            );
            assert!(d.goal_position.iter().all(|x| x.abs() <= 0.05));
            assert!(
                d.object_velocity_scale
                    .iter()
                    .chain(&d.object_angvel_scale)
                    .all(|s| (0.8..=1.2).contains(s))
            );
            max_obj_rot =
                max_obj_rot.max(d.object_rotation.iter().fold(0.0, |m, a| m.max(a.abs())));
        }
        assert!(
            max_obj_rot > 0.3 && max_obj_rot <= 20f32.to_radians() + 1e-6,
            "{max_obj_rot}"
        );
    }

    #[test]
    fn orientation_is_a_unit_quaternion() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let p = sample_randomization(&RandomizationConfig::default(), &mut rng);
        let n: f32 = p.orientation.iter().map(|x| x * x).sum();
        assert!((n - 1.0).abs() < 1e-5);
        let fixed = RandomizationConfig {
            random_orientation: false,
            ..Default::default()
        };
        assert_eq!(
            sample_randomization(&fixed, &mut rng).orientation,
            [0.0, 0.0, 0.0, 1.0]
        );
    }
}
