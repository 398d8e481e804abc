//! Orthogonal initialisation (Saxe et al. 2013), computed with modified Gram–Schmidt from a seeded Gaussian draw.

use rand_distr::{Distribution, StandardNormal};

use ltc_core::SeedStream;

/// A `rows × cols` matrix (row-major) with orthonormal rows (if rows ≤ cols) or columns (otherwise), times `gain`.
/// As PyTorch's `orthogonal_`: draw a Gaussian matrix, orthonormalise it; the sign of each direction follows the
/// positive diagonal of R in its QR factorisation.
pub fn orthogonal(rows: usize, cols: usize, gain: f32, rng: &mut SeedStream) -> Vec<f32> {
    let (long, short) = (rows.max(cols), rows.min(cols));
    // `short` vectors of length `long`, orthonormalised in turn.
    let mut q: Vec<Vec<f64>> = Vec::with_capacity(short);
    while q.len() < short {
        let mut v: Vec<f64> = (0..long).map(|_| StandardNormal.sample(rng)).collect();
        for u in &q {
            let dot: f64 = v.iter().zip(u).map(|(a, b)| a * b).sum();
            v.iter_mut().zip(u).for_each(|(a, b)| *a -= dot * b);
        }
        let norm = v.iter().map(|a| a * a).sum::<f64>().sqrt();
        if norm > 1e-6 {
            v.iter_mut().for_each(|a| *a /= norm);
            q.push(v);
        }
    }
    let mut out = vec![0.0f32; rows * cols];
    for r in 0..rows {
        for c in 0..cols {
            let x = if rows <= cols { q[r][c] } else { q[c][r] };
            out[r * cols + c] = (x * f64::from(gain)) as f32;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use ltc_core::rng_for;

    fn gram(m: &[f32], rows: usize, cols: usize, by_rows: bool) -> Vec<f64> {
        let n = if by_rows { rows } else { cols };
        let at = |i: usize, k: usize| {
            f64::from(if by_rows {
                m[i * cols + k]
            } else {
                m[k * cols + i]
            })
        };
        let len = if by_rows { cols } else { rows };
        let mut g = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..n {
                g[i * n + j] = (0..len).map(|k| at(i, k) * at(j, k)).sum();
            }
        }
        g
    }

    #[test]
    fn wide_and_tall_matrices_are_orthonormal_times_gain() {
        let mut rng = rng_for(0, "init", 0);
        for (rows, cols, by_rows) in [(3, 7, true), (9, 4, false), (5, 5, true)] {
            let m = orthogonal(rows, cols, 2.0, &mut rng);
            let g = gram(&m, rows, cols, by_rows);
            let n = rows.min(cols);
            for i in 0..n {
                for j in 0..n {
                    let want = if i == j { 4.0 } else { 0.0 };
                    assert!(
                        (g[i * n + j] - want).abs() < 1e-5,
                        "{rows}x{cols} gram[{i},{j}] = {}",
                        g[i * n + j]
                    );
                }
            }
        }
    }
}
