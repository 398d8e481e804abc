//! The animated GIF: one global 256-colour palette made of what the renderer can draw (each solid material's shade
//! ramp from the ambient term to full light, the floor's and shadow's one shade each, the sky, a grey ramp for text
//! and edges), and a 15-bit lookup table from RGB to the nearest palette entry.

use std::io::Write;
use std::path::Path;

use anyhow::{Result, anyhow};

use super::draw::{AMBIENT, BACKGROUND, lit};
use super::mesh::Material;

/// Shades per material ramp.
const RAMP: usize = 32;
/// Levels of the grey ramp.
const GREYS: usize = 40;

/// The palette, RGB triples (at most 256).
fn palette() -> Vec<[u8; 3]> {
    let mut p = vec![BACKGROUND];
    for g in 0..GREYS {
        let v = (g * 255 / (GREYS - 1)) as u8;
        p.push([v; 3]);
    }
    for m in Material::ALL {
        if m.on_floor() {
            p.push(lit(m, [0.0, 0.0, 1.0]));
            continue;
        }
        let c = m.colour();
        for s in 0..RAMP {
            let k = 0.9 * AMBIENT + (1.0 - 0.9 * AMBIENT) * s as f32 / (RAMP - 1) as f32;
            p.push(c.map(|v| (f32::from(v) * k).round() as u8));
        }
    }
    p.truncate(256);
    p
}

/// The palette and, for every 5-bit-per-channel colour, the index of its nearest palette entry.
pub struct Quantizer {
    palette: Vec<[u8; 3]>,
    lut: Vec<u8>,
}

impl Default for Quantizer {
    fn default() -> Self {
        let palette = palette();
        let lut = (0..1u32 << 15)
            .map(|key| {
                let c = [key >> 10, (key >> 5) & 31, key & 31].map(|v| (v * 8 + 4) as i32);
                let dist =
                    |p: &[u8; 3]| (0..3).map(|k| (i32::from(p[k]) - c[k]).pow(2)).sum::<i32>();
                (0..palette.len())
                    .min_by_key(|&i| dist(&palette[i]))
                    .unwrap_or(0) as u8
            })
            .collect();
        Self { palette, lut }
    }
}

impl Quantizer {
    /// Palette indices of an RGB image.
    pub fn indices(&self, rgb: &[u8]) -> Vec<u8> {
        rgb.chunks_exact(3)
            .map(|p| {
                let [r, g, b] = [p[0], p[1], p[2]].map(|v| usize::from(v >> 3));
                self.lut[(r << 10) | (g << 5) | b]
            })
            .collect()
    }

    /// The palette as the GIF encoder wants it (RGB bytes).
    pub fn palette_bytes(&self) -> Vec<u8> {
        self.palette.iter().flatten().copied().collect()
    }
}

/// A GIF being written: square frames of `side` pixels, `delay` hundredths of a second each, looping.
pub struct GifWriter<W: Write> {
    enc: gif::Encoder<W>,
    quant: Quantizer,
    side: u16,
    delay: u16,
}

impl<W: Write> GifWriter<W> {
    /// A looping GIF of `side` × `side` frames into `out`.
    pub fn new(out: W, side: u32, delay: u16) -> Result<Self> {
        let side = u16::try_from(side)
            .map_err(|_| anyhow!("a GIF side is at most 65535 px, not {side}"))?;
        let quant = Quantizer::default();
        let mut enc = gif::Encoder::new(out, side, side, &quant.palette_bytes())?;
        enc.set_repeat(gif::Repeat::Infinite)?;
        Ok(Self {
            enc,
            quant,
            side,
            delay,
        })
    }

    /// Appends one frame (RGB bytes, row by row).
    pub fn frame(&mut self, rgb: &[u8]) -> Result<()> {
        let mut f =
            gif::Frame::from_indexed_pixels(self.side, self.side, self.quant.indices(rgb), None);
        f.delay = self.delay;
        self.enc.write_frame(&f)?;
        Ok(())
    }
}

/// Writes `frames` (RGB, `side` × `side` each) as a GIF at `path`.
pub fn write_gif(
    path: &Path,
    side: u32,
    delay: u16,
    frames: impl IntoIterator<Item = Result<Vec<u8>>>,
) -> Result<()> {
    let file = std::fs::File::create(path)?;
    let mut w = GifWriter::new(std::io::BufWriter::new(file), side, delay)?;
    for rgb in frames {
        w.frame(&rgb?)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn palette_colours_map_to_themselves_closely() {
        let q = Quantizer::default();
        assert!(
            q.palette.len() <= 256 && q.palette.len() > 200,
            "{}",
            q.palette.len()
        );
        for (i, c) in q.palette.iter().enumerate() {
            let j = q.indices(c)[0] as usize;
            let d: i32 = (0..3)
                .map(|k| (i32::from(q.palette[j][k]) - i32::from(c[k])).abs())
                .max()
                .unwrap_or(0);
            assert!(d <= 8, "entry {i} {c:?} maps to {j} {:?}", q.palette[j]);
        }
        // The three owner colours stay distinct.
        let idx: Vec<u8> = [Material::Thrower, Material::Catcher, Material::Object]
            .iter()
            .map(|m| q.indices(&m.colour())[0])
            .collect();
        assert!(
            idx[0] != idx[1] && idx[1] != idx[2] && idx[0] != idx[2],
            "{idx:?}"
        );
    }
}
