//! Convex pieces: point-set generators for the embedded shapes, convex hulls, the collider shape and the surface
//! triangle mesh shared by both sources. Every object — embedded or loaded — is a list of convex pieces given as
//! point sets in the object frame (metres); the collider is their hulls (one hull, or a compound of hulls).

use rapier3d::geometry::SharedShape;
use rapier3d::math::{Pose, Vector};
use rapier3d::parry::shape::ConvexPolyhedron;

use super::error::{ObjectError, ObjectResult};

/// A closed triangle surface (the union of the pieces' hull boundaries).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SurfaceMesh {
    /// Vertex positions in the object frame, metres.
    pub vertices: Vec<[f32; 3]>,
    /// Triangles as indices into `vertices` (outward orientation is not relied upon).
    pub triangles: Vec<[u32; 3]>,
}

impl SurfaceMesh {
    /// The three corners of triangle `t`.
    pub fn corners(&self, t: usize) -> [[f32; 3]; 3] {
        let [a, b, c] = self.triangles[t];
        [
            self.vertices[a as usize],
            self.vertices[b as usize],
            self.vertices[c as usize],
        ]
    }

    /// Total surface area in m².
    pub fn area(&self) -> f64 {
        (0..self.triangles.len())
            .map(|t| triangle_area(&self.corners(t)))
            .sum()
    }
}

/// Area of a triangle given by its corners.
pub fn triangle_area(c: &[[f32; 3]; 3]) -> f64 {
    let a = Vector::from_array(c[0]);
    let u = Vector::from_array(c[1]) - a;
    let v = Vector::from_array(c[2]) - a;
    0.5 * f64::from(u.cross(v).length())
}

/// Axis-aligned bounds `(min, max)` of all points of all pieces.
pub fn bounds(pieces: &[Vec<Vector>]) -> (Vector, Vector) {
    let mut lo = Vector::splat(f32::INFINITY);
    let mut hi = Vector::splat(f32::NEG_INFINITY);
    for p in pieces.iter().flatten() {
        lo = lo.min(*p);
        hi = hi.max(*p);
    }
    (lo, hi)
}

/// Translates all pieces so that their bounding-box centre is the origin; returns that centre.
pub fn recentre(pieces: &mut [Vec<Vector>]) -> Vector {
    let (lo, hi) = bounds(pieces);
    let c = (lo + hi) * 0.5;
    pieces.iter_mut().flatten().for_each(|p| *p -= c);
    c
}

/// Scales the pieces per axis so that their bounding box has exactly `extents` (metres), centred at the origin.
/// Returns the map applied, `p ↦ (p − centre) · scale`, as `(centre, scale)`.
pub fn fit_to_extents(pieces: &mut [Vec<Vector>], extents: Vector) -> (Vector, Vector) {
    let centre = recentre(pieces);
    let (lo, hi) = bounds(pieces);
    let s = extents / (hi - lo).max(Vector::splat(1e-9));
    pieces.iter_mut().flatten().for_each(|p| *p *= s);
    (centre, s)
}

/// Convex hulls of the pieces; `object` names the object in errors.
pub fn hulls(object: &str, pieces: &[Vec<Vector>]) -> ObjectResult<Vec<ConvexPolyhedron>> {
    pieces
        .iter()
        .enumerate()
        .map(|(i, p)| {
            ConvexPolyhedron::from_convex_hull(p).ok_or_else(|| ObjectError::Hull {
                object: object.to_string(),
                piece: i,
                points: p.len(),
            })
        })
        .collect()
}

/// The collider shape: the single hull, or a compound of all hulls (identity poses: hulls are in the object frame).
pub fn shape_from_hulls(hulls: &[ConvexPolyhedron]) -> SharedShape {
    if let [one] = hulls {
        SharedShape::new(one.clone())
    } else {
        SharedShape::compound(
            hulls
                .iter()
                .map(|h| (Pose::IDENTITY, SharedShape::new(h.clone())))
                .collect(),
        )
    }
}

/// The union of the hulls' boundary triangles (interior faces between touching pieces are kept).
pub fn surface_of_hulls(hulls: &[ConvexPolyhedron]) -> SurfaceMesh {
    let mut mesh = SurfaceMesh::default();
    for h in hulls {
        let (v, t) = h.to_trimesh();
        let base = mesh.vertices.len() as u32;
        mesh.vertices.extend(v.iter().map(|p| p.to_array()));
        mesh.triangles
            .extend(t.iter().map(|[a, b, c]| [a + base, b + base, c + base]));
    }
    mesh
}

// ---- point-set generators (each returns the points of one convex piece) ----

/// Points of an ellipsoid surface (8 latitude bands × 16 meridians; poles and the equator's axis points included,
/// so the bounding box is exact).
pub fn ellipsoid(center: Vector, radii: Vector) -> Vec<Vector> {
    let (nlat, nlon) = (8, 16);
    let mut pts = Vec::with_capacity((nlat - 1) * nlon + 2);
    pts.push(center + Vector::new(0.0, 0.0, radii.z));
    pts.push(center - Vector::new(0.0, 0.0, radii.z));
    for i in 1..nlat {
        let th = std::f32::consts::PI * i as f32 / nlat as f32;
        for j in 0..nlon {
            let ph = std::f32::consts::TAU * j as f32 / nlon as f32;
            let d = Vector::new(th.sin() * ph.cos(), th.sin() * ph.sin(), th.cos());
            pts.push(center + d * radii);
        }
    }
    pts
}

/// Points of a sphere.
pub fn sphere(center: Vector, r: f32) -> Vec<Vector> {
    ellipsoid(center, Vector::splat(r))
}

/// Points of a capsule from `a` to `b` with radius `r` (the hull of two spheres).
pub fn capsule(a: Vector, b: Vector, r: f32) -> Vec<Vector> {
    let mut p = sphere(a, r);
    p.extend(sphere(b, r));
    p
}

/// Corners of a box with half-extents `half`, rotated by `yaw` radians about z, centred at `center`.
pub fn cuboid(center: Vector, half: Vector, yaw: f32) -> Vec<Vector> {
    let (s, c) = yaw.sin_cos();
    let mut pts = Vec::with_capacity(8);
    for sx in [-1.0, 1.0] {
        for sy in [-1.0, 1.0] {
            for sz in [-1.0, 1.0] {
                let (x, y) = (sx * half.x, sy * half.y);
                pts.push(center + Vector::new(c * x - s * y, s * x + c * y, sz * half.z));
            }
        }
    }
    pts
}

/// Points of a z-axis cylinder (24 segments).
pub fn cylinder_z(center: Vector, r: f32, half_h: f32) -> Vec<Vector> {
    let mut pts = Vec::with_capacity(48);
    for j in 0..24 {
        let ph = std::f32::consts::TAU * j as f32 / 24.0;
        for z in [-half_h, half_h] {
            pts.push(center + Vector::new(r * ph.cos(), r * ph.sin(), z));
        }
    }
    pts
}

/// One wall segment of a solid of revolution about z: the part between angles `a0`, `a1` (radians) of a shell whose
/// inner/outer radii are `(r_in, r_out)` at `z0` and `(r_in_top, r_out_top)` at `z1`.
pub fn shell_sector(
    a0: f32,
    a1: f32,
    bottom: (f32, f32, f32),
    top: (f32, f32, f32),
) -> Vec<Vector> {
    let mut pts = Vec::with_capacity(12);
    for a in [a0, 0.5 * (a0 + a1), a1] {
        let (s, c) = a.sin_cos();
        for (r_in, r_out, z) in [bottom, top] {
            pts.push(Vector::new(r_in * c, r_in * s, z));
            pts.push(Vector::new(r_out * c, r_out * s, z));
        }
    }
    pts
}

/// A dish (bowl or plate) about z: a base disc of radius `base_r` and thickness `wall`, and `n` wall sectors rising
/// from the base rim to radius `rim_r` at height `height`. Concave as a whole, each piece convex.
pub fn dish(base_r: f32, rim_r: f32, height: f32, wall: f32, n: usize) -> Vec<Vec<Vector>> {
    let mut pieces = vec![cylinder_z(
        Vector::new(0.0, 0.0, 0.5 * wall),
        base_r,
        0.5 * wall,
    )];
    for k in 0..n {
        let a0 = std::f32::consts::TAU * k as f32 / n as f32;
        let a1 = std::f32::consts::TAU * (k + 1) as f32 / n as f32;
        pieces.push(shell_sector(
            a0,
            a1,
            (base_r - wall, base_r, 0.0),
            (rim_r - wall, rim_r, height),
        ));
    }
    pieces
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fit_to_extents_gives_exact_box() {
        let mut pieces = vec![
            sphere(Vector::new(1.0, 2.0, 3.0), 0.5),
            cuboid(Vector::ZERO, Vector::splat(0.1), 0.3),
        ];
        fit_to_extents(&mut pieces, Vector::new(0.2, 0.1, 0.05));
        let (lo, hi) = bounds(&pieces);
        assert!(
            ((hi - lo) - Vector::new(0.2, 0.1, 0.05))
                .abs()
                .max_element()
                < 1e-6
        );
        assert!((lo + hi).abs().max_element() < 1e-6);
    }

    #[test]
    fn hull_surface_area_of_unit_cube() {
        let h = hulls("cube", &[cuboid(Vector::ZERO, Vector::splat(0.5), 0.0)]).expect("hull");
        let s = surface_of_hulls(&h);
        assert!((s.area() - 6.0).abs() < 1e-5, "area {}", s.area());
    }

    #[test]
    fn degenerate_piece_is_an_error() {
        let flat = vec![Vector::ZERO, Vector::X, Vector::X * 2.0];
        let e = hulls("sheet", &[flat]).expect_err("degenerate");
        assert!(e.to_string().contains("sheet"), "{e}");
    }
}
