//! The object's start clearance (`env.objects.origin = "model"`): an object that would start overlapping a hand is
//! moved out along the thrower palm's outward normal, just clear of every hand link.
//!
//! The authors give one start point per task (bidexhands-facts §7.2) and move only some objects by hand (the washer
//! pitched 90° on Underarm, the sugar box rolled on Under2Overarm, Overarm starts between 0.96 and 0.98 m); at
//! their start point a large object, or a random start orientation, can overlap the thrower's fingers, and PhysX
//! pushes it out in the first step. The reset does that here, along one known direction and without the impulse.

use rapier3d::dynamics::RigidBodyHandle;
use rapier3d::geometry::Collider;
use rapier3d::math::{Pose, Vector};
use rapier3d::parry::bounding_volume::BoundingVolume;
use rapier3d::parry::query;
use rapier3d::parry::shape::Shape;
use rapier3d::pipeline::PhysicsWorld;

use crate::hand::Hand;

/// Gap left between a moved object and the hand link it was moved clear of, metres.
pub const START_CLEARANCE: f32 = 1e-3;

/// At most this many rounds of moving (each clears the links overlapped at the last position).
const MAX_ROUNDS: usize = 8;

/// At most this many steps to clear one link.
const MAX_STEPS: usize = 200;

/// The smallest step of a clearing move, metres.
const MIN_STEP: f32 = 1e-4;

/// The world pose of `c` from its parent body's pose (a reset moves the bodies; colliders follow at the next step).
fn pose_of(world: &PhysicsWorld, c: &Collider) -> Pose {
    match (c.parent(), c.position_wrt_parent()) {
        (Some(b), Some(local)) => world
            .bodies
            .get(b)
            .map_or(*c.position(), |rb| *rb.position() * *local),
        _ => *c.position(),
    }
}

/// A shape as a core and a rounding radius: a capsule as its segment and radius, any other shape as itself and 0.
/// parry's distance and contact queries run GJK on a capsule's rounded support map, which between a banana capsule
/// and a finger capsule here was off by up to 7 mm; on the segments it is exact.
fn core(shape: &dyn Shape) -> (&dyn Shape, f32) {
    match shape.as_capsule() {
        Some(c) => (&c.segment, c.radius),
        None => (shape, 0.0),
    }
}

/// The signed distance between `a` at `pa` and `b` at `pb` (negative: penetration depth), read up to `reach`
/// (further apart reads as `reach`).
fn signed_gap(pa: &Pose, a: &dyn Shape, pb: &Pose, b: &dyn Shape, reach: f32) -> f32 {
    let ((ca, ra), (cb, rb)) = (core(a), core(b));
    query::contact(pa, ca, pb, cb, reach + ra + rb)
        .ok()
        .flatten()
        .map_or(reach, |c| c.dist - ra - rb)
}

/// The distance to move the object body along the unit vector `dir` from its current pose so that it overlaps no
/// collider of `hands`; 0 when it overlaps none. Each round takes the links the object overlaps at the current
/// position and moves it out along `dir` until it is [`START_CLEARANCE`] from each (conservative steps: the gap
/// grows by at most the step, so no step passes that point); a link it comes to overlap there is cleared in the
/// next round.
pub(super) fn start_lift(
    world: &PhysicsWorld,
    object: RigidBodyHandle,
    hands: &[Hand; 2],
    dir: Vector,
) -> f32 {
    let Some(body) = world.bodies.get(object) else {
        return 0.0;
    };
    let placed = |h: &rapier3d::geometry::ColliderHandle| {
        world.colliders.get(*h).map(|c| (pose_of(world, c), c))
    };
    let pieces: Vec<(Pose, &Collider)> = body.colliders().iter().filter_map(placed).collect();
    let links: Vec<(Pose, &Collider)> = hands
        .iter()
        .flat_map(|h| h.colliders())
        .filter_map(placed)
        .collect();
    let boxes: Vec<_> = links
        .iter()
        .map(|(p, c)| c.shape().compute_aabb(p))
        .collect();
    let moved = |pose: &Pose, by: f32| Pose::from_translation(dir * by) * *pose;
    let mut lift = 0.0f32;
    for _ in 0..MAX_ROUNDS {
        let mut next = lift;
        for (pose, piece) in &pieces {
            let piece_box = piece.shape().compute_aabb(&moved(pose, lift));
            for ((link_pose, link), link_box) in links.iter().zip(&boxes) {
                let gap = |by: f32| {
                    signed_gap(
                        &moved(pose, by),
                        piece.shape(),
                        link_pose,
                        link.shape(),
                        1.0,
                    )
                };
                if !piece_box.intersects(link_box) || gap(lift) >= 0.0 {
                    continue;
                }
                let mut by = lift;
                for _ in 0..MAX_STEPS {
                    let short = START_CLEARANCE - gap(by);
                    if short <= 0.0 {
                        break;
                    }
                    by += short.max(MIN_STEP);
                }
                next = next.max(by);
            }
        }
        if next <= lift {
            break;
        }
        lift = next;
    }
    lift
}
