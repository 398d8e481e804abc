//! One picture of a scene: the parts through the camera into a 2× supersampled canvas, Lambert-shaded under a
//! fixed key light, shrunk to the output size, with caption lines on top.

use anyhow::{Result, anyhow};
use plotters::prelude::*;

use super::camera::{Camera, Inset, v3};
use super::mesh::{Material, Part};
use super::raster::{Canvas, shade};

/// Supersampling factor per axis (anti-aliasing).
pub const SUPERSAMPLE: usize = 2;
/// Sky colour behind the scene.
pub const BACKGROUND: [u8; 3] = [228, 235, 243];
/// Share of a surface's colour it keeps facing away from the light.
pub const AMBIENT: f32 = 0.35;
/// Direction towards the key light (world; up and in front of the default view).
pub const KEY_LIGHT: [f32; 3] = [0.45, -0.6, 1.0];
/// Where the camera looks from (towards the eye; world): a three-quarter view from above.
pub const VIEW_FROM: [f32; 3] = [1.0, -0.55, 0.7];
/// Vertical field of view, degrees.
pub const FOV_DEG: f32 = 40.0;

/// The unit normal of a triangle wound counter-clockwise seen from outside.
fn normal(t: [[f32; 3]; 3]) -> [f32; 3] {
    v3::unit(v3::cross(v3::sub(t[1], t[0]), v3::sub(t[2], t[0])))
}

/// The colour of a surface of `m` with unit normal `n` under the key light; floor surfaces face up.
pub fn lit(m: Material, n: [f32; 3]) -> [u8; 3] {
    let n = if m.on_floor() { [0.0, 0.0, 1.0] } else { n };
    shade(m.colour(), n, v3::unit(KEY_LIGHT), AMBIENT)
}

/// Height of the drawn shadows above the floor, metres (above the tiles, so the z-buffer keeps them).
const SHADOW_LIFT: f32 = 1e-3;

/// The parts drawn through `cam` (built for `size × SUPERSAMPLE` pixels) and shrunk to `size` × `size` RGB bytes.
/// Every part above the floor also casts a shadow straight down onto it (a depth cue for height).
pub fn render(parts: &[&Part], cam: &Camera, size: u32) -> Vec<u8> {
    let side = size as usize * SUPERSAMPLE;
    let mut canvas = Canvas::new(side, side, BACKGROUND);
    let shadow = lit(Material::Shadow, [0.0, 0.0, 1.0]);
    for part in parts {
        let on_floor = part.material.on_floor();
        for t in part.triangles() {
            canvas.draw(cam, t, lit(part.material, normal(t)));
            if !on_floor {
                canvas.draw(cam, t.map(|[x, y, _]| [x, y, SHADOW_LIFT]), shadow);
            }
        }
    }
    canvas.downsample(SUPERSAMPLE)
}

/// Caption text height in pixels for a `size`-pixel image.
fn text_px(size: u32) -> u32 {
    (size / 40).max(10)
}

/// The image margins [`caption`] writes into, for fitting the camera around them.
pub fn caption_inset(size: u32) -> Inset {
    let px = text_px(size) as f32;
    let size = size as f32;
    Inset {
        left: 0.03,
        top: (2.0 * (px + 3.0) + 8.0) / size,
        right: 0.03,
        bottom: (px + 10.0) / size,
    }
}

/// Writes `lines` from the top-left of the `size` × `size` RGB image `rgb`, and `footer` along its bottom.
pub fn caption(rgb: &mut [u8], size: u32, lines: &[String], footer: &str) -> Result<()> {
    crate::plot::ensure_font();
    let px = text_px(size);
    let root = BitMapBackend::with_buffer(rgb, (size, size)).into_drawing_area();
    let err = |e: DrawingAreaErrorKind<_>| anyhow!("drawing the caption: {e}");
    let font = ("sans-serif", px as f64).into_font().color(&BLACK);
    for (k, line) in lines.iter().enumerate() {
        let y = 4 + k as i32 * (px as i32 + 3);
        root.draw(&Text::new(line.as_str(), (6, y), font.clone()))
            .map_err(err)?;
    }
    let small = ("sans-serif", (px as f64 * 0.85).max(9.0))
        .into_font()
        .color(&BLACK);
    root.draw(&Text::new(footer, (6, size as i32 - px as i32 - 4), small))
        .map_err(err)?;
    root.present().map_err(err)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::replay::mesh::floor;

    #[test]
    fn a_rendered_floor_shows_both_tile_colours_and_the_sky() {
        let parts = floor([-0.3, -0.3, 0.0], [0.3, 0.3, 0.0]);
        let size = 64;
        let side = size * SUPERSAMPLE as u32;
        let points: Vec<[f32; 3]> = parts.iter().flat_map(|p| p.points.clone()).collect();
        let cam = Camera::fit(
            &points,
            VIEW_FROM,
            FOV_DEG,
            (side, side),
            caption_inset(size),
        );
        let rgb = render(&[&parts[0], &parts[1]], &cam, size);
        let has = |c: [u8; 3]| rgb.chunks_exact(3).any(|p| p == c);
        assert!(has(BACKGROUND), "sky above the floor");
        let light = v3::unit(KEY_LIGHT);
        for m in [Material::FloorLight, Material::FloorDark] {
            assert!(
                has(shade(m.colour(), [0.0, 0.0, 1.0], light, AMBIENT)),
                "{m:?}"
            );
        }
    }
}
