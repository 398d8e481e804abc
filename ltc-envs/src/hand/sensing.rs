//! Contact wrenches on hand links, read from rapier's narrow phase after a step.

use rapier3d::geometry::{ColliderHandle, ColliderSet, NEW_CONTACT_BIT, NarrowPhase};
use rapier3d::math::{Real, Vector};

/// A force (N) and a torque (N·m) about a stated point, both in the world frame.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Wrench {
    /// Force in N.
    pub force: Vector,
    /// Torque in N·m.
    pub torque: Vector,
}

/// rapier's deterministic contact tangent (Pixar's branchless orthonormal basis), as used by its solver to store
/// `tangent_impulse`.
fn orthonormal_vector(n: Vector) -> Vector {
    let sign = if n.z >= 0.0 { 1.0 } else { -1.0 };
    let a = -1.0 / (sign + n.z);
    let b = n.x * n.y * a;
    Vector::new(b, sign + n.y * n.y * a, -n.y)
}

/// Sum of the contact forces that the last physics step applied to the given colliders, with the torque taken about
/// `about` (world point). `dt` is the physics step length in s (impulses are divided by it).
///
/// Contacts between two of the given colliders are skipped. Normal and friction impulses are both included; only the
/// contact points the solver used in the last step count (rapier leaves stale impulses on inactive manifold points,
/// which `ContactPair::total_impulse` sums as well).
pub fn contact_wrench(
    narrow_phase: &NarrowPhase,
    colliders: &ColliderSet,
    on: &[ColliderHandle],
    about: Vector,
    dt: Real,
) -> Wrench {
    let mut w = Wrench::default();
    if dt <= 0.0 {
        return w;
    }
    for &handle in on {
        for pair in narrow_phase.contact_pairs_with(handle) {
            let sign = if pair.collider1 == handle { 1.0 } else { -1.0 };
            let other = if pair.collider1 == handle {
                pair.collider2
            } else {
                pair.collider1
            };
            if on.contains(&other) {
                continue;
            }
            let Some(c1) = colliders.get(pair.collider1) else {
                continue;
            };
            for m in pair.solver_manifolds() {
                let dir1 = -m.data.normal;
                let t1 = orthonormal_vector(dir1);
                let t2 = dir1.cross(t1);
                // Only points the solver used this step: inactive points keep stale impulses.
                for sc in &m.data.solver_contacts {
                    let Some(p) = m.points.get((sc.contact_id[0] & !NEW_CONTACT_BIT) as usize)
                    else {
                        continue;
                    };
                    let imp = dir1 * p.data.impulse
                        + t1 * p.data.tangent_impulse.x
                        + t2 * p.data.tangent_impulse.y;
                    if imp == Vector::ZERO {
                        continue;
                    }
                    let f = imp * (sign / dt);
                    let at = c1.position() * p.local_p1;
                    w.force += f;
                    w.torque += (at - about).cross(f);
                }
            }
        }
    }
    w
}
