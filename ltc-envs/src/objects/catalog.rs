//! The loaded catalog: every object of `objects.train` and `objects.test` with its collider shape, extents, shape
//! class and 2-D feature, plus the env-to-object assignment of META training.

use std::path::PathBuf;
use std::sync::Arc;

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rapier3d::geometry::{ColliderBuilder, SharedShape};
use rapier3d::math::Vector;
use rapier3d::parry::mass_properties::MassProperties;
use rapier3d::parry::shape::{Capsule, ConvexPolyhedron};

use super::config::{ObjectSource, ObjectsConfig, SplitSelection};
use super::embedded::embedded_object;
use super::error::{ObjectError, ObjectResult};
use super::fast_hull::{ClimbingHull, HullGraph};
use super::features::{
    GeometricDescriptor, ShapeClass, ShapeEncoder, ShapeFeatures, fit_shape_features,
    sample_surface,
};
use super::geometry::{bounds, hulls, recentre, shape_from_hulls, surface_of_hulls};
use super::mesh::load_model_pieces;
use super::origin::{CentreOfMass, ObjectOrigin, centred_to_model_frame};
use super::randomization::ObjectParams;
use super::table::{Split, find_spec, known_names};

/// Density used for the nominal (uniform-density) mass properties, kg/m³. Only the centre of mass and the shape of
/// the inertia are used; randomization overrides mass and inertia.
pub const NOMINAL_DENSITY: f32 = 1000.0;

/// One object of the catalog.
#[derive(Debug, Clone)]
pub struct CatalogObject {
    /// Paper name (`banana`).
    pub name: String,
    /// Model folder of the collection (`plastic_banana`).
    pub model: String,
    /// Train or test.
    pub split: Split,
    /// Where the shape came from.
    pub source: ObjectSource,
    /// The collision mesh read (mesh source only).
    pub path: Option<PathBuf>,
    /// Collider shape at scale 1: one convex hull or a compound of convex hulls, in the object (body) frame of
    /// `origin`: the model's own frame, or centred at its bounding-box centre.
    pub shape: SharedShape,
    /// The point the object frame is placed at (`objects.origin`).
    pub origin: ObjectOrigin,
    /// Bounding-box extents along x, y, z at scale 1, metres.
    pub extents: [f32; 3],
    /// Bounding-box centre in the object frame at scale 1, metres: zero for `bbox_centre` (to rounding), the
    /// mesh's own centre relative to the model origin for `model` (a scaled instance scales it too).
    pub bbox_centre: [f32; 3],
    /// Number of convex pieces.
    pub num_pieces: usize,
    /// Shape class from the clustering.
    pub class: ShapeClass,
    /// The 2-D shape feature (observation dims 422–423).
    pub feature: [f32; 2],
    /// The surface points the feature was computed from (metres, centred at the bounding box whatever `origin`).
    pub surface_points: Vec<[f32; 3]>,
    /// The convex pieces at scale 1.
    hulls: Vec<ConvexPolyhedron>,
    /// Their vertex graphs, shared by every scaled instance ([`ClimbingHull`]).
    graphs: Vec<Arc<HullGraph>>,
    /// Per piece, the capsule the hull samples where the piece is a capsule by construction (embedded banana and
    /// pen): such a piece collides as that capsule ([`CatalogObject::scaled_pieces`]).
    capsules: Vec<Option<Capsule>>,
    /// [`CatalogObject::nominal_mass_properties`], computed once at load (every reset needs them).
    nominal_mass: MassProperties,
}

impl CatalogObject {
    /// The convex pieces scaled uniformly by `scale` (points scaled in place: a uniform scale keeps the hull's faces
    /// and normals, so nothing is re-hulled).
    fn scaled_hulls(&self, scale: f32) -> Vec<ConvexPolyhedron> {
        self.hulls
            .iter()
            .filter_map(|h| h.clone().scaled(Vector::splat(scale)))
            .collect()
    }

    /// The pieces as collision shapes, scaled uniformly by `scale`: a capsule primitive where the piece is a
    /// capsule by construction (its hull only samples it; parry's capsule queries are exact and far cheaper than a
    /// 130-vertex polyhedron's), otherwise the hull with a hill-climbing support function ([`ClimbingHull`]).
    pub fn scaled_pieces(&self, scale: f32) -> Vec<SharedShape> {
        // Each hull is paired with its own graph and capsule before a failed scale could drop it.
        self.hulls
            .iter()
            .zip(&self.graphs)
            .zip(&self.capsules)
            .filter_map(|((h, g), c)| match c {
                Some(c) => Some(SharedShape::new(Capsule::new(
                    c.segment.a * scale,
                    c.segment.b * scale,
                    c.radius * scale,
                ))),
                None => {
                    let h = h.clone().scaled(Vector::splat(scale))?;
                    Some(SharedShape::new(ClimbingHull::new(h, g.clone())))
                }
            })
            .collect()
    }

    /// [`CatalogObject::shape`] scaled uniformly by `scale` (one hull or a compound; for queries and rendering —
    /// attach [`CatalogObject::colliders`] to bodies instead, see there).
    pub fn scaled_shape(&self, scale: f32) -> SharedShape {
        if (scale - 1.0).abs() < 1e-7 {
            return self.shape.clone();
        }
        shape_from_hulls(&self.scaled_hulls(scale))
    }

    /// Uniform-density mass properties at scale 1 ([`NOMINAL_DENSITY`]), the centre of mass where `origin` puts it
    /// (the URDF `<inertial><origin>` for `model`, the centroid for `bbox_centre`).
    pub fn nominal_mass_properties(&self) -> MassProperties {
        self.nominal_mass
    }

    /// The colliders of one instance, to attach to one rigid body (e.g. [`ObjectsConfig::body_builder`]) at identity
    /// local pose: one collider per convex piece, scaled by `params.scale`, with `params.friction`; the first carries
    /// the whole mass properties ([`ObjectParams::mass_properties`]), the others have density 0.
    ///
    /// Why not one compound collider: in rapier 0.36.1 a body whose compound has pieces at different heights comes
    /// to rest with the lower pieces sunk into a supporting box (a two-box compound with an 8 mm height step sinks
    /// 3.2 mm; the scissors 5 mm), while the same pieces as separate colliders of the body rest exactly on it
    /// (`tests/objects_physics.rs` checks the latter).
    pub fn colliders(&self, params: &ObjectParams) -> Vec<ColliderBuilder> {
        let mp = params.mass_properties(&self.nominal_mass_properties());
        self.scaled_pieces(params.scale)
            .into_iter()
            .enumerate()
            .map(|(i, shape)| {
                let b = ColliderBuilder::new(shape).friction(params.friction);
                if i == 0 {
                    b.mass_properties(mp)
                } else {
                    b.density(0.0)
                }
            })
            .collect()
    }
}

/// All objects of the configured lists, with their shape features.
#[derive(Debug, Clone)]
pub struct ObjectCatalog {
    objects: Vec<CatalogObject>,
    features: ShapeFeatures,
    selected: Vec<usize>,
}

/// An object's pieces centred at their bounding box, before the hulls.
struct Pieces {
    /// Convex pieces (point sets).
    points: Vec<Vec<Vector>>,
    /// Per piece, its capsule ([`embedded_object`]; none from a mesh).
    capsules: Vec<Option<Capsule>>,
    /// Model folder.
    model: &'static str,
    /// Collision-mesh path (mesh source only).
    path: Option<PathBuf>,
    /// The bounding-box centre in the model's frame.
    bbox_centre: Vector,
    /// The URDF `<inertial><origin>` in the model's frame.
    inertial_origin: Vector,
}

/// The pieces of object `name`, centred at their bounding box: the embedded ones as built, a mesh's moved by its
/// bounding-box centre in the URDF link frame.
fn build_pieces(cfg: &ObjectsConfig, name: &str) -> ObjectResult<Pieces> {
    let spec = find_spec(name).ok_or_else(|| {
        ltc_core::ConfigError::new(
            "objects",
            format!("unknown object `{name}`; allowed: {}", known_names()),
        )
    })?;
    Ok(match cfg.source {
        ObjectSource::Embedded => {
            let (points, capsules) = embedded_object(spec);
            // The URDF inertial origin is the link origin in every model of the table.
            let centre = Vector::from_array(spec.bbox_centre_mm) * 1e-3;
            Pieces {
                points,
                capsules,
                model: spec.model,
                path: None,
                bbox_centre: centre,
                inertial_origin: Vector::ZERO,
            }
        }
        ObjectSource::Dir => {
            let (mut points, info) = load_model_pieces(name, spec.model, &cfg.dir)?;
            let centre = recentre(&mut points);
            Pieces {
                capsules: vec![None; points.len()],
                points,
                model: spec.model,
                path: Some(info.collision_mesh),
                bbox_centre: centre,
                inertial_origin: info.inertial_origin,
            }
        }
    })
}

/// Object `name` of `split`: its pieces' hulls in the object frame of `cfg.origin` and `cfg.feature_points` surface
/// points (stream `object-surface/<name>` of `cfg.feature_seed`) sampled on the centred hulls, so both origins give
/// the same feature. The feature and class are filled in by [`ObjectCatalog::load_with_encoder`].
fn build_object(cfg: &ObjectsConfig, name: &str, split: Split) -> ObjectResult<CatalogObject> {
    let mut pieces = build_pieces(cfg, name)?;
    let mut hs = hulls(name, &pieces.points)?;
    // Seeded per object name, so reordering the lists does not change an object's samples.
    let seed = ltc_core::derive_seed(cfg.feature_seed, &format!("object-surface/{name}"), 0);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let surface_points = sample_surface(&surface_of_hulls(&hs), &hs, cfg.feature_points, &mut rng);
    if surface_points.len() < cfg.feature_points / 2 {
        return Err(ObjectError::Features(format!(
            "object `{name}`: only {} surface points",
            surface_points.len()
        )));
    }
    let model = cfg.origin == ObjectOrigin::Model;
    if model {
        centred_to_model_frame(&mut pieces.points, &mut pieces.capsules, pieces.bbox_centre);
        hs = hulls(name, &pieces.points)?;
    }
    let hull_points: Vec<Vec<Vector>> = hs.iter().map(|h| h.points().to_vec()).collect();
    let (lo, hi) = bounds(&hull_points);
    let shape = shape_from_hulls(&hs);
    let mut nominal_mass = shape.mass_properties(NOMINAL_DENSITY);
    let com = cfg
        .centre_of_mass
        .unwrap_or(CentreOfMass::following(cfg.origin));
    if com == CentreOfMass::Urdf {
        // The URDF inertial origin in the body's frame: the model's, or the bounding-box-centred one.
        nominal_mass.local_com = if model {
            pieces.inertial_origin
        } else {
            pieces.inertial_origin - pieces.bbox_centre
        };
    }
    Ok(CatalogObject {
        name: name.to_string(),
        model: pieces.model.to_string(),
        split,
        source: cfg.source,
        path: pieces.path,
        shape,
        origin: cfg.origin,
        extents: (hi - lo).to_array(),
        bbox_centre: ((lo + hi) * 0.5).to_array(),
        num_pieces: hs.len(),
        class: ShapeClass::Regular,
        feature: [0.0; 2],
        surface_points,
        graphs: hs.iter().map(|h| Arc::new(HullGraph::new(h))).collect(),
        capsules: pieces.capsules,
        hulls: hs,
        nominal_mass,
    })
}

impl ObjectCatalog {
    /// Validates `cfg`, builds (embedded) or loads (dir) every object of `cfg.train` and `cfg.test` in the object
    /// frame of `cfg.origin`, samples `cfg.feature_points` surface points per object (stream
    /// `object-surface/<name>` of `cfg.feature_seed`) and fits the shape features with the [`GeometricDescriptor`]
    /// (PCA on `cfg.train`, so an object's feature depends on the training list).
    pub fn load(cfg: &ObjectsConfig) -> ObjectResult<ObjectCatalog> {
        Self::load_with_encoder(cfg, &GeometricDescriptor::default())
    }

    /// [`ObjectCatalog::load`] with another shape encoder.
    pub fn load_with_encoder(
        cfg: &ObjectsConfig,
        encoder: &dyn ShapeEncoder,
    ) -> ObjectResult<ObjectCatalog> {
        cfg.validate()?;
        let names: Vec<(String, Split)> = cfg
            .train
            .iter()
            .map(|n| (n.clone(), Split::Train))
            .chain(cfg.test.iter().map(|n| (n.clone(), Split::Test)))
            .collect();
        let mut objects = names
            .iter()
            .map(|(name, split)| build_object(cfg, name, *split))
            .collect::<ObjectResult<Vec<_>>>()?;
        let points: Vec<Vec<[f32; 3]>> = objects.iter().map(|o| o.surface_points.clone()).collect();
        let is_train: Vec<bool> = objects.iter().map(|o| o.split == Split::Train).collect();
        let features =
            fit_shape_features(&points, &is_train, encoder).map_err(ObjectError::Features)?;
        for (o, (f, c)) in objects
            .iter_mut()
            .zip(features.features.iter().zip(&features.classes))
        {
            o.feature = *f;
            o.class = *c;
        }
        let selected_names = cfg.selected_names();
        let selected = (0..objects.len())
            .filter(|&i| selected_names.contains(&objects[i].name))
            .collect();
        tracing::info!(
            source = cfg.source.as_str(),
            objects = objects.len(),
            "object catalog loaded"
        );
        Ok(ObjectCatalog {
            objects,
            features,
            selected,
        })
    }

    /// All objects: the training list first, then the test list, in config order.
    pub fn objects(&self) -> &[CatalogObject] {
        &self.objects
    }

    /// The object called `name`.
    pub fn get(&self, name: &str) -> Option<&CatalogObject> {
        self.objects.iter().find(|o| o.name == name)
    }

    /// Index (into [`ObjectCatalog::objects`]) of the object called `name`.
    pub fn index_of(&self, name: &str) -> Option<usize> {
        self.objects.iter().position(|o| o.name == name)
    }

    /// The fitted shape-feature model (descriptors, PCA, classes).
    pub fn features(&self) -> &ShapeFeatures {
        &self.features
    }

    /// Indices of the objects the config selects (`objects.split`, restricted by `objects.only`).
    pub fn selected(&self) -> &[usize] {
        &self.selected
    }

    /// Indices of the objects of `split`.
    pub fn split_indices(&self, split: SplitSelection) -> Vec<usize> {
        (0..self.objects.len())
            .filter(|&i| split.contains(self.objects[i].split))
            .collect()
    }

    /// META assignment of `num_envs` envs to the objects of `split`: contiguous, balanced blocks in object order
    /// (env `e` gets object `⌊e·n / num_envs⌋` of the split's `n`), so `num_envs = n × envs_per_object` gives each
    /// object exactly `envs_per_object` envs. Returns indices into [`ObjectCatalog::objects`].
    pub fn assign_objects(&self, split: SplitSelection, num_envs: usize) -> Vec<usize> {
        assign_blocks(&self.split_indices(split), num_envs)
    }

    /// META assignment over the configured selection with `envs_per_object` envs each.
    pub fn assign_selected(&self, envs_per_object: usize) -> Vec<usize> {
        assign_blocks(&self.selected, self.selected.len() * envs_per_object)
    }
}

/// Contiguous balanced blocks: element `e` of the result is `items[⌊e·n / num_envs⌋]`.
pub fn assign_blocks(items: &[usize], num_envs: usize) -> Vec<usize> {
    let n = items.len();
    if n == 0 {
        return Vec::new();
    }
    if num_envs < n {
        tracing::warn!(
            num_envs,
            objects = n,
            "fewer envs than objects: some objects get no env"
        );
    }
    (0..num_envs).map(|e| items[e * n / num_envs]).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use rapier3d::parry::query::PointQuery;
    use rapier3d::parry::shape::SupportMap;

    #[test]
    fn blocks_are_balanced_and_contiguous() {
        assert_eq!(assign_blocks(&[4, 7, 9], 6), vec![4, 4, 7, 7, 9, 9]);
        let a = assign_blocks(&[0, 1, 2], 10);
        assert_eq!(a.len(), 10);
        for k in 0..3 {
            let c = a.iter().filter(|&&x| x == k).count();
            assert!((3..=4).contains(&c));
        }
        assert!(a.windows(2).all(|w| w[0] <= w[1]));
        assert!(assign_blocks(&[], 5).is_empty());
    }

    /// The embedded banana and pen collide as the capsules their hulls sample: every hull vertex lies on or just
    /// inside the capsule (sphere samples leaning along a tilted axis sit up to a sampling gap inside; 0.2 % slack
    /// for the fit to the measured extents), and in every direction the capsule reaches at most a sampling gap
    /// beyond the hull.
    /// Every other embedded object collides as its hulls.
    #[test]
    fn capsule_built_objects_collide_as_the_capsules_their_hulls_sample() {
        let cfg = ObjectsConfig::default();
        let catalog = ObjectCatalog::load(&cfg).expect("embedded catalog");
        let mut checked = 0;
        for o in catalog.objects() {
            let capsule_built = matches!(o.name.as_str(), "banana" | "pen");
            assert_eq!(
                o.capsules.iter().all(Option::is_some),
                capsule_built,
                "{}",
                o.name
            );
            let shapes = o.scaled_pieces(1.02);
            assert_eq!(shapes.len(), o.hulls.len(), "{}", o.name);
            for ((s, h), c) in shapes.iter().zip(&o.hulls).zip(&o.capsules) {
                let Some(c) = c else {
                    assert!(s.as_shape::<ClimbingHull>().is_some(), "{}", o.name);
                    continue;
                };
                let cap = s.as_capsule().expect("a capsule shape");
                assert!((cap.radius - 1.02 * c.radius).abs() < 1e-6);
                for p in h.points() {
                    let d = c.segment.project_local_point(*p, true).point.distance(*p);
                    assert!(
                        d > 0.95 * c.radius && d < 1.002 * c.radius,
                        "{}: {d} vs {}",
                        o.name,
                        c.radius
                    );
                }
                for i in 0..200 {
                    let t = i as f32 * 0.731;
                    let dir = Vector::new(t.sin() * (0.37 * t).cos(), t.cos(), (1.3 * t).sin())
                        .normalize();
                    let gap =
                        c.local_support_point(dir).dot(dir) - h.local_support_point(dir).dot(dir);
                    assert!(
                        gap > -1e-6 && gap < 0.05 * c.radius,
                        "{}: gap {gap}",
                        o.name
                    );
                }
                checked += 1;
            }
        }
        assert_eq!(checked, 5, "four banana pieces and the pen");
    }
}
