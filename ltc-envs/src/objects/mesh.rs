//! The mesh collection: `models/<model>/model.urdf` and its collision mesh (`collision.obj`) from a copy of
//! pybullet-URDF-models.
//!
//! The URDF is parsed with `rapier3d-urdf` (only its parser: collider creation is switched off). The OBJ is read by
//! the small parser below rather than `rapier3d-meshloader`: the collection's collision meshes are already
//! convex decompositions, one `o convex_<k>` object per convex piece (bowl: 104 pieces, mug: 62), and the
//! `mesh-loader` 0.1 OBJ reader under `rapier3d-meshloader` 0.36 ignores `o` statements (it splits only on `g` and
//! `usemtl`), so it returns every piece merged into one mesh, whose convex hull would fill the bowl. Reading the
//! pieces keeps the authors' decomposition; each piece becomes one convex hull of a compound.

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
    Ok(UrdfInfo {
        mass: link.inertial.mass.value as f32,
        inertia: [i.ixx as f32, i.iyy as f32, i.izz as f32],
        collision_mesh: folder.join(filename),
        scale: Vector::new(s[0] as f32, s[1] as f32, s[2] as f32),
        rotation: Rotation::from_rotation_z(rpy[2] as f32)
            * Rotation::from_rotation_y(rpy[1] as f32)
            * Rotation::from_rotation_x(rpy[0] as f32),
        translation: Vector::new(xyz[0] as f32, xyz[1] as f32, xyz[2] as f32),
    })
}

/// Parses a Wavefront OBJ into pieces (one per `o`/`g` statement; a file without any is one piece). Each piece is
/// the list of vertices its faces use. Faces may use `v`, `v/vt`, `v//vn` and negative (relative) indices.
pub fn parse_obj_pieces(text: &str) -> Result<Vec<Vec<Vector>>, String> {
    let mut vertices: Vec<Vector> = Vec::new();
    let mut pieces: Vec<Vec<usize>> = vec![Vec::new()];
    for (lineno, line) in text.lines().enumerate() {
        let mut it = line.split_whitespace();
        match it.next() {
            Some("v") => {
                let c: Vec<f32> = it
                    .take(3)
                    .map(str::parse)
                    .collect::<Result<_, _>>()
                    .map_err(|e| format!("line {}: bad vertex: {e}", lineno + 1))?;
                if c.len() != 3 || c.iter().any(|x| !x.is_finite()) {
                    return Err(format!(
                        "line {}: a vertex needs 3 finite coordinates",
                        lineno + 1
                    ));
                }
                vertices.push(Vector::new(c[0], c[1], c[2]));
            }
            Some("o" | "g") if pieces.last().is_some_and(|p| !p.is_empty()) => {
                pieces.push(Vec::new())
            }
            Some("f") => {
                let current = pieces.last_mut().ok_or("internal: no piece")?;
                for tok in it {
                    let idx = face_index(tok, vertices.len())
                        .map_err(|e| format!("line {}: {e}", lineno + 1))?;
                    current.push(idx);
                }
            }
            _ => {}
        }
    }
    let out: Vec<Vec<Vector>> = pieces
        .into_iter()
        .filter(|p| !p.is_empty())
        .map(|mut p| {
            p.sort_unstable();
            p.dedup();
            p.into_iter().map(|i| vertices[i]).collect()
        })
        .collect();
    if out.is_empty() {
        return Err("no faces".into());
    }
    Ok(out)
}

fn face_index(tok: &str, num_vertices: usize) -> Result<usize, String> {
    let first = tok.split('/').next().unwrap_or("");
    let i: i64 = first
        .parse()
        .map_err(|_| format!("bad face index `{tok}`"))?;
    let n = num_vertices as i64;
    let zero_based = if i > 0 { i - 1 } else { n + i };
    if i == 0 || zero_based < 0 || zero_based >= n {
        return Err(format!(
            "face index {i} out of range (1..={n} vertices defined so far)"
        ));
    }
    Ok(zero_based as usize)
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
    fn bad_obj_is_reported_with_line() {
        assert!(
            parse_obj_pieces("v 0 0\n")
                .expect_err("bad")
                .contains("line 1")
        );
        assert!(
            parse_obj_pieces("v 0 0 0\nf 1 2 3\n")
                .expect_err("range")
                .contains("out of range")
        );
        assert_eq!(
            parse_obj_pieces("# nothing\n").expect_err("empty"),
            "no faces"
        );
    }
}
