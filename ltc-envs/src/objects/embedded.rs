//! The embedded default: each object built in code as convex pieces that keep its character (a curved capsule chain
//! for the banana, a flat box for the poker, a concave dish compound for the bowl, …), then scaled per axis to the
//! measured bounding box of its collision mesh (§8.2), centred at the origin. Builders work in millimetres; only the
//! proportions matter because of the final fit. With `objects.origin = "model"` the catalog then moves the pieces
//! into the model's own frame by the table's `bbox_centre_mm`, so the model origin lies where the mesh has it.

use rapier3d::math::Vector;
use rapier3d::parry::shape::Capsule;

use super::geometry::{capsule, cuboid, cylinder_z, dish, ellipsoid, fit_to_extents, sphere};
use super::table::ObjectSpec;

fn v(x: f32, y: f32, z: f32) -> Vector {
    Vector::new(x, y, z)
}

fn boxed(ext: [f32; 3]) -> Vec<Vec<Vector>> {
    vec![cuboid(Vector::ZERO, Vector::from_array(ext) * 0.5, 0.0)]
}

fn hull_of(parts: Vec<Vec<Vector>>) -> Vec<Vec<Vector>> {
    vec![parts.into_iter().flatten().collect()]
}

/// A capsule piece in builder units: segment end points and radius.
type Axis = (Vector, Vector, f32);

/// A banana: four capsules along a circular arc in the xy plane (chord 160, sagitta 38, radius 18.5).
fn banana() -> Vec<Axis> {
    let (half_chord, sag, r) = (80.0_f32, 38.0_f32, 18.5);
    let radius = (half_chord * half_chord + sag * sag) / (2.0 * sag);
    let half_angle = (half_chord / radius).asin();
    let centre = v(0.0, sag - radius, 0.0);
    let pts: Vec<Vector> = (0..5)
        .map(|i| {
            let a = -half_angle + 2.0 * half_angle * i as f32 / 4.0;
            centre + v(radius * a.sin(), radius * a.cos(), 0.0)
        })
        .collect();
    pts.windows(2).map(|w| (w[0], w[1], r)).collect()
}

/// The objects built from capsules alone (builder units): their pieces collide as capsule primitives.
fn capsule_axes(name: &str) -> Option<Vec<Axis>> {
    match name {
        "banana" => Some(banana()),
        "pen" => Some(vec![(v(-64.0, 0.0, 0.0), v(64.0, 0.0, 0.0), 8.5)]),
        _ => None,
    }
}

/// A cup or mug: base disc, 12 vertical wall sectors and a three-bar handle on +x.
fn cup(body_d: f32, height: f32, handle: f32) -> Vec<Vec<Vector>> {
    let r = 0.5 * body_d;
    let wall = 0.05 * body_d;
    let mut pieces = dish(r, r, height, wall, 12);
    let (z_lo, z_hi) = (0.25 * height, 0.8 * height);
    let t = 0.06 * height;
    let x_out = r + handle;
    pieces.push(cuboid(
        v(r + 0.5 * handle - 1.0, 0.0, z_hi),
        v(0.5 * handle + 1.0, 0.5 * t, 0.5 * t),
        0.0,
    ));
    pieces.push(cuboid(
        v(r + 0.5 * handle - 1.0, 0.0, z_lo),
        v(0.5 * handle + 1.0, 0.5 * t, 0.5 * t),
        0.0,
    ));
    pieces.push(cuboid(
        v(x_out - 0.5 * t, 0.0, 0.5 * (z_lo + z_hi)),
        v(0.5 * t, 0.5 * t, 0.5 * (z_hi - z_lo)),
        0.0,
    ));
    pieces
}

/// Scissors (long axis y): two thin crossing blades and two flat finger loops.
fn scissors() -> Vec<Vec<Vector>> {
    let blade = v(5.0, 55.0, 3.0);
    vec![
        cuboid(v(-3.0, 45.0, -3.0), blade, 0.06),
        cuboid(v(3.0, 45.0, 3.0), blade, -0.06),
        cuboid(v(-24.0, -70.0, -3.0), v(20.0, 31.0, 3.0), 0.0),
        cuboid(v(24.0, -70.0, 3.0), v(20.0, 31.0, 3.0), 0.0),
        cuboid(v(-6.0, -20.0, -3.0), v(6.0, 25.0, 3.0), 0.0),
        cuboid(v(6.0, -20.0, 3.0), v(6.0, 25.0, 3.0), 0.0),
    ]
}

/// A fork (long axis x): handle, a neck rising to the raised head, the head and four tines.
fn fork() -> Vec<Vec<Vector>> {
    let mut pieces = vec![cuboid(v(-44.0, 0.0, 0.0), v(55.0, 6.0, 2.0), 0.0)];
    let neck_a = cuboid(v(11.0, 0.0, 0.0), v(0.1, 4.0, 2.0), 0.0);
    let neck_b = cuboid(v(30.0, 0.0, 8.0), v(0.1, 6.0, 1.5), 0.0);
    pieces.push(neck_a.into_iter().chain(neck_b).collect());
    pieces.push(cuboid(v(42.5, 0.0, 8.0), v(12.5, 14.0, 1.5), 0.0));
    for y in [-11.5, -4.0, 4.0, 11.5] {
        pieces.push(cuboid(v(77.0, y, 10.0), v(22.0, 2.0, 1.25), 0.0));
    }
    pieces
}

/// A stapler (long axis x): base plate, hinge block at the back and the upper arm.
fn stapler() -> Vec<Vec<Vector>> {
    vec![
        cuboid(v(0.0, 0.0, -15.0), v(32.0, 14.5, 7.0), 0.0),
        cuboid(v(-27.0, 0.0, -4.0), v(5.0, 11.0, 4.0), 0.0),
        cuboid(v(-2.0, 0.0, 9.0), v(30.0, 11.0, 13.0), 0.0),
    ]
}

/// A detergent bottle: box body and an off-centre cylindrical cap.
fn washer() -> Vec<Vec<Vector>> {
    vec![
        cuboid(v(0.0, 0.0, -16.0), v(48.0, 28.5, 110.0), 0.0),
        cylinder_z(v(20.0, 0.0, 110.0), 15.0, 16.0),
    ]
}

/// The convex pieces of object `spec`, fitted to its measured extents (metres, centred at the origin).
pub fn embedded_pieces(spec: &ObjectSpec) -> Vec<Vec<Vector>> {
    embedded_object(spec).0
}

/// [`embedded_pieces`] and, per piece, the exact capsule it samples where the object is built from capsules (the
/// banana, the pen) and the fit to the measured extents scales all three axes alike (within 0.1 %; a non-uniform
/// scale would turn a capsule into something else); `None` for every other piece.
pub fn embedded_object(spec: &ObjectSpec) -> (Vec<Vec<Vector>>, Vec<Option<Capsule>>) {
    let e = spec.extents_mm;
    let axes = capsule_axes(spec.name);
    let built_from_capsules = axes
        .as_ref()
        .map(|axes| axes.iter().map(|&(a, b, r)| capsule(a, b, r)).collect());
    let mut pieces = built_from_capsules.unwrap_or_else(|| match spec.name {
        "apple" | "peach" | "orange" => vec![ellipsoid(Vector::ZERO, Vector::from_array(e) * 0.5)],
        "lemon" => hull_of(vec![
            ellipsoid(Vector::ZERO, v(26.0, 29.5, 27.0)),
            sphere(v(30.5, 0.0, 0.0), 5.0),
            sphere(v(-30.5, 0.0, 0.0), 5.0),
        ]),
        "strawberry" => hull_of(vec![
            sphere(v(0.0, 0.0, 6.0), 23.0),
            sphere(v(0.0, 0.0, -17.0), 6.0),
        ]),
        "pear" => hull_of(vec![
            sphere(v(0.0, -17.0, 0.0), 33.0),
            sphere(v(0.0, 28.0, 0.0), 22.0),
        ]),
        "mug" => cup(94.0, 82.0, 24.0),
        "cup" => cup(82.0, 68.0, 25.0),
        "bowl" => dish(40.0, 81.0, 56.0, 5.0, 16),
        "plate" => dish(60.0, 93.0, 26.0, 4.0, 20),
        "scissors" => scissors(),
        "fork" => fork(),
        "stapler" => stapler(),
        "washer" => washer(),
        // poker (card box), pie (snack box), sugar (stick pack box), remote: boxes.
        _ => boxed(e),
    });
    let (centre, scale) = fit_to_extents(&mut pieces, Vector::from_array(e) * 1e-3);
    let uniform = scale.max_element() - scale.min_element() <= 1e-3 * scale.max_element();
    let capsules = match axes {
        Some(axes) if uniform => {
            let k = (scale.x + scale.y + scale.z) / 3.0;
            axes.into_iter()
                .map(|(a, b, r)| {
                    Some(Capsule::new(
                        (a - centre) * scale,
                        (b - centre) * scale,
                        r * k,
                    ))
                })
                .collect()
        }
        _ => vec![None; pieces.len()],
    };
    (pieces, capsules)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::objects::geometry::bounds;
    use crate::objects::table::OBJECT_SPECS;

    #[test]
    fn every_embedded_object_has_its_measured_extents() {
        for s in &OBJECT_SPECS {
            let (lo, hi) = bounds(&embedded_pieces(s));
            let got = (hi - lo) * 1e3;
            let want = Vector::from_array(s.extents_mm);
            assert!(
                (got - want).abs().max_element() < 0.01,
                "{}: {got:?} vs {want:?}",
                s.name
            );
        }
    }

    #[test]
    fn compounds_keep_their_character() {
        let count =
            |n: &str| embedded_pieces(crate::objects::table::find_spec(n).expect("known")).len();
        assert_eq!(count("banana"), 4);
        assert_eq!(count("bowl"), 17);
        assert_eq!(count("poker"), 1);
        assert!(count("mug") > 10 && count("scissors") >= 4 && count("fork") >= 6);
    }
}
