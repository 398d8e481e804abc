//! The mesh collection: loading real models from the shared copy of pybullet-URDF-models, and clear errors for
//! missing or malformed files. Requires `../shared/objects/pybullet-urdf-models` next to the workspace (CI has it).

use std::path::{Path, PathBuf};

use ltc_envs::objects::{
    ObjectCatalog, ObjectError, ObjectSource, ObjectsConfig, ShapeClass, find_spec,
};

const COLLECTION: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../shared/objects/pybullet-urdf-models"
);

fn collection() -> PathBuf {
    let p = PathBuf::from(COLLECTION);
    assert!(
        p.join("models").is_dir(),
        "this test needs the shared copy of pybullet-URDF-models at {} (expected a `models/` folder there)",
        p.display()
    );
    p
}

fn dir_config(dir: &Path) -> ObjectsConfig {
    ObjectsConfig {
        source: ObjectSource::Dir,
        dir: dir.to_path_buf(),
        ..Default::default()
    }
}

#[test]
fn five_real_models_load_with_measured_extents() {
    let cat = ObjectCatalog::load(&dir_config(&collection())).expect("collection loads");
    // (name, expected number of convex pieces in collision.obj)
    for (name, pieces) in [
        ("banana", 5),
        ("poker", 1),
        ("mug", 62),
        ("bowl", 104),
        ("scissors", 13),
    ] {
        let o = cat.get(name).expect(name);
        assert_eq!(o.source, ObjectSource::Dir);
        assert_eq!(o.num_pieces, pieces, "{name}");
        assert!(
            o.path
                .as_ref()
                .is_some_and(|p| p.ends_with("collision.obj")),
            "{name}"
        );
        let want = find_spec(name).expect("known").extents_mm;
        let aabb = o.shape.compute_local_aabb();
        let got = (aabb.maxs - aabb.mins) * 1e3;
        for k in 0..3 {
            // §8.2 rounds to the millimetre.
            assert!(
                (got[k] - want[k]).abs() < 1.0,
                "{name} axis {k}: {} vs {}",
                got[k],
                want[k]
            );
        }
        // The default `origin = "model"` keeps the mesh's own frame: the box's centre where the table has it.
        let c = (aabb.maxs + aabb.mins) * 0.5 * 1e3;
        let table = find_spec(name).expect("known").bbox_centre_mm;
        assert!(
            (0..3).all(|k| (c[k] - table[k]).abs() < 0.01),
            "{name}: centre {c:?} mm, table {table:?}"
        );
        let mp = o.nominal_mass_properties();
        assert!(
            mp.mass() > 0.0 && mp.principal_inertia().min_element() > 0.0,
            "{name}"
        );
    }
    // The bowl is concave: its compound encloses much less volume than its convex hull would (a solid dish).
    let bowl = cat.get("bowl").expect("bowl");
    let e = bowl.extents;
    let disc = std::f32::consts::PI * 0.25 * e[0] * e[1] * e[2];
    let vol = bowl.nominal_mass_properties().mass() / 1000.0;
    assert!(vol < 0.5 * disc, "bowl volume {vol} m³ vs solid {disc} m³");
}

#[test]
fn real_meshes_cluster_as_the_paper() {
    for seed in [0, 1, 2] {
        let cfg = ObjectsConfig {
            feature_seed: seed,
            ..dir_config(&collection())
        };
        let cat = ObjectCatalog::load(&cfg).expect("collection loads");
        let class = |n: &str| cat.get(n).expect(n).class;
        for (names, want) in [
            (["banana", "pen", "fork"], ShapeClass::Elongated),
            (["poker", "plate", "scissors"], ShapeClass::Flat),
            (["apple", "orange", "mug"], ShapeClass::Regular),
        ] {
            for n in names {
                assert_eq!(class(n), want, "{n} with seed {seed}");
            }
        }
    }
}

fn scratch(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("ltc-objects-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[test]
fn missing_and_malformed_files_name_object_and_path() {
    let src = collection().join("models").join("poker_1");
    let d = scratch("bad");
    let poker = d.join("models").join("poker_1");
    std::fs::create_dir_all(&poker).expect("mkdir");
    let cfg = ObjectsConfig {
        train: vec!["poker".into(), "apple".into()],
        test: vec![],
        ..dir_config(&d)
    };
    let cfg = ObjectsConfig {
        split: ltc_envs::objects::SplitSelection::Train,
        ..cfg
    };

    // No model.urdf at all.
    let e = ObjectCatalog::load(&cfg).expect_err("missing urdf");
    assert!(matches!(e, ObjectError::Io { .. }), "{e}");
    let msg = e.to_string();
    assert!(
        msg.contains("`poker`") && msg.contains("poker_1/model.urdf"),
        "{msg}"
    );

    // URDF present, collision mesh missing.
    std::fs::copy(src.join("model.urdf"), poker.join("model.urdf")).expect("copy");
    let msg = ObjectCatalog::load(&cfg)
        .expect_err("missing obj")
        .to_string();
    assert!(
        msg.contains("`poker`") && msg.contains("collision.obj"),
        "{msg}"
    );

    // Malformed mesh.
    std::fs::write(poker.join("collision.obj"), "v 0 0 0\nv 1 0\n").expect("write");
    let e = ObjectCatalog::load(&cfg).expect_err("malformed obj");
    assert!(matches!(e, ObjectError::Malformed { .. }), "{e}");
    assert!(e.to_string().contains("position parse error"), "{e}");

    // Malformed URDF.
    std::fs::write(poker.join("model.urdf"), "<robot name=\"x\"><link></robot>").expect("write");
    let e = ObjectCatalog::load(&cfg).expect_err("malformed urdf");
    assert!(
        matches!(e, ObjectError::Malformed { .. }) && e.to_string().contains("model.urdf"),
        "{e}"
    );
    let _ = std::fs::remove_dir_all(&d);
}
