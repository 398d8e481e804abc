//! Per-env, per-reset object randomization and the paper's observation disturbance. Randomness comes only from the
//! generator passed in (derive it from the run seed, e.g. `ltc_core::rng_for(seed, "objects", env_index)`), and for
//! the authors' per-env mass and inertia from the run seed ([`env_mass_inertia`]).

use rand::{Rng, RngExt};
use rand_distr::{Distribution, StandardNormal};
use rapier3d::math::{Rotation, Vector};
use rapier3d::parry::mass_properties::MassProperties;

use super::config::{DisturbanceConfig, InertiaMode, MassDistribution, RandomizationConfig};

/// An env's fixed mass and principal moments of inertia (`mass_distribution = "authors"`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MassInertia {
    /// Mass, kg.
    pub mass: f32,
    /// Principal moments of inertia (Ixx, Iyy, Izz) about the centre of mass, kg·m² (products of inertia zero).
    pub principal_inertia: [f32; 3],
}

/// The authors' map of a normal draw `g` into `range` (bidexhands-facts §7.5): `((g / max_abs) + 1)/2·(hi − lo) +
/// lo`, `max_abs` the largest `|g|` of the vector (so `±max_abs` gives the endpoints). A `max_abs` of 0 (every draw
/// exactly 0) gives the midpoint.
pub fn authors_map(g: f64, max_abs: f64, range: [f32; 2]) -> f64 {
    let u = if max_abs > 0.0 { g / max_abs } else { 0.0 };
    let (lo, hi) = (f64::from(range[0]), f64::from(range[1]));
    (u + 1.0) / 2.0 * (hi - lo) + lo
}

/// Env `index`'s mass and inertia from the normal draws `g` of every env of its vector (`g[j]` = mass, Ixx, Iyy,
/// Izz of env `j`), each quantity mapped by [`authors_map`] with its own largest `|g|` over the vector. The mass is
/// rounded to 3 decimals (1 g) as the authors do; the moments are not (our choice: 3 decimals would zero them).
/// `None` when `index` is out of `g`.
pub fn authors_mass_inertia(
    cfg: &RandomizationConfig,
    g: &[[f64; 4]],
    index: usize,
) -> Option<MassInertia> {
    let own = g.get(index)?;
    let max_abs = |k: usize| g.iter().fold(0.0_f64, |m, x| m.max(x[k].abs()));
    let mass = authors_map(own[0], max_abs(0), cfg.mass);
    let inertia = |k: usize| authors_map(own[k], max_abs(k), cfg.principal_inertia) as f32;
    Some(MassInertia {
        mass: ((mass * 1000.0).round() / 1000.0) as f32,
        principal_inertia: [inertia(1), inertia(2), inertia(3)],
    })
}

/// The fixed mass and inertia of env `index` of a vector of `count` under `mass_distribution = "authors"`: every
/// env `j` draws its `g ~ N(0, 1)` for mass, Ixx, Iyy, Izz (in that order) from `rng_for(run_seed, "object_mass",
/// j)`, and [`authors_mass_inertia`] maps them. `None` for `uniform` (drawn at every reset instead) or when `index >=
/// count`. Costs `4·count` normal draws, so a whole vector `4·count²`.
pub fn env_mass_inertia(
    cfg: &RandomizationConfig,
    run_seed: u64,
    index: usize,
    count: usize,
) -> Option<MassInertia> {
    if cfg.mass_distribution != MassDistribution::Authors {
        return None;
    }
    let g: Vec<[f64; 4]> = (0..count as u64)
        .map(|j| {
            let mut rng = ltc_core::rng_for(run_seed, "object_mass", j);
            [0; 4].map(|_| StandardNormal.sample(&mut rng))
        })
        .collect();
    authors_mass_inertia(cfg, &g, index)
}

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

/// Draws one instance's parameters: mass and each principal inertia uniformly in their ranges, or `fixed` when given
/// (the env's [`env_mass_inertia`], `mass_distribution = "authors"`: then nothing is drawn for them); friction
/// multiplier and scale uniformly in their ranges; the start offset `U(-n, n)` per axis; the start orientation
/// `Rx(u0·π)·Ry(u1·π)` with `u ~ U(-1, 1)` (bidexhands-facts §2.6) when `random_orientation` is on. Always consumes
/// the same number of draws for a given `fixed.is_some()`.
pub fn sample_randomization(
    cfg: &RandomizationConfig,
    fixed: Option<MassInertia>,
    rng: &mut impl Rng,
) -> ObjectParams {
    let MassInertia {
        mass,
        principal_inertia,
    } = fixed.unwrap_or_else(|| MassInertia {
        mass: uniform(rng, cfg.mass),
        principal_inertia: [0; 3].map(|_| uniform(rng, cfg.principal_inertia)),
    });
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
    fn authors_map_reaches_the_endpoints_at_the_largest_draw() {
        let r = [0.01, 0.1];
        assert!((authors_map(2.0, 2.0, r) - 0.1).abs() < 1e-7);
        assert!((authors_map(-2.0, 2.0, r) - 0.01).abs() < 1e-7);
        assert!((authors_map(0.0, 2.0, r) - 0.055).abs() < 1e-7);
        assert!((authors_map(1.0, 2.0, r) - 0.0775).abs() < 1e-7);
        assert!(
            (authors_map(0.0, 0.0, r) - 0.055).abs() < 1e-7,
            "all draws 0"
        );
    }

    #[test]
    fn authors_mass_is_rounded_to_grams_and_inertia_is_not() {
        let cfg = RandomizationConfig::default();
        // Env 0 has the largest |g| of every quantity but Iyy; env 1 the most negative Iyy.
        let g = [[1.5, 0.7, 0.2, -0.9], [0.3, -0.35, -0.8, 0.45]];
        let a = authors_mass_inertia(&cfg, &g, 0).expect("env 0");
        assert_eq!(a.mass, 0.1);
        assert_eq!(a.principal_inertia[0], 2e-4);
        // Iyy: (0.2 / 0.8 + 1) / 2 · 1.5e-4 + 5e-5 = 1.4375e-4, unrounded.
        assert!((a.principal_inertia[1] - 1.4375e-4).abs() < 1e-10, "{a:?}");
        assert_eq!(a.principal_inertia[2], 5e-5);
        let b = authors_mass_inertia(&cfg, &g, 1).expect("env 1");
        // (0.3 / 1.5 + 1) / 2 · 0.09 + 0.01 = 0.064 exactly; Ixx (−0.5 + 1) / 2 · 1.5e-4 + 5e-5 = 8.75e-5.
        assert_eq!(b.mass, 0.064);
        assert!((b.principal_inertia[0] - 8.75e-5).abs() < 1e-10, "{b:?}");
        assert_eq!(b.principal_inertia[1], 5e-5);
        // (0.0508 / 2) · 0.09 + 0.01 = 0.012286: rounded to 0.012 (1 g).
        let c = authors_mass_inertia(&cfg, &[[-1.0, 1.0, 1.0, 1.0], [-0.9492, 1.0, 1.0, 1.0]], 1)
            .expect("env 1");
        assert_eq!(c.mass, 0.012, "{c:?}");
        assert!(authors_mass_inertia(&cfg, &g, 2).is_none());
    }

    #[test]
    fn env_mass_inertia_is_fixed_by_run_seed_and_index_within_the_ranges() {
        let cfg = RandomizationConfig {
            mass: [0.02, 0.05],
            ..RandomizationConfig::default()
        };
        let vector = |seed: u64, n: usize| {
            (0..n)
                .map(|i| env_mass_inertia(&cfg, seed, i, n).expect("authors"))
                .collect::<Vec<_>>()
        };
        let a = vector(3, 16);
        assert_eq!(a, vector(3, 16));
        assert_ne!(a, vector(4, 16));
        for m in &a {
            assert!((0.02..=0.05).contains(&m.mass), "{m:?}");
            assert!(
                m.principal_inertia
                    .iter()
                    .all(|i| (5e-5..=2e-4).contains(i))
            );
        }
        let lo_hi = |k: usize| {
            let v: Vec<f32> = a.iter().map(|m| m.principal_inertia[k]).collect();
            let lo = v.iter().copied().fold(f32::INFINITY, f32::min);
            let hi = v.iter().copied().fold(0.0, f32::max);
            (lo, hi)
        };
        // Each quantity's largest |g| lands on one endpoint of its range.
        let masses: Vec<f32> = a.iter().map(|m| m.mass).collect();
        assert!(
            masses.contains(&0.02) || masses.contains(&0.05),
            "{masses:?}"
        );
        for k in 0..3 {
            let (lo, hi) = lo_hi(k);
            assert!(lo == 5e-5 || hi == 2e-4, "axis {k}: {lo} {hi}");
        }
        let one = env_mass_inertia(&cfg, 3, 0, 1).expect("authors");
        assert!(
            one.mass == 0.02 || one.mass == 0.05,
            "one env: an endpoint {one:?}"
        );
        let uniform = RandomizationConfig {
            mass_distribution: MassDistribution::Uniform,
            ..cfg
        };
        assert_eq!(env_mass_inertia(&uniform, 3, 0, 16), None);
    }

    #[test]
    fn fixed_mass_draws_nothing_for_it_and_uniform_draws_as_before() {
        let cfg = RandomizationConfig::default();
        let fixed = MassInertia {
            mass: 0.042,
            principal_inertia: [6e-5, 7e-5, 8e-5],
        };
        let mut a = ChaCha8Rng::seed_from_u64(9);
        let mut b = ChaCha8Rng::seed_from_u64(9);
        let p = sample_randomization(&cfg, Some(fixed), &mut a);
        assert_eq!((p.mass, p.principal_inertia), (0.042, [6e-5, 7e-5, 8e-5]));
        // Uniform: mass, 3 moments, then friction from the same stream.
        let mass = uniform(&mut b, cfg.mass);
        let inertia = [0; 3].map(|_| uniform(&mut b, cfg.principal_inertia));
        let mut c = b.clone();
        let q = sample_randomization(&cfg, None, &mut ChaCha8Rng::seed_from_u64(9));
        assert_eq!((q.mass, q.principal_inertia), (mass, inertia));
        assert_eq!(
            q.friction,
            cfg.base_friction * uniform(&mut c, cfg.friction_scale)
        );
        // The fixed path's friction is the first draw of the stream.
        let mut d = ChaCha8Rng::seed_from_u64(9);
        assert_eq!(
            p.friction,
            cfg.base_friction * uniform(&mut d, cfg.friction_scale)
        );
        let mut e = ChaCha8Rng::seed_from_u64(9);
        let _ = sample_randomization(&cfg, None, &mut e);
        assert!(
            a.get_word_pos() < e.get_word_pos(),
            "fewer draws when fixed"
        );
    }

    #[test]
    fn orientation_is_a_unit_quaternion() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let p = sample_randomization(&RandomizationConfig::default(), None, &mut rng);
        let n: f32 = p.orientation.iter().map(|x| x * x).sum();
        assert!((n - 1.0).abs() < 1e-5);
        let fixed = RandomizationConfig {
            random_orientation: false,
            ..Default::default()
        };
        assert_eq!(
            sample_randomization(&fixed, None, &mut rng).orientation,
            [0.0, 0.0, 0.0, 1.0]
        );
    }
}
