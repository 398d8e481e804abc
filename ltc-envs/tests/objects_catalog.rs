//! The embedded catalog: extents, inertia, shape classes, META assignment and seeded randomization.

use ltc_envs::objects::{
    ObjectCatalog, ObjectsConfig, RandomizationConfig, ShapeClass, Split, SplitSelection,
    find_spec, sample_randomization,
};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

fn embedded() -> ObjectCatalog {
    ObjectCatalog::load(&ObjectsConfig::default()).expect("embedded catalog loads")
}

#[test]
fn embedded_objects_have_measured_extents_and_positive_definite_inertia() {
    let cat = embedded();
    assert_eq!(cat.objects().len(), 20);
    for o in cat.objects() {
        let want = find_spec(&o.name).expect("known").extents_mm;
        let aabb = o.shape.compute_local_aabb();
        let got = (aabb.maxs - aabb.mins) * 1e3;
        for k in 0..3 {
            assert!(
                (got[k] - want[k]).abs() < 0.05,
                "{}: axis {k}: {} mm vs {} mm",
                o.name,
                got[k],
                want[k]
            );
            assert!((o.extents[k] * 1e3 - want[k]).abs() < 0.05, "{}", o.name);
        }
        // The default `origin = "model"`: the box's centre lies where the model has it (`objects_origin.rs`).
        let c = (aabb.maxs + aabb.mins) * 0.5;
        let want =
            rapier3d::math::Vector::from_array(find_spec(&o.name).expect("known").bbox_centre_mm)
                * 1e-3;
        assert!(
            (c - want).abs().max_element() < 1e-5,
            "{} centre {c:?}, model's {want:?}",
            o.name
        );
        let mp = o.nominal_mass_properties();
        let i = mp.principal_inertia();
        assert!(
            mp.mass() > 0.0 && i.min_element() > 0.0,
            "{}: mass {} inertia {i:?}",
            o.name,
            mp.mass()
        );
        // Physical inertia: each principal moment is at most the sum of the other two.
        assert!(
            i.x <= i.y + i.z + 1e-9 && i.y <= i.x + i.z + 1e-9 && i.z <= i.x + i.y + 1e-9,
            "{}",
            o.name
        );
    }
}

#[test]
fn solid_box_inertia_matches_formula() {
    let cat = embedded();
    let poker = cat.get("poker").expect("poker");
    let mp = poker.nominal_mass_properties();
    let (a, b, c) = (0.092_f32, 0.061_f32, 0.022_f32);
    let m = 1000.0 * a * b * c;
    assert!((mp.mass() - m).abs() / m < 1e-4, "{} vs {m}", mp.mass());
    let mut want = [
        m * (b * b + c * c) / 12.0,
        m * (a * a + c * c) / 12.0,
        m * (a * a + b * b) / 12.0,
    ];
    let mut got = mp.principal_inertia().to_array();
    want.sort_by(f32::total_cmp);
    got.sort_by(f32::total_cmp);
    for k in 0..3 {
        assert!(
            (got[k] - want[k]).abs() / want[k] < 1e-3,
            "{got:?} vs {want:?}"
        );
    }
}

#[test]
fn shape_classes_of_the_embedded_catalog() {
    let cat = embedded();
    let class = |n: &str| cat.get(n).expect(n).class;
    for n in ["banana", "pen", "fork"] {
        assert_eq!(class(n), ShapeClass::Elongated, "{n}");
    }
    for n in ["poker", "plate", "scissors"] {
        assert_eq!(class(n), ShapeClass::Flat, "{n}");
    }
    for n in ["apple", "orange", "mug"] {
        assert_eq!(class(n), ShapeClass::Regular, "{n}");
    }
    // The 2-D features are finite, distinct per class and reproducible.
    let again = embedded();
    for (a, b) in cat.objects().iter().zip(again.objects()) {
        assert!(a.feature.iter().all(|x| x.is_finite()));
        assert_eq!(a.feature, b.feature, "{}", a.name);
    }
    let pen = cat.get("pen").expect("pen").feature;
    let apple = cat.get("apple").expect("apple").feature;
    let d = ((pen[0] - apple[0]).powi(2) + (pen[1] - apple[1]).powi(2)).sqrt();
    assert!(d > 0.3, "pen and apple features too close: {d}");
    assert!(
        cat.features().pca.explained_ratio() > 0.8,
        "{}",
        cat.features().pca.explained_ratio()
    );
}

#[test]
fn shape_classes_hold_for_other_sampling_seeds_and_sizes() {
    for (seed, points) in [(1, 512), (2, 1024), (3, 4096), (7, 2048), (9, 512)] {
        let cfg = ObjectsConfig {
            feature_seed: seed,
            feature_points: points,
            ..Default::default()
        };
        let cat = ObjectCatalog::load(&cfg).expect("load");
        for (names, want) in [
            (["banana", "pen", "fork"], ShapeClass::Elongated),
            (["poker", "plate", "scissors"], ShapeClass::Flat),
            (["apple", "orange", "mug"], ShapeClass::Regular),
        ] {
            for n in names {
                assert_eq!(
                    cat.get(n).expect(n).class,
                    want,
                    "{n} with seed {seed}, {points} points"
                );
            }
        }
    }
}

#[test]
fn meta_assignment_gives_each_training_object_n_envs() {
    let cat = embedded();
    let a = cat.assign_objects(SplitSelection::Train, 9 * 4);
    assert_eq!(a.len(), 36);
    for i in cat.split_indices(SplitSelection::Train) {
        assert_eq!(
            a.iter().filter(|&&x| x == i).count(),
            4,
            "{}",
            cat.objects()[i].name
        );
        assert_eq!(cat.objects()[i].split, Split::Train);
    }
    let cfg = ObjectsConfig {
        split: SplitSelection::Test,
        only: vec!["fork".into()],
        ..Default::default()
    };
    let one = ObjectCatalog::load(&cfg).expect("load");
    let fork = one.index_of("fork").expect("fork");
    assert_eq!(one.assign_selected(3), vec![fork; 3]);
}

#[test]
fn randomized_masses_stay_in_range_and_repeat_by_seed() {
    let cfg = RandomizationConfig::default();
    let draw = |seed: u64| {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        (0..2000)
            .map(|_| sample_randomization(&cfg, None, &mut rng))
            .collect::<Vec<_>>()
    };
    let a = draw(7);
    assert_eq!(a, draw(7));
    assert_ne!(a, draw(8));
    let (mut lo, mut hi) = (f32::INFINITY, 0.0_f32);
    let mut mean = 0.0;
    for p in &a {
        assert!((0.01..=0.1).contains(&p.mass), "mass {}", p.mass);
        assert!(
            p.principal_inertia
                .iter()
                .all(|i| (5e-5..=2e-4).contains(i)),
            "{:?}",
            p.principal_inertia
        );
        assert!((0.7..=1.3).contains(&p.friction) && (0.95..=1.05).contains(&p.scale));
        assert!(p.position_offset.iter().all(|x| x.abs() <= 0.01));
        lo = lo.min(p.mass);
        hi = hi.max(p.mass);
        mean += p.mass / a.len() as f32;
    }
    // Uniform on [0.01, 0.1]: mean 0.055, and 2000 draws reach both ends.
    assert!((mean - 0.055).abs() < 0.003, "mean {mean}");
    assert!(lo < 0.0115 && hi > 0.0985, "{lo} {hi}");
}

#[test]
fn scaled_shape_scales_extents() {
    let cat = embedded();
    let banana = cat.get("banana").expect("banana");
    let s = banana.scaled_shape(1.05).compute_local_aabb();
    let e = (s.maxs - s.mins).to_array();
    for k in 0..3 {
        assert!((e[k] - 1.05 * banana.extents[k]).abs() < 1e-5, "{e:?}");
    }
    assert_eq!(banana.num_pieces, 4);
}
