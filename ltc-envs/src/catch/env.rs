//! The throw-catch environment: one rapier world per env with two Shadow-style hands (free, force-driven bases),
//! the object, a ground plane at z = 0, and a goal pose (a marker only: no body, no collisions). 60 Hz control,
//! `physics.substeps` physics steps per control step. Reset puts bodies back; the world is never rebuilt.
//! With `[env.objects.disturbance]` enabled, reset moves the hands' start poses and every observation carries noise
//! (`disturbance.rs`); with `env.objects.origin = "model"` it moves an object that would start inside a hand out of
//! it (`start.rs`).

use ltc_core::{EnvSpec, SeedStream, StepInfo};
use rand::{RngExt, SeedableRng};
use rapier3d::dynamics::{RigidBodyBuilder, RigidBodyHandle};
use rapier3d::geometry::{
    ColliderBuilder, ColliderHandle, Group, InteractionGroups, InteractionTestMode,
};
use rapier3d::math::{Pose, Rotation, Vector};
use rapier3d::pipeline::PhysicsWorld;

use super::config::{CatchConfig, SuccessMetric};
use super::disturbance::Disturbance;
use super::error::{CatchError, CatchResult};
use super::flight::Flight;
use super::obs::{
    ACT_DIM, CONTROL_DT, FORCE_UNIT, HAND_ACTIONS, OBS_CLIP, ObsState, TORQUE_UNIT,
    clip_observation, equilibrium, layout, write_raw_observation,
};
use super::reset::ResetState;
use super::reward::{RewardParams, RewardTerms};
use super::sense::{hand_obs, palm_body};
use super::start::start_lift;
use super::task::TaskParams;
use crate::hand::{BaseMode, Hand, HandConfig, HandModel, NUM_JOINTS, RapierSets};
use crate::objects::{
    CatalogObject, MassDistribution, MassInertia, ObjectOrigin, ObjectParams, ObjectsConfig,
    sample_randomization,
};

mod step;

/// Collision groups: hand `i` is in group `i` and collides with everything but itself (no self-contacts); the
/// object (group 2) and the ground (group 3) collide with everything.
fn groups(member: u32) -> InteractionGroups {
    let own = Group::from_bits_truncate(1 << member);
    let filter = if member < 2 {
        Group::ALL.difference(own)
    } else {
        Group::ALL
    };
    InteractionGroups::new(own, filter, InteractionTestMode::And)
}

/// The object of one env: its catalog entry and the randomization it is drawn with.
struct ObjectSlot {
    body: RigidBodyHandle,
    colliders: Vec<ColliderHandle>,
    source: CatalogObject,
    objects: ObjectsConfig,
    /// The env's fixed mass and inertia (`mass_distribution = "authors"`); `None`: drawn at every reset.
    fixed: Option<MassInertia>,
    params: ObjectParams,
}

/// The rapier state right after construction (no step taken yet). Restoring it at every reset makes an episode
/// independent of the previous ones (rapier keeps warm-start impulses, contact-graph order and island state across
/// teleports, so without it a reseeded episode does not replay bit-for-bit). A restore clones a few sets; nothing is
/// parsed or inserted again.
struct Snapshot {
    bodies: rapier3d::dynamics::RigidBodySet,
    colliders: rapier3d::geometry::ColliderSet,
    impulse_joints: rapier3d::dynamics::ImpulseJointSet,
    multibody_joints: rapier3d::dynamics::MultibodyJointSet,
    islands: rapier3d::dynamics::IslandManager,
    broad_phase: rapier3d::geometry::BroadPhaseBvh,
    narrow_phase: rapier3d::geometry::NarrowPhase,
    ccd_solver: rapier3d::dynamics::CCDSolver,
    object_colliders: Vec<ColliderHandle>,
}

impl Snapshot {
    fn take(w: &PhysicsWorld, object_colliders: &[ColliderHandle]) -> Self {
        Self {
            bodies: w.bodies.clone(),
            colliders: w.colliders.clone(),
            impulse_joints: w.impulse_joints.clone(),
            multibody_joints: w.multibody_joints.clone(),
            islands: w.islands.clone(),
            broad_phase: w.broad_phase.clone(),
            narrow_phase: w.narrow_phase.clone(),
            ccd_solver: w.ccd_solver.clone(),
            object_colliders: object_colliders.to_vec(),
        }
    }

    fn restore(&self, w: &mut PhysicsWorld, object_colliders: &mut Vec<ColliderHandle>) {
        w.bodies.clone_from(&self.bodies);
        w.colliders.clone_from(&self.colliders);
        w.impulse_joints.clone_from(&self.impulse_joints);
        w.multibody_joints.clone_from(&self.multibody_joints);
        w.islands.clone_from(&self.islands);
        w.broad_phase.clone_from(&self.broad_phase);
        w.narrow_phase.clone_from(&self.narrow_phase);
        w.ccd_solver.clone_from(&self.ccd_solver);
        object_colliders.clone_from(&self.object_colliders);
    }
}

/// One throw-catch env (any of the eight tasks).
pub struct CatchEnv {
    cfg: CatchConfig,
    params: TaskParams,
    reward: RewardParams,
    spec: EnvSpec,
    pub(super) world: PhysicsWorld,
    pub(super) hands: [Hand; 2],
    pub(super) palms: [RigidBodyHandle; 2],
    object: ObjectSlot,
    snapshot: Option<Snapshot>,
    pub(super) dof_limits: [[f32; 2]; NUM_JOINTS],
    pub(super) goal_rot: Rotation,
    pub(super) last_actions: [f32; ACT_DIM],
    pub(super) rng: SeedStream,
    /// `[env.objects.disturbance]` when enabled (`None`: nothing drawn, nothing changed).
    pub(super) disturbance: Option<Disturbance>,
    steps: usize,
    episode_return: f64,
    /// This episode's contacts and flights (`success_caught`).
    flight: Flight,
}

impl CatchEnv {
    /// Builds the world for `cfg.task` with hands from `model` (configured by `hand_cfg`; its base must be free,
    /// its `solver` is ignored in favour of `cfg.physics`) and the object `object` randomized by `objects`, with
    /// the env's fixed mass and inertia `fixed` (`objects::env_mass_inertia`: given exactly when
    /// `mass_distribution = "authors"`). The env is reset with `seed`.
    pub fn new(
        cfg: &CatchConfig,
        model: &HandModel,
        hand_cfg: &HandConfig,
        object: &CatalogObject,
        objects: &ObjectsConfig,
        fixed: Option<MassInertia>,
        seed: u64,
    ) -> CatchResult<Self> {
        cfg.validate()?;
        if hand_cfg.base != BaseMode::Free {
            return Err(CatchError::Input(
                "env.hand.base must be `free` for the catch tasks".into(),
            ));
        }
        let authors = objects.randomization.mass_distribution == MassDistribution::Authors;
        if fixed.is_some() != authors {
            return Err(CatchError::Input(
                "objects.randomization.mass_distribution = \"authors\" needs the env's fixed mass and inertia \
                 (objects::env_mass_inertia), \"uniform\" none"
                    .into(),
            ));
        }
        let params = cfg.resolved();
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::new(0.0, 0.0, -9.81);
        cfg.physics.solver().apply(&mut world);
        let ground = RigidBodyBuilder::fixed().translation(Vector::new(0.0, 0.0, -0.05));
        world.insert(
            ground,
            ColliderBuilder::cuboid(3.0, 3.0, 0.05).collision_groups(groups(3)),
        );
        let h0 = Hand::insert(
            model,
            hand_cfg,
            params.thrower.pose(),
            groups(0),
            RapierSets::of(&mut world),
        )?;
        let h1 = Hand::insert(
            model,
            hand_cfg,
            params.catcher.pose(),
            groups(1),
            RapierSets::of(&mut world),
        )?;
        let palms = [
            palm_body(&h0, &world.bodies, params.thrower.palm())?,
            palm_body(&h1, &world.bodies, params.catcher.palm())?,
        ];
        let dof_limits =
            <[[f32; 2]; NUM_JOINTS]>::try_from(model.joint_limits()).map_err(|_| {
                CatchError::Input(format!(
                    "the hand has {} joints, expected 24",
                    model.joint_limits().len()
                ))
            })?;
        let body = objects
            .body_builder()
            .ccd_enabled(cfg.physics.object_ccd)
            .pose(Pose::from_translation(params.object_start));
        let body = world.insert_body(body);
        let nominal = ObjectParams::nominal(&objects.randomization);
        let object = ObjectSlot {
            body,
            colliders: Vec::new(),
            source: object.clone(),
            objects: objects.clone(),
            fixed,
            params: nominal,
        };
        let reward = cfg.reward_params();
        let spec = EnvSpec {
            obs_groups: layout(cfg.shape_feature),
            equilibrium: Some(equilibrium(cfg.shape_feature)),
            ..EnvSpec::symmetric(
                cfg.task.id(),
                cfg.obs_dim(),
                OBS_CLIP,
                ACT_DIM,
                1.0,
                cfg.episode_length,
                CONTROL_DT,
            )
        };
        let mut env = Self {
            cfg: cfg.clone(),
            params,
            reward,
            spec,
            world,
            hands: [h0, h1],
            palms,
            object,
            snapshot: None,
            dof_limits,
            goal_rot: Rotation::IDENTITY,
            last_actions: [0.0; ACT_DIM],
            rng: SeedStream::seed_from_u64(seed),
            disturbance: Disturbance::new(&objects.disturbance, seed),
            steps: 0,
            episode_return: 0.0,
            flight: Flight::default(),
        };
        env.set_object_colliders(nominal);
        env.snapshot = Some(Snapshot::take(&env.world, &env.object.colliders));
        let mut obs = vec![0.0; env.spec.obs_dim];
        env.try_reset(Some(seed), &mut obs)?;
        Ok(env)
    }

    /// The resolved task parameters (poses, constants, reset rules).
    pub fn params(&self) -> &TaskParams {
        &self.params
    }

    /// The config this env was built from.
    pub fn config(&self) -> &CatchConfig {
        &self.cfg
    }

    /// The rapier world (read-only; for rendering and tests).
    pub fn world(&self) -> &PhysicsWorld {
        &self.world
    }

    /// The two hands (thrower, catcher).
    pub fn hands(&self) -> &[Hand; 2] {
        &self.hands
    }

    /// The palm bodies of the thrower and the catcher.
    pub fn palm_bodies(&self) -> [RigidBodyHandle; 2] {
        self.palms
    }

    /// The object's rigid body.
    pub fn object_body(&self) -> RigidBodyHandle {
        self.object.body
    }

    /// The object's catalog entry.
    pub fn object(&self) -> &CatalogObject {
        &self.object.source
    }

    /// The object parameters of the last reset (mass and inertia fixed for the env with
    /// `mass_distribution = "authors"`).
    pub fn object_params(&self) -> &ObjectParams {
        &self.object.params
    }

    /// The goal pose (fixed position of the task, orientation drawn at reset).
    pub fn goal(&self) -> Pose {
        Pose::from_parts(self.params.goal, self.goal_rot)
    }

    /// The object's shape feature as observed (zeros when `shape_feature` is off).
    pub(super) fn shape_feature(&self) -> [f32; 2] {
        if self.cfg.shape_feature {
            self.object.source.feature
        } else {
            [0.0; 2]
        }
    }

    /// Replaces the object's colliders by those of `params` (mass, inertia, friction, scale).
    fn set_object_colliders(&mut self, params: ObjectParams) {
        for h in self.object.colliders.drain(..) {
            self.world.remove_collider(h);
        }
        for c in self.object.source.colliders(&params) {
            let c = c.collision_groups(groups(2));
            let h = self.world.insert_collider(c, Some(self.object.body));
            self.object.colliders.push(h);
        }
        self.object.params = params;
    }

    /// Places the object at `pos` with orientation `rot`, at rest.
    pub fn place_object(&mut self, pos: Vector, rot: Rotation, linvel: Vector, angvel: Vector) {
        if let Some(rb) = self.world.bodies.get_mut(self.object.body) {
            rb.set_position(Pose::from_parts(pos, rot), true);
            rb.set_linvel(linvel, true);
            rb.set_angvel(angvel, true);
            rb.reset_forces(false);
            rb.reset_torques(false);
        }
    }

    /// Object position, orientation, linear and angular velocity.
    pub fn object_state(&self) -> CatchResult<(Vector, Rotation, Vector, Vector)> {
        let rb = self
            .world
            .bodies
            .get(self.object.body)
            .ok_or(CatchError::MissingBody("object"))?;
        Ok((rb.translation(), *rb.rotation(), rb.linvel(), rb.angvel()))
    }

    /// The plain observation state (fingertip wrenches zero when `fresh`).
    pub(super) fn obs_state(&self, fresh: bool) -> CatchResult<ObsState> {
        let (pos, rot, linvel, angvel) = self.object_state()?;
        let hand = |i: usize| {
            let last = &self.last_actions[i * HAND_ACTIONS..(i + 1) * HAND_ACTIONS];
            hand_obs(&self.hands[i], &self.world, self.dof_limits, last, fresh)
        };
        Ok(ObsState {
            hands: [hand(0)?, hand(1)?],
            object_pos: pos.to_array(),
            object_quat: rot.to_array(),
            object_linvel: linvel.to_array(),
            object_angvel: angvel.to_array(),
            goal_pos: self.params().goal.to_array(),
            goal_quat: self.goal_rot.to_array(),
            shape_feature: self.shape_feature(),
        })
    }

    /// Writes the current observation (fingertip wrenches from the last physics step; zero with `fresh`; with the
    /// observation disturbance, when on, drawn anew) and clips it. A non-finite value is an error naming its
    /// observation group.
    fn write_obs(&mut self, obs: &mut [f32], fresh: bool) -> CatchResult<()> {
        if let Some(d) = &mut self.disturbance {
            d.draw_observation();
        }
        self.raw_observation(obs, fresh)?;
        clip_observation(obs);
        Ok(())
    }

    /// The observation before the ±5 clip (fingertip wrenches zero with `fresh`; the observation disturbance, when
    /// on, as drawn for the last observation: nothing is drawn here), checked finite: what the soak tests bound.
    pub fn raw_observation(&self, obs: &mut [f32], fresh: bool) -> CatchResult<()> {
        let mut state = self.obs_state(fresh)?;
        if let Some(d) = &self.disturbance {
            d.observe(&mut state);
        }
        write_raw_observation(&state, obs);
        match obs.iter().position(|v| !v.is_finite()) {
            None => Ok(()),
            Some(i) => {
                let group = self
                    .spec
                    .obs_groups
                    .iter()
                    .find(|g| g.range.contains(&i))
                    .map_or("?", |g| g.name.as_str());
                Err(CatchError::NonFinite {
                    what: format!("observation value {i} ({group}) = {}", obs[i]),
                })
            }
        }
    }

    /// Whether every body's pose and velocity is finite ([`CatchEnv::try_step`] fails when one is not).
    pub fn state_is_finite(&self) -> bool {
        self.first_non_finite_body().is_none()
    }

    fn first_non_finite_body(&self) -> Option<RigidBodyHandle> {
        self.world.bodies.iter().find_map(|(h, b)| {
            let p = b.position();
            let finite = p.translation.is_finite()
                && p.rotation.is_finite()
                && b.linvel().is_finite()
                && b.angvel().is_finite();
            (!finite).then_some(h)
        })
    }

    /// One control step of physics with the already-set actions; errors when a body's state is not finite after it.
    fn simulate(&mut self) -> CatchResult<()> {
        for _ in 0..self.cfg.physics.substeps {
            for h in &self.hands {
                h.pre_step(&mut self.world.multibody_joints)?;
            }
            self.world.step();
        }
        match self.first_non_finite_body() {
            None => Ok(()),
            Some(h) => {
                let who = if h == self.object.body {
                    "the object".to_string()
                } else if let Some(i) = self
                    .hands
                    .iter()
                    .position(|hand| hand.bodies().contains(&h))
                {
                    format!("a body of hand {i}")
                } else {
                    "a body".to_string()
                };
                Err(CatchError::NonFinite {
                    what: format!("physics state: pose or velocity of {who}"),
                })
            }
        }
    }

    /// `e` with the task, object and step it happened at.
    fn in_context(&self, e: CatchError) -> CatchError {
        CatchError::Episode {
            task: self.cfg.task.id(),
            object: self.object.source.name.clone(),
            step: self.steps,
            source: Box::new(e),
        }
    }

    /// Applies the 52 (clipped) actions: base wrench and joint targets of both hands.
    fn apply_actions(&mut self, a: &[f32; ACT_DIM]) -> CatchResult<()> {
        let fs = CONTROL_DT * self.params.transition_scale * FORCE_UNIT;
        let ts = CONTROL_DT * self.params.orientation_scale * TORQUE_UNIT;
        for (i, hand) in self.hands.iter_mut().enumerate() {
            let b = &a[i * HAND_ACTIONS..(i + 1) * HAND_ACTIONS];
            let force = Vector::new(b[0], b[1], b[2]) * fs;
            let torque = Vector::new(b[3], b[4], b[5]) * ts;
            hand.set_base_wrench(&mut self.world.bodies, force, torque)?;
            hand.set_actions(
                &b[6..],
                &mut self.world.bodies,
                &mut self.world.multibody_joints,
            )?;
        }
        Ok(())
    }

    fn reset_state(&self) -> CatchResult<ResetState> {
        let root = |i: usize| {
            self.hands[i]
                .base_pose(&self.world.bodies)
                .map(|p| p.translation)
        };
        let palm = |i: usize| {
            self.world
                .bodies
                .get(self.palms[i])
                .map(|b| b.translation())
                .ok_or(CatchError::MissingBody("palm"))
        };
        Ok(ResetState {
            object: self.object_state()?.0,
            goal: self.params.goal,
            roots: [root(0)?, root(1)?],
            palms: [palm(0)?, palm(1)?],
        })
    }

    fn reset_episode(&mut self) -> CatchResult<()> {
        if let Some(snap) = &self.snapshot {
            snap.restore(&mut self.world, &mut self.object.colliders);
        }
        let r = sample_randomization(
            &self.object.objects.randomization,
            self.object.fixed,
            &mut self.rng,
        );
        let (u0, u1): (f32, f32) = (
            self.rng.random_range(-1.0..=1.0),
            self.rng.random_range(-1.0..=1.0),
        );
        self.goal_rot = if self.cfg.randomization.random_goal_orientation {
            Rotation::from_rotation_x(u0 * std::f32::consts::PI)
                * Rotation::from_rotation_y(u1 * std::f32::consts::PI)
        } else {
            Rotation::IDENTITY
        };
        let noise = self.cfg.randomization.dof_reset_noise;
        let mut q = [0.0; NUM_JOINTS];
        for (x, l) in q.iter_mut().zip(&self.dof_limits) {
            let u: f32 = self.rng.random_range(-1.0..=1.0);
            *x = noise * (l[0] + (l[1] - l[0]) * u);
        }
        let mut poses = [self.params.thrower, self.params.catcher];
        if let Some(d) = &mut self.disturbance {
            poses = d.draw_hand_poses(poses)?;
        }
        for (hand, pose) in self.hands.iter_mut().zip(poses) {
            hand.reset(
                &q,
                pose.pose(),
                &mut self.world.bodies,
                &mut self.world.multibody_joints,
            )?;
        }
        self.set_object_colliders(r);
        let start = self.params.object_start + Vector::from_array(r.position_offset);
        self.place_object(start, r.rotation(), Vector::ZERO, Vector::ZERO);
        if self.object.source.origin == ObjectOrigin::Model {
            // Out of the thrower's palm (its outward normal is the palm frame's −y, §6.0) if it overlaps a hand.
            let palm = self.world.bodies.get(self.palms[0]);
            let out = *palm.ok_or(CatchError::MissingBody("palm"))?.rotation() * Vector::NEG_Y;
            let lift = start_lift(&self.world, self.object.body, &self.hands, out);
            if lift > 0.0 {
                self.place_object(start + out * lift, r.rotation(), Vector::ZERO, Vector::ZERO);
            }
        }
        self.last_actions = [0.0; ACT_DIM];
        self.steps = 0;
        self.episode_return = 0.0;
        self.flight = Flight::new(self.object_state()?.0);
        Ok(())
    }

    fn info(&self, t: &RewardTerms, cause_code: u8, at_limit: bool) -> StepInfo {
        let threshold = self.params.return_threshold;
        let by_return = self.episode_return >= f64::from(threshold);
        let by_distance = t.goal_dist < self.cfg.success.distance_tolerance;
        let success = match self.cfg.success.metric {
            SuccessMetric::Return => by_return,
            SuccessMetric::Distance => by_distance,
        };
        let caught = self
            .flight
            .caught(by_return, at_limit, self.cfg.success.min_flight_steps);
        let [touch_thrower, touch_catcher] = self.flight.last();
        let b = |x: bool| if x { 1.0 } else { 0.0 };
        // Where the catcher first met the object: how far it had come from its start, how far it was from the
        // goal; and the control steps since it last touched the catcher (all 0 until the catcher touches it;
        // `catcher_touched` says which).
        let first_catch = self.flight.first_catch();
        let catch_travel = self.flight.catch_travel().unwrap_or(0.0);
        let catch_goal_dist = first_catch.map_or(0.0, |p| (p - self.params.goal).length());
        StepInfo {
            success: Some(success),
            scalars: vec![
                ("goal_dist", f64::from(t.goal_dist)),
                ("rot_dist", f64::from(t.rot_dist)),
                ("pose_reward", f64::from(t.pose)),
                ("action_penalty", f64::from(t.action_penalty)),
                ("success_bonus", f64::from(t.success_bonus)),
                ("fall_penalty", f64::from(t.fall_penalty)),
                ("reset_cause", f64::from(cause_code)),
                ("episode_return", self.episode_return),
                ("success_return", b(by_return)),
                ("success_distance", b(by_distance)),
                ("flight_steps", self.flight.longest() as f64),
                ("touch_thrower", b(touch_thrower)),
                ("touch_catcher", b(touch_catcher)),
                ("success_caught", b(caught)),
                ("catcher_touched", b(first_catch.is_some())),
                ("catch_travel", f64::from(catch_travel)),
                ("catch_goal_dist", f64::from(catch_goal_dist)),
                (
                    "steps_since_catcher",
                    self.flight.since_catch().unwrap_or(0) as f64,
                ),
            ],
        }
    }
}
