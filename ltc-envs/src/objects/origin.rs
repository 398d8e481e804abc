//! `env.objects.origin`: the point of an object its rigid body's frame is placed at (the point the start pose sets,
//! the observation reports and the reward and success distance measure) and where its centre of mass sits.

use rapier3d::math::Vector;
use rapier3d::parry::shape::Capsule;
use serde::{Deserialize, Serialize};

/// The object body's reference point and centre of mass (`docs/physics.md`, "The object's reference point").
///
/// The authors place each object as an IsaacGym actor whose root is the URDF link origin, and their start poses and
/// goals refer to it (bidexhands-facts §7.2). The collection's fruit meshes have that origin at their bottom (apple
/// 35.5 mm below its bounding-box centre, pear 50 mm from it; `ObjectSpec::bbox_centre_mm`), most boxes and tools
/// at their centre.
///
/// Centre of mass under `model`: the URDF `<inertial><origin>`, which is the link origin (`xyz="0 0 0"`) in all 20
/// models. IsaacGym takes it unless `AssetOptions.override_com` is set; Bi-DexHands loads the catch objects with
/// `density = 500` as the only asset option (§1), and the authors rewrite the URDF's mass and inertia per env
/// (§7.5), which matters only when the URDF inertial is read. Not verified: their rebuttal's VHACD decomposition
/// (§7.6) means asset options beyond `density`, and PKU-MARL's VHACD options elsewhere also set `override_com`.
/// For the pear, peach and lemon the link origin lies 14–20 mm outside the mesh. `inertia_mode` still chooses only
/// the moments (with `shape`, the shape's moments about its own centroid, unshifted).
///
/// Under `model` the catch env's reset also moves an object that would start overlapping a hand out of it
/// (`catch/start.rs`); `bbox_centre` keeps the start exactly as before the key.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum ObjectOrigin {
    /// The model's own origin (the URDF link origin), centre of mass at the URDF `<inertial><origin>`: as in the
    /// authors' IsaacGym setup. A start overlapping a hand is moved out of it.
    #[default]
    Model,
    /// The centre of the collision mesh's bounding box, centre of mass at the shape's uniform-density centroid (the
    /// behaviour before this key existed; runs whose resolved config lacks it resume with it).
    BboxCentre,
}

impl ObjectOrigin {
    /// Lower-case name as written in configs.
    pub fn as_str(self) -> &'static str {
        match self {
            ObjectOrigin::Model => "model",
            ObjectOrigin::BboxCentre => "bbox_centre",
        }
    }
}

/// `env.objects.centre_of_mass`: where the object's centre of mass sits, apart from its reference point
/// ([`ObjectOrigin`]). Unset, it follows `origin` (`model` → `urdf`, `bbox_centre` → `shape`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CentreOfMass {
    /// The URDF `<inertial><origin>` (the link origin in all 20 models), as IsaacGym takes it without
    /// `AssetOptions.override_com`. For the fruits that is their bottom; for the pear, peach and lemon a point
    /// 14–20 mm outside the mesh.
    Urdf,
    /// The collision shape's uniform-density centroid, as IsaacGym computes it with `override_com` (and as a solid
    /// object of uniform density has it).
    Shape,
}

impl CentreOfMass {
    /// What an unset `centre_of_mass` means under `origin`.
    pub fn following(origin: ObjectOrigin) -> Self {
        match origin {
            ObjectOrigin::Model => CentreOfMass::Urdf,
            ObjectOrigin::BboxCentre => CentreOfMass::Shape,
        }
    }
}

/// Moves pieces (and their capsules) built centred at their bounding box into the model's frame, in which the
/// bounding-box centre is `bbox_centre` (metres).
pub(super) fn centred_to_model_frame(
    pieces: &mut [Vec<Vector>],
    capsules: &mut [Option<Capsule>],
    bbox_centre: Vector,
) {
    pieces.iter_mut().flatten().for_each(|p| *p += bbox_centre);
    for c in capsules.iter_mut().flatten() {
        c.segment.a += bbox_centre;
        c.segment.b += bbox_centre;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn origin_defaults_to_model_and_lists_its_values() {
        assert_eq!(ObjectOrigin::default(), ObjectOrigin::Model);
        #[derive(Debug, Deserialize)]
        struct T {
            origin: ObjectOrigin,
        }
        let t: T = toml::from_str("origin = \"bbox_centre\"").expect("parse");
        assert_eq!(t.origin, ObjectOrigin::BboxCentre);
        assert_eq!(t.origin.as_str(), "bbox_centre");
        let e = toml::from_str::<T>("origin = \"centre\"")
            .expect_err("unknown value")
            .to_string();
        assert!(
            e.contains("centre") && e.contains("`model`") && e.contains("`bbox_centre`"),
            "{e}"
        );
    }

    #[test]
    fn pieces_and_capsules_move_together() {
        let mut pieces = vec![vec![Vector::ZERO, Vector::X]];
        let mut caps = vec![Some(Capsule::new(Vector::ZERO, Vector::Y, 0.1)), None];
        let c = Vector::new(0.01, -0.02, 0.03);
        centred_to_model_frame(&mut pieces, &mut caps, c);
        assert_eq!(pieces[0], vec![c, Vector::X + c]);
        let cap = caps[0].expect("capsule");
        assert_eq!(
            (cap.segment.a, cap.segment.b, cap.radius),
            (c, Vector::Y + c, 0.1)
        );
    }
}
