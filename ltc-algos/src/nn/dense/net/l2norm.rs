//! The penultimate normalisation of Bjorck et al. 2021 ("Towards deeper deep reinforcement learning with spectral
//! normalization"): each row is divided by its L2 norm, so the features reaching the output layer lie on the unit
//! sphere.
//!
//! Forward, per row x: n = ‖x‖₂, y = x / max(n, ε). Backward, with g = ∂L/∂y: ∂L/∂x = (I − y yᵀ) g / n when n > ε,
//! and g / ε otherwise (where y = x / ε is linear in x). ε = [`L2_EPS`] = 1e-12, the clamp of PyTorch's
//! `F.normalize` and of the peer (`torch_mlp.py --ltc`); it only matters for an all-zero row, which maps to zero.
//!
//! With a `scale` s the output is s·x / max(n, ε) (rows of length s) and the gradient s times the above, with
//! y replaced by y / s; s = 1 is the paper's layer.

/// Smallest norm divided by (see the module docs).
pub const L2_EPS: f32 = 1e-12;

/// Writes y = scale · x / max(‖x‖, ε) row by row (rows of width `cols`) and each row's ‖x‖ into `norms`.
pub fn forward(x: &[f32], cols: usize, scale: f32, y: &mut Vec<f32>, norms: &mut Vec<f32>) {
    let cols = cols.max(1);
    y.resize(x.len(), 0.0);
    norms.resize(x.len() / cols, 0.0);
    pulp::Arch::new().dispatch(
        #[inline(always)]
        || {
            for ((xr, yr), n) in x
                .chunks_exact(cols)
                .zip(y.chunks_exact_mut(cols))
                .zip(norms.iter_mut())
            {
                *n = xr.iter().map(|v| v * v).sum::<f32>().sqrt();
                let inv = scale / n.max(L2_EPS);
                yr.iter_mut().zip(xr).for_each(|(o, &v)| *o = v * inv);
            }
        },
    );
}

/// Writes ∂L/∂x into `dx` given the upstream gradient `g`, the layer's output `y` (of [`forward`] with the same
/// `scale`) and the forward pass's norms.
pub fn backward(
    g: &[f32],
    y: &[f32],
    norms: &[f32],
    (cols, scale): (usize, f32),
    dx: &mut Vec<f32>,
) {
    let cols = cols.max(1);
    dx.resize(g.len(), 0.0);
    pulp::Arch::new().dispatch(
        #[inline(always)]
        || {
            for (((gr, yr), dr), &n) in g
                .chunks_exact(cols)
                .zip(y.chunks_exact(cols))
                .zip(dx.chunks_exact_mut(cols))
                .zip(norms)
            {
                if n > L2_EPS {
                    let dot: f32 =
                        gr.iter().zip(yr).map(|(a, b)| a * b).sum::<f32>() / (scale * scale);
                    let inv = scale / n;
                    for ((d, &a), &b) in dr.iter_mut().zip(gr).zip(yr) {
                        *d = (a - b * dot) * inv;
                    }
                } else {
                    dr.iter_mut()
                        .zip(gr)
                        .for_each(|(d, &a)| *d = a * scale / L2_EPS);
                }
            }
        },
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_have_unit_norm_and_the_gradient_is_orthogonal_to_y() {
        let x = [3.0, 4.0, 0.0, 0.0, 1.0, -2.0, 2.0, 1.0, 0.0, 0.0, 0.0, 0.0];
        let (mut y, mut n) = (Vec::new(), Vec::new());
        forward(&x, 4, 1.0, &mut y, &mut n);
        assert_eq!(&y[..4], &[0.6, 0.8, 0.0, 0.0]);
        assert!((n[1] - 10f32.sqrt()).abs() < 1e-6);
        for r in 0..2 {
            let s: f32 = y[4 * r..4 * r + 4].iter().map(|v| v * v).sum();
            assert!((s - 1.0).abs() < 1e-6, "row {r}: {s}");
        }
        assert_eq!(&y[8..], &[0.0; 4], "a zero row stays zero");
        let g = [1.0, 0.0, 2.0, 0.0, 0.5, 0.5, -1.0, 3.0, 1.0, 1.0, 1.0, 1.0];
        let mut dx = Vec::new();
        backward(&g, &y, &n, (4, 1.0), &mut dx);
        // (I − yyᵀ) g / ‖x‖ for row 0: g − 0.6 y = (0.64, −0.48, 2, 0), over 5.
        for (a, b) in dx[..4].iter().zip([0.128, -0.096, 0.4, 0.0]) {
            assert!((a - b).abs() < 1e-6, "{a} vs {b}");
        }
        for r in 0..2 {
            let dot: f32 = (0..4).map(|j| dx[4 * r + j] * y[4 * r + j]).sum();
            assert!(dot.abs() < 1e-6, "row {r}");
        }
    }

    #[test]
    fn a_scaled_layer_has_rows_of_that_length_and_its_gradient_matches_finite_differences() {
        let (x, g, scale) = ([0.3f32, -1.2, 0.7, 2.0], [0.5f32, -1.0, 0.25, 2.0], 3.0);
        let loss = |x: &[f32]| {
            let (mut y, mut n) = (Vec::new(), Vec::new());
            forward(x, 4, scale, &mut y, &mut n);
            y.iter().zip(&g).map(|(a, b)| f64::from(a * b)).sum::<f64>()
        };
        let (mut y, mut n) = (Vec::new(), Vec::new());
        forward(&x, 4, scale, &mut y, &mut n);
        let len: f32 = y.iter().map(|v| v * v).sum::<f32>().sqrt();
        assert!((len - scale).abs() < 1e-5, "row length {len}");
        let mut dx = Vec::new();
        backward(&g, &y, &n, (4, scale), &mut dx);
        for j in 0..4 {
            let (mut up, mut down) = (x, x);
            up[j] += 1e-3;
            down[j] -= 1e-3;
            let fd = (loss(&up) - loss(&down)) / 2e-3;
            assert!(
                (f64::from(dx[j]) - fd).abs() < 2e-3,
                "x[{j}]: {} vs {fd}",
                dx[j]
            );
        }
    }
}
