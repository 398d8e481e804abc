//! `objects.origin`: under `model` every object's frame is its model's own frame, the same from the embedded table
//! and from the mesh collection, with the centre of mass at the URDF `<inertial><origin>`; a scaled instance scales
//! the offset; under `bbox_centre` the objects stay centred. Reads `../shared/objects/pybullet-urdf-models` (as
//! `tests/objects_mesh.rs` does).

use std::path::PathBuf;

use ltc_envs::objects::{
    CentreOfMass, OBJECT_SPECS, ObjectCatalog, ObjectOrigin, ObjectParams, ObjectSource,
    ObjectsConfig, RandomizationConfig, SplitSelection, read_urdf,
};
use rapier3d::math::Vector;

const COLLECTION: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../shared/objects/pybullet-urdf-models"
);

fn catalog(source: ObjectSource, origin: ObjectOrigin) -> ObjectCatalog {
    catalog_with(source, origin, None)
}

fn catalog_with(
    source: ObjectSource,
    origin: ObjectOrigin,
    centre_of_mass: Option<CentreOfMass>,
) -> ObjectCatalog {
    let dir = PathBuf::from(COLLECTION);
    assert!(
        dir.join("models").is_dir(),
        "this test needs the shared copy of pybullet-URDF-models at {}",
        dir.display()
    );
    let cfg = ObjectsConfig {
        source,
        dir,
        origin,
        centre_of_mass,
        split: SplitSelection::All,
        ..ObjectsConfig::default()
    };
    ObjectCatalog::load(&cfg).expect("catalog loads")
}

/// The table's bounding-box centres (0.01 mm) are the meshes' (within 0.01 mm), so the embedded default places the
/// model origin where a user's copy of the models does; every URDF's centre of mass is its link origin, which is
/// where both sources put it.
#[test]
fn embedded_and_mesh_model_origins_agree_for_every_object() {
    let embedded = catalog(ObjectSource::Embedded, ObjectOrigin::Model);
    let mesh = catalog(ObjectSource::Dir, ObjectOrigin::Model);
    assert_eq!(embedded.objects().len(), 20);
    let mut worst = 0.0f32;
    for spec in &OBJECT_SPECS {
        let (e, m) = (
            embedded.get(spec.name).expect("embedded"),
            mesh.get(spec.name).expect("mesh"),
        );
        assert_eq!(
            (e.origin, m.origin),
            (ObjectOrigin::Model, ObjectOrigin::Model)
        );
        let want = Vector::from_array(spec.bbox_centre_mm);
        let got_e = Vector::from_array(e.bbox_centre) * 1e3;
        let got_m = Vector::from_array(m.bbox_centre) * 1e3;
        assert!(
            (got_e - want).abs().max_element() < 1e-3,
            "{}: embedded {got_e:?} mm vs table {want:?}",
            spec.name
        );
        let d = (got_m - want).abs().max_element();
        worst = worst.max(d);
        assert!(
            d < 0.01,
            "{}: mesh {got_m:?} mm vs table {want:?}",
            spec.name
        );
        let urdf = read_urdf(
            spec.name,
            &PathBuf::from(COLLECTION)
                .join("models")
                .join(spec.model)
                .join("model.urdf"),
        )
        .expect("urdf");
        assert_eq!(urdf.inertial_origin, Vector::ZERO, "{}", spec.name);
        for o in [e, m] {
            assert_eq!(
                o.nominal_mass_properties().local_com,
                Vector::ZERO,
                "{}: centre of mass at the URDF inertial origin",
                spec.name
            );
        }
    }
    eprintln!("largest mesh-vs-table bbox-centre difference {worst:.4} mm");
    // The fruits' origins are at their bottom (bidexhands-facts §8.2: apple (1, −3, 36) mm): the apple's lowest
    // point is 1 mm below its origin.
    let apple = embedded.get("apple").expect("apple");
    let bottom = apple.bbox_centre[2] - 0.5 * apple.extents[2];
    assert!(
        bottom < 0.0 && bottom > -1.5e-3,
        "apple bottom at {bottom} m"
    );
}

/// Under `bbox_centre` both sources stay centred with the centre of mass at the centroid, as before the key.
#[test]
fn bbox_centre_keeps_every_object_centred() {
    for source in [ObjectSource::Embedded, ObjectSource::Dir] {
        let cat = catalog(source, ObjectOrigin::BboxCentre);
        for o in cat.objects() {
            let c = Vector::from_array(o.bbox_centre);
            assert!(c.abs().max_element() < 1e-5, "{}: {c:?}", o.name);
            let aabb = o.shape.compute_local_aabb();
            assert!(((aabb.mins + aabb.maxs) * 0.5).abs().max_element() < 1e-5);
            let centroid = o.shape.mass_properties(1000.0).local_com;
            assert_eq!(
                o.nominal_mass_properties().local_com,
                centroid,
                "{}",
                o.name
            );
        }
    }
}

/// `centre_of_mass` moves the centre of mass and nothing else: `shape` puts it at the shape's centroid under
/// either origin (for the apple 35 mm above its model origin), `urdf` at the URDF inertial origin (the link
/// origin, so under `bbox_centre` at minus the bounding-box centre); the shapes stay where `origin` puts them.
#[test]
fn centre_of_mass_is_chosen_apart_from_the_origin() {
    for source in [ObjectSource::Embedded, ObjectSource::Dir] {
        for origin in [ObjectOrigin::Model, ObjectOrigin::BboxCentre] {
            let plain = catalog(source, origin);
            let shape = catalog_with(source, origin, Some(CentreOfMass::Shape));
            let urdf = catalog_with(source, origin, Some(CentreOfMass::Urdf));
            for o in plain.objects() {
                let (s, u) = (
                    shape.get(&o.name).expect("shape"),
                    urdf.get(&o.name).expect("urdf"),
                );
                assert_eq!(
                    (s.bbox_centre, u.bbox_centre),
                    (o.bbox_centre, o.bbox_centre)
                );
                let centroid = o.shape.mass_properties(1000.0).local_com;
                assert_eq!(
                    s.nominal_mass_properties().local_com,
                    centroid,
                    "{}",
                    o.name
                );
                let want = match origin {
                    ObjectOrigin::Model => Vector::ZERO,
                    ObjectOrigin::BboxCentre => -Vector::from_array(spec_centre(&o.name)),
                };
                let got = u.nominal_mass_properties().local_com;
                assert!(
                    (got - want).abs().max_element() < 1e-4,
                    "{}: {got:?} vs {want:?}",
                    o.name
                );
                let unset = o.nominal_mass_properties().local_com;
                assert_eq!(
                    unset,
                    if origin == ObjectOrigin::Model {
                        got
                    } else {
                        centroid
                    },
                    "{}: unset follows the origin",
                    o.name
                );
            }
            let apple = shape
                .get("apple")
                .expect("apple")
                .nominal_mass_properties()
                .local_com;
            if origin == ObjectOrigin::Model {
                assert!((apple.z - 0.035).abs() < 3e-3, "apple centroid {apple:?}");
            }
        }
    }
}

/// The table's bounding-box centre of `name`, metres, in the model's frame.
fn spec_centre(name: &str) -> [f32; 3] {
    let s = OBJECT_SPECS.iter().find(|s| s.name == name).expect("spec");
    (Vector::from_array(s.bbox_centre_mm) * 1e-3).to_array()
}

/// A scaled instance scales the offset: the colliders' bounding-box centre is `scale ×` the scale-1 centre, and
/// the centre of mass stays at the origin.
#[test]
fn the_randomized_scale_scales_the_origin_offset() {
    let cat = catalog(ObjectSource::Embedded, ObjectOrigin::Model);
    let mut params = ObjectParams::nominal(&RandomizationConfig::default());
    for name in ["apple", "pear", "scissors"] {
        let o = cat.get(name).expect(name);
        for scale in [0.95, 1.05] {
            params.scale = scale;
            let mut lo = Vector::splat(f32::INFINITY);
            let mut hi = Vector::splat(f32::NEG_INFINITY);
            for shape in o.scaled_pieces(scale) {
                let a = shape.compute_local_aabb();
                lo = lo.min(a.mins);
                hi = hi.max(a.maxs);
            }
            let want = Vector::from_array(o.bbox_centre) * scale;
            assert!(
                ((lo + hi) * 0.5 - want).abs().max_element() < 1e-6,
                "{name} at {scale}: {:?} vs {want:?}",
                (lo + hi) * 0.5
            );
            let mp = params.mass_properties(&o.nominal_mass_properties());
            assert_eq!(mp.local_com, Vector::ZERO, "{name}");
        }
    }
}

/// The shape feature (observation values 422–423) and class are sampled on the centred hulls: the same bits under
/// both origins.
#[test]
fn the_shape_feature_does_not_depend_on_the_origin() {
    for source in [ObjectSource::Embedded, ObjectSource::Dir] {
        let (model, centred) = (
            catalog(source, ObjectOrigin::Model),
            catalog(source, ObjectOrigin::BboxCentre),
        );
        for (m, c) in model.objects().iter().zip(centred.objects()) {
            assert_eq!(
                m.feature.map(f32::to_bits),
                c.feature.map(f32::to_bits),
                "{}",
                m.name
            );
            assert_eq!(m.class, c.class, "{}", m.name);
            assert_eq!(m.surface_points, c.surface_points, "{}", m.name);
        }
    }
}
