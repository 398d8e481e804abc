//! The contact manifolds a capsule (finger, forearm) gets against a box or a convex hull (palm, object pieces): the
//! clipped contacts (segment ends over the face, crossings of face edges) and the closest point, none twice. parry
//! 0.31.1 pushed each crossing of the capsule's segment with a face edge twice and, for convex hulls, the closest
//! point again after the clipped points it already was (`vendor/parry3d/PATCHES.md`); the duplicates doubled the
//! solver's contact rows. A disc resting on its 24-gon cap was held by four contacts on one side of it.

use rapier3d::math::{Pose, Vector};
use rapier3d::parry::query::{ContactManifold, DefaultQueryDispatcher, PersistentQueryDispatcher};
use rapier3d::parry::shape::{Capsule, ConvexPolyhedron, Cuboid, Shape};

/// The contact points (on shape 1, local frame) of `g1` at the origin against `g2` at the origin.
fn contacts(g1: &dyn Shape, g2: &dyn Shape) -> Vec<Vector> {
    let mut manifolds: Vec<ContactManifold<(), ()>> = Vec::new();
    DefaultQueryDispatcher
        .contact_manifolds(&Pose::IDENTITY, g1, g2, 0.002, &mut manifolds, &mut None)
        .expect("a supported pair");
    manifolds
        .iter()
        .flat_map(|m| m.points.iter().map(|p| p.local_p1))
        .collect()
}

/// The 10 cm box centred at the origin, as a cuboid and as a convex hull of its corners.
fn boxes() -> Vec<(&'static str, Box<dyn Shape>)> {
    let h = 0.05;
    let corners: Vec<Vector> = (0..8)
        .map(|k| {
            let s = |b: usize| if k & b == 0 { -h } else { h };
            Vector::new(s(1), s(2), s(4))
        })
        .collect();
    vec![
        ("cuboid", Box::new(Cuboid::new(Vector::splat(h)))),
        (
            "convex hull",
            Box::new(ConvexPolyhedron::from_convex_hull(&corners).expect("a box hull")),
        ),
    ]
}

/// A capsule of radius 1 cm lying along x on the box's top face, sunk 1 mm, from `x0` to `x1`.
fn lying_capsule(x0: f32, x1: f32) -> Capsule {
    let (r, z) = (0.01, 0.05 + 0.01 - 0.001);
    Capsule::new(Vector::new(x0, 0.0, z), Vector::new(x1, 0.0, z), r)
}

/// No two contacts at one point, and at most the two clipped ones plus the closest point.
fn assert_distinct(name: &str, case: &str, points: &[Vector]) {
    for (i, a) in points.iter().enumerate() {
        for b in &points[..i] {
            assert!(
                (*a - *b).length() > 1e-4,
                "{name}, {case}: two contacts at the same point {a:?} (all: {points:?})"
            );
        }
    }
    assert!(
        (2..=3).contains(&points.len()),
        "{name}, {case}: contacts {points:?}"
    );
}

#[test]
fn a_capsule_across_a_face_edge_gets_each_contact_once() {
    for (name, shape) in boxes() {
        // One end over the face, the segment leaving it across the +x edge: the end and the crossing.
        let points = contacts(shape.as_ref(), &lying_capsule(0.02, 0.08));
        assert_distinct(name, "across the edge", &points);
        assert!(
            points.iter().any(|p| (p.x - 0.05).abs() < 1e-4),
            "{name}: no contact at the edge crossing x = 0.05: {points:?}"
        );
    }
}

#[test]
fn a_capsule_lying_on_a_face_gets_each_end_once() {
    for (name, shape) in boxes() {
        let points = contacts(shape.as_ref(), &lying_capsule(-0.03, 0.03));
        assert_distinct(name, "on the face", &points);
        for x in [-0.03, 0.03] {
            assert!(
                points.iter().any(|p| (p.x - x).abs() < 1e-4),
                "{name}: no contact under the end x = {x}: {points:?}"
            );
        }
    }
}

#[test]
fn a_tilted_capsule_gets_its_deepest_point_once() {
    // The -x end sunk 1 mm, the +x end 1 mm above the face: the deepest point is the -x end, also a clipped contact.
    let r = 0.01;
    let capsule = Capsule::new(
        Vector::new(-0.03, 0.0, 0.05 + r - 0.001),
        Vector::new(0.03, 0.0, 0.05 + r + 0.001),
        r,
    );
    for (name, shape) in boxes() {
        let points = contacts(shape.as_ref(), &capsule);
        assert_distinct(name, "tilted", &points);
    }
}

/// A 24-sided prism (the hull of a disc: a cup's or a bowl's base) resting on a box on its cap gets its contacts
/// spread around the cap, so the box holds it up under its centre. A contact feature holds four vertices; parry
/// 0.31.1 took the cap's first four, a 45° arc on one side (`vendor/parry3d/PATCHES.md`, change 3).
#[test]
fn a_disc_resting_on_its_cap_is_held_around_its_rim() {
    let (r, h) = (0.04, 0.005);
    let rim: Vec<Vector> = (0..24)
        .flat_map(|j| {
            let a = std::f32::consts::TAU * j as f32 / 24.0;
            [-h, h].map(|z| Vector::new(r * a.cos(), r * a.sin(), z))
        })
        .collect();
    let disc = ConvexPolyhedron::from_convex_hull(&rim).expect("a prism hull");
    // The box's top face 0.5 mm into the disc's bottom cap.
    let slab = Cuboid::new(Vector::new(0.1, 0.1, 0.01));
    let mut manifolds: Vec<ContactManifold<(), ()>> = Vec::new();
    let slab_pose = Pose::from_translation(Vector::new(0.0, 0.0, -h - 0.01 + 0.0005));
    DefaultQueryDispatcher
        .contact_manifolds(&slab_pose, &disc, &slab, 0.002, &mut manifolds, &mut None)
        .expect("a supported pair");
    let points: Vec<Vector> = manifolds
        .iter()
        .flat_map(|m| m.points.iter().map(|p| p.local_p1))
        .collect();
    assert!(points.len() >= 3, "contacts {points:?}");
    let centroid = points.iter().copied().sum::<Vector>() / points.len() as f32;
    assert!(
        centroid.truncate().length() < 0.1 * r,
        "contacts off-centre (centroid {centroid:?}): {points:?}"
    );
    for p in &points {
        assert!(
            (p.z + h).abs() < 1e-4,
            "a contact off the bottom cap: {p:?}"
        );
    }
}
