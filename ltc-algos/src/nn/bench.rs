//! Timing of one MLP training step (forward, MSE backward, Adam) and one forward pass, for `ltc-bench bench nn`
//! and the criterion benchmark.

use std::time::Instant;

use burn::module::Module;
use burn::optim::{AdamConfig, GradientsParams, ModuleOptimizer};
use burn::tensor::Tensor;
use rand_distr::{Distribution, StandardNormal};

use ltc_core::rng_for;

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

/// Times an ELU MLP with layer sizes `dims` at batch size `batch` (3 warm-up steps, best of `reps`).
pub fn time_mlp(dims: &[usize], batch: usize, reps: usize) -> NnTiming {
    let mut b = MlpBench::new(dims, batch);
    let best = |f: &mut dyn FnMut()| {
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
    };
    let train_step_ms = best(&mut || {
        b.train_step();
    });
    let forward_ms = best(&mut || {
        b.forward();
    });
    NnTiming {
        train_step_ms,
        forward_ms,
    }
}
