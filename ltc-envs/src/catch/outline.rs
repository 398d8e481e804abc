//! The scene as plain point sets (for drawing): every collider of the hands and the object as the world points that
//! outline it, and the goal marker. No rapier types leave this module.

use rapier3d::math::{Pose, Vector};
use rapier3d::parry::shape::Shape;

use super::env::CatchEnv;

/// Who a shape belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Owner {
    /// Hand 0.
    Thrower,
    /// Hand 1.
    Catcher,
    /// The thrown object.
    Object,
}

/// One convex piece: world points whose convex hull (in any projection) is the piece's outline.
#[derive(Debug, Clone, PartialEq)]
pub struct OutlinePiece {
    /// Owner of the piece.
    pub owner: Owner,
    /// World points, metres.
    pub points: Vec<[f32; 3]>,
}

/// The scene for drawing.
#[derive(Debug, Clone, PartialEq)]
pub struct SceneOutline {
    /// Every convex piece of every hand and object collider.
    pub pieces: Vec<OutlinePiece>,
    /// The object body's reference point (what the reward compares with the goal: `env.objects.origin`), metres.
    pub object_pos: [f32; 3],
    /// Goal position, metres.
    pub goal_pos: [f32; 3],
    /// Goal frame axes (x, y, z) in the world.
    pub goal_axes: [[f32; 3]; 3],
}

fn ring(c: Vector, r: f32, pts: &mut Vec<Vector>) {
    for k in 0..16 {
        let (s, co) = (k as f32 * std::f32::consts::TAU / 16.0).sin_cos();
        for d in [
            Vector::new(co, s, 0.0),
            Vector::new(co, 0.0, s),
            Vector::new(0.0, co, s),
        ] {
            pts.push(c + d * r);
        }
    }
}

fn corners(lo: Vector, hi: Vector, pose: &Pose, pts: &mut Vec<Vector>) {
    for k in 0..8 {
        let v = Vector::new(
            if k & 1 == 0 { lo.x } else { hi.x },
            if k & 2 == 0 { lo.y } else { hi.y },
            if k & 4 == 0 { lo.z } else { hi.z },
        );
        pts.push(*pose * v);
    }
}

/// World points outlining `shape` at `pose`; compounds give one set per part.
fn shape_points(shape: &dyn Shape, pose: &Pose, out: &mut Vec<Vec<Vector>>) {
    let mut pts = Vec::new();
    if let Some(c) = shape.as_compound() {
        for (p, s) in c.shapes() {
            shape_points(s.as_ref(), &(*pose * *p), out);
        }
        return;
    } else if let Some(b) = shape.as_ball() {
        ring(pose.translation, b.radius, &mut pts);
    } else if let Some(c) = shape.as_capsule() {
        ring(*pose * c.segment.a, c.radius, &mut pts);
        ring(*pose * c.segment.b, c.radius, &mut pts);
    } else if let Some(c) = shape.as_cuboid() {
        corners(-c.half_extents, c.half_extents, pose, &mut pts);
    } else if let Some(c) = crate::objects::polyhedron_of(shape) {
        pts.extend(c.points().iter().map(|p| *pose * *p));
    } else {
        let a = shape.compute_local_aabb();
        corners(a.mins, a.maxs, pose, &mut pts);
    }
    out.push(pts);
}

/// The current scene of `env` (hands, object, goal; the ground plane is at z = 0 and not listed).
pub fn scene_outline(env: &CatchEnv) -> SceneOutline {
    let w = env.world();
    let mut pieces = Vec::new();
    for (h, c) in w.colliders.iter() {
        let owner = if env.hands()[0].colliders().contains(&h) {
            Owner::Thrower
        } else if env.hands()[1].colliders().contains(&h) {
            Owner::Catcher
        } else if c.parent() == Some(env.object_body()) {
            Owner::Object
        } else {
            continue;
        };
        let mut groups = Vec::new();
        shape_points(c.shape(), c.position(), &mut groups);
        pieces.extend(groups.into_iter().map(|p| OutlinePiece {
            owner,
            points: p.iter().map(|v| v.to_array()).collect(),
        }));
    }
    let goal = env.goal();
    // The object body always exists; NaN would mark a missing one.
    let object_pos = env.object_state().map_or([f32::NAN; 3], |s| s.0.to_array());
    SceneOutline {
        pieces,
        object_pos,
        goal_pos: goal.translation.to_array(),
        goal_axes: [Vector::X, Vector::Y, Vector::Z].map(|a| (goal.rotation * a).to_array()),
    }
}
