//! `DenseNet`: a sequence of [`Layer`]s (Linear, BatchNorm1d, activation, L2 normalisation) over one flat parameter
//! vector (trained) and one flat buffer vector (BatchNorm's running statistics: saved, never seen by the optimiser),
//! with a hand-written backward pass and the method surface of [`super::DenseMlp`].
//!
//! Modes: [`DenseNet::forward`] is evaluation mode (BatchNorm uses its running statistics, nothing is kept);
//! [`DenseNet::forward_train`] is training mode (BatchNorm normalises with the batch's statistics, moves its running
//! statistics and keeps what [`DenseNet::backward`] needs; the backward pass goes through the batch statistics);
//! [`DenseNet::forward_batch_stats`] computes training mode's output without touching the running statistics or the
//! kept pass. Layers other than BatchNorm behave the same in every mode.
//!
//! Parameter layout (`params()`, and the same for `grads()`): the layers' parameters in order (Linear: W row-major
//! `in × out`, then b; BatchNorm: γ, then β). Buffer layout (`buffers()`): each BatchNorm's running mean, then its
//! running variance.

mod batchnorm;
mod io;
mod l2norm;
mod layer;
#[cfg(test)]
mod tests;
#[cfg(test)]
mod tests_burn;

pub use batchnorm::{BN_EPS, BN_MOMENTUM};
pub use l2norm::L2_EPS;
pub use layer::{Layer, ltc_layers, ltc_layers_with, mlp_layers};

use ltc_core::{CoreError, CoreResult, SeedStream};

use super::act::{act_backward, activate, add_column_sums, bias_act};
use super::matmul::{MatRef, matmul};
use crate::nn::orthogonal;

/// Gain of the orthogonal initialisation of the hidden Linear layers of [`DenseNet::ltc`]: √2, as PPO's plain MLP
/// (Bi-DexHands, SB3).
pub const LTC_HIDDEN_GAIN: f32 = std::f32::consts::SQRT_2;

/// Which statistics BatchNorm normalises with in one forward pass.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Stats {
    /// The running statistics (evaluation mode).
    Running,
    /// The batch's statistics (training mode); `update` moves the running statistics.
    Batch { update: bool },
}

/// What a forward pass computed, per layer.
#[derive(Debug, Clone, Default)]
struct Pass {
    /// `acts[0]` the input, `acts[i + 1]` the output of layer i.
    acts: Vec<Vec<f32>>,
    /// BatchNorm layers: x̂ of the pass.
    x_hat: Vec<Vec<f32>>,
    /// BatchNorm layers in training mode: 1 / √(σ² + ε) per feature.
    inv_std: Vec<Vec<f32>>,
    /// L2 normalisation layers: the row norms.
    norms: Vec<Vec<f32>>,
    batch: usize,
}

impl Pass {
    fn new(layers: usize) -> Self {
        Self {
            acts: vec![Vec::new(); layers + 1],
            x_hat: vec![Vec::new(); layers],
            inv_std: vec![Vec::new(); layers],
            norms: vec![Vec::new(); layers],
            batch: 0,
        }
    }
}

/// A layer-sequence network with runtime sizes, its gradient buffer and reusable scratch space.
#[derive(Debug, Clone)]
pub struct DenseNet {
    layers: Vec<Layer>,
    /// `dims[i]` the input width of layer i, `dims[layers.len()]` the output width.
    dims: Vec<usize>,
    param_offsets: Vec<usize>,
    buffer_offsets: Vec<usize>,
    params: Vec<f32>,
    grads: Vec<f32>,
    buffers: Vec<f32>,
    /// Kept by [`Self::forward_train`] for [`Self::backward`].
    train: Pass,
    /// Scratch of [`Self::forward`] and [`Self::forward_batch_stats`].
    infer: Pass,
    /// Backward scratch (two gradients, ping-pong).
    delta: [Vec<f32>; 2],
    /// Row length after each L2 normalisation layer (1: the paper's unit sphere; see [`Self::set_l2_scale`]).
    l2_scale: f32,
}

impl DenseNet {
    /// The LTC paper's network ([`ltc_layers`]): Linear weights orthogonal with gain [`LTC_HIDDEN_GAIN`] (hidden)
    /// and `out_gain` (output), drawn from `rng` in layer order as [`super::DenseMlp::new`] draws them; biases 0,
    /// γ 1, β 0, running mean 0, running variance 1 (PyTorch's initial state).
    pub fn ltc(
        input: usize,
        hidden: &[usize],
        output: usize,
        out_gain: f32,
        rng: &mut SeedStream,
    ) -> Self {
        let layers = ltc_layers(input, hidden, output);
        Self::new(input, layers, LTC_HIDDEN_GAIN, out_gain, rng)
    }

    /// A network of `layers` on `input` features, Linear weights orthogonal (gain `out_gain` on the last Linear,
    /// `hidden_gain` on the others), the rest as [`Self::from_layers`].
    pub fn new(
        input: usize,
        layers: Vec<Layer>,
        hidden_gain: f32,
        out_gain: f32,
        rng: &mut SeedStream,
    ) -> Self {
        let mut net = Self::from_layers(input, layers);
        let last = net
            .layers
            .iter()
            .rposition(|l| matches!(l, Layer::Linear { .. }));
        for i in 0..net.layers.len() {
            if let Layer::Linear { input, output } = net.layers[i] {
                let gain = if Some(i) == last {
                    out_gain
                } else {
                    hidden_gain
                };
                let w_out_in = orthogonal(output, input, gain, rng);
                let w = &mut net.params[net.param_offsets[i]..][..input * output];
                for o in 0..output {
                    for c in 0..input {
                        w[c * output + o] = w_out_in[o * input + c];
                    }
                }
            }
        }
        net
    }

    /// A network of `layers` on `input` features with zero Linear weights and biases, and every BatchNorm in
    /// PyTorch's initial state (γ 1, β 0, running mean 0, running variance 1).
    ///
    /// # Panics
    /// If `layers` is empty or a layer's width differs from the previous layer's output (programming errors).
    pub fn from_layers(input: usize, layers: Vec<Layer>) -> Self {
        assert!(!layers.is_empty(), "a network needs at least one layer");
        let mut dims = vec![input];
        let (mut param_offsets, mut buffer_offsets, mut np, mut nb) = (vec![], vec![], 0, 0);
        for l in &layers {
            let din = dims[dims.len() - 1];
            if let Some(want) = l.input_dim() {
                assert_eq!(want, din, "{l:?} after a layer of width {din}");
            }
            dims.push(l.output_dim(din));
            param_offsets.push(np);
            buffer_offsets.push(nb);
            np += l.num_params();
            nb += l.num_buffers();
        }
        let n = layers.len();
        let mut net = Self {
            layers,
            dims,
            param_offsets,
            buffer_offsets,
            params: vec![0.0; np],
            grads: vec![0.0; np],
            buffers: vec![0.0; nb],
            train: Pass::new(n),
            infer: Pass::new(n),
            delta: [Vec::new(), Vec::new()],
            l2_scale: 1.0,
        };
        for i in 0..n {
            if let Layer::BatchNorm { dim } = net.layers[i] {
                net.params[net.param_offsets[i]..][..dim].fill(1.0);
                net.buffers[net.buffer_offsets[i] + dim..][..dim].fill(1.0);
            }
        }
        net
    }

    /// The layers, input side first.
    pub fn layers(&self) -> &[Layer] {
        &self.layers
    }

    /// Input width.
    pub fn input_dim(&self) -> usize {
        self.dims[0]
    }

    /// Output width.
    pub fn output_dim(&self) -> usize {
        self.dims[self.layers.len()]
    }

    /// Whether any layer is a BatchNorm (whose training and evaluation modes differ).
    pub fn has_batch_norm(&self) -> bool {
        !self.buffers.is_empty()
    }

    /// All trained parameters, in the layout of the module docs.
    pub fn params(&self) -> &[f32] {
        &self.params
    }

    /// All parameters, writable.
    pub fn params_mut(&mut self) -> &mut [f32] {
        &mut self.params
    }

    /// Accumulated gradients, same layout as [`Self::params`].
    pub fn grads(&self) -> &[f32] {
        &self.grads
    }

    /// Parameters and gradients at once (for an optimiser step).
    pub fn params_and_grads(&mut self) -> (&mut [f32], &mut [f32]) {
        (&mut self.params, &mut self.grads)
    }

    /// Sets every gradient to zero.
    pub fn zero_grad(&mut self) {
        self.grads.fill(0.0);
    }

    /// BatchNorm running statistics, in the layout of the module docs.
    pub fn buffers(&self) -> &[f32] {
        &self.buffers
    }

    /// Parameters of layer `i` (empty for layers without).
    pub fn layer_params(&self, i: usize) -> &[f32] {
        &self.params[self.param_offsets[i]..][..self.layers[i].num_params()]
    }

    /// Buffers of layer `i` (BatchNorm: running mean then running variance; empty for the others).
    pub fn layer_buffers(&self, i: usize) -> &[f32] {
        &self.buffers[self.buffer_offsets[i]..][..self.layers[i].num_buffers()]
    }

    /// Replaces all parameters; `params` must have [`Self::params`]'s length.
    pub fn set_params(&mut self, params: &[f32]) -> CoreResult<()> {
        replace(&mut self.params, params, "parameters")
    }

    /// Replaces all buffers; `buffers` must have [`Self::buffers`]'s length.
    pub fn set_buffers(&mut self, buffers: &[f32]) -> CoreResult<()> {
        replace(&mut self.buffers, buffers, "buffers")
    }

    /// Evaluation-mode inference on a row-major `batch × input` slice; returns `batch × output` (valid until the
    /// next call). Reuses internal buffers.
    pub fn forward(&mut self, x: &[f32]) -> &[f32] {
        self.run_infer(x, Stats::Running)
    }

    /// Training mode's output (batch statistics) without moving the running statistics or replacing the pass
    /// kept for [`Self::backward`]: the same bits as [`Self::forward_train`] on the same batch and parameters.
    pub fn forward_batch_stats(&mut self, x: &[f32]) -> &[f32] {
        self.run_infer(x, Stats::Batch { update: false })
    }

    fn run_infer(&mut self, x: &[f32], stats: Stats) -> &[f32] {
        let mut pass = std::mem::take(&mut self.infer);
        self.run(&mut pass, x, stats);
        self.infer = pass;
        &self.infer.acts[self.layers.len()]
    }

    /// Training-mode forward pass that moves BatchNorm's running statistics and keeps every layer's output for
    /// [`Self::backward`]; returns `batch × output`.
    pub fn forward_train(&mut self, x: &[f32]) -> &[f32] {
        let mut pass = std::mem::take(&mut self.train);
        self.run(&mut pass, x, Stats::Batch { update: true });
        self.train = pass;
        &self.train.acts[self.layers.len()]
    }

    /// Sets the row length after the L2 normalisation layers to `scale` ([`l2norm`]; 1 by default, the paper's).
    pub fn set_l2_scale(&mut self, scale: f32) {
        self.l2_scale = scale;
    }

    fn run(&mut self, pass: &mut Pass, x: &[f32], stats: Stats) {
        let din = self.input_dim().max(1);
        assert!(
            x.len().is_multiple_of(din),
            "input of length {} is not a multiple of the input width {din}",
            x.len()
        );
        pass.batch = x.len() / din;
        pass.acts[0].clear();
        pass.acts[0].extend_from_slice(x);
        for i in 0..self.layers.len() {
            self.forward_layer(i, pass, stats);
        }
    }

    /// Layer i from `pass.acts[i]` into `pass.acts[i + 1]`.
    fn forward_layer(&mut self, i: usize, pass: &mut Pass, stats: Stats) {
        let (done, rest) = pass.acts.split_at_mut(i + 1);
        let (x, y) = (&done[i], &mut rest[0]);
        let p = &self.params[self.param_offsets[i]..][..self.layers[i].num_params()];
        match self.layers[i] {
            Layer::Linear { input, output } => {
                let (w, b) = p.split_at(input * output);
                y.resize(pass.batch * output, 0.0);
                matmul(
                    y,
                    MatRef::row_major(x, pass.batch, input),
                    MatRef::row_major(w, input, output),
                    false,
                );
                bias_act(y, b, None);
            }
            Layer::BatchNorm { dim } => {
                let affine = p.split_at(dim);
                let buf = &mut self.buffers[self.buffer_offsets[i]..][..2 * dim];
                match stats {
                    Stats::Running => {
                        let (rm, rv) = buf.split_at(dim);
                        batchnorm::forward_eval(x, affine, (rm, rv), y);
                    }
                    Stats::Batch { update } => {
                        let running = update.then(|| buf.split_at_mut(dim));
                        pass.inv_std[i] =
                            batchnorm::forward_train(x, affine, running, &mut pass.x_hat[i], y);
                    }
                }
            }
            Layer::Act(a) => {
                y.clear();
                y.extend_from_slice(x);
                activate(y, a);
            }
            Layer::L2Norm { dim } => l2norm::forward(x, dim, self.l2_scale, y, &mut pass.norms[i]),
        }
    }

    /// Back-propagates `d_out` (∂loss/∂output, `batch × output`) through the last [`Self::forward_train`]: adds
    /// ∂loss/∂params to [`Self::grads`] and, if `d_input` is given, writes ∂loss/∂input into it.
    pub fn backward(&mut self, d_out: &[f32], d_input: Option<&mut Vec<f32>>) {
        let batch = self.train.batch;
        assert_eq!(d_out.len(), batch * self.output_dim(), "d_out shape");
        let [mut cur, mut next] = std::mem::take(&mut self.delta);
        cur.clear();
        cur.extend_from_slice(d_out);
        let want_input = d_input.is_some();
        let first_trained = self.layers.iter().position(|l| l.num_params() > 0);
        let mut grads = std::mem::take(&mut self.grads);
        for i in (0..self.layers.len()).rev() {
            if !want_input && first_trained.is_none_or(|f| i < f) {
                break;
            }
            let need_dx = want_input || first_trained.is_some_and(|f| i > f);
            let pass = &self.train;
            let np = self.layers[i].num_params();
            let g = &mut grads[self.param_offsets[i]..][..np];
            let p = &self.params[self.param_offsets[i]..][..np];
            match self.layers[i] {
                Layer::Linear { input, output } => {
                    let (gw, gb) = g.split_at_mut(input * output);
                    let dm = MatRef::row_major(&cur, batch, output);
                    matmul(
                        gw,
                        MatRef::row_major(&pass.acts[i], batch, input).t(),
                        dm,
                        true,
                    );
                    add_column_sums(gb, &cur);
                    if need_dx {
                        next.resize(batch * input, 0.0);
                        let w = MatRef::row_major(&p[..input * output], input, output);
                        matmul(&mut next, dm, w.t(), false);
                        std::mem::swap(&mut cur, &mut next);
                    }
                }
                Layer::BatchNorm { dim } => {
                    let (dg, db) = g.split_at_mut(dim);
                    let (x_hat, s) = (&pass.x_hat[i], &pass.inv_std[i]);
                    let dx = need_dx.then_some(&mut next);
                    batchnorm::backward(&cur, x_hat, &p[..dim], s, (dg, db), dx);
                    if need_dx {
                        std::mem::swap(&mut cur, &mut next);
                    }
                }
                Layer::Act(a) => act_backward(&mut cur, &pass.acts[i + 1], a),
                Layer::L2Norm { dim } => {
                    let (y, norms) = (&pass.acts[i + 1], &pass.norms[i]);
                    l2norm::backward(&cur, y, norms, (dim, self.l2_scale), &mut next);
                    std::mem::swap(&mut cur, &mut next);
                }
            }
        }
        if let Some(out) = d_input {
            out.clear();
            out.extend_from_slice(&cur);
        }
        self.grads = grads;
        self.delta = [cur, next];
    }
}

fn replace(dst: &mut [f32], src: &[f32], what: &str) -> CoreResult<()> {
    if src.len() != dst.len() {
        return Err(CoreError::Shape(format!(
            "{} {what} given, the network has {}",
            src.len(),
            dst.len()
        )));
    }
    dst.copy_from_slice(src);
    Ok(())
}
