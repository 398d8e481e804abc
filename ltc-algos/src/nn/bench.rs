//! Timing of one MLP training step (forward, MSE backward, Adam) and one forward pass, for `ltc-bench bench nn`.

use std::time::Instant;

use burn::module::Module;
use burn::optim::{AdamConfig, GradientsParams};
use rand_distr::{Distribution, StandardNormal};

use ltc_core::rng_for;

use super::{Activation, Mlp, from_rows, train_device};

/// Best-of-`reps` milliseconds of a training step and of a forward pass.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NnTiming {
    /// Forward + backward + Adam, milliseconds.
    pub train_step_ms: f64,
    /// Forward only (no autodiff), milliseconds.
    pub forward_ms: f64,
}

/// Times an ELU MLP with layer sizes `dims` at batch size `batch` (3 warm-up steps, best of `reps`).
pub fn time_mlp(dims: &[usize], batch: usize, reps: usize) -> NnTiming {
    let dev = train_device();
    let mut rng = rng_for(0, "bench", 0);
    let mut net = Mlp::new(dims, Activation::Elu, 2f32.sqrt(), 1.0, &mut rng, &dev);
    let (din, dout) = (dims[0], dims[dims.len() - 1]);
    let xs: Vec<f32> = (0..batch * din)
        .map(|_| StandardNormal.sample(&mut rng))
        .collect();
    let ys: Vec<f32> = (0..batch * dout)
        .map(|_| StandardNormal.sample(&mut rng))
        .collect();
    let x = from_rows(&xs, batch, din, &dev);
    let y = from_rows(&ys, batch, dout, &dev);
    let mut optim = AdamConfig::new().init();
    let mut best_train = f64::INFINITY;
    for i in 0..reps + 3 {
        let t = Instant::now();
        let loss = (net.forward(x.clone()) - y.clone()).square().mean();
        let grads = GradientsParams::from_grads(loss.backward(), &net);
        net = optim.step(3e-4, net, grads);
        let _ = net.layers[0].weight.val().into_data();
        if i >= 3 {
            best_train = best_train.min(t.elapsed().as_secs_f64() * 1e3);
        }
    }
    let infer = net.valid();
    let xv = from_rows(&xs, batch, din, &super::cpu_device());
    let mut best_fwd = f64::INFINITY;
    for i in 0..reps + 3 {
        let t = Instant::now();
        let _ = infer.forward(xv.clone()).into_data();
        if i >= 3 {
            best_fwd = best_fwd.min(t.elapsed().as_secs_f64() * 1e3);
        }
    }
    NnTiming {
        train_step_ms: best_train,
        forward_ms: best_fwd,
    }
}
