//! Timing of one MLP training step (forward, MSE backward, Adam) and one forward pass, with burn and with the
//! dense engine on the same initial weights and data (and of the LTC network on the dense engine), for
//! `ltc-bench bench nn` and the criterion benchmark.

use std::time::Instant;

use burn::module::Module;
use burn::optim::{AdamConfig, GradientsParams, ModuleOptimizer};
use burn::tensor::Tensor;
use rand_distr::{Distribution, StandardNormal};

use ltc_core::rng_for;

use super::dense::{Adam, DenseMlp, DenseNet, Network};
use super::{Activation, Mlp, cpu_device, from_rows, train_device};

/// Best-of-`reps` milliseconds of a training step and of a forward pass.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NnTiming {
    /// Forward + backward + Adam, milliseconds.
    pub train_step_ms: f64,
    /// Forward only (no autodiff), milliseconds.
    pub forward_ms: f64,
}

/// An ELU MLP with random regression data, stepped with Adam on an MSE loss.
pub struct MlpBench {
    net: Option<Mlp>,
    optim: ModuleOptimizer,
    x: Tensor<2>,
    y: Tensor<2>,
    x_plain: Tensor<2>,
}

impl MlpBench {
    /// An MLP with layer sizes `dims` and a batch of `batch` random rows.
    pub fn new(dims: &[usize], batch: usize) -> Self {
        let dev = train_device();
        let mut rng = rng_for(0, "bench", 0);
        let net = Mlp::new(dims, Activation::Elu, 2f32.sqrt(), 1.0, &mut rng, &dev);
        let (din, dout) = (dims[0], dims[dims.len() - 1]);
        let xs: Vec<f32> = (0..batch * din)
            .map(|_| StandardNormal.sample(&mut rng))
            .collect();
        let ys: Vec<f32> = (0..batch * dout)
            .map(|_| StandardNormal.sample(&mut rng))
            .collect();
        Self {
            net: Some(net),
            optim: AdamConfig::new().init(),
            x: from_rows(&xs, batch, din, &dev),
            y: from_rows(&ys, batch, dout, &dev),
            x_plain: from_rows(&xs, batch, din, &cpu_device()),
        }
    }

    /// One forward + backward + Adam step; returns the loss.
    pub fn train_step(&mut self) -> f32 {
        let Some(net) = self.net.take() else {
            return f32::NAN;
        };
        let loss = (net.forward(self.x.clone()) - self.y.clone())
            .square()
            .mean();
        let value = loss.clone().into_scalar::<f32>();
        let grads = GradientsParams::from_grads(loss.backward(), &net);
        self.net = Some(self.optim.step(3e-4, net, grads));
        value
    }

    /// One forward pass without autodiff; returns the first output.
    pub fn forward(&self) -> f32 {
        self.net.as_ref().map_or(f32::NAN, |n| {
            n.valid()
                .forward(self.x_plain.clone())
                .slice([0..1, 0..1])
                .into_scalar::<f32>()
        })
    }
}

/// The same problem as [`MlpBench`] on the dense engine ([`super::dense`]), as the plain MLP or the LTC network.
pub struct DenseBench {
    net: Network,
    adam: Adam,
    x: Vec<f32>,
    y: Vec<f32>,
    d_out: Vec<f32>,
}

impl DenseBench {
    /// An MLP with layer sizes `dims` and a batch of `batch` random rows (the same weights and data as
    /// [`MlpBench::new`]).
    pub fn new(dims: &[usize], batch: usize) -> Self {
        Self::with(dims, batch, false)
    }

    /// The LTC network ([`DenseNet::ltc`]) with layer sizes `dims` (input, hidden…, output), trained in training
    /// mode and timed forward in evaluation mode, as `torch_mlp.py --ltc`.
    pub fn ltc(dims: &[usize], batch: usize) -> Self {
        Self::with(dims, batch, true)
    }

    fn with(dims: &[usize], batch: usize, ltc: bool) -> Self {
        let mut rng = rng_for(0, "bench", 0);
        let (din, dout) = (dims[0], dims[dims.len() - 1]);
        let net = if ltc {
            Network::Ltc(Box::new(DenseNet::ltc(
                din,
                &dims[1..dims.len() - 1],
                dout,
                1.0,
                &mut rng,
            )))
        } else {
            Network::Mlp(DenseMlp::new(
                dims,
                Activation::Elu,
                2f32.sqrt(),
                1.0,
                &mut rng,
            ))
        };
        let x = (0..batch * din)
            .map(|_| StandardNormal.sample(&mut rng))
            .collect();
        let y = (0..batch * dout)
            .map(|_| StandardNormal.sample(&mut rng))
            .collect();
        Self {
            adam: Adam::new(&[net.params().len()]),
            net,
            x,
            y,
            d_out: Vec::new(),
        }
    }

    /// One forward + backward + Adam step on the MSE loss; returns the loss.
    pub fn train_step(&mut self) -> f32 {
        let out = self.net.forward_train(&self.x);
        let scale = 2.0 / out.len().max(1) as f32;
        self.d_out.clear();
        let mut loss = 0.0f64;
        for (o, t) in out.iter().zip(&self.y) {
            loss += f64::from((o - t) * (o - t));
            self.d_out.push(scale * (o - t));
        }
        self.net.zero_grad();
        self.net.backward(&self.d_out, None);
        let (p, g) = self.net.params_and_grads();
        if self.adam.step(3e-4, &mut [(p, &*g)]).is_err() {
            return f32::NAN;
        }
        (loss / self.y.len().max(1) as f64) as f32
    }

    /// One forward pass (evaluation mode); returns the first output.
    pub fn forward(&mut self) -> f32 {
        self.net
            .forward(&self.x)
            .first()
            .copied()
            .unwrap_or(f32::NAN)
    }
}

/// Best of `reps` runs of `f` after 3 warm-up runs, in milliseconds.
fn best_ms(reps: usize, f: &mut dyn FnMut()) -> f64 {
    (0..reps + 3)
        .map(|i| {
            let t = Instant::now();
            f();
            if i >= 3 {
                t.elapsed().as_secs_f64() * 1e3
            } else {
                f64::INFINITY
            }
        })
        .fold(f64::INFINITY, f64::min)
}

/// Times burn on an ELU MLP with layer sizes `dims` at batch size `batch` (3 warm-up steps, best of `reps`).
pub fn time_mlp(dims: &[usize], batch: usize, reps: usize) -> NnTiming {
    let mut b = MlpBench::new(dims, batch);
    NnTiming {
        train_step_ms: best_ms(reps, &mut || {
            b.train_step();
        }),
        forward_ms: best_ms(reps, &mut || {
            b.forward();
        }),
    }
}

/// Times the dense engine on the same problem as [`time_mlp`].
pub fn time_dense_mlp(dims: &[usize], batch: usize, reps: usize) -> NnTiming {
    time_dense(DenseBench::new(dims, batch), reps)
}

/// Times the LTC network on the dense engine ([`DenseBench::ltc`]).
pub fn time_dense_ltc(dims: &[usize], batch: usize, reps: usize) -> NnTiming {
    time_dense(DenseBench::ltc(dims, batch), reps)
}

fn time_dense(mut b: DenseBench, reps: usize) -> NnTiming {
    NnTiming {
        train_step_ms: best_ms(reps, &mut || {
            b.train_step();
        }),
        forward_ms: best_ms(reps, &mut || {
            b.forward();
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn burn_and_dense_follow_the_same_adam_trajectory() {
        let (mut a, mut b) = (
            MlpBench::new(&[6, 16, 3], 32),
            DenseBench::new(&[6, 16, 3], 32),
        );
        let (first_a, first_b) = (a.train_step(), b.train_step());
        assert!(
            (first_a - first_b).abs() < 1e-5 * first_a.abs(),
            "{first_a} vs {first_b}"
        );
        let (mut la, mut lb) = (first_a, first_b);
        for step in 1..30 {
            (la, lb) = (a.train_step(), b.train_step());
            assert!(
                (la - lb).abs() < 1e-4 * la.abs(),
                "step {step}: burn {la} vs dense {lb}"
            );
        }
        assert!(la < first_a && lb < first_b, "both descend");
    }
}
