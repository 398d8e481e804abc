//! The 3-D convex hull of a point set as outward-facing triangles (incremental, farthest points first), for turning
//! the scene outline's convex pieces into surfaces.

use std::collections::HashSet;

/// A triangle of the hull: indices into the input points, counter-clockwise seen from outside.
pub type Face = [usize; 3];

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}

/// A live face with its unit outward normal `n` and offset `d` (points `x` of the plane have `n·x = d`).
struct Plane {
    v: Face,
    n: [f64; 3],
    d: f64,
}

impl Plane {
    /// The plane through `v`, its normal turned away from `inside`; `None` when the three points are collinear.
    fn new(p: &[[f64; 3]], mut v: Face, inside: [f64; 3]) -> Option<Self> {
        let mut n = cross(sub(p[v[1]], p[v[0]]), sub(p[v[2]], p[v[0]]));
        let len = norm(n);
        if len == 0.0 {
            return None;
        }
        n = n.map(|c| c / len);
        if dot(n, sub(inside, p[v[0]])) > 0.0 {
            v.swap(1, 2);
            n = n.map(|c| -c);
        }
        Some(Self {
            v,
            n,
            d: dot(n, p[v[0]]),
        })
    }

    fn height(&self, x: [f64; 3]) -> f64 {
        dot(self.n, x) - self.d
    }
}

/// The index of the point of `idx` that maximises `f`.
fn farthest(idx: impl Iterator<Item = usize>, f: impl Fn(usize) -> f64) -> usize {
    idx.max_by(|&a, &b| f(a).total_cmp(&f(b))).unwrap_or(0)
}

/// Four affinely independent points to start from, or `None` when the set is flat (all on a plane within `eps`).
fn initial_tetrahedron(p: &[[f64; 3]], eps: f64) -> Option<[usize; 4]> {
    let all = || 0..p.len();
    let a = farthest(all(), |i| -p[i][0]);
    let b = farthest(all(), |i| norm(sub(p[i], p[a])));
    let ab = sub(p[b], p[a]);
    let c = farthest(all(), |i| norm(cross(ab, sub(p[i], p[a]))));
    let n = cross(ab, sub(p[c], p[a]));
    let (ln, lab) = (norm(n), norm(ab));
    if lab <= eps || ln <= eps * lab {
        return None;
    }
    let d = farthest(all(), |i| dot(n, sub(p[i], p[a])).abs());
    (dot(n, sub(p[d], p[a])).abs() > eps * ln).then_some([a, b, c, d])
}

/// The convex hull of `points` as outward-facing triangles (indices into `points`; points inside or on the hull
/// are not used). Points within a tolerance of a face (1e-6 of the set's size) count as on it. `None` when the set
/// has no volume (fewer than four points, or all on one plane): such a piece has no surface to draw.
pub fn convex_hull(points: &[[f32; 3]]) -> Option<Vec<Face>> {
    let p: Vec<[f64; 3]> = points.iter().map(|q| q.map(f64::from)).collect();
    if p.len() < 4 {
        return None;
    }
    let (mut lo, mut hi) = ([f64::MAX; 3], [f64::MIN; 3]);
    for q in &p {
        for k in 0..3 {
            lo[k] = lo[k].min(q[k]);
            hi[k] = hi[k].max(q[k]);
        }
    }
    let eps = 1e-6 * norm(sub(hi, lo)).max(1e-12);
    let t = initial_tetrahedron(&p, eps)?;
    let centre = [0, 1, 2].map(|k| t.iter().map(|&i| p[i][k]).sum::<f64>() / 4.0);
    let mut faces: Vec<Plane> = [
        [t[0], t[1], t[2]],
        [t[0], t[1], t[3]],
        [t[0], t[2], t[3]],
        [t[1], t[2], t[3]],
    ]
    .into_iter()
    .map(|v| Plane::new(&p, v, centre))
    .collect::<Option<_>>()?;
    let mut order: Vec<usize> = (0..p.len()).filter(|i| !t.contains(i)).collect();
    order.sort_by(|&a, &b| norm(sub(p[b], centre)).total_cmp(&norm(sub(p[a], centre))));
    for i in order {
        let visible: Vec<bool> = faces.iter().map(|f| f.height(p[i]) > eps).collect();
        if !visible.contains(&true) {
            continue;
        }
        let edges: HashSet<(usize, usize)> = faces
            .iter()
            .zip(&visible)
            .filter(|(_, v)| **v)
            .flat_map(|(f, _)| [(f.v[0], f.v[1]), (f.v[1], f.v[2]), (f.v[2], f.v[0])])
            .collect();
        let mut kept: Vec<Plane> = faces
            .into_iter()
            .zip(visible)
            .filter_map(|(f, v)| (!v).then_some(f))
            .collect();
        for &(a, b) in edges.iter().filter(|&&(a, b)| !edges.contains(&(b, a))) {
            // A horizon edge keeps its direction, so the new face (a, b, i) is wound like the face it replaces.
            kept.extend(Plane::new(&p, [a, b, i], centre));
        }
        faces = kept;
    }
    Some(faces.into_iter().map(|f| f.v).collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::RngExt;

    fn check_hull(points: &[[f32; 3]]) -> Vec<Face> {
        let faces = convex_hull(points).expect("a solid point set has a hull");
        let p: Vec<[f64; 3]> = points.iter().map(|q| q.map(f64::from)).collect();
        let n = p.len() as f64;
        let mean = [0, 1, 2].map(|k| p.iter().map(|q| q[k]).sum::<f64>() / n);
        let mut directed = HashSet::new();
        for f in &faces {
            let normal = cross(sub(p[f[1]], p[f[0]]), sub(p[f[2]], p[f[0]]));
            let unit = normal.map(|c| c / norm(normal));
            // Outward: the centroid is behind every face.
            assert!(
                dot(unit, sub(mean, p[f[0]])) < 0.0,
                "face {f:?} faces inward"
            );
            // Every input point is inside or on the hull.
            for (i, q) in p.iter().enumerate() {
                let h = dot(unit, sub(*q, p[f[0]]));
                assert!(h < 1e-5, "point {i} is {h} outside face {f:?}");
            }
            for e in [(f[0], f[1]), (f[1], f[2]), (f[2], f[0])] {
                assert!(directed.insert(e), "edge {e:?} used twice in one direction");
            }
        }
        // Closed: every directed edge has its reverse.
        for &(a, b) in &directed {
            assert!(
                directed.contains(&(b, a)),
                "edge ({a}, {b}) is on the boundary"
            );
        }
        faces
    }

    #[test]
    fn a_cube_with_inner_and_duplicate_points_gives_twelve_outward_triangles() {
        let mut pts: Vec<[f32; 3]> = (0..8)
            .map(|k| [k & 1, (k >> 1) & 1, (k >> 2) & 1].map(|b| b as f32 * 2.0 - 1.0))
            .collect();
        pts.extend([
            [0.0, 0.0, 0.0],
            [0.5, -0.2, 0.1],
            [1.0, 1.0, 1.0],
            [1.0, 0.0, 0.0],
        ]);
        let faces = check_hull(&pts);
        assert_eq!(faces.len(), 12, "{faces:?}");
        // Only corners are used (index 10 repeats corner 7 and may stand in for it).
        let corner = |p: [f32; 3]| p.iter().all(|c| c.abs() == 1.0);
        assert!(
            faces.iter().flatten().all(|&i| corner(pts[i])),
            "inner points used: {faces:?}"
        );
    }

    #[test]
    fn random_clouds_and_rings_give_closed_outward_hulls() {
        let mut rng = ltc_core::rng_for(3, "hull-test", 0);
        for _ in 0..20 {
            let pts: Vec<[f32; 3]> = (0..60)
                .map(|_| [0; 3].map(|_| rng.random_range(-0.05f32..0.05) + 0.4))
                .collect();
            check_hull(&pts);
        }
        // Three great circles of a small ball far from the origin (the outline's ball), shared points included.
        let mut ring = Vec::new();
        for k in 0..16 {
            let (s, c) = (k as f32 * std::f32::consts::TAU / 16.0).sin_cos();
            for d in [[c, s, 0.0], [c, 0.0, s], [0.0, c, s]] {
                ring.push([0.3 + 0.02 * d[0], -0.7 + 0.02 * d[1], 0.5 + 0.02 * d[2]]);
            }
        }
        check_hull(&ring);
    }

    #[test]
    fn a_flat_set_has_no_hull() {
        let pts = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [1.0, 1.0, 0.0],
        ];
        assert!(convex_hull(&pts).is_none());
        assert!(convex_hull(&pts[..3]).is_none());
    }
}
