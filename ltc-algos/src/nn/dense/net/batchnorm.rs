//! BatchNorm1d (Ioffe & Szegedy 2015) over the columns of a row-major `rows × cols` batch, as PyTorch's
//! `nn.BatchNorm1d` with its defaults (ε = 1e-5, momentum 0.1, affine γ and β, running statistics tracked).
//!
//! Training mode, per column j over the N rows: μ_j = (1/N) Σ_i x_ij, σ²_j = (1/N) Σ_i (x_ij − μ_j)² (biased),
//! s_j = 1 / √(σ²_j + ε), x̂_ij = (x_ij − μ_j) s_j, y_ij = γ_j x̂_ij + β_j. When asked, the running statistics move
//! by r_μ ← (1 − m) r_μ + m μ and r_σ² ← (1 − m) r_σ² + m σ² N / (N − 1) (the unbiased variance, as PyTorch; with
//! N = 1 the variance 0 is used, where PyTorch refuses the batch).
//! Backward through the batch statistics, with g = ∂L/∂y: ∂L/∂β_j = Σ_i g_ij, ∂L/∂γ_j = Σ_i g_ij x̂_ij,
//! ∂L/∂x_ij = γ_j s_j (g_ij − (1/N) Σ_k g_kj − x̂_ij (1/N) Σ_k g_kj x̂_kj).
//!
//! Evaluation mode uses the running statistics as constants: y = γ (x − r_μ) / √(r_σ² + ε) + β.
//! Column sums accumulate in f64, rows in order.

/// ε added to the variance (PyTorch's default).
pub const BN_EPS: f64 = 1e-5;

/// Weight of the newest batch in the running statistics (PyTorch's default momentum).
pub const BN_MOMENTUM: f64 = 0.1;

/// Per-column f64 sums of `f(x_ij, j)` over the rows of `x`.
fn column_sums(x: &[f32], cols: usize, f: impl Fn(f32, usize) -> f64) -> Vec<f64> {
    let mut out = vec![0.0f64; cols];
    for row in x.chunks_exact(cols.max(1)) {
        for (j, (s, &v)) in out.iter_mut().zip(row).enumerate() {
            *s += f(v, j);
        }
    }
    out
}

/// `y = x · scale + shift` per column.
fn affine(x: &[f32], y: &mut [f32], scale: &[f32], shift: &[f32]) {
    let cols = scale.len().max(1);
    pulp::Arch::new().dispatch(
        #[inline(always)]
        || {
            for (yr, xr) in y.chunks_exact_mut(cols).zip(x.chunks_exact(cols)) {
                for (((o, &v), &a), &b) in yr.iter_mut().zip(xr).zip(scale).zip(shift) {
                    *o = v * a + b;
                }
            }
        },
    );
}

/// Training-mode forward: writes x̂ into `x_hat` and y = γ x̂ + β into `y`, returns s = 1 / √(σ² + ε) per column,
/// and with `running` moves the running (mean, variance) by one batch.
pub fn forward_train(
    x: &[f32],
    (gamma, beta): (&[f32], &[f32]),
    running: Option<(&mut [f32], &mut [f32])>,
    x_hat: &mut Vec<f32>,
    y: &mut Vec<f32>,
) -> Vec<f32> {
    let cols = gamma.len();
    let n = (x.len() / cols.max(1)) as f64;
    let mean: Vec<f64> = column_sums(x, cols, |v, _| f64::from(v))
        .into_iter()
        .map(|s| s / n.max(1.0))
        .collect();
    let var: Vec<f64> = column_sums(x, cols, |v, j| (f64::from(v) - mean[j]).powi(2))
        .into_iter()
        .map(|s| s / n.max(1.0))
        .collect();
    let inv_std: Vec<f32> = var
        .iter()
        .map(|v| (1.0 / (v + BN_EPS).sqrt()) as f32)
        .collect();
    if let Some((rm, rv)) = running {
        let unbias = if n > 1.0 { n / (n - 1.0) } else { 1.0 };
        for j in 0..cols {
            rm[j] = ((1.0 - BN_MOMENTUM) * f64::from(rm[j]) + BN_MOMENTUM * mean[j]) as f32;
            rv[j] = ((1.0 - BN_MOMENTUM) * f64::from(rv[j]) + BN_MOMENTUM * var[j] * unbias) as f32;
        }
    }
    let shift: Vec<f32> = mean
        .iter()
        .zip(&inv_std)
        .map(|(&m, &s)| -(m as f32) * s)
        .collect();
    x_hat.resize(x.len(), 0.0);
    affine(x, x_hat, &inv_std, &shift);
    y.resize(x.len(), 0.0);
    affine(x_hat, y, gamma, beta);
    inv_std
}

/// Evaluation-mode forward: y = γ (x − r_μ) / √(r_σ² + ε) + β, computed as x · a + (β − r_μ a), a = γ / √(r_σ² + ε).
pub fn forward_eval(
    x: &[f32],
    (gamma, beta): (&[f32], &[f32]),
    (rm, rv): (&[f32], &[f32]),
    y: &mut Vec<f32>,
) {
    let scale: Vec<f32> = gamma
        .iter()
        .zip(rv)
        .map(|(&g, &v)| (f64::from(g) / (f64::from(v) + BN_EPS).sqrt()) as f32)
        .collect();
    let shift: Vec<f32> = beta
        .iter()
        .zip(rm)
        .zip(&scale)
        .map(|((&b, &m), &a)| b - m * a)
        .collect();
    y.resize(x.len(), 0.0);
    affine(x, y, &scale, &shift);
}

/// Training-mode backward: adds ∂L/∂γ, ∂L/∂β to `d_gamma`, `d_beta`; with `dx`, writes ∂L/∂x into it (through the
/// batch statistics). `g` is ∂L/∂y, `x_hat` and `inv_std` come from [`forward_train`].
pub fn backward(
    g: &[f32],
    x_hat: &[f32],
    gamma: &[f32],
    inv_std: &[f32],
    (d_gamma, d_beta): (&mut [f32], &mut [f32]),
    dx: Option<&mut Vec<f32>>,
) {
    let cols = gamma.len();
    let n = (g.len() / cols.max(1)).max(1) as f64;
    let sum_g = column_sums(g, cols, |v, _| f64::from(v));
    let mut sum_gx = vec![0.0f64; cols];
    for (gr, xr) in g.chunks_exact(cols).zip(x_hat.chunks_exact(cols)) {
        for ((s, &a), &b) in sum_gx.iter_mut().zip(gr).zip(xr) {
            *s += f64::from(a) * f64::from(b);
        }
    }
    for j in 0..cols {
        d_gamma[j] += sum_gx[j] as f32;
        d_beta[j] += sum_g[j] as f32;
    }
    let Some(dx) = dx else { return };
    // dx = a (g − mean g) − c x̂ with a = γ s and c = γ s · mean(g x̂).
    let a: Vec<f32> = gamma.iter().zip(inv_std).map(|(g, s)| g * s).collect();
    let mg: Vec<f32> = sum_g.iter().map(|s| (s / n) as f32).collect();
    let c: Vec<f32> = (0..cols)
        .map(|j| (f64::from(a[j]) * sum_gx[j] / n) as f32)
        .collect();
    dx.resize(g.len(), 0.0);
    pulp::Arch::new().dispatch(
        #[inline(always)]
        || {
            for ((dr, gr), xr) in dx
                .chunks_exact_mut(cols)
                .zip(g.chunks_exact(cols))
                .zip(x_hat.chunks_exact(cols))
            {
                for j in 0..cols {
                    dr[j] = a[j] * (gr[j] - mg[j]) - c[j] * xr[j];
                }
            }
        },
    );
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hand_numbers_for_batch_and_running_statistics() {
        // Column 0: 1, 2, 3, 4 (μ 2.5, σ² 1.25, unbiased 5/3); column 1 constant 7.
        let x = [1.0, 7.0, 2.0, 7.0, 3.0, 7.0, 4.0, 7.0];
        let (mut x_hat, mut y) = (Vec::new(), Vec::new());
        let (mut rm, mut rv) = (vec![0.0; 2], vec![1.0; 2]);
        let (gamma, beta) = ([2.0, 1.0], [0.5, -1.0]);
        let s = forward_train(
            &x,
            (&gamma, &beta),
            Some((&mut rm, &mut rv)),
            &mut x_hat,
            &mut y,
        );
        let s0 = 1.0 / (1.25f64 + 1e-5).sqrt();
        assert!((f64::from(s[0]) - s0).abs() < 1e-6);
        for (i, v) in [1.0, 2.0, 3.0, 4.0].iter().enumerate() {
            let want = 2.0 * (v - 2.5) * s0 + 0.5;
            assert!((f64::from(y[2 * i]) - want).abs() < 1e-6, "{i}");
            assert_eq!(y[2 * i + 1], -1.0, "a constant column maps to β");
        }
        assert!((rm[0] - 0.25).abs() < 1e-7 && (rm[1] - 0.7).abs() < 1e-6);
        assert!((f64::from(rv[0]) - (0.9 + 0.1 * 5.0 / 3.0)).abs() < 1e-6);
        assert!((rv[1] - 0.9).abs() < 1e-7);
        let mut e = Vec::new();
        forward_eval(&x, (&[1.0, 1.0], &[0.0, 0.0]), (&rm, &rv), &mut e);
        let want = (1.0 - f64::from(rm[0])) / (f64::from(rv[0]) + 1e-5).sqrt();
        assert!((f64::from(e[0]) - want).abs() < 1e-6);
        // Without `running` the statistics stay.
        let (rm0, rv0) = (rm.clone(), rv.clone());
        forward_train(&x, (&gamma, &beta), None, &mut x_hat, &mut y);
        assert_eq!((rm, rv), (rm0, rv0));
    }
}
