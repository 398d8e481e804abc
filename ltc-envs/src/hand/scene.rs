//! Small test/bench worlds: one hand, or two facing hands with a free 5 cm, 100 g box.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rapier3d::dynamics::{RigidBodyBuilder, RigidBodyHandle};
use rapier3d::geometry::{ColliderBuilder, Group, InteractionGroups, InteractionTestMode};
use rapier3d::math::{Pose, Real, Rotation, Vector};
use rapier3d::pipeline::PhysicsWorld;

use super::config::{HandConfig, SolverConfig};
use super::error::HandResult;
use super::hand::{Hand, RapierSets};
use super::model::{HandModel, NUM_ACTUATORS};

/// Which test world to build.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SceneKind {
    /// One hand, base at (0, 0, 0.5) m, palm up; no ground, no object.
    OneHand,
    /// Two facing hands (bases at (0, ±0.625, 0.15) m, the second turned by π about z), a ground plane at z = 0,
    /// and a free 5 cm, 100 g box resting on the first hand (MuJoCo peer case `rest`).
    TwoHandsRest,
    /// As [`SceneKind::TwoHandsRest`] with the box starting mid-air between the hands (peer case `flight`); use
    /// [`HandScene::relaunch_object`] every 15 control steps as the peer does.
    TwoHandsFlight,
}

/// Edge of the box (m) and its mass (kg).
const BOX_EDGE: Real = 0.05;
const BOX_MASS: Real = 0.1;

/// A world with hands (and maybe a box) stepped at the control rate.
pub struct HandScene {
    /// The rapier world (gravity (0, 0, −9.81), Z up).
    pub world: PhysicsWorld,
    /// The hands, in insertion order.
    pub hands: Vec<Hand>,
    /// The free box, if any.
    pub object: Option<RigidBodyHandle>,
    object_start: Pose,
    solver: SolverConfig,
}

impl HandScene {
    /// Builds the scene with hands from `model` configured by `cfg` (including `cfg.solver`).
    pub fn new(model: &HandModel, cfg: &HandConfig, kind: SceneKind) -> HandResult<Self> {
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::new(0.0, 0.0, -9.81);
        cfg.solver.apply(&mut world);
        let bases = match kind {
            SceneKind::OneHand => vec![Pose::from_translation(Vector::new(0.0, 0.0, 0.5))],
            _ => vec![
                Pose::from_translation(Vector::new(0.0, 0.625, 0.15)),
                Pose::from_parts(
                    Vector::new(0.0, -0.625, 0.15),
                    Rotation::from_rotation_z(std::f32::consts::PI),
                ),
            ],
        };
        let mut hands = Vec::with_capacity(bases.len());
        for (i, base) in bases.into_iter().enumerate() {
            hands.push(Hand::insert(
                model,
                cfg,
                base,
                hand_groups(i),
                RapierSets::of(&mut world),
            )?);
        }
        let mut scene = Self {
            world,
            hands,
            object: None,
            object_start: Pose::IDENTITY,
            solver: cfg.solver.clone(),
        };
        if kind != SceneKind::OneHand {
            let start = if kind == SceneKind::TwoHandsRest {
                Vector::new(0.0, 0.245, 0.2)
            } else {
                Vector::new(0.0, 0.0, 0.45)
            };
            scene.add_ground_and_box(Pose::from_translation(start));
        }
        Ok(scene)
    }

    fn add_ground_and_box(&mut self, start: Pose) {
        let ground = RigidBodyBuilder::fixed().translation(Vector::new(0.0, 0.0, -0.05));
        self.world
            .insert(ground, ColliderBuilder::cuboid(2.0, 2.0, 0.05));
        let h = BOX_EDGE / 2.0;
        let body = RigidBodyBuilder::dynamic()
            .pose(start)
            .linear_damping(0.0)
            .angular_damping(0.0);
        let collider = ColliderBuilder::cuboid(h, h, h)
            .mass(BOX_MASS)
            .friction(1.0);
        let (handle, _) = self.world.insert(body, collider);
        self.object = Some(handle);
        self.object_start = start;
    }

    /// Puts the box back at its start with velocity (0, 1, 0) m/s (the peer's relaunch).
    pub fn relaunch_object(&mut self) {
        if let Some(rb) = self.object.and_then(|h| self.world.bodies.get_mut(h)) {
            rb.set_position(self.object_start, true);
            rb.set_linvel(Vector::new(0.0, 1.0, 0.0), true);
            rb.set_angvel(Vector::ZERO, true);
        }
    }

    /// The step settings in use.
    pub fn solver(&self) -> &SolverConfig {
        &self.solver
    }

    /// Physics step length (s).
    pub fn physics_dt(&self) -> Real {
        self.solver.physics_dt()
    }

    /// Advances one control step (`solver.substeps` physics steps, each preceded by [`Hand::pre_step`]).
    pub fn step(&mut self) {
        for _ in 0..self.solver.substeps.max(1) {
            for h in &self.hands {
                // A stale handle cannot happen here: the scene owns the world the hands live in.
                let _ = h.pre_step(&mut self.world.multibody_joints);
            }
            self.world.step();
        }
    }

    /// Gives every hand uniformly random joint targets (actions in [−1, 1]) drawn from `rng`.
    pub fn random_targets(&mut self, rng: &mut ChaCha8Rng) -> HandResult<()> {
        for hand in &mut self.hands {
            let a: Vec<Real> = (0..NUM_ACTUATORS)
                .map(|_| rng.random_range(-1.0..=1.0))
                .collect();
            hand.set_actions(&a, &mut self.world.bodies, &mut self.world.multibody_joints)?;
        }
        Ok(())
    }

    /// A seeded generator for [`Self::random_targets`].
    pub fn rng(seed: u64) -> ChaCha8Rng {
        ChaCha8Rng::seed_from_u64(seed)
    }
}

/// Collision groups of hand `i`: member of group `i`, colliding with every group but its own. Links of one hand never
/// collide with each other (MuJoCo `contype=1 conaffinity=0`); hands collide with each other and with everything else.
pub fn hand_groups(i: usize) -> InteractionGroups {
    let own = Group::from_bits_truncate(1 << (i % 32));
    InteractionGroups::new(own, Group::ALL.difference(own), InteractionTestMode::And)
}

impl HandScene {
    /// Turns rapier's CCD on or off for the free box.
    pub fn set_object_ccd(&mut self, on: bool) {
        if let Some(rb) = self.object.and_then(|h| self.world.bodies.get_mut(h)) {
            rb.enable_ccd(on);
        }
    }

    /// Joint positions of every hand, concatenated (24 per hand).
    pub fn joint_positions(&self) -> HandResult<Vec<Real>> {
        let mut out = Vec::with_capacity(24 * self.hands.len());
        for h in &self.hands {
            out.extend_from_slice(&h.joint_positions(&self.world.multibody_joints)?);
        }
        Ok(out)
    }

    /// Whether every hand joint coordinate and the box pose are finite.
    pub fn is_finite(&self) -> bool {
        let joints_ok = self
            .joint_positions()
            .map(|q| q.iter().all(|x| x.is_finite()))
            .unwrap_or(false);
        let box_ok = self
            .object
            .and_then(|h| self.world.bodies.get(h))
            .is_none_or(|rb| rb.position().is_finite());
        joints_ok && box_ok
    }
}
