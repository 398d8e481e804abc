//! One Shadow-style hand inserted into caller-owned rapier sets: motors, free base, sensing, reset.
//!
//! # Frames
//! The *base frame* of a hand is the Bi-DexHands actor frame (bidexhands-facts §6.0): the pose passed to
//! [`Hand::insert`] / [`Hand::reset`] and returned by [`Hand::base_pose`]. The forearm (the multibody root, the body
//! that receives the base force and torque) sits at `base · M`, where `M` = [`HandModel::forearm_in_base`] is the MJCF
//! mount transform: rotation `R_mount = Rx(90°)·Rz(180°)` (quaternion w,x,y,z = 0, 0, 0.7071, −0.7071) and
//! translation (0, 0, −0.01) m. With an identity base pose the fingers point along world −y, the palm normal is world
//! +z and the thumb is on the −x side; the palm body is 0.29 m from the base origin. All positions, velocities and
//! forces returned here are in the world frame unless a method says otherwise; quaternions are glam `Quat`
//! (stored x, y, z, w like IsaacGym).

use rapier3d::dynamics::{
    ImpulseJointSet, JointAxesMask, JointAxis, MotorModel, MultibodyJointHandle, MultibodyJointSet,
    RigidBodyActivation, RigidBodyHandle, RigidBodySet, RigidBodyType,
};
use rapier3d::geometry::{ColliderHandle, ColliderSet, InteractionGroups, NarrowPhase};
use rapier3d::math::{Pose, Real, Rotation, Vector};
use rapier3d::pipeline::PhysicsWorld;
use rapier3d_mjcf::MjcfMultibodyOptions;

use super::config::{BaseMode, HandConfig, ServoModel};
use super::error::{HandError, HandResult, OrStale};
use super::model::{
    ActuatorSpec, HandModel, NUM_ACTUATORS, NUM_FINGERTIPS, NUM_JOINTS, actions_to_targets,
};
use super::sensing::{Wrench, contact_wrench};

/// Mutable borrows of the rapier sets a hand is inserted into.
pub struct RapierSets<'a> {
    /// Rigid bodies.
    pub bodies: &'a mut RigidBodySet,
    /// Colliders.
    pub colliders: &'a mut ColliderSet,
    /// Multibody (reduced-coordinate) joints: one multibody per hand.
    pub multibody_joints: &'a mut MultibodyJointSet,
    /// Impulse joints (the hand inserts none; MJCF equality welds would go here).
    pub impulse_joints: &'a mut ImpulseJointSet,
}

impl<'a> RapierSets<'a> {
    /// Borrows the sets of a [`PhysicsWorld`].
    pub fn of(world: &'a mut PhysicsWorld) -> Self {
        Self {
            bodies: &mut world.bodies,
            colliders: &mut world.colliders,
            multibody_joints: &mut world.multibody_joints,
            impulse_joints: &mut world.impulse_joints,
        }
    }
}

/// State of one fingertip (distal link) body: origin position, orientation, and velocities of that origin.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FingertipState {
    /// Position of the distal link frame origin (m, world).
    pub pos: Vector,
    /// Orientation of the distal link frame (world).
    pub quat: Rotation,
    /// Linear velocity of the frame origin (m/s, world).
    pub linvel: Vector,
    /// Angular velocity (rad/s, world).
    pub angvel: Vector,
}

/// One hand in a rapier world. Cheap to keep; every method takes the sets it reads or writes.
///
/// A control step with a caller-owned world: `set_actions` (20 actions), `set_base_wrench` (free base), then
/// `PhysicsWorld::step` `SolverConfig::substeps` times (calling [`Hand::pre_step`] before each step when there is
/// more than one), then read `joint_positions` / `joint_velocities` / `joint_efforts` / `fingertip_states` /
/// `fingertip_wrenches` (with the physics step length) / `base_pose`. Use [`hand_groups`](super::hand_groups) for the
/// collision groups of hand *i* and apply [`SolverConfig::apply`](super::SolverConfig::apply) to the world.
#[derive(Clone, Debug)]
pub struct Hand {
    pub(super) root: RigidBodyHandle,
    pub(super) bodies: Vec<RigidBodyHandle>,
    pub(super) colliders: Vec<ColliderHandle>,
    pub(super) joints: Vec<MultibodyJointHandle>,
    pub(super) joint_limits: Vec<[Real; 2]>,
    pub(super) actuators: Vec<ActuatorSpec>,
    pub(super) targets: Vec<Real>,
    pub(super) distal: [RigidBodyHandle; NUM_FINGERTIPS],
    pub(super) distal_colliders: [Vec<ColliderHandle>; NUM_FINGERTIPS],
    pub(super) tip_offset: [Vector; NUM_FINGERTIPS],
    pub(super) root_in_base: Pose,
    pub(super) base: BaseMode,
    pub(super) base_damping: [Real; 2],
    pub(super) servo: ServoModel,
}

impl Hand {
    /// Inserts one hand with its base frame at `base_pose` (see the module doc for frames). All hand colliders get
    /// `groups` (collision and solver groups); contacts between links of the same hand are always off.
    /// Joints start at 0 with their targets at 0 (clamped into the target ranges).
    pub fn insert(
        model: &HandModel,
        cfg: &HandConfig,
        base_pose: Pose,
        groups: InteractionGroups,
        sets: RapierSets<'_>,
    ) -> HandResult<Self> {
        let mut robot = model.robot.clone();
        robot.append_transform(&base_pose);
        for (i, b) in robot.bodies.iter_mut().enumerate().skip(1) {
            b.body
                .set_gravity_scale(if cfg.hand_gravity { 1.0 } else { 0.0 }, false);
            b.body.enable_ccd(cfg.ccd);
            *b.body.activation_mut() = RigidBodyActivation::cannot_sleep();
            if i == model.root_body && cfg.base == BaseMode::Fixed {
                b.body.set_body_type(RigidBodyType::Fixed, false);
            }
            for c in &mut b.colliders {
                c.set_collision_groups(groups);
                c.set_solver_groups(groups);
            }
        }
        let RapierSets {
            bodies,
            colliders,
            multibody_joints,
            impulse_joints,
        } = sets;
        let handles = robot.insert_using_multibody_joints(
            bodies,
            colliders,
            multibody_joints,
            impulse_joints,
            MjcfMultibodyOptions::DISABLE_SELF_CONTACTS,
        );
        let stale = || HandError::Structure {
            path: model.source.clone(),
            message: "a joint was dropped when inserting the multibody".into(),
        };
        let body_of = |i: usize| {
            handles
                .bodies
                .get(i)
                .and_then(|b| b.as_ref())
                .map(|b| b.body)
        };
        let joints = model
            .joint_index
            .iter()
            .map(|&ji| handles.joints.get(ji).and_then(|j| j.joint))
            .collect::<Option<Vec<_>>>()
            .ok_or_else(stale)?;
        let root = body_of(model.root_body).ok_or_else(stale)?;
        let mut distal = [root; NUM_FINGERTIPS];
        let mut distal_colliders: [Vec<ColliderHandle>; NUM_FINGERTIPS] = Default::default();
        for k in 0..NUM_FINGERTIPS {
            let b = handles
                .bodies
                .get(model.distal_body[k])
                .and_then(|b| b.as_ref())
                .ok_or_else(stale)?;
            distal[k] = b.body;
            distal_colliders[k] = b.colliders.iter().map(|c| c.handle).collect();
        }
        let all = handles.bodies.iter().flatten();
        let hand_bodies: Vec<RigidBodyHandle> = all.clone().map(|b| b.body).collect();
        let hand_colliders: Vec<ColliderHandle> = all
            .flat_map(|b| b.colliders.iter().map(|c| c.handle))
            .collect();
        let actuators: Vec<ActuatorSpec> = model
            .actuators
            .iter()
            .map(|a| ActuatorSpec {
                kp: a.kp * cfg.motor_gain_scale,
                kv: a.kv * cfg.motor_gain_scale,
                force_max: a.force_max * cfg.motor_force_scale,
                ..a.clone()
            })
            .collect();
        let targets = actuators
            .iter()
            .map(|a| 0.0_f32.clamp(a.clamp[0], a.clamp[1]))
            .collect();
        let mut hand = Self {
            root,
            bodies: hand_bodies,
            colliders: hand_colliders,
            joints,
            joint_limits: model.joint_limits.clone(),
            actuators,
            targets,
            distal,
            distal_colliders,
            tip_offset: model.tip_offset,
            root_in_base: model.root_in_base,
            base: cfg.base,
            base_damping: [cfg.base_linear_damping, cfg.base_angular_damping],
            servo: cfg.servo,
        };
        let frictionloss = if cfg.joint_frictionloss {
            model.joint_frictionloss.clone()
        } else {
            Vec::new()
        };
        hand.finish_insert(bodies, colliders, multibody_joints, &frictionloss)?;
        tracing::debug!(source = %model.source.display(), ?base_pose, "inserted hand");
        Ok(hand)
    }

    /// Mass properties, free-root damping, frictionloss and motors after the multibody exists.
    fn finish_insert(
        &mut self,
        bodies: &mut RigidBodySet,
        colliders: &ColliderSet,
        multibody_joints: &mut MultibodyJointSet,
        frictionloss: &[Real],
    ) -> HandResult<()> {
        for &b in &self.bodies {
            if let Some(rb) = bodies.get_mut(b) {
                rb.recompute_mass_properties_from_colliders(colliders);
            }
        }
        let (mass, inertia) = self.composite_mass(bodies);
        let (mb, _) = multibody_joints
            .get_mut(self.joints[0])
            .or_stale("multibody")?;
        // Forward kinematics first: it settles the root's DoF count (fixed or free), which shifts the DoF indices.
        mb.forward_kinematics(bodies, true);
        let dofs: Vec<usize> = self
            .joints
            .iter()
            .map(|&h| {
                let (mb, l) = multibody_joints.get(h).or_stale("joint")?;
                Ok(mb.link(l).or_stale("link")?.assembly_id())
            })
            .collect::<HandResult<_>>()?;
        let (mb, _) = multibody_joints
            .get_mut(self.joints[0])
            .or_stale("multibody")?;
        let frictions = mb.frictions_mut();
        frictions.fill(0.0);
        for (&dof, &f) in dofs.iter().zip(frictionloss) {
            if dof < frictions.len() {
                frictions[dof] = f;
            }
        }
        if self.base == BaseMode::Free && mb.root().joint().ndofs() == 6 {
            let d = mb.damping_mut();
            for i in 0..3 {
                d[i] = self.base_damping[0] * mass;
                d[i + 3] = self.base_damping[1] * inertia;
            }
        }
        mb.update_rigid_bodies(bodies, true);
        let targets = self.targets.clone();
        self.set_joint_targets(&targets, bodies, multibody_joints)
    }

    /// Total mass (kg) and mean principal moment of inertia about the total centre of mass (kg·m²).
    fn composite_mass(&self, bodies: &RigidBodySet) -> (Real, Real) {
        let parts: Vec<(Real, Vector, Real)> = self
            .bodies
            .iter()
            .filter_map(|&h| bodies.get(h))
            .map(|rb| {
                let mp = &rb.mass_properties().local_mprops;
                let i = mp.principal_inertia();
                (
                    mp.mass(),
                    rb.position() * mp.local_com,
                    (i.x + i.y + i.z) / 3.0,
                )
            })
            .collect();
        let mass: Real = parts.iter().map(|p| p.0).sum();
        if mass <= 0.0 {
            return (0.0, 0.0);
        }
        let com = parts.iter().fold(Vector::ZERO, |a, p| a + p.1 * p.0) / mass;
        // trace(I)/3 of the composite body: Σ (trace(I_i)/3 + m_i·(2/3)|d_i|²).
        let inertia = parts
            .iter()
            .map(|p| p.2 + p.0 * (2.0 / 3.0) * (p.1 - com).length_squared())
            .sum();
        (mass, inertia)
    }

    /// Sets the 20 actuator targets from actions (§6.3 order) with [`actions_to_targets`]: each action clipped to
    /// [−1, 1], `target = lower + (a + 1)/2 · (upper − lower)` over the `ctrlrange`, clamped to
    /// [`ActuatorSpec::clamp`]. A non-finite action is an error.
    pub fn set_actions(
        &mut self,
        actions: &[Real],
        bodies: &mut RigidBodySet,
        multibody_joints: &mut MultibodyJointSet,
    ) -> HandResult<()> {
        let targets = actions_to_targets(&self.actuators, actions)?;
        self.set_joint_targets(&targets, bodies, multibody_joints)
    }

    /// Sets the 20 actuator targets directly in rad (clamped to each [`ActuatorSpec::clamp`]), as PD position motors
    /// (force-based, `kp`, `kv`, torque limit from the file, scaled by the config).
    pub fn set_joint_targets(
        &mut self,
        targets: &[Real],
        bodies: &mut RigidBodySet,
        multibody_joints: &mut MultibodyJointSet,
    ) -> HandResult<()> {
        if targets.len() != NUM_ACTUATORS {
            return Err(HandError::Input(format!(
                "expected {NUM_ACTUATORS} targets, got {}",
                targets.len()
            )));
        }
        for (k, s) in self.actuators.iter().enumerate() {
            let t = if targets[k].is_finite() {
                targets[k].clamp(s.clamp[0], s.clamp[1])
            } else {
                self.targets[k]
            };
            self.targets[k] = t;
            let (mb, link_id) = multibody_joints
                .get_mut(self.joints[s.joint])
                .or_stale("joint")?;
            let link = mb.link_mut(link_id).or_stale("link")?;
            match self.servo {
                ServoModel::Motor => {
                    let data = &mut link.joint.data;
                    data.set_motor_model(JointAxis::AngX, MotorModel::ForceBased);
                    data.set_motor_position(JointAxis::AngX, t, s.kp, s.kv);
                    data.set_motor_max_force(JointAxis::AngX, s.force_max);
                }
                ServoModel::Spring => {
                    link.joint.data.motor_axes.remove(JointAxesMask::ANG_X);
                    let q = link.joint.coords()[3];
                    let reach = if s.kp > 0.0 { s.force_max / s.kp } else { 0.0 };
                    link.joint
                        .set_spring(3, s.kp, q + (t - q).clamp(-reach, reach));
                }
            }
        }
        if let Some(rb) = bodies.get_mut(self.root) {
            rb.wake_up(true);
        }
        Ok(())
    }

    /// Re-applies the servo torque limit before a physics step. Needed only with [`ServoModel::Spring`] (the default):
    /// the spring's rest point is moved to `q + clamp(target − q, ±force_max/kp)` for the current `q`.
    /// [`Hand::set_actions`] / [`Hand::set_joint_targets`] already do this, so with one physics step per control step
    /// (the default) and new actions every control step nothing else is needed; otherwise call it before every
    /// `PhysicsWorld::step` ([`HandScene::step`](super::HandScene::step) does). A no-op for [`ServoModel::Motor`].
    pub fn pre_step(&self, multibody_joints: &mut MultibodyJointSet) -> HandResult<()> {
        if self.servo != ServoModel::Spring {
            return Ok(());
        }
        for (k, s) in self.actuators.iter().enumerate() {
            let (mb, link_id) = multibody_joints
                .get_mut(self.joints[s.joint])
                .or_stale("joint")?;
            let link = mb.link_mut(link_id).or_stale("link")?;
            let q = link.joint.coords()[3];
            let reach = if s.kp > 0.0 { s.force_max / s.kp } else { 0.0 };
            link.joint
                .set_spring(3, s.kp, q + (self.targets[k] - q).clamp(-reach, reach));
        }
        Ok(())
    }

    /// The current 20 actuator targets (rad).
    pub fn joint_targets(&self) -> &[Real] {
        &self.targets
    }

    /// The 20 actuators (action order) with the gains in use.
    pub fn actuators(&self) -> &[ActuatorSpec] {
        &self.actuators
    }

    /// The 24 joint ranges `[lower, upper]` (rad).
    pub fn joint_limits(&self) -> &[[Real; 2]] {
        &self.joint_limits
    }

    /// Replaces the force (N, at the forearm's centre of mass) and torque (N·m) on the forearm, both in the world
    /// frame. rapier keeps user forces
    /// until they are reset, so call this once every control step (with zeros to stop pushing). No effect on a
    /// fixed base.
    pub fn set_base_wrench(
        &self,
        bodies: &mut RigidBodySet,
        force: Vector,
        torque: Vector,
    ) -> HandResult<()> {
        let rb = bodies.get_mut(self.root).or_stale("root body")?;
        rb.reset_forces(false);
        rb.reset_torques(false);
        if force.is_finite() && torque.is_finite() {
            rb.add_force(force, true);
            rb.add_torque(torque, true);
        }
        Ok(())
    }

    /// Joint positions (rad, 24, hand joint order).
    pub fn joint_positions(
        &self,
        multibody_joints: &MultibodyJointSet,
    ) -> HandResult<[Real; NUM_JOINTS]> {
        let mut q = [0.0; NUM_JOINTS];
        for (i, &h) in self.joints.iter().enumerate() {
            let (mb, link_id) = multibody_joints.get(h).or_stale("joint")?;
            q[i] = mb.link(link_id).or_stale("link")?.joint().coords()[3];
        }
        Ok(q)
    }

    /// Joint velocities (rad/s, 24).
    pub fn joint_velocities(
        &self,
        multibody_joints: &MultibodyJointSet,
    ) -> HandResult<[Real; NUM_JOINTS]> {
        let mut v = [0.0; NUM_JOINTS];
        for (i, &h) in self.joints.iter().enumerate() {
            let (mb, link_id) = multibody_joints.get(h).or_stale("joint")?;
            let link = mb.link(link_id).or_stale("link")?;
            v[i] = mb.joint_velocity(link)[0];
        }
        Ok(v)
    }

    /// Motor efforts (N·m, 24): `clamp(kp·(target − q) − kv·q̇, ±force_max)` for the 20 actuated joints, evaluated
    /// on the current state; 0 for the four tendon-coupled distal joints (they carry no motor).
    pub fn joint_efforts(
        &self,
        multibody_joints: &MultibodyJointSet,
    ) -> HandResult<[Real; NUM_JOINTS]> {
        let q = self.joint_positions(multibody_joints)?;
        let v = self.joint_velocities(multibody_joints)?;
        let mut e = [0.0; NUM_JOINTS];
        for (k, s) in self.actuators.iter().enumerate() {
            let j = s.joint;
            e[j] = (s.kp * (self.targets[k] - q[j]) - s.kv * v[j]).clamp(-s.force_max, s.force_max);
        }
        Ok(e)
    }

    /// States of the five distal links (ff, mf, rf, lf, th).
    pub fn fingertip_states(
        &self,
        bodies: &RigidBodySet,
    ) -> HandResult<[FingertipState; NUM_FINGERTIPS]> {
        let mut out = [FingertipState {
            pos: Vector::ZERO,
            quat: Rotation::IDENTITY,
            linvel: Vector::ZERO,
            angvel: Vector::ZERO,
        }; NUM_FINGERTIPS];
        for (k, &h) in self.distal.iter().enumerate() {
            let rb = bodies.get(h).or_stale("distal body")?;
            let pos = rb.translation();
            out[k] = FingertipState {
                pos,
                quat: *rb.rotation(),
                linvel: rb.velocity_at_point(pos),
                angvel: rb.angvel(),
            };
        }
        Ok(out)
    }

    /// World positions (m) of the five fingertip sites (26 mm along each distal link, thumb 27.5 mm).
    pub fn fingertip_sites(&self, bodies: &RigidBodySet) -> HandResult<[Vector; NUM_FINGERTIPS]> {
        let mut out = [Vector::ZERO; NUM_FINGERTIPS];
        for (k, &h) in self.distal.iter().enumerate() {
            out[k] = bodies.get(h).or_stale("distal body")?.position() * self.tip_offset[k];
        }
        Ok(out)
    }

    /// Contact force-torque on each distal link from the last physics step, in that link's own frame, torque about
    /// the link origin: `[fx, fy, fz, tx, ty, tz]` (N, N·m) per fingertip. `dt` is the physics step length (s).
    pub fn fingertip_wrenches(
        &self,
        narrow_phase: &NarrowPhase,
        bodies: &RigidBodySet,
        colliders: &ColliderSet,
        dt: Real,
    ) -> HandResult<[[Real; 6]; NUM_FINGERTIPS]> {
        let mut out = [[0.0; 6]; NUM_FINGERTIPS];
        for (k, o) in out.iter_mut().enumerate() {
            let pose = *bodies
                .get(self.distal[k])
                .or_stale("distal body")?
                .position();
            let w = contact_wrench(
                narrow_phase,
                colliders,
                &self.distal_colliders[k],
                pose.translation,
                dt,
            );
            let (f, t) = (
                pose.rotation.inverse() * w.force,
                pose.rotation.inverse() * w.torque,
            );
            *o = [f.x, f.y, f.z, t.x, t.y, t.z];
        }
        Ok(out)
    }

    /// Total contact wrench (world frame, torque about the base origin) on all links of this hand from the last
    /// physics step; contacts between this hand's own links are excluded.
    pub fn contact_wrench(
        &self,
        narrow_phase: &NarrowPhase,
        bodies: &RigidBodySet,
        colliders: &ColliderSet,
        dt: Real,
    ) -> HandResult<Wrench> {
        let about = self.base_pose(bodies)?.translation;
        Ok(contact_wrench(
            narrow_phase,
            colliders,
            &self.colliders,
            about,
            dt,
        ))
    }

    /// The base (actor) pose: forearm pose · `M⁻¹` (module doc).
    pub fn base_pose(&self, bodies: &RigidBodySet) -> HandResult<Pose> {
        Ok(*bodies.get(self.root).or_stale("root body")?.position() * self.root_in_base.inverse())
    }

    /// Linear and angular velocity of the forearm (world; linear velocity of the base origin).
    pub fn base_velocity(&self, bodies: &RigidBodySet) -> HandResult<(Vector, Vector)> {
        let rb = bodies.get(self.root).or_stale("root body")?;
        let origin = self.base_pose(bodies)?.translation;
        Ok((rb.velocity_at_point(origin), rb.angvel()))
    }

    /// The forearm (root) rigid body: the body that receives the base wrench.
    pub fn root_body(&self) -> RigidBodyHandle {
        self.root
    }

    /// All rigid bodies of the hand (26).
    pub fn bodies(&self) -> &[RigidBodyHandle] {
        &self.bodies
    }

    /// All colliders of the hand.
    pub fn colliders(&self) -> &[ColliderHandle] {
        &self.colliders
    }

    /// The five distal link bodies (ff, mf, rf, lf, th).
    pub fn fingertip_bodies(&self) -> &[RigidBodyHandle; NUM_FINGERTIPS] {
        &self.distal
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hand::{HandScene, SceneKind};

    /// The hand's targets are the model's mapping of the same actions (one function), out-of-range actions clip,
    /// and a non-finite action is an error that leaves the targets as they were.
    #[test]
    fn set_actions_targets_are_the_models_mapping() {
        let model = HandModel::load(None).expect("embedded hand");
        let mut scene =
            HandScene::new(&model, &HandConfig::default(), SceneKind::OneHand).expect("scene");
        let actions: Vec<Real> = (0..NUM_ACTUATORS)
            .map(|i| -1.7 + 3.4 * i as Real / (NUM_ACTUATORS - 1) as Real)
            .collect();
        let w = &mut scene.world;
        scene.hands[0]
            .set_actions(&actions, &mut w.bodies, &mut w.multibody_joints)
            .expect("set");
        let expected = model.action_to_targets(&actions).expect("targets");
        assert_eq!(scene.hands[0].joint_targets(), expected.as_slice());
        for (s, t) in model.actuators().iter().zip(&expected) {
            assert!(*t >= s.clamp[0] && *t <= s.clamp[1], "{}: {t}", s.name);
        }
        let mut bad = actions.clone();
        bad[4] = Real::NAN;
        assert!(
            scene.hands[0]
                .set_actions(&bad, &mut w.bodies, &mut w.multibody_joints)
                .is_err()
        );
        assert!(model.action_to_targets(&bad).is_err());
        assert_eq!(scene.hands[0].joint_targets(), expected.as_slice());
    }
}
