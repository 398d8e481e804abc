//! A perspective pin-hole camera: look-at placement, field of view, and a fit that keeps a bounding box in view.

/// 3-vector helpers (f32, world metres).
pub mod v3 {
    /// `a − b`.
    pub fn sub(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
        [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
    }
    /// `a + s·b`.
    pub fn add_scaled(a: [f32; 3], s: f32, b: [f32; 3]) -> [f32; 3] {
        [a[0] + s * b[0], a[1] + s * b[1], a[2] + s * b[2]]
    }
    /// `a · b`.
    pub fn dot(a: [f32; 3], b: [f32; 3]) -> f32 {
        a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
    }
    /// `a × b`.
    pub fn cross(a: [f32; 3], b: [f32; 3]) -> [f32; 3] {
        [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ]
    }
    /// `a / |a|` (the zero vector stays zero).
    pub fn unit(a: [f32; 3]) -> [f32; 3] {
        let n = dot(a, a).sqrt();
        if n > 0.0 { a.map(|c| c / n) } else { a }
    }
}

/// A camera at `eye` looking along `forward`, with `right` and `up` spanning the image plane; `focal` is the
/// distance (in pixels) from the eye to the image plane, which the view axis meets at pixel (`cx`, `cy`).
#[derive(Debug, Clone, Copy)]
pub struct Camera {
    eye: [f32; 3],
    right: [f32; 3],
    up: [f32; 3],
    forward: [f32; 3],
    focal: f32,
    cx: f32,
    cy: f32,
}

/// Points nearer to the eye than this (metres, along the view direction) are not drawn.
pub const NEAR: f32 = 1e-3;

/// Where a fitted box lands: the image less these fractions of its width (left, right) and height (top, bottom).
#[derive(Debug, Clone, Copy)]
pub struct Inset {
    /// Fraction of the width kept free on the left.
    pub left: f32,
    /// Fraction of the height kept free at the top.
    pub top: f32,
    /// Fraction of the width kept free on the right.
    pub right: f32,
    /// Fraction of the height kept free at the bottom.
    pub bottom: f32,
}

impl Camera {
    /// A camera at `eye` looking at `target` (projected to the image centre) with world `+z` up and a vertical
    /// field of view of `fov_deg` degrees over a `width` × `height` image.
    pub fn look_at(
        eye: [f32; 3],
        target: [f32; 3],
        fov_deg: f32,
        (width, height): (u32, u32),
    ) -> Self {
        let forward = v3::unit(v3::sub(target, eye));
        let mut right = v3::cross(forward, [0.0, 0.0, 1.0]);
        if v3::dot(right, right) < 1e-12 {
            right = [1.0, 0.0, 0.0];
        }
        let right = v3::unit(right);
        let up = v3::cross(right, forward);
        Self {
            eye,
            right,
            up,
            forward,
            focal: 0.5 * height as f32 / (0.5 * fov_deg.to_radians()).tan(),
            cx: 0.5 * width as f32,
            cy: 0.5 * height as f32,
        }
    }

    /// The camera looking from direction `from` (towards the eye, any length) at the centre of the box around
    /// `points`, as far away as the box's bounding sphere needs to fit the field of view; then zoomed and shifted
    /// in the image plane (focal length and principal point, which moves no point relative to another) so that the
    /// points' projection fills the image less `inset`, centred, keeping the aspect ratio.
    pub fn fit(
        points: &[[f32; 3]],
        from: [f32; 3],
        fov_deg: f32,
        size: (u32, u32),
        inset: Inset,
    ) -> Self {
        let (w, h) = (size.0 as f32, size.1 as f32);
        let (mut lo, mut hi) = ([f32::MAX; 3], [f32::MIN; 3]);
        for p in points {
            (0..3).for_each(|k| (lo[k], hi[k]) = (lo[k].min(p[k]), hi[k].max(p[k])));
        }
        if points.is_empty() {
            (lo, hi) = ([0.0; 3], [0.0; 3]);
        }
        let centre = [0, 1, 2].map(|k| 0.5 * (lo[k] + hi[k]));
        let radius = (0.5 * v3::dot(v3::sub(hi, lo), v3::sub(hi, lo)).sqrt()).max(0.05);
        let half = ((0.5 * fov_deg.to_radians()).tan() * (w / h).min(1.0)).atan();
        let eye = v3::add_scaled(centre, 1.05 * radius / half.sin(), v3::unit(from));
        let mut cam = Self::look_at(eye, centre, fov_deg, size);
        let (mut a, mut b) = ([f32::MAX; 2], [f32::MIN; 2]);
        for q in points.iter().filter_map(|&p| cam.project(p)) {
            (0..2).for_each(|c| (a[c], b[c]) = (a[c].min(q[c]), b[c].max(q[c])));
        }
        if a[0] > b[0] {
            return cam;
        }
        let (fw, fh) = (
            w * (1.0 - inset.left - inset.right),
            h * (1.0 - inset.top - inset.bottom),
        );
        let s = (fw / (b[0] - a[0]).max(1e-6)).min(fh / (b[1] - a[1]).max(1e-6));
        let mid = [0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1])];
        cam.focal *= s;
        cam.cx = w * (inset.left + 0.5 * (1.0 - inset.left - inset.right)) - s * (mid[0] - cam.cx);
        cam.cy = h * (inset.top + 0.5 * (1.0 - inset.top - inset.bottom)) - s * (mid[1] - cam.cy);
        cam
    }

    /// Pixel coordinates (x right, y down; pixel centres at half-integers) and view depth of world point `p`;
    /// `None` when `p` is closer than [`NEAR`] or behind the eye.
    pub fn project(&self, p: [f32; 3]) -> Option<[f32; 3]> {
        let q = v3::sub(p, self.eye);
        let z = v3::dot(q, self.forward);
        if z < NEAR {
            return None;
        }
        let x = self.cx + self.focal * v3::dot(q, self.right) / z;
        let y = self.cy - self.focal * v3::dot(q, self.up) / z;
        Some([x, y, z])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_target_projects_to_the_centre_and_up_is_up() {
        let cam = Camera::look_at([2.0, -1.0, 1.0], [0.0, 0.0, 0.5], 40.0, (200, 100));
        let c = cam.project([0.0, 0.0, 0.5]).expect("in front");
        assert!(
            (c[0] - 100.0).abs() < 1e-3 && (c[1] - 50.0).abs() < 1e-3,
            "{c:?}"
        );
        let above = cam.project([0.0, 0.0, 0.6]).expect("in front");
        assert!(
            above[1] < c[1],
            "a higher point is higher in the image: {above:?}"
        );
        assert!(cam.project([4.0, -2.0, 1.5]).is_none(), "behind the eye");
    }

    #[test]
    fn fitted_points_fill_the_inset_image() {
        let (lo, hi) = ([-0.5, -1.2, 0.0], [0.3, 0.2, 0.9]);
        let corners: Vec<[f32; 3]> = (0..8)
            .map(|k| [0, 1, 2].map(|c| if k >> c & 1 == 0 { lo[c] } else { hi[c] }))
            .collect();
        let inset = Inset {
            left: 0.05,
            top: 0.1,
            right: 0.05,
            bottom: 0.05,
        };
        let cam = Camera::fit(&corners, [1.0, -0.6, 0.7], 40.0, (160, 120), inset);
        let (mut a, mut b) = ([f32::MAX; 2], [f32::MIN; 2]);
        for &p in &corners {
            let q = cam.project(p).expect("in front");
            (0..2).for_each(|c| (a[c], b[c]) = (a[c].min(q[c]), b[c].max(q[c])));
        }
        let tol = 1e-2;
        assert!(a[0] >= 8.0 - tol && b[0] <= 152.0 + tol, "x {a:?} {b:?}");
        assert!(a[1] >= 12.0 - tol && b[1] <= 114.0 + tol, "y {a:?} {b:?}");
        // It fills one direction exactly and is centred in the other.
        let fills_x = (a[0] - 8.0).abs() < tol && (b[0] - 152.0).abs() < tol;
        let fills_y = (a[1] - 12.0).abs() < tol && (b[1] - 114.0).abs() < tol;
        assert!(fills_x || fills_y, "x {a:?} {b:?}");
        assert!(
            (0.5 * (a[0] + b[0]) - 80.0).abs() < tol && (0.5 * (a[1] + b[1]) - 63.0).abs() < tol
        );
    }
}
