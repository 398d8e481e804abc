//! The everyday-object catalog: embedded shapes and the mesh collection, split, randomization, shape features.
//!
//! - [`ObjectsConfig`] — the `[objects]` config section (source, lists, split, origin, randomization, disturbance).
//! - [`ObjectOrigin`] — which point the object's body frame sits at (the model's own origin or its bounding-box
//!   centre) and where its centre of mass is.
//! - [`ObjectCatalog::load`] — builds or loads the 20 objects: collider [`SharedShape`](rapier3d::geometry::SharedShape),
//!   extents, [`ShapeClass`], 2-D feature; [`ObjectCatalog::assign_objects`] for META training.
//! - [`CatalogObject::colliders`] + [`ObjectsConfig::body_builder`] — one rapier collider per convex piece on one
//!   damped body (not a compound collider: see [`CatalogObject::colliders`] for the rapier 0.36.1 defect).
//! - [`sample_randomization`] / [`sample_disturbance`] — per-reset draws from a passed-in seeded generator;
//!   [`env_mass_inertia`] — the authors' mass and inertia, fixed per env from the run seed.
//! - [`ShapeEncoder`] / [`GeometricDescriptor`], [`Pca`], [`kmeans`] — the shape-feature pipeline as pure functions.

mod catalog;
mod config;
mod embedded;
mod error;
mod fast_hull;
mod features;
mod geometry;
mod mesh;
mod origin;
mod pca;
mod randomization;
mod table;

pub use catalog::{CatalogObject, NOMINAL_DENSITY, ObjectCatalog, assign_blocks};
pub use config::{
    DisturbanceConfig, InertiaMode, MassDistribution, ObjectSource, ObjectsConfig,
    RandomizationConfig, SplitSelection,
};
pub use embedded::embedded_pieces;
pub use error::{ObjectError, ObjectResult};
pub use fast_hull::{ClimbingHull, HullGraph, polyhedron_of};
pub use features::{
    GeometricDescriptor, HullPlanes, ShapeClass, ShapeEncoder, ShapeFeatures, extent_ratios,
    fit_shape_features, name_clusters, sample_surface,
};
pub use geometry::{SurfaceMesh, hulls, shape_from_hulls, surface_of_hulls, triangle_area};
pub use mesh::{UrdfInfo, load_model_pieces, models_root, parse_obj_pieces, read_urdf};
pub use origin::{CentreOfMass, ObjectOrigin};
pub use pca::{Pca, kmeans, symmetric_eigen};
pub use randomization::{
    MassInertia, ObjectParams, ObservationDisturbance, authors_map, authors_mass_inertia,
    env_mass_inertia, sample_disturbance, sample_randomization,
};
pub use table::{OBJECT_SPECS, ObjectSpec, Split, find_spec, known_names};
