//! Catalog objects in rapier: dropped on a flat, box-shaped stand-in for the palm, each object settles without
//! tunnelling or jitter, with nominal and randomized physical parameters, under both `objects.origin` values (the
//! model origin moves the centre of mass: see the two tests' exceptions). Bodies use the config's damping
//! (angular 0.5 /s, see `ObjectsConfig::angular_damping`); rapier's default 1/60 s step, one step per control step.

use ltc_envs::objects::{
    CatalogObject, ObjectCatalog, ObjectOrigin, ObjectParams, ObjectsConfig, sample_randomization,
};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rapier3d::prelude::*;

/// Top surface of the palm box (2 cm thick, centred at the origin), metres.
const PALM_TOP: f32 = 0.01;
/// Half-width of the palm box: wide, so that an object which rolls after impact stays on it.
const PALM_HALF: f32 = 0.5;

struct Trace {
    /// Lowest point of the object over the whole run (metres).
    min_bottom: f32,
    /// Final lowest point.
    final_bottom: f32,
    /// Largest linear / angular speed over the last second.
    late_speed: f32,
    late_spin: f32,
    /// Largest displacement of the centre over the last second (metres).
    late_drift: f32,
    /// Whether the object rolled off the palm's footprint (recording stops then).
    left_palm: bool,
}

/// Lowest z of all colliders of `body` in the world: their hull vertices, or a capsule's lower end minus its radius.
fn lowest_point(world: &PhysicsWorld, body: RigidBodyHandle) -> f32 {
    world.bodies[body]
        .colliders()
        .iter()
        .filter_map(|h| {
            let c = &world.colliders[*h];
            let pose = c.position();
            if let Some(cap) = c.shape().as_capsule() {
                let (a, b) = (*pose * cap.segment.a, *pose * cap.segment.b);
                return Some(a.z.min(b.z) - cap.radius);
            }
            let hull = ltc_envs::objects::polyhedron_of(c.shape())?;
            Some(
                hull.points()
                    .iter()
                    .map(|p| (pose * *p).z)
                    .fold(f32::INFINITY, f32::min),
            )
        })
        .fold(f32::INFINITY, f32::min)
}

fn drop_on_palm(object: &CatalogObject, params: &ObjectParams) -> Trace {
    drop_with(object, params, 0.05, 0.0, 1)
}

/// Drops `object` with its lowest point `height` above the palm and initial downward speed `speed` (m/s), for 4 s
/// of 1/60 s control steps split into `substeps` rapier steps. Recording stops if the object rolls off the palm.
fn drop_with(
    object: &CatalogObject,
    params: &ObjectParams,
    height: f32,
    speed: f32,
    substeps: usize,
) -> Trace {
    let cfg = ObjectsConfig::default();
    let mut world = PhysicsWorld::new();
    world.gravity = Vector::new(0.0, 0.0, -9.81);
    world.integration_parameters.dt = 1.0 / (60.0 * substeps as f32);
    let palm = ColliderBuilder::cuboid(PALM_HALF, PALM_HALF, 0.01)
        .friction(1.0)
        .build();
    world.insert_collider(palm, None);
    // The body origin is `bbox_centre` off the bounding box's centre (the model's origin under `origin = "model"`).
    let below_origin = (0.5 * object.extents[2] - object.bbox_centre[2]) * params.scale;
    let start = Vector::new(0.0, 0.0, PALM_TOP + below_origin + height);
    let body = world.insert_body(
        cfg.body_builder()
            .translation(start)
            .linvel(Vector::new(0.0, 0.0, -speed)),
    );
    for c in object.colliders(params) {
        world.insert_collider(c, Some(body));
    }
    let steps = 480 * substeps; // 8 s
    let mut trace = Trace {
        min_bottom: f32::INFINITY,
        final_bottom: 0.0,
        late_speed: 0.0,
        late_spin: 0.0,
        late_drift: 0.0,
        left_palm: false,
    };
    let mut late_start = None;
    for step in 0..steps {
        world.step();
        let centre = world.bodies[body].translation();
        if centre.x.abs().max(centre.y.abs()) > PALM_HALF - 0.1 {
            trace.left_palm = true;
            break;
        }
        let bottom = lowest_point(&world, body);
        trace.min_bottom = trace.min_bottom.min(bottom);
        trace.final_bottom = bottom;
        let rb = &world.bodies[body];
        if step >= steps - 60 * substeps {
            let p = rb.translation();
            let p0 = *late_start.get_or_insert(p);
            trace.late_speed = trace.late_speed.max(rb.linvel().length());
            trace.late_spin = trace.late_spin.max(rb.angvel().length());
            trace.late_drift = trace.late_drift.max((p - p0).length());
        }
    }
    trace
}

/// Resting checks. Transient penetration is bounded by `max_dip`: rapier steps discretely (1/60 s here), so an
/// impact may sink up to about one step of travel before the contact pushes back (measured: ≤ 1.1 mm for most
/// objects dropped from 5 cm, 10.6 mm for the pear, whose narrow end swings down fast as it topples).
fn check(name: &str, t: &Trace, max_dip: f32) {
    eprintln!(
        "{name}: lowest {:.4} m, final {:.4} m, late speed {:.1e} m/s, spin {:.1e} rad/s, drift {:.1e} m",
        t.min_bottom, t.final_bottom, t.late_speed, t.late_spin, t.late_drift
    );
    assert!(!t.left_palm, "{name} rolled off the palm");
    assert!(
        t.min_bottom > PALM_TOP - max_dip,
        "{name} sank into the palm: lowest point {} m",
        t.min_bottom
    );
    // Rapier leaves up to `normalized_allowed_linear_error` (1 mm) of penetration uncorrected.
    assert!(
        (t.final_bottom - PALM_TOP).abs() < 1.5e-3,
        "{name} not resting on the palm: bottom {} m",
        t.final_bottom
    );
    assert!(
        t.late_speed < 5e-3 && t.late_spin < 5e-2,
        "{name} jitters: {} m/s, {} rad/s",
        t.late_speed,
        t.late_spin
    );
    assert!(
        t.late_drift < 5e-4,
        "{name} drifts {} m in the last second",
        t.late_drift
    );
}

/// The embedded catalog with `origin`.
fn catalog(origin: ObjectOrigin) -> ObjectCatalog {
    ObjectCatalog::load(&ObjectsConfig {
        origin,
        ..ObjectsConfig::default()
    })
    .expect("catalog")
}

/// Under `model` the pear's centre of mass is its model origin, 23 mm outside its hull at the bottom edge: it comes
/// to rest on the palm but keeps rocking (measured: 2.6 cm/s, 1.8 rad/s, 5 mm drift in the 8th second), so its
/// jitter checks are left out there.
#[test]
fn every_embedded_object_settles_on_a_flat_palm() {
    for origin in [ObjectOrigin::BboxCentre, ObjectOrigin::Model] {
        let cat = catalog(origin);
        let nominal = ObjectParams {
            scale: 1.0,
            ..ObjectParams::nominal(&ObjectsConfig::default().randomization)
        };
        let mut deep = Vec::new();
        for o in cat.objects() {
            let mut t = drop_on_palm(o, &nominal);
            if origin == ObjectOrigin::Model && o.name == "pear" {
                assert!(
                    t.late_spin < 2.5 && t.late_drift < 0.01,
                    "pear rocks more: {}",
                    t.late_spin
                );
                (t.late_speed, t.late_spin, t.late_drift) = (0.0, 0.0, 0.0);
            }
            check(&format!("{} ({})", o.name, origin.as_str()), &t, 0.012);
            if t.min_bottom < PALM_TOP - 0.002 {
                deep.push(o.name.clone());
            }
        }
        // Only the toppling pear dips more than 2 mm.
        assert!(deep.len() <= 1, "objects dipping more than 2 mm: {deep:?}");
    }
}

/// Thrown objects: while an object is over the palm its lowest point never goes deeper than 1 cm into it (half the
/// palm's thickness, beyond which a contact would push it out below), and every object that stays over the palm
/// ends resting on top. At 15 m/s a 1/60 s step travels 25 cm, more than ten times the palm's thickness, yet
/// rapier's speculative contacts (prediction distance 2 cm by default) stop every object on the palm without CCD.
/// (Measured while writing this test: `ccd_enabled(true)` changed nothing here, and `soft_ccd_prediction(0.1)`
/// left the pen resting 17 mm deep inside the palm — do not use soft CCD for the catch.)
///
/// Under `model` the fruits turn about their model origin at or outside their bottom, and a part swinging down on
/// impact dips deeper for a step (measured into the 2 cm palm at 15 m/s: pear 37 mm, lemon 24, orange 18, peach
/// 14, apple 12; at 4 m/s pear 16, lemon 13, the others ≤ 4; under `bbox_centre` at most 8 mm; CCD changes
/// nothing); they still end on top, so the transient bound is 4 cm there.
#[test]
fn thrown_objects_do_not_tunnel_through_the_palm() {
    for (origin, max_dip) in [
        (ObjectOrigin::BboxCentre, 0.01),
        (ObjectOrigin::Model, 0.04),
    ] {
        let cat = catalog(origin);
        let nominal = ObjectParams {
            scale: 1.0,
            ..ObjectParams::nominal(&ObjectsConfig::default().randomization)
        };
        for o in cat.objects() {
            for speed in [4.0, 15.0] {
                let t = drop_with(o, &nominal, 0.2, speed, 1);
                let name = format!("{} ({}) at {speed} m/s", o.name, origin.as_str());
                assert!(
                    t.min_bottom > PALM_TOP - max_dip,
                    "{name} went into the palm: {} m",
                    t.min_bottom
                );
                // A round object may bounce and roll off the palm's edge; if it stayed, it rests on top.
                assert!(
                    t.left_palm || (t.final_bottom - PALM_TOP).abs() < 1.5e-3,
                    "{name} did not end on the palm: {} m",
                    t.final_bottom
                );
            }
        }
    }
}

#[test]
fn randomized_light_and_heavy_instances_settle() {
    let cfg = ObjectsConfig::default();
    let cat = ObjectCatalog::load(&cfg).expect("catalog");
    let fixed = ltc_envs::objects::RandomizationConfig {
        random_orientation: false,
        ..cfg.randomization.clone()
    };
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for name in ["poker", "banana", "mug", "bowl", "scissors"] {
        let o = cat.get(name).expect(name);
        for _ in 0..3 {
            let p = sample_randomization(&fixed, None, &mut rng);
            let t = drop_on_palm(o, &p);
            check(
                &format!("{name} (mass {:.3} kg, scale {:.3})", p.mass, p.scale),
                &t,
                0.003,
            );
        }
        for mass in [0.01, 0.1] {
            let p = ObjectParams {
                mass,
                ..ObjectParams::nominal(&fixed)
            };
            check(&format!("{name} at {mass} kg"), &drop_on_palm(o, &p), 0.003);
            let physical = ObjectParams {
                inertia_from_shape: true,
                ..p
            };
            check(
                &format!("{name} at {mass} kg, shape inertia"),
                &drop_on_palm(o, &physical),
                0.003,
            );
        }
    }
}

/// Canary for the rapier 0.36.1 defect that makes `CatalogObject::colliders` attach one collider per piece instead
/// of one compound: two boxes 8 mm apart in height, as a compound on one body, rest with the lower box sunk about
/// 3 mm into the palm; the same boxes as two colliders of the body rest on it. If this test fails because the
/// compound rests correctly, rapier has fixed the defect and a compound collider would do.
#[test]
fn rapier_compound_with_a_height_step_sinks_but_separate_colliders_do_not() {
    let half = Vector::new(0.02, 0.01, 0.004);
    let offsets = [
        Vector::new(-0.03, 0.0, -0.004),
        Vector::new(0.03, 0.0, 0.004),
    ];
    let lowest_box = |compound: bool| {
        let mut world = PhysicsWorld::new();
        world.gravity = Vector::new(0.0, 0.0, -9.81);
        world.insert_collider(
            ColliderBuilder::cuboid(PALM_HALF, PALM_HALF, 0.01).build(),
            None,
        );
        let body =
            world.insert_body(RigidBodyBuilder::dynamic().translation(Vector::new(0.0, 0.0, 0.05)));
        if compound {
            let parts = offsets.iter().map(|o| {
                (
                    Pose::from_translation(*o),
                    SharedShape::cuboid(half.x, half.y, half.z),
                )
            });
            world.insert_collider(
                ColliderBuilder::compound(parts.collect()).density(100.0),
                Some(body),
            );
        } else {
            for o in offsets {
                world.insert_collider(
                    ColliderBuilder::cuboid(half.x, half.y, half.z)
                        .translation(o)
                        .density(100.0),
                    Some(body),
                );
            }
        }
        for _ in 0..240 {
            world.step();
        }
        let pose = *world.bodies[body].position();
        offsets
            .iter()
            .map(|o| {
                SharedShape::cuboid(half.x, half.y, half.z)
                    .compute_aabb(&(pose * Pose::from_translation(*o)))
                    .mins
                    .z
            })
            .fold(f32::INFINITY, f32::min)
    };
    let (compound, separate) = (lowest_box(true), lowest_box(false));
    assert!(
        compound < PALM_TOP - 0.002,
        "compound now rests correctly ({compound} m): rapier fixed the defect"
    );
    assert!(
        (separate - PALM_TOP).abs() < 1e-3,
        "separate colliders should rest on the palm: {separate} m"
    );
}
