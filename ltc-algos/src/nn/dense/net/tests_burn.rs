//! The LTC network against the same network built from burn's modules (burn-nn's `Linear` and `BatchNorm`, `elu`,
//! the L2 normalisation as tensor operations), differentiated by burn's autodiff, on a tiny batch.

use burn::module::{Module, Param, RunningState};
use burn::nn::{BatchNorm, BatchNormConfig, Linear, LinearConfig};
use burn::optim::GradientsParams;
use burn::tensor::Tensor;
use burn::tensor::activation::elu;
use ltc_core::rng_for;
use rand_distr::{Distribution, StandardNormal};

use super::{DenseNet, L2_EPS, Layer};
use crate::nn::{Device, from_rows, to_vec, train_device, vector};

#[derive(Module, Debug)]
struct Oracle {
    linears: Vec<Linear>,
    norms: Vec<BatchNorm>,
}

impl Oracle {
    /// The same layers and values as `net` (an LTC-shaped `DenseNet`), trainable tensors tracked.
    fn of(net: &DenseNet, dev: &Device) -> Self {
        let (mut linears, mut norms) = (Vec::new(), Vec::new());
        for (i, layer) in net.layers().iter().enumerate() {
            let p = net.layer_params(i);
            match *layer {
                Layer::Linear { input, output } => {
                    let mut lin = LinearConfig::new(input, output).init(dev);
                    let (w, b) = p.split_at(input * output);
                    lin.weight =
                        Param::from_tensor(from_rows(w, input, output, dev).require_grad());
                    lin.bias = Some(Param::from_tensor(vector(b, dev).require_grad()));
                    linears.push(lin);
                }
                Layer::BatchNorm { dim } => {
                    let mut bn = BatchNormConfig::new(dim).init(dev);
                    bn.gamma = Param::from_tensor(vector(&p[..dim], dev).require_grad());
                    bn.beta = Param::from_tensor(vector(&p[dim..], dev).require_grad());
                    let r = net.layer_buffers(i);
                    bn.running_mean = RunningState::new(vector(&r[..dim], dev));
                    bn.running_var = RunningState::new(vector(&r[dim..], dev));
                    norms.push(bn);
                }
                _ => {}
            }
        }
        Self { linears, norms }
    }

    fn forward(&self, mut x: Tensor<2>) -> Tensor<2> {
        for (lin, bn) in self.linears.iter().zip(&self.norms) {
            x = elu(bn.forward(lin.forward(x)), 1.0);
        }
        let norm = x.clone().square().sum_dim(1).sqrt().clamp_min(L2_EPS);
        x = x / norm;
        self.linears[self.linears.len() - 1].forward(x)
    }

    /// Gradients in `DenseNet::params` order.
    fn grads(&self, net: &DenseNet, g: &GradientsParams) -> Vec<f32> {
        let (mut lin, mut bn) = (self.linears.iter(), self.norms.iter());
        let mut out = Vec::new();
        for layer in net.layers() {
            match layer {
                Layer::Linear { .. } => {
                    let l = lin.next().expect("linear");
                    out.extend(to_vec(g.get::<2>(l.weight.id).expect("w grad")).expect("w"));
                    let b = l.bias.as_ref().expect("bias");
                    out.extend(to_vec(g.get::<1>(b.id).expect("b grad")).expect("b"));
                }
                Layer::BatchNorm { .. } => {
                    let n = bn.next().expect("batchnorm");
                    out.extend(to_vec(g.get::<1>(n.gamma.id).expect("γ grad")).expect("γ"));
                    out.extend(to_vec(g.get::<1>(n.beta.id).expect("β grad")).expect("β"));
                }
                _ => {}
            }
        }
        out
    }

    /// Running statistics in `DenseNet::buffers` order.
    fn buffers(&self) -> Vec<f32> {
        let mut out = Vec::new();
        for n in &self.norms {
            out.extend(to_vec(n.running_mean.value_sync()).expect("mean"));
            out.extend(to_vec(n.running_var.value_sync()).expect("var"));
        }
        out
    }
}

fn assert_close(name: &str, got: &[f32], want: &[f32]) {
    assert_eq!(got.len(), want.len(), "{name} length");
    let scale = want.iter().fold(0.0f32, |m, v| m.max(v.abs())).max(1e-6);
    for (i, (g, w)) in got.iter().zip(want).enumerate() {
        assert!(
            (g - w).abs() <= 1e-4 * scale + 1e-6,
            "{name}[{i}]: {g} vs {w} (scale {scale})"
        );
    }
}

#[test]
fn ltc_network_matches_burn_batchnorm_and_autodiff() {
    let (batch, din, dout) = (6, 3, 2);
    let mut net = DenseNet::ltc(din, &[5, 4], dout, 0.8, &mut rng_for(7, "w", 0));
    // γ, β and biases away from their initial values, so that every path is checked.
    let mut rng = rng_for(8, "net-burn", 0);
    let p: Vec<f32> = net
        .params()
        .iter()
        .map(|v| {
            let n: f32 = StandardNormal.sample(&mut rng);
            v + 0.2 * n
        })
        .collect();
    net.set_params(&p).expect("params");
    let x: Vec<f32> = (0..batch * din)
        .map(|_| StandardNormal.sample(&mut rng))
        .collect();
    let c: Vec<f32> = (0..batch * dout)
        .map(|_| StandardNormal.sample(&mut rng))
        .collect();

    let dev = train_device();
    let oracle = Oracle::of(&net, &dev);
    let xt = from_rows(&x, batch, din, &dev).require_grad();
    let y = oracle.forward(xt.clone());
    let want_y = to_vec(y.clone()).expect("y");
    let loss = (y * from_rows(&c, batch, dout, &dev)).sum();
    let mut grads = loss.backward();
    let want_dx = to_vec(xt.grad_remove(&mut grads).expect("input grad")).expect("dx");
    let gp = GradientsParams::from_grads(grads, &oracle);

    let got_y = net.forward_train(&x).to_vec();
    net.zero_grad();
    let mut dx = Vec::new();
    net.backward(&c, Some(&mut dx));
    assert_close("output", &got_y, &want_y);
    assert_close("params", net.grads(), &oracle.grads(&net, &gp));
    assert_close("input", &dx, &want_dx);
    // burn moves the running variance with the biased batch variance, PyTorch (and the dense engine) with the
    // unbiased one: from the initial variance 1, r_σ² − 0.9 is 0.1 σ² in burn and 0.1 σ² N / (N − 1) here.
    let unbias = batch as f32 / (batch as f32 - 1.0);
    let mut want = oracle.buffers();
    let mut off = 0;
    for layer in net.layers() {
        if let Layer::BatchNorm { dim } = *layer {
            for v in &mut want[off + dim..off + 2 * dim] {
                *v = 0.9 + (*v - 0.9) * unbias;
            }
            off += 2 * dim;
        }
    }
    assert_close("running statistics", net.buffers(), &want);
}
