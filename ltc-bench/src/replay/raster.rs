//! A software rasteriser: flat-coloured triangles into an RGB image with a z-buffer, Lambert shading, and a box
//! downsample for anti-aliasing.

use super::camera::{Camera, v3};

/// Lambert shading of a surface of colour `base` with unit normal `normal` under a light from unit direction
/// `light` (pointing towards the light): `base · (ambient + (1 − ambient) · max(0, n·l))`.
pub fn shade(base: [u8; 3], normal: [f32; 3], light: [f32; 3], ambient: f32) -> [u8; 3] {
    let k = ambient + (1.0 - ambient) * v3::dot(normal, light).max(0.0);
    base.map(|c| (f32::from(c) * k).round().clamp(0.0, 255.0) as u8)
}

/// An RGB image with a depth per pixel (view depth in metres; smaller is nearer).
pub struct Canvas {
    width: usize,
    height: usize,
    rgb: Vec<[u8; 3]>,
    depth: Vec<f32>,
}

impl Canvas {
    /// A `width` × `height` canvas filled with `background`, every depth at infinity.
    pub fn new(width: usize, height: usize, background: [u8; 3]) -> Self {
        Self {
            width,
            height,
            rgb: vec![background; width * height],
            depth: vec![f32::INFINITY; width * height],
        }
    }

    /// The colour of pixel (`x`, `y`), `y` down.
    pub fn pixel(&self, x: usize, y: usize) -> [u8; 3] {
        self.rgb[y * self.width + x]
    }

    /// Fills the triangle of screen points `s` (pixel x, pixel y, view depth) with `colour` where it is nearer
    /// than what is drawn. A pixel is covered when its centre is inside or on the triangle; depth is interpolated
    /// perspective-correctly (1/z is linear in screen space). Either winding is drawn.
    pub fn fill(&mut self, s: [[f32; 3]; 3], colour: [u8; 3]) {
        let edge = |a: [f32; 3], b: [f32; 3], x: f32, y: f32| {
            (b[0] - a[0]) * (y - a[1]) - (b[1] - a[1]) * (x - a[0])
        };
        let area = edge(s[0], s[1], s[2][0], s[2][1]);
        if area == 0.0 || !area.is_finite() {
            return;
        }
        let lo = |k: usize| s.iter().map(|p| p[k]).fold(f32::MAX, f32::min);
        let hi = |k: usize| s.iter().map(|p| p[k]).fold(f32::MIN, f32::max);
        let x0 = (lo(0) - 0.5).ceil().max(0.0) as usize;
        let y0 = (lo(1) - 0.5).ceil().max(0.0) as usize;
        let x1 = ((hi(0) - 0.5).floor() + 1.0).clamp(0.0, self.width as f32) as usize;
        let y1 = ((hi(1) - 0.5).floor() + 1.0).clamp(0.0, self.height as f32) as usize;
        let inv = s.map(|p| 1.0 / p[2]);
        for y in y0..y1 {
            let py = y as f32 + 0.5;
            for x in x0..x1 {
                let px = x as f32 + 0.5;
                let w = [
                    edge(s[1], s[2], px, py) / area,
                    edge(s[2], s[0], px, py) / area,
                    edge(s[0], s[1], px, py) / area,
                ];
                if w.iter().any(|&b| b < 0.0) {
                    continue;
                }
                let z = 1.0 / (w[0] * inv[0] + w[1] * inv[1] + w[2] * inv[2]);
                let i = y * self.width + x;
                if z < self.depth[i] {
                    self.depth[i] = z;
                    self.rgb[i] = colour;
                }
            }
        }
    }

    /// Projects the world triangle `t` through `cam` and fills it with `colour`; skipped when a corner is behind
    /// the camera's near plane (every fitted scene lies in front of it).
    pub fn draw(&mut self, cam: &Camera, t: [[f32; 3]; 3], colour: [u8; 3]) {
        if let [Some(a), Some(b), Some(c)] = t.map(|p| cam.project(p)) {
            self.fill([a, b, c], colour);
        }
    }

    /// The image shrunk by `factor` in each direction, each output pixel the mean of a `factor` × `factor`
    /// block, as RGB bytes row by row (`width / factor` × `height / factor`).
    pub fn downsample(&self, factor: usize) -> Vec<u8> {
        let (w, h) = (self.width / factor, self.height / factor);
        let n = (factor * factor) as u32;
        let mut out = Vec::with_capacity(3 * w * h);
        for y in 0..h {
            for x in 0..w {
                let mut sum = [0u32; 3];
                for dy in 0..factor {
                    for dx in 0..factor {
                        let p = self.pixel(x * factor + dx, y * factor + dy);
                        (0..3).for_each(|k| sum[k] += u32::from(p[k]));
                    }
                }
                out.extend(sum.map(|s| ((s + n / 2) / n) as u8));
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const BG: [u8; 3] = [255, 255, 255];
    const RED: [u8; 3] = [200, 0, 0];
    const BLUE: [u8; 3] = [0, 0, 200];

    #[test]
    fn a_triangle_covers_the_pixels_inside_it_and_no_others() {
        let mut c = Canvas::new(10, 10, BG);
        // The lower-left half of the image: x ≤ y.
        c.fill([[0.0, 0.0, 1.0], [0.0, 10.0, 1.0], [10.0, 10.0, 1.0]], RED);
        let mut covered = 0;
        for y in 0..10 {
            for x in 0..10 {
                let inside = x <= y;
                assert_eq!(c.pixel(x, y) == RED, inside, "pixel ({x}, {y})");
                covered += usize::from(inside);
            }
        }
        assert_eq!(covered, 55);
        // Clockwise winding draws the same pixels.
        let mut d = Canvas::new(10, 10, BG);
        d.fill([[0.0, 0.0, 1.0], [10.0, 10.0, 1.0], [0.0, 10.0, 1.0]], RED);
        assert_eq!(d.rgb, c.rgb);
    }

    #[test]
    fn the_z_buffer_keeps_the_nearer_triangle_in_either_order() {
        let near = [[0.0, 0.0, 1.0], [10.0, 0.0, 1.0], [0.0, 10.0, 1.0]];
        let far = [[0.0, 0.0, 2.0], [10.0, 0.0, 2.0], [10.0, 10.0, 2.0]];
        for order in [[(near, RED), (far, BLUE)], [(far, BLUE), (near, RED)]] {
            let mut c = Canvas::new(10, 10, BG);
            for (t, col) in order {
                c.fill(t, col);
            }
            assert_eq!(c.pixel(6, 2), RED, "overlap: the nearer one");
            assert_eq!(c.pixel(8, 7), BLUE, "only the far one covers this");
            assert_eq!(c.pixel(1, 8), RED, "only the near one covers this");
        }
    }

    #[test]
    fn depth_is_interpolated_across_a_slanted_triangle() {
        // A slanted triangle (depth 1 on the left, 3 on the right) against a flat one at depth 2: each wins on its
        // nearer side.
        let mut c = Canvas::new(20, 4, BG);
        c.fill([[0.0, 0.0, 2.0], [20.0, 0.0, 2.0], [0.0, 40.0, 2.0]], BLUE);
        c.fill([[0.0, 0.0, 1.0], [20.0, 0.0, 3.0], [0.0, 8.0, 1.0]], RED);
        assert_eq!(c.pixel(2, 0), RED);
        assert_eq!(c.pixel(17, 0), BLUE);
    }

    #[test]
    fn a_face_towards_the_light_is_brighter_than_one_facing_away() {
        let light = v3::unit([0.3, -0.2, 1.0]);
        let base = [180, 120, 60];
        let lit = shade(base, light, light, 0.3);
        let side = shade(base, v3::unit([1.0, 0.0, 0.3]), light, 0.3);
        let away = shade(base, light.map(|c| -c), light, 0.3);
        assert_eq!(lit, base, "full light gives the base colour");
        assert!(
            lit[0] > side[0] && side[0] > away[0],
            "{lit:?} {side:?} {away:?}"
        );
        assert_eq!(away, [54, 36, 18], "facing away: the ambient term alone");
    }

    #[test]
    fn downsampling_averages_blocks() {
        let mut c = Canvas::new(4, 2, [0, 0, 0]);
        c.fill(
            [[0.0, 0.0, 1.0], [2.0, 0.0, 1.0], [2.0, 2.0, 1.0]],
            [200, 100, 40],
        );
        let out = c.downsample(2);
        assert_eq!(out.len(), 6);
        // Pixels (0,0), (1,0), (1,1) of the 2×2 block are covered: 3/4 of the colour.
        assert_eq!(&out[..3], &[150, 75, 30]);
        assert_eq!(&out[3..], &[0, 0, 0]);
    }
}
