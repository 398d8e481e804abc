//! The episode as Wavefront OBJ files, one per frame (`frame_0000.obj`, …) sharing `replay.mtl` (one material per
//! owner colour), for stepping through in a free viewer (`f3d --up=+Z DIR`, then the arrow keys).

use std::fmt::Write as _;
use std::path::Path;

use anyhow::{Context, Result};

use super::mesh::{Material, Part};

/// The material library file's name.
pub const MTL: &str = "replay.mtl";

/// The `.mtl` text: each material's diffuse colour (linear 0–1 of the sRGB bytes) and a matching ambient.
fn mtl_text() -> String {
    let mut s = String::from("# ltc-bench replay materials\n");
    for m in Material::ALL {
        let [r, g, b] = m.colour().map(|c| f32::from(c) / 255.0);
        let _ = write!(
            s,
            "newmtl {}\nKa {:.3} {:.3} {:.3}\nKd {r:.3} {g:.3} {b:.3}\nd 1\nillum 1\n\n",
            m.name(),
            0.3 * r,
            0.3 * g,
            0.3 * b
        );
    }
    s
}

/// One frame's OBJ text: an object per part (`o <material>_<k>`), vertices in world metres (z up).
pub fn obj_text(parts: &[&Part], title: &str) -> String {
    let mut s = format!("# {title}\nmtllib {MTL}\n");
    let mut base = 1;
    for (k, p) in parts.iter().enumerate() {
        let _ = writeln!(
            s,
            "o {}_{k}\nusemtl {}",
            p.material.name(),
            p.material.name()
        );
        for v in &p.points {
            let _ = writeln!(s, "v {:.5} {:.5} {:.5}", v[0], v[1], v[2]);
        }
        for f in &p.faces {
            let _ = writeln!(s, "f {} {} {}", f[0] + base, f[1] + base, f[2] + base);
        }
        base += p.points.len();
    }
    s
}

/// Writes `replay.mtl` and `frame_<k>.obj` for each frame of `frames` (its parts and title) into `dir`.
pub fn write_frames<'a>(
    dir: &Path,
    frames: impl IntoIterator<Item = (Vec<&'a Part>, String)>,
) -> Result<usize> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    ltc_core::write_atomic(&dir.join(MTL), mtl_text().as_bytes())?;
    let mut n = 0;
    for (k, (parts, title)) in frames.into_iter().enumerate() {
        let path = dir.join(format!("frame_{k:04}.obj"));
        ltc_core::write_atomic(&path, obj_text(&parts, &title).as_bytes())?;
        n += 1;
    }
    Ok(n)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn indices_are_one_based_and_continue_across_parts() {
        let tri = |m| Part {
            material: m,
            points: vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]],
            faces: vec![[0, 1, 2]],
        };
        let (a, b) = (tri(Material::Thrower), tri(Material::Object));
        let text = obj_text(&[&a, &b], "t");
        let faces: Vec<&str> = text.lines().filter(|l| l.starts_with("f ")).collect();
        assert_eq!(faces, ["f 1 2 3", "f 4 5 6"]);
        assert!(
            text.contains("usemtl object") && text.contains("mtllib replay.mtl"),
            "{text}"
        );
        assert!(mtl_text().contains("newmtl catcher"));
    }
}
