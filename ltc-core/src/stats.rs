//! Running mean and variance, for observation normalisation (saved with the agent).

use serde::{Deserialize, Serialize};

/// Per-dimension running mean and variance (Chan et al.'s parallel update), as in SB3's `RunningMeanStd`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunningMeanStd {
    /// Running mean.
    pub mean: Vec<f64>,
    /// Running (population) variance.
    pub var: Vec<f64>,
    /// Number of samples seen (starts at a small epsilon, as in SB3).
    pub count: f64,
}

impl RunningMeanStd {
    /// Mean 0, variance 1, count 1e-4.
    pub fn new(dim: usize) -> Self {
        Self {
            mean: vec![0.0; dim],
            var: vec![1.0; dim],
            count: 1e-4,
        }
    }

    /// Dimension.
    pub fn dim(&self) -> usize {
        self.mean.len()
    }

    /// Updates with a batch of rows (`rows × dim`, row-major).
    pub fn update(&mut self, batch: &[f32]) {
        let d = self.dim();
        if d == 0 || batch.len() < d {
            return;
        }
        let n = (batch.len() / d) as f64;
        let mut bmean = vec![0.0f64; d];
        for row in batch.chunks_exact(d) {
            for (m, &x) in bmean.iter_mut().zip(row) {
                *m += f64::from(x);
            }
        }
        bmean.iter_mut().for_each(|m| *m /= n);
        let mut bvar = vec![0.0f64; d];
        for row in batch.chunks_exact(d) {
            for ((v, &x), m) in bvar.iter_mut().zip(row).zip(&bmean) {
                let dx = f64::from(x) - m;
                *v += dx * dx;
            }
        }
        bvar.iter_mut().for_each(|v| *v /= n);
        let tot = self.count + n;
        for i in 0..d {
            let delta = bmean[i] - self.mean[i];
            let m2 = self.var[i] * self.count + bvar[i] * n + delta * delta * self.count * n / tot;
            self.mean[i] += delta * n / tot;
            self.var[i] = m2 / tot;
        }
        self.count = tot;
    }

    /// Writes `clip((x − mean) / sqrt(var + eps), ±clip)` into `out` for rows of `x`.
    pub fn normalize_into(&self, x: &[f32], clip: f32, out: &mut Vec<f32>) {
        let d = self.dim().max(1);
        out.clear();
        out.reserve(x.len());
        for row in x.chunks(d) {
            for ((&v, m), s) in row.iter().zip(&self.mean).zip(&self.var) {
                let z = ((f64::from(v) - m) / (s + 1e-8).sqrt()) as f32;
                out.push(z.clamp(-clip, clip));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn batched_updates_match_direct_moments() {
        let data: Vec<f32> = (0..100)
            .map(|i| (i as f32 * 0.37).sin() * 3.0 + 1.0)
            .collect();
        let mut rms = RunningMeanStd::new(1);
        for chunk in data.chunks(7) {
            rms.update(chunk);
        }
        let mean = data.iter().map(|&x| f64::from(x)).sum::<f64>() / 100.0;
        let var = data
            .iter()
            .map(|&x| (f64::from(x) - mean).powi(2))
            .sum::<f64>()
            / 100.0;
        assert!(
            (rms.mean[0] - mean).abs() < 1e-4,
            "{} vs {mean}",
            rms.mean[0]
        );
        assert!((rms.var[0] - var).abs() < 1e-3, "{} vs {var}", rms.var[0]);
        let mut out = Vec::new();
        rms.normalize_into(&[mean as f32 + 100.0], 5.0, &mut out);
        assert_eq!(out, vec![5.0]);
    }
}
