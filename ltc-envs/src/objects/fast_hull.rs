//! A convex piece as a collision shape whose support point is found by hill climbing over the hull's vertex graph
//! instead of parry's scan over every vertex.
//!
//! GJK, EPA and the nonlinear CCD casts call the support function of the object's hulls many times per contact pair
//! and step; on the 114–138-vertex hulls of the round objects parry's linear scan was ~8 % of a catch step. On a
//! convex polytope a vertex whose neighbours all have a smaller or equal `p·dir` maximises `p·dir` over the whole
//! polytope, so climbing from a good start vertex returns a support point (the same point as the scan, except that
//! among vertices with exactly equal `p·dir` it may pick another one). Everything else (contact features, ray casts,
//! point projections, mass properties, the typed shape that rapier's CCD sweeps) is delegated to the wrapped
//! [`ConvexPolyhedron`], so parry's default query dispatcher treats the shape as the polyhedron it wraps
//! (`ShapeType::Custom`, support map and polygonal feature map).

use std::sync::Arc;

use rapier3d::math::{Pose, Real, Vector};
use rapier3d::parry::bounding_volume::{Aabb, BoundingSphere};
use rapier3d::parry::mass_properties::MassProperties;
use rapier3d::parry::query::{PointProjection, PointQuery, Ray, RayCast, RayIntersection};
use rapier3d::parry::shape::{
    ConvexPolyhedron, FeatureId, PolygonalFeature, PolygonalFeatureMap, Shape, ShapeType,
    SubShapeId, SupportMap, TypedShape,
};

/// The vertex graph of a hull and the start vertices of the climb. Invariant under a uniform positive scale.
#[derive(Debug, Clone, PartialEq)]
pub struct HullGraph {
    /// `neighbors[offsets[v]..offsets[v + 1]]` are the vertices sharing an edge with vertex `v`.
    offsets: Vec<u32>,
    neighbors: Vec<u32>,
    /// The vertex of largest `+x, −x, +y, −y, +z, −z` coordinate.
    starts: [u32; 6],
}

impl HullGraph {
    /// The graph of `hull`'s edges.
    pub fn new(hull: &ConvexPolyhedron) -> Self {
        let pts = hull.points();
        let mut adjacent = vec![Vec::new(); pts.len()];
        for e in hull.edges() {
            let [a, b] = e.vertices;
            adjacent[a as usize].push(b);
            adjacent[b as usize].push(a);
        }
        let mut offsets = Vec::with_capacity(pts.len() + 1);
        let mut neighbors = Vec::new();
        offsets.push(0);
        for mut n in adjacent {
            n.sort_unstable();
            n.dedup();
            neighbors.extend(n);
            offsets.push(neighbors.len() as u32);
        }
        let extreme = |axis: usize, sign: Real| {
            let mut best = 0;
            for (i, p) in pts.iter().enumerate() {
                if sign * p[axis] > sign * pts[best][axis] {
                    best = i;
                }
            }
            best as u32
        };
        let starts = [
            extreme(0, 1.0),
            extreme(0, -1.0),
            extreme(1, 1.0),
            extreme(1, -1.0),
            extreme(2, 1.0),
            extreme(2, -1.0),
        ];
        Self {
            offsets,
            neighbors,
            starts,
        }
    }

    /// Index of a vertex of `points` maximising `p·dir`: from the extreme vertex along `dir`'s dominant axis, move
    /// to any neighbour with a strictly larger `p·dir` until none has one.
    fn support_vertex(&self, points: &[Vector], dir: Vector) -> usize {
        let a = dir.abs();
        let axis = if a.x >= a.y && a.x >= a.z {
            0
        } else if a.y >= a.z {
            1
        } else {
            2
        };
        let mut best = self.starts[2 * axis + usize::from(dir[axis] < 0.0)] as usize;
        let mut best_dot = points[best].dot(dir);
        loop {
            let current = best;
            let range = self.offsets[current] as usize..self.offsets[current + 1] as usize;
            for &n in &self.neighbors[range] {
                let d = points[n as usize].dot(dir);
                if d > best_dot {
                    best_dot = d;
                    best = n as usize;
                }
            }
            if best == current {
                return best;
            }
        }
    }
}

/// A [`ConvexPolyhedron`] with a hill-climbing support function (see the module doc).
#[derive(Debug, Clone)]
pub struct ClimbingHull {
    hull: ConvexPolyhedron,
    graph: Arc<HullGraph>,
    /// `hull.compute_local_aabb()`, computed once (rapier's CCD asks for it every step; it scans every vertex).
    local_aabb: Aabb,
}

impl ClimbingHull {
    /// Wraps `hull`; `graph` must be [`HullGraph::new`] of `hull` or of a uniformly, positively scaled copy of it.
    pub fn new(hull: ConvexPolyhedron, graph: Arc<HullGraph>) -> Self {
        debug_assert_eq!(graph.offsets.len(), hull.points().len() + 1);
        let local_aabb = hull.compute_local_aabb();
        Self {
            hull,
            graph,
            local_aabb,
        }
    }

    /// The wrapped polyhedron.
    pub fn hull(&self) -> &ConvexPolyhedron {
        &self.hull
    }
}

/// The polyhedron of a hull shape: a [`ClimbingHull`] or a plain [`ConvexPolyhedron`].
pub fn polyhedron_of(shape: &dyn Shape) -> Option<&ConvexPolyhedron> {
    shape
        .as_shape::<ClimbingHull>()
        .map(ClimbingHull::hull)
        .or_else(|| shape.as_convex_polyhedron())
}

impl SupportMap for ClimbingHull {
    #[inline]
    fn local_support_point(&self, dir: Vector) -> Vector {
        let points = self.hull.points();
        points[self.graph.support_vertex(points, dir)]
    }
}

impl PolygonalFeatureMap for ClimbingHull {
    fn local_support_feature(&self, dir: Vector, out_feature: &mut PolygonalFeature) {
        self.hull.local_support_feature(dir, out_feature);
    }

    fn is_convex_polyhedron(&self) -> bool {
        true
    }
}

impl PointQuery for ClimbingHull {
    fn project_local_point(&self, point: Vector, solid: bool) -> PointProjection {
        self.hull.project_local_point(point, solid)
    }

    fn project_local_point_and_get_feature(&self, point: Vector) -> (PointProjection, FeatureId) {
        self.hull.project_local_point_and_get_feature(point)
    }
}

impl RayCast for ClimbingHull {
    fn cast_local_ray_and_get_normal(
        &self,
        ray: &Ray,
        max_time_of_impact: Real,
        solid: bool,
    ) -> Option<RayIntersection> {
        self.hull
            .cast_local_ray_and_get_normal(ray, max_time_of_impact, solid)
    }
}

impl Shape for ClimbingHull {
    fn compute_local_aabb(&self) -> Aabb {
        self.local_aabb
    }

    fn compute_local_bounding_sphere(&self) -> BoundingSphere {
        self.hull.compute_local_bounding_sphere()
    }

    fn compute_aabb(&self, position: &Pose) -> Aabb {
        self.hull.compute_aabb(position)
    }

    fn clone_dyn(&self) -> Box<dyn Shape> {
        Box::new(self.clone())
    }

    fn scale_dyn(&self, scale: Vector, num_subdivisions: u32) -> Option<Box<dyn Shape>> {
        let uniform = scale.x > 0.0 && scale.x == scale.y && scale.y == scale.z;
        if !uniform {
            // The start vertices (and the vertex order) may change: the plain polyhedron.
            return self.hull.scale_dyn(scale, num_subdivisions);
        }
        let hull = self.hull.clone().scaled(scale)?;
        Some(Box::new(Self::new(hull, self.graph.clone())))
    }

    fn mass_properties(&self, density: Real) -> MassProperties {
        self.hull.mass_properties(density)
    }

    fn is_convex(&self) -> bool {
        true
    }

    fn shape_type(&self) -> ShapeType {
        ShapeType::Custom
    }

    /// The wrapped polyhedron: code that matches on the typed shape (rapier's CCD builds its point-cloud sweep proxy
    /// from it, parry's `ToiProxy`) treats the piece exactly as before. `shape_type` stays `Custom`, so nothing
    /// downcasts `self` to a `ConvexPolyhedron`.
    fn as_typed_shape(&self) -> TypedShape<'_> {
        TypedShape::ConvexPolyhedron(&self.hull)
    }

    fn ccd_thickness(&self) -> Real {
        self.hull.ccd_thickness()
    }

    fn ccd_angular_thickness(&self) -> Real {
        self.hull.ccd_angular_thickness()
    }

    fn as_support_map(&self) -> Option<&dyn SupportMap> {
        Some(self as &dyn SupportMap)
    }

    fn as_polygonal_feature_map(&self) -> Option<(&dyn PolygonalFeatureMap, Real)> {
        Some((self as &dyn PolygonalFeatureMap, 0.0))
    }

    fn feature_normal_at_point(
        &self,
        subshape: SubShapeId,
        feature: FeatureId,
        point: Vector,
    ) -> Option<Vector> {
        self.hull.feature_normal_at_point(subshape, feature, point)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::objects::geometry::{cuboid, ellipsoid};
    use rand::{RngExt, SeedableRng};

    fn hull(points: &[Vector]) -> ConvexPolyhedron {
        ConvexPolyhedron::from_convex_hull(points).expect("hull")
    }

    /// The climb reaches the scan's maximum of `p·dir` in every direction (the point may differ only on exact ties).
    #[test]
    fn support_point_maximises_the_dot_product_like_the_scan() {
        let mut rng = rand::rngs::StdRng::seed_from_u64(7);
        let shapes = [
            hull(&ellipsoid(
                Vector::new(0.01, -0.02, 0.0),
                Vector::new(0.04, 0.035, 0.05),
            )),
            hull(&cuboid(Vector::ZERO, Vector::new(0.1, 0.02, 0.05), 0.3)),
        ];
        for h in shapes {
            let fast = ClimbingHull::new(h.clone(), Arc::new(HullGraph::new(&h)));
            for _ in 0..2000 {
                let dir = Vector::new(
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                );
                let want = h.local_support_point(dir).dot(dir);
                let got = fast.local_support_point(dir).dot(dir);
                assert!(
                    got >= want - 1e-6 * want.abs().max(1e-3),
                    "dir {dir:?}: {got} < {want}"
                );
            }
            // The axis directions, where the start vertex is chosen.
            for dir in [
                Vector::X,
                -Vector::X,
                Vector::Y,
                -Vector::Y,
                Vector::Z,
                -Vector::Z,
            ] {
                assert_eq!(
                    fast.local_support_point(dir).dot(dir),
                    h.local_support_point(dir).dot(dir)
                );
            }
        }
    }

    /// A uniform scale keeps the graph; the scaled shape still climbs to the maximum.
    #[test]
    fn uniform_scale_keeps_the_graph() {
        let h = hull(&ellipsoid(Vector::ZERO, Vector::new(0.03, 0.04, 0.05)));
        let fast = ClimbingHull::new(h.clone(), Arc::new(HullGraph::new(&h)));
        let scaled = fast.scale_dyn(Vector::splat(1.5), 0).expect("scaled");
        let s = scaled
            .as_shape::<ClimbingHull>()
            .expect("still a ClimbingHull");
        assert!(Arc::ptr_eq(&s.graph, &fast.graph));
        let dir = Vector::new(0.3, -0.8, 0.5);
        let want = h
            .clone()
            .scaled(Vector::splat(1.5))
            .expect("scaled")
            .local_support_point(dir);
        assert!((s.local_support_point(dir).dot(dir) - want.dot(dir)).abs() < 1e-6);
        assert_eq!(
            polyhedron_of(scaled.as_ref()).map(|p| p.points().len()),
            Some(h.points().len())
        );
    }
}
