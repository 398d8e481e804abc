//! Shape features: area-weighted surface sampling, a geometric point-cloud descriptor behind [`ShapeEncoder`], PCA
//! to 2-D fitted on the training objects, and k-means into the paper's three shape classes.
//!
//! The paper encodes each object's point cloud with PointCLIPv2 and reduces it to 2-D with PCA (appendix B). Those
//! weights cannot be fetched here, so [`GeometricDescriptor`] stands in; a learned encoder can implement
//! [`ShapeEncoder`] later and the rest of the pipeline is unchanged.

use rand::{Rng, RngExt};
use rapier3d::math::Vector;
use rapier3d::parry::shape::ConvexPolyhedron;
use serde::{Deserialize, Serialize};

use super::geometry::{SurfaceMesh, triangle_area};
use super::pca::{Pca, kmeans, mean_and_covariance, symmetric_eigen};

/// The paper's three shape classes (appendix B).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ShapeClass {
    /// Extends along one direction (pen, banana, fork).
    Elongated,
    /// Extends along two directions (poker box, plate, scissors).
    Flat,
    /// Extends along all three (apple, orange, mug).
    Regular,
}

impl ShapeClass {
    /// Lower-case name.
    pub fn as_str(self) -> &'static str {
        match self {
            ShapeClass::Elongated => "elongated",
            ShapeClass::Flat => "flat",
            ShapeClass::Regular => "regular",
        }
    }
}

impl std::fmt::Display for ShapeClass {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.as_str())
    }
}

/// The face planes of a convex hull (outward unit normals and offsets), from its boundary triangles.
#[derive(Debug, Clone, PartialEq)]
pub struct HullPlanes {
    planes: Vec<(Vector, f32)>,
}

impl HullPlanes {
    /// The planes of `hull`; each triangle's normal is oriented away from the hull's vertex centroid.
    pub fn new(hull: &ConvexPolyhedron) -> Self {
        let (v, tris) = hull.to_trimesh();
        let centroid = v.iter().copied().sum::<Vector>() / v.len().max(1) as f32;
        let planes = tris
            .iter()
            .filter_map(|[a, b, c]| {
                let (a, b, c) = (v[*a as usize], v[*b as usize], v[*c as usize]);
                let n = (b - a).cross(c - a).try_normalize()?;
                let n = if n.dot(centroid - a) > 0.0 { -n } else { n };
                Some((n, n.dot(a)))
            })
            .collect();
        Self { planes }
    }

    /// Signed depth of `p` below the hull boundary: positive inside, zero on the surface, negative outside.
    pub fn depth(&self, p: Vector) -> f32 {
        self.planes
            .iter()
            .map(|(n, d)| d - n.dot(p))
            .fold(f32::INFINITY, f32::min)
    }
}

/// Samples `n` points uniformly over the area of `mesh` (triangle chosen with probability ∝ area, then a uniform
/// point in it). Points deeper than 0.1 mm inside any of `hulls` are rejected and redrawn, so a compound's overlaps
/// and shared inner faces do not count as surface (pass no hulls to keep every point). Deterministic given `rng`.
pub fn sample_surface(
    mesh: &SurfaceMesh,
    hulls: &[ConvexPolyhedron],
    n: usize,
    rng: &mut impl Rng,
) -> Vec<[f32; 3]> {
    let mut cum = Vec::with_capacity(mesh.triangles.len());
    let mut total = 0.0;
    for t in 0..mesh.triangles.len() {
        total += triangle_area(&mesh.corners(t));
        cum.push(total);
    }
    if total <= 0.0 || n == 0 {
        return Vec::new();
    }
    let planes: Vec<HullPlanes> = hulls.iter().map(HullPlanes::new).collect();
    let mut out = Vec::with_capacity(n);
    for _ in 0..100 * n {
        if out.len() == n {
            break;
        }
        let u: f64 = rng.random_range(0.0..total);
        let t = cum.partition_point(|&c| c <= u).min(cum.len() - 1);
        let [a, b, c] = mesh.corners(t).map(Vector::from_array);
        let (r1, r2): (f32, f32) = (rng.random(), rng.random());
        let s = r1.sqrt();
        let p = a * (1.0 - s) + b * (s * (1.0 - r2)) + c * (s * r2);
        if !planes.iter().any(|h| h.depth(p) > 1e-4) {
            out.push(p.to_array());
        }
    }
    out
}

/// Turns a point cloud into a fixed-length descriptor. Implementations must be deterministic.
pub trait ShapeEncoder {
    /// Short name (recorded next to the features).
    fn name(&self) -> &str;
    /// Names of the descriptor's components, one per value of [`ShapeEncoder::encode`].
    fn component_names(&self) -> Vec<String>;
    /// The descriptor of one object's surface points (metres, any frame).
    fn encode(&self, points: &[[f32; 3]]) -> Vec<f64>;
}

/// Principal frame of a point cloud: centroid, eigenvalues of the covariance (descending), unit axes.
fn principal_frame(points: &[[f32; 3]]) -> (Vec<f64>, Vec<f64>, Vec<Vec<f64>>) {
    let rows: Vec<Vec<f64>> = points
        .iter()
        .map(|p| p.iter().map(|&x| f64::from(x)).collect())
        .collect();
    let (mean, cov) = mean_and_covariance(&rows);
    let (values, axes) = symmetric_eigen(&cov);
    (mean, values.into_iter().map(|v| v.max(0.0)).collect(), axes)
}

fn coords(points: &[[f32; 3]], mean: &[f64], axes: &[Vec<f64>]) -> Vec<[f64; 3]> {
    points
        .iter()
        .map(|p| {
            let d: Vec<f64> = (0..3).map(|i| f64::from(p[i]) - mean[i]).collect();
            [0, 1, 2].map(|k| axes[k].iter().zip(&d).map(|(a, x)| a * x).sum())
        })
        .collect()
}

/// Extent ratios `(a2/a1, a3/a2)` of a point cloud along its principal axes (a1 ≥ a2 ≥ a3 are the spans of the
/// projections): small a2/a1 = elongated, small a3/a2 = flat. Encoder-independent geometry, used to name the
/// clusters.
pub fn extent_ratios(points: &[[f32; 3]]) -> [f64; 2] {
    let (mean, _, axes) = principal_frame(points);
    let c = coords(points, &mean, &axes);
    let span = |k: usize| {
        let (lo, hi) = c
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), p| {
                (l.min(p[k]), h.max(p[k]))
            });
        (hi - lo).max(0.0)
    };
    let mut s = [span(0), span(1), span(2)];
    s.sort_by(|a, b| b.total_cmp(a));
    [s[1] / s[0].max(1e-12), s[2] / s[1].max(1e-12)]
}

/// The geometric stand-in for PointCLIPv2: six scale-free numbers in `[0, 1]` from the surface points, three for
/// elongation and three for flatness.
///
/// With covariance eigenvalues λ1 ≥ λ2 ≥ λ3 (principal axes e1, e2, e3) and spans a1 ≥ a2 ≥ a3 of the points along
/// the axes:
/// 1. √(λ2/λ1) and 2. √(λ3/λ2) — spread ratios;
/// 3. a2/a1 and 4. a3/a2 — normalised extents;
/// 5. slice width and 6. slice aspect: the points are cut into `slices` bins along e1; in each bin the 2-D
///    covariance of the (e2, e3) coordinates about the bin's own centre gives σ_w ≥ σ_t; (5) is the point-weighted
///    mean σ_w divided by √λ1 and (6) the mean σ_t over the mean σ_w. Slices follow a curved object (a banana's
///    cross-section stays round while its bounding box looks flat), which the global statistics cannot.
///
/// Small 1/3/5 mean elongated, small 2/4/6 flat, all near 1 regular. The eigenvalue features of Demantké et al.
/// (linearity (λ1−λ2)/λ1, planarity (λ2−λ3)/λ1, sphericity λ3/λ1) are not used: all three are normalised by λ1,
/// so a long flat object (scissors, 202 × 97 × 16 mm: λ2/λ1 ≈ 0.15) scores as linear and the clustering puts it
/// with the pen.
#[derive(Debug, Clone, PartialEq)]
pub struct GeometricDescriptor {
    /// Number of slices along the main axis (default 8).
    pub slices: usize,
}

impl Default for GeometricDescriptor {
    fn default() -> Self {
        Self { slices: 8 }
    }
}

impl GeometricDescriptor {
    fn slice_stats(&self, c: &[[f64; 3]], lambda1: f64) -> (f64, f64) {
        let (lo, hi) = c
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), p| {
                (l.min(p[0]), h.max(p[0]))
            });
        let n = self.slices.max(1);
        let width = (hi - lo).max(1e-12) / n as f64;
        let mut bins: Vec<Vec<Vec<f64>>> = vec![Vec::new(); n];
        for p in c {
            let b = (((p[0] - lo) / width) as usize).min(n - 1);
            bins[b].push(vec![p[1], p[2]]);
        }
        let (mut sw, mut st, mut count) = (0.0, 0.0, 0.0);
        for bin in bins.iter().filter(|b| b.len() >= 8) {
            let (_, cov) = mean_and_covariance(bin);
            let (vals, _) = symmetric_eigen(&cov);
            let m = bin.len() as f64;
            sw += m * vals[0].max(0.0).sqrt();
            st += m * vals[1].max(0.0).sqrt();
            count += m;
        }
        if count == 0.0 || sw == 0.0 {
            return (0.0, 0.0);
        }
        ((sw / count) / lambda1.sqrt().max(1e-12), st / sw)
    }
}

impl ShapeEncoder for GeometricDescriptor {
    fn name(&self) -> &str {
        "geometric-v1"
    }

    fn component_names(&self) -> Vec<String> {
        [
            "s2_over_s1",
            "s3_over_s2",
            "a2_over_a1",
            "a3_over_a2",
            "slice_width",
            "slice_aspect",
        ]
        .map(String::from)
        .to_vec()
    }

    fn encode(&self, points: &[[f32; 3]]) -> Vec<f64> {
        if points.len() < 4 {
            return vec![0.0; 6];
        }
        let (mean, l, axes) = principal_frame(points);
        let l1 = l[0].max(1e-18);
        let c = coords(points, &mean, &axes);
        let [r2, r3] = extent_ratios(points);
        let (sw, sa) = self.slice_stats(&c, l1);
        let l2 = l[1].max(1e-18);
        vec![
            (l[1] / l1).sqrt(),
            (l[2] / l2).sqrt(),
            r2,
            r3,
            sw.min(1.0),
            sa,
        ]
    }
}

/// The fitted shape-feature model and its results for a list of objects.
#[derive(Debug, Clone, PartialEq)]
pub struct ShapeFeatures {
    /// Name of the encoder that produced the descriptors.
    pub encoder: String,
    /// Names of the descriptor components.
    pub component_names: Vec<String>,
    /// Descriptor of each object.
    pub descriptors: Vec<Vec<f64>>,
    /// PCA fitted on the training objects' descriptors (2 components).
    pub pca: Pca,
    /// 2-D feature of each object (its descriptor projected on the PCA).
    pub features: Vec<[f32; 2]>,
    /// Shape class of each object (k-means with 3 clusters on the 2-D features of all objects).
    pub classes: Vec<ShapeClass>,
}

/// Names the clusters from geometry: the cluster whose members have the smallest mean a2/a1 is elongated, of the
/// other two the one with the smallest mean a3/a1 is flat, the last regular.
pub fn name_clusters(labels: &[usize], ratios: &[[f64; 2]], k: usize) -> Vec<ShapeClass> {
    let mean = |c: usize, j: usize| {
        let v: Vec<f64> = labels
            .iter()
            .zip(ratios)
            .filter(|(l, _)| **l == c)
            .map(|(_, r)| r[j])
            .collect();
        if v.is_empty() {
            f64::INFINITY
        } else {
            v.iter().sum::<f64>() / v.len() as f64
        }
    };
    let elongated = (0..k)
        .min_by(|&a, &b| mean(a, 0).total_cmp(&mean(b, 0)))
        .unwrap_or(0);
    let flat = (0..k)
        .filter(|&c| c != elongated)
        .min_by(|&a, &b| mean(a, 1).total_cmp(&mean(b, 1)))
        .unwrap_or(0);
    labels
        .iter()
        .map(|&l| {
            if l == elongated {
                ShapeClass::Elongated
            } else if l == flat {
                ShapeClass::Flat
            } else {
                ShapeClass::Regular
            }
        })
        .collect()
}

/// Encodes every object's points, fits a 2-component PCA on the objects with `is_train`, projects all objects and
/// clusters the 2-D features into three named classes.
pub fn fit_shape_features(
    points: &[Vec<[f32; 3]>],
    is_train: &[bool],
    encoder: &dyn ShapeEncoder,
) -> Result<ShapeFeatures, String> {
    let descriptors: Vec<Vec<f64>> = points.iter().map(|p| encoder.encode(p)).collect();
    let train: Vec<Vec<f64>> = descriptors
        .iter()
        .zip(is_train)
        .filter(|(_, t)| **t)
        .map(|(d, _)| d.clone())
        .collect();
    let pca = Pca::fit(&train, 2)?;
    let projected: Vec<Vec<f64>> = descriptors.iter().map(|d| pca.project(d)).collect();
    let (labels, _) = kmeans(&projected, 3, 100);
    let ratios: Vec<[f64; 2]> = points.iter().map(|p| extent_ratios(p)).collect();
    let classes = name_clusters(&labels, &ratios, 3);
    Ok(ShapeFeatures {
        encoder: encoder.name().to_string(),
        component_names: encoder.component_names(),
        descriptors,
        features: projected
            .iter()
            .map(|p| [p[0] as f32, p[1] as f32])
            .collect(),
        pca,
        classes,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::objects::geometry::{cuboid, hulls, surface_of_hulls};
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;

    fn box_points(half: Vector, n: usize, seed: u64) -> Vec<[f32; 3]> {
        let h = hulls("box", &[cuboid(Vector::ZERO, half, 0.0)]).expect("hull");
        sample_surface(
            &surface_of_hulls(&h),
            &h,
            n,
            &mut ChaCha8Rng::seed_from_u64(seed),
        )
    }

    #[test]
    fn sampled_points_lie_on_the_box_surface_and_cover_faces_by_area() {
        let half = Vector::new(0.1, 0.05, 0.01);
        let pts = box_points(half, 4000, 3);
        assert_eq!(pts.len(), 4000);
        let mut on_big_faces = 0;
        for p in &pts {
            let d = [0, 1, 2].map(|k| (half[k] - p[k].abs()).abs());
            assert!(
                d.iter().copied().fold(f32::INFINITY, f32::min) < 1e-6,
                "{p:?} not on surface"
            );
            assert!((0..3).all(|k| p[k].abs() <= half[k] + 1e-6));
            on_big_faces += usize::from(d[2] < 1e-6);
        }
        // The two z faces hold 0.2·0.1·2 / (2·(0.02 + 0.004 + 0.002)) = 0.769 of the area.
        let frac = on_big_faces as f64 / pts.len() as f64;
        assert!((frac - 0.769).abs() < 0.03, "{frac}");
        assert_eq!(pts, box_points(half, 4000, 3));
    }

    #[test]
    fn compound_samples_lie_on_the_union_surface() {
        use crate::objects::geometry::sphere;
        // Two overlapping balls (hulls of sampled spheres): every point on some hull's boundary, none buried.
        let h = hulls(
            "balls",
            &[
                sphere(Vector::ZERO, 0.05),
                sphere(Vector::new(0.06, 0.0, 0.0), 0.05),
            ],
        )
        .expect("hull");
        let planes: Vec<HullPlanes> = h.iter().map(HullPlanes::new).collect();
        let pts = sample_surface(
            &surface_of_hulls(&h),
            &h,
            3000,
            &mut ChaCha8Rng::seed_from_u64(9),
        );
        assert_eq!(pts.len(), 3000);
        for p in &pts {
            let d: Vec<f32> = planes
                .iter()
                .map(|pl| pl.depth(Vector::from_array(*p)))
                .collect();
            assert!(
                d.iter().any(|x| x.abs() < 1e-5),
                "{p:?} on no boundary: {d:?}"
            );
            assert!(d.iter().all(|x| *x < 1e-4), "{p:?} buried: {d:?}");
        }
        // The overlap lens (x in [0.01, 0.05]) holds no surface point strictly between the two caps' inner sides.
        assert!(
            pts.iter()
                .all(|p| !(p[0] > 0.02 && p[0] < 0.04 && p[1].hypot(p[2]) < 0.03))
        );
    }

    #[test]
    fn descriptor_tells_rods_plates_and_cubes_apart() {
        let e = GeometricDescriptor::default();
        assert_eq!(e.component_names().len(), 6);
        // Non-square cross-sections, so the principal axes are unique.
        let rod = e.encode(&box_points(Vector::new(0.1, 0.01, 0.005), 3000, 1));
        let plate = e.encode(&box_points(Vector::new(0.1, 0.08, 0.0025), 3000, 1));
        let cube = e.encode(&box_points(Vector::splat(0.05), 3000, 1));
        // Spans: rod 200 × 20 × 10 mm, plate 200 × 160 × 5 mm.
        assert!(
            (rod[2] - 0.1).abs() < 0.005 && (rod[3] - 0.5).abs() < 0.02,
            "rod {rod:?}"
        );
        assert!(
            (plate[2] - 0.8).abs() < 0.01 && (plate[3] - 0.031).abs() < 0.005,
            "plate {plate:?}"
        );
        // σ ratios follow the spans' order; a cube is ~1 everywhere.
        assert!(
            rod[0] < 0.15 && plate[0] > 0.7 && plate[1] < 0.1 && cube[0] > 0.9 && cube[1] > 0.9,
            "{cube:?}"
        );
        // Slice width: small for the rod, large for plate and cube; slice aspect: small only for the plate
        // (the rod's 2:1 cross-section gives about 0.5–0.6).
        assert!(
            rod[4] < 0.15 && plate[4] > 0.6 && cube[4] > 0.8,
            "{rod:?} {plate:?} {cube:?}"
        );
        assert!(
            plate[5] < 0.1 && (0.45..0.7).contains(&rod[5]) && cube[5] > 0.8,
            "{rod:?} {plate:?} {cube:?}"
        );
    }
}
