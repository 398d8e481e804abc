//! The mesh collection: `models/<model>/model.urdf` and its collision mesh (`collision.obj`) from a copy of
//! pybullet-URDF-models.
//!
//! The URDF is parsed with `rapier3d-urdf` (only its parser: collider creation is switched off), the OBJ with
//! `tobj`. The collection's collision meshes are already convex decompositions, one `o convex_<k>` object per
//! convex piece (bowl: 104 pieces, mug: 62); `tobj` returns each object as its own model, and each piece becomes one
//! convex hull of a compound, so the authors' decomposition is kept. (The OBJ reader under `rapier3d-meshloader`
//! splits only on `g` and `usemtl` and would merge the pieces into one mesh, whose hull would fill the bowl.)

use std::path::{Path, PathBuf};

use rapier3d::math::{Rotation, Vector};
use rapier3d_urdf::urdf_rs::Geometry;
use rapier3d_urdf::{UrdfLoaderOptions, UrdfRobot};

use super::error::{ObjectError, ObjectResult};

/// What the URDF says about a model (mass and inertia are informative only: every URDF of the collection carries the
/// same placeholder 0.1 kg, and the catalog randomizes both).
#[derive(Debug, Clone, PartialEq)]
pub struct UrdfInfo {
    /// Mass from `<inertial>`, kg.
    pub mass: f32,
    /// Diagonal of the inertia tensor from `<inertial>`, kg·m².
    pub inertia: [f32; 3],
    /// Centre of mass: the translation of `<inertial><origin xyz>`, metres in the link frame (its `rpy`, the
    /// principal axes, is not read; it is zero in every model of the collection).
    pub inertial_origin: Vector,
    /// The collision mesh file, resolved against the URDF's folder.
    pub collision_mesh: PathBuf,
    /// Per-axis mesh scale from `<mesh scale>`.
    pub scale: Vector,
    /// Rotation of the collision `<origin rpy>`.
    pub rotation: Rotation,
    /// Translation of the collision `<origin xyz>`, metres.
    pub translation: Vector,
}

/// The folder holding the model folders: `dir/models` if that exists, else `dir` itself.
pub fn models_root(dir: &Path) -> PathBuf {
    let nested = dir.join("models");
    if nested.is_dir() {
        nested
    } else {
        dir.to_path_buf()
    }
}

fn malformed(object: &str, path: &Path, message: impl Into<String>) -> ObjectError {
    ObjectError::Malformed {
        object: object.into(),
        path: path.to_path_buf(),
        message: message.into(),
    }
}

/// Reads `urdf_path` and returns its first link's inertial and collision mesh.
pub fn read_urdf(object: &str, urdf_path: &Path) -> ObjectResult<UrdfInfo> {
    let text = std::fs::read_to_string(urdf_path).map_err(|source| ObjectError::Io {
        object: object.into(),
        path: urdf_path.to_path_buf(),
        source,
    })?;
    let folder = urdf_path.parent().unwrap_or_else(|| Path::new("."));
    let options = UrdfLoaderOptions {
        create_colliders_from_collision_shapes: false,
        create_colliders_from_visual_shapes: false,
        ..Default::default()
    };
    let (_, robot) = UrdfRobot::from_str(&text, options, folder)
        .map_err(|e| malformed(object, urdf_path, e.to_string()))?;
    let link = robot
        .links
        .first()
        .ok_or_else(|| malformed(object, urdf_path, "no <link>"))?;
    let collision = link
        .collision
        .first()
        .ok_or_else(|| malformed(object, urdf_path, "link has no <collision>"))?;
    let Geometry::Mesh { filename, scale } = &collision.geometry else {
        return Err(malformed(
            object,
            urdf_path,
            "the <collision> geometry is not a <mesh>",
        ));
    };
    let s = scale.as_ref().map_or([1.0; 3], |s| s.0);
    let (xyz, rpy) = (collision.origin.xyz.0, collision.origin.rpy.0);
    let i = &link.inertial.inertia;
    let com = link.inertial.origin.xyz.0;
    Ok(UrdfInfo {
        mass: link.inertial.mass.value as f32,
        inertia: [i.ixx as f32, i.iyy as f32, i.izz as f32],
        inertial_origin: Vector::new(com[0] as f32, com[1] as f32, com[2] as f32),
        collision_mesh: folder.join(filename),
        scale: Vector::new(s[0] as f32, s[1] as f32, s[2] as f32),
        rotation: Rotation::from_rotation_z(rpy[2] as f32)
            * Rotation::from_rotation_y(rpy[1] as f32)
            * Rotation::from_rotation_x(rpy[0] as f32),
        translation: Vector::new(xyz[0] as f32, xyz[1] as f32, xyz[2] as f32),
    })
}

/// Parses a Wavefront OBJ into pieces with `tobj`: one piece per `o`/`g` statement that has faces (a file without
/// any is one piece), each the vertices its faces use, in the order the faces first use them. Faces may use `v`,
/// `v/vt`, `v//vn` and negative (relative) indices; materials, points and lines are ignored.
pub fn parse_obj_pieces(text: &str) -> Result<Vec<Vec<Vector>>, String> {
    let options = tobj::LoadOptions {
        single_index: false,
        triangulate: false,
        ignore_points: true,
        ignore_lines: true,
    };
    let (models, _) = tobj::load_obj_buf(&mut text.as_bytes(), &options, |_| {
        Ok((Vec::new(), Default::default()))
    })
    .map_err(|e| format!("not a readable OBJ: {e}"))?;
    let mut pieces = Vec::with_capacity(models.len());
    for model in models.iter().filter(|m| !m.mesh.positions.is_empty()) {
        let xyz = &model.mesh.positions;
        if xyz.iter().any(|x| !x.is_finite()) {
            return Err(format!(
                "object `{}`: a vertex has a non-finite coordinate",
                model.name
            ));
        }
        pieces.push(
            xyz.chunks_exact(3)
                .map(|c| Vector::new(c[0], c[1], c[2]))
                .collect(),
        );
    }
    if pieces.is_empty() {
        return Err("no faces".into());
    }
    Ok(pieces)
}

/// Loads the convex pieces of model `model` (object `object`) from the collection at `dir`, in the URDF's frame
/// (metres, mesh scale and collision origin applied). Returns the pieces and the URDF information.
pub fn load_model_pieces(
    object: &str,
    model: &str,
    dir: &Path,
) -> ObjectResult<(Vec<Vec<Vector>>, UrdfInfo)> {
    let urdf_path = models_root(dir).join(model).join("model.urdf");
    let info = read_urdf(object, &urdf_path)?;
    let mesh_path = &info.collision_mesh;
    let text = std::fs::read_to_string(mesh_path).map_err(|source| ObjectError::Io {
        object: object.into(),
        path: mesh_path.clone(),
        source,
    })?;
    let mut pieces = parse_obj_pieces(&text).map_err(|m| malformed(object, mesh_path, m))?;
    for p in pieces.iter_mut().flatten() {
        *p = info.rotation * (*p * info.scale) + info.translation;
    }
    tracing::debug!(object, model, pieces = pieces.len(), path = %mesh_path.display(), "loaded collision mesh");
    Ok((pieces, info))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn obj_objects_become_pieces() {
        let text = "o a\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 2 4\nf 1 3 4\nf 2 3 4\n\
                    o b\nv 5 0 0\nv 6 0 0\nv 5 1 0\nv 5 0 1\nf 5//5 6//6 7//7\nf -4 -3 -1\n";
        let p = parse_obj_pieces(text).expect("parse");
        assert_eq!(p.len(), 2);
        assert_eq!(p[0].len(), 4);
        assert_eq!(p[1].len(), 4);
        assert_eq!(p[1][0], Vector::new(5.0, 0.0, 0.0));
    }

    #[test]
    fn bad_obj_is_reported() {
        for (text, what) in [
            ("v 0 0\n", "a vertex with two coordinates"),
            ("v 0 0 0\nf 1 2 3\n", "a face index out of range"),
            (
                "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 x 3\n",
                "a face index that is not a number",
            ),
        ] {
            let e = parse_obj_pieces(text).expect_err(what);
            assert!(e.starts_with("not a readable OBJ"), "{what}: {e}");
        }
        let e = parse_obj_pieces("v nan 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").expect_err("nan");
        assert!(e.contains("non-finite"), "{e}");
        assert_eq!(
            parse_obj_pieces("# nothing\n").expect_err("empty"),
            "no faces"
        );
    }
}
