//! Resetting a hand to a joint configuration and base pose without rebuilding the world.

use rapier3d::dynamics::{MultibodyJointSet, RigidBodySet};
use rapier3d::math::{Pose, Real, Vector};

use super::error::{HandError, HandResult, OrStale};
use super::hand::Hand;
use super::model::NUM_JOINTS;

impl Hand {
    /// Puts the hand at joint configuration `q` (24 rad, clamped to the joint ranges; a tendon-coupled distal joint is
    /// set to its coupling `coeff · q(J1)`) and base pose `base_pose`, with zero velocities, zero base wrench, and
    /// motor targets equal to `q`. Nothing is removed from or added to the world.
    pub fn reset(
        &mut self,
        q: &[Real],
        base_pose: Pose,
        bodies: &mut RigidBodySet,
        multibody_joints: &mut MultibodyJointSet,
    ) -> HandResult<()> {
        self.place(q, base_pose, true, bodies, multibody_joints)?;
        let q = self.joint_positions(multibody_joints)?;
        let targets: Vec<Real> = self.actuators.iter().map(|s| q[s.joint]).collect();
        self.set_joint_targets(&targets, bodies, multibody_joints)
    }

    /// Writes joint coordinates (clamped to the ranges; couplings applied when `couple`) and the base pose, zeroes
    /// velocities and the base wrench, and runs forward kinematics. Motor targets are left alone.
    pub(crate) fn place(
        &self,
        q: &[Real],
        base_pose: Pose,
        couple: bool,
        bodies: &mut RigidBodySet,
        multibody_joints: &mut MultibodyJointSet,
    ) -> HandResult<()> {
        if q.len() != NUM_JOINTS || q.iter().any(|x| !x.is_finite()) {
            return Err(HandError::Input(format!(
                "expected {NUM_JOINTS} finite joint positions, got {}",
                q.len()
            )));
        }
        let mut q: Vec<Real> = q
            .iter()
            .zip(&self.joint_limits)
            .map(|(&x, l)| x.clamp(l[0], l[1]))
            .collect();
        if couple {
            self.apply_couplings(&mut q, multibody_joints)?;
        }
        for (i, &h) in self.joints.iter().enumerate() {
            let (mb, link_id) = multibody_joints.get_mut(h).or_stale("joint")?;
            let link = mb.link_mut(link_id).or_stale("link")?;
            let now = link.joint.coords()[3];
            link.joint.apply_displacement(&[q[i] - now]);
        }
        let root = bodies.get_mut(self.root).or_stale("root body")?;
        root.set_position(base_pose * self.root_in_base, true);
        root.reset_forces(false);
        root.reset_torques(false);
        let (mb, _) = multibody_joints
            .get_mut(self.joints[0])
            .or_stale("multibody")?;
        mb.generalized_velocity_mut().fill(0.0);
        mb.forward_kinematics(bodies, true);
        mb.update_rigid_bodies(bodies, true);
        for &b in &self.bodies {
            if let Some(rb) = bodies.get_mut(b) {
                rb.set_linvel(Vector::ZERO, false);
                rb.set_angvel(Vector::ZERO, true);
            }
        }
        Ok(())
    }

    /// Overwrites coupled joints in `q` with `coeff · q1 + offset` from the multibody's DoF couplings.
    fn apply_couplings(
        &self,
        q: &mut [Real],
        multibody_joints: &MultibodyJointSet,
    ) -> HandResult<()> {
        let (mb, _) = multibody_joints.get(self.joints[0]).or_stale("multibody")?;
        let link_ids: Vec<usize> = self
            .joints
            .iter()
            .map(|&h| {
                multibody_joints
                    .get(h)
                    .map(|(_, l)| l)
                    .unwrap_or(usize::MAX)
            })
            .collect();
        for c in mb.couplings() {
            let (Some(i1), Some(i2)) = (
                link_ids.iter().position(|&l| l == c.link1),
                link_ids.iter().position(|&l| l == c.link2),
            ) else {
                continue;
            };
            let [lo, hi] = self.joint_limits[i2];
            q[i2] = (c.coeff * q[i1] + c.offset).clamp(lo, hi);
        }
        Ok(())
    }
}
