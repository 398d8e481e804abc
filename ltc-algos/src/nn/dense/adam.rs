//! Adam (Kingma & Ba 2015) over flat parameter slices, global gradient-norm clipping, and the optimiser's state on
//! disk so a resumed run continues exactly where it stopped.

use std::path::Path;

use serde::{Deserialize, Serialize};

use ltc_core::{CoreError, CoreResult};

use super::io::{NamedTensor, load_tensors, save_tensors};

/// Scales all gradient groups together so that their joint L2 norm is at most `max_norm` (as PyTorch's
/// `clip_grad_norm_`, factor `max_norm / (norm + 1e-6)`); returns the norm before clipping.
pub fn clip_grad_norm(groups: &mut [&mut [f32]], max_norm: f32) -> f32 {
    let sq: f64 = groups
        .iter()
        .flat_map(|g| g.iter())
        .map(|&v| f64::from(v) * f64::from(v))
        .sum();
    let norm = sq.sqrt() as f32;
    if norm > max_norm && norm.is_finite() {
        let factor = max_norm / (norm + 1e-6);
        groups
            .iter_mut()
            .for_each(|g| g.iter_mut().for_each(|v| *v *= factor));
    }
    norm
}

/// Adam's hyperparameters and step count (saved in the state file's metadata).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct AdamHyper {
    /// Decay of the first moment.
    pub beta1: f64,
    /// Decay of the second moment.
    pub beta2: f64,
    /// Added to √v̂ in the denominator.
    pub eps: f64,
    /// Steps taken so far (for the bias correction).
    pub step: u64,
}

/// Adam with bias correction over a fixed list of parameter groups, moments kept as one flat vector.
#[derive(Debug, Clone, PartialEq)]
pub struct Adam {
    hyper: AdamHyper,
    group_lens: Vec<usize>,
    m: Vec<f32>,
    v: Vec<f32>,
}

impl Adam {
    /// Adam for groups of the given lengths, with PyTorch's and burn's defaults β1 0.9, β2 0.999, ε 1e-8.
    pub fn new(group_lens: &[usize]) -> Self {
        let total = group_lens.iter().sum();
        Self {
            hyper: AdamHyper {
                beta1: 0.9,
                beta2: 0.999,
                eps: 1e-8,
                step: 0,
            },
            group_lens: group_lens.to_vec(),
            m: vec![0.0; total],
            v: vec![0.0; total],
        }
    }

    /// Hyperparameters and step count.
    pub fn hyper(&self) -> AdamHyper {
        self.hyper
    }

    /// One step with learning rate `lr`: for each group, `(params, grads)` of the lengths given to [`Adam::new`].
    pub fn step(&mut self, lr: f64, groups: &mut [(&mut [f32], &[f32])]) -> CoreResult<()> {
        let lens: Vec<usize> = groups.iter().map(|(p, g)| p.len().min(g.len())).collect();
        if lens != self.group_lens || groups.iter().any(|(p, g)| p.len() != g.len()) {
            return Err(CoreError::Shape(format!(
                "Adam expects groups {:?}, got {lens:?}",
                self.group_lens
            )));
        }
        let h = &mut self.hyper;
        h.step += 1;
        let t = h.step as i32;
        let bc1 = 1.0 - h.beta1.powi(t);
        let bc2_sqrt = (1.0 - h.beta2.powi(t)).sqrt();
        let (b1, b2) = (h.beta1 as f32, h.beta2 as f32);
        let step_size = (lr / bc1) as f32;
        let inv_bc2_sqrt = (1.0 / bc2_sqrt) as f32;
        let eps = h.eps as f32;
        let mut start = 0;
        for (p, g) in groups.iter_mut() {
            let end = start + p.len();
            let (m, v) = (&mut self.m[start..end], &mut self.v[start..end]);
            pulp::Arch::new().dispatch(
                #[inline(always)]
                || {
                    for (((p, &g), m), v) in p.iter_mut().zip(g.iter()).zip(m).zip(v) {
                        *m = b1 * *m + (1.0 - b1) * g;
                        *v = b2 * *v + (1.0 - b2) * g * g;
                        *p -= step_size * *m / (v.sqrt() * inv_bc2_sqrt + eps);
                    }
                },
            );
            start = end;
        }
        Ok(())
    }

    /// Writes the moments and step count to `path` (safetensors, tensors `m` and `v`, metadata `adam`) atomically.
    pub fn save(&self, path: &Path) -> CoreResult<()> {
        let meta = serde_json::to_string(&self.hyper).map_err(|e| CoreError::Checkpoint {
            path: path.to_owned(),
            message: e.to_string(),
        })?;
        let n = self.m.len();
        save_tensors(
            path,
            &[
                NamedTensor::new("m", vec![n], &self.m),
                NamedTensor::new("v", vec![n], &self.v),
            ],
            Some(("adam", meta)),
        )
    }

    /// Reads a state written by [`Adam::save`]; the total length must match.
    pub fn load(&mut self, path: &Path) -> CoreResult<()> {
        let file = load_tensors(path)?;
        let n = self.m.len();
        let m = file.get("m", &[n])?;
        let v = file.get("v", &[n])?;
        let meta = file.metadata("adam")?;
        let hyper: AdamHyper = serde_json::from_str(&meta).map_err(|e| CoreError::Checkpoint {
            path: path.to_owned(),
            message: format!("adam metadata: {e}"),
        })?;
        self.hyper = hyper;
        self.m = m;
        self.v = v;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_steps_match_hand_computation() {
        // One parameter p0 = 1, gradients 0.5 then -1, lr 0.1.
        let mut adam = Adam::new(&[1]);
        let mut p = [1.0f32];
        adam.step(0.1, &mut [(&mut p, &[0.5])]).expect("step 1");
        // m = 0.05, v = 0.00025; m̂ = 0.5, v̂ = 0.25 → p = 1 − 0.1 · 0.5 / (0.5 + 1e-8)
        let p1 = 1.0 - 0.1 * 0.5 / (0.5 + 1e-8);
        assert!((f64::from(p[0]) - p1).abs() < 1e-6, "{}", p[0]);
        adam.step(0.1, &mut [(&mut p, &[-1.0])]).expect("step 2");
        // m = 0.045 − 0.1 = −0.055, v = 0.00024975 + 0.001 = 0.00124975
        let (m, v) = (-0.055, 0.001_249_75);
        let (mh, vh) = (m / (1.0 - 0.81), v / (1.0 - 0.998_001));
        let p2 = p1 - 0.1 * mh / (f64::sqrt(vh) + 1e-8);
        assert!((f64::from(p[0]) - p2).abs() < 1e-6, "{} vs {p2}", p[0]);
        assert_eq!(adam.hyper().step, 2);
    }

    #[test]
    fn wrong_group_lengths_are_an_error() {
        let mut adam = Adam::new(&[2, 1]);
        let mut p = [0.0f32; 3];
        assert!(adam.step(0.1, &mut [(&mut p, &[0.0; 3])]).is_err());
    }

    #[test]
    fn clipping_scales_all_groups_jointly() {
        let (mut a, mut b) = ([3.0f32], [0.0f32, 4.0]);
        let norm = clip_grad_norm(&mut [&mut a, &mut b], 1.0);
        assert!((norm - 5.0).abs() < 1e-6);
        let scale = 1.0 / (5.0 + 1e-6);
        assert!((a[0] - 3.0 * scale).abs() < 1e-6 && (b[1] - 4.0 * scale).abs() < 1e-6);
        let mut c = [0.3f32];
        assert!((clip_grad_norm(&mut [&mut c], 1.0) - 0.3).abs() < 1e-7);
        assert_eq!(c[0], 0.3, "below the limit nothing changes");
    }

    #[test]
    fn saved_state_continues_identically() {
        let dir = std::env::temp_dir().join(format!("ltc-adam-{}", std::process::id()));
        let path = dir.join("optim.safetensors");
        let mut a = Adam::new(&[3]);
        let mut p = [0.1f32, -0.2, 0.3];
        a.step(0.01, &mut [(&mut p, &[1.0, -2.0, 0.5])])
            .expect("step");
        a.save(&path).expect("save");
        let mut b = Adam::new(&[3]);
        b.load(&path).expect("load");
        assert_eq!(a, b);
        let mut q = p;
        a.step(0.01, &mut [(&mut p, &[0.3, 0.1, -1.0])]).expect("a");
        b.step(0.01, &mut [(&mut q, &[0.3, 0.1, -1.0])]).expect("b");
        assert_eq!(p, q);
        assert!(Adam::new(&[4]).load(&path).is_err(), "length mismatch");
        let _ = std::fs::remove_dir_all(dir);
    }
}
