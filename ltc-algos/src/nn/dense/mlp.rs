//! `DenseMlp`: a multilayer perceptron over one flat parameter vector, with hand-written backward pass.
//!
//! Parameter layout (`params()`, and the same for `grads()`): for each layer l = 0, 1, … in order, its weight
//! `W_l` as a row-major `in_l × out_l` matrix (element (i, o) at `w_l + i · out_l + o`, the orientation burn's
//! `Linear` uses), then its bias `b_l` (`out_l` values). A layer computes `y = act(x · W_l + b_l)` on row-major
//! `batch × in_l` inputs; the last layer has no activation.

use ltc_core::{CoreError, CoreResult, SeedStream};

use super::act::{act_backward, add_column_sums, bias_act};
use super::matmul::{MatRef, matmul};
use crate::nn::{Activation, orthogonal};

/// A dense MLP with runtime layer sizes, its gradient buffer and reusable scratch space.
#[derive(Debug, Clone)]
pub struct DenseMlp {
    sizes: Vec<usize>,
    activation: Activation,
    params: Vec<f32>,
    grads: Vec<f32>,
    /// Offset of each layer's weight in `params`; its bias follows the weight.
    offsets: Vec<usize>,
    /// Training activations: `acts[0]` the input, `acts[l + 1]` the output of layer l.
    acts: Vec<Vec<f32>>,
    /// Inference scratch: the output of each layer.
    scratch: Vec<Vec<f32>>,
    /// Backward scratch (two gradients, ping-pong).
    delta: [Vec<f32>; 2],
    /// Rows of the last `forward_train`.
    batch: usize,
}

impl DenseMlp {
    /// An MLP with layer sizes `sizes` (input, hidden…, output), orthogonally initialised with gain `hidden_gain` on
    /// hidden layers and `out_gain` on the last; biases zero. Draws from `rng` exactly as [`crate::nn::Mlp::new`],
    /// so the same stream gives the same weights.
    pub fn new(
        sizes: &[usize],
        activation: Activation,
        hidden_gain: f32,
        out_gain: f32,
        rng: &mut SeedStream,
    ) -> Self {
        let mut net = Self::zeros(sizes, activation);
        let n = net.num_layers();
        for l in 0..n {
            let (din, dout) = (sizes[l], sizes[l + 1]);
            let gain = if l + 1 == n { out_gain } else { hidden_gain };
            let w_out_in = orthogonal(dout, din, gain, rng);
            let w = &mut net.params[net.offsets[l]..net.offsets[l] + din * dout];
            for o in 0..dout {
                for i in 0..din {
                    w[i * dout + o] = w_out_in[o * din + i];
                }
            }
        }
        net
    }

    /// An MLP with all parameters zero.
    pub fn zeros(sizes: &[usize], activation: Activation) -> Self {
        let mut offsets = Vec::new();
        let mut total = 0;
        for w in sizes.windows(2) {
            offsets.push(total);
            total += w[0] * w[1] + w[1];
        }
        Self {
            sizes: sizes.to_vec(),
            activation,
            params: vec![0.0; total],
            grads: vec![0.0; total],
            acts: vec![Vec::new(); sizes.len()],
            scratch: vec![Vec::new(); sizes.len()],
            offsets,
            delta: [Vec::new(), Vec::new()],
            batch: 0,
        }
    }

    /// Layer sizes, input first.
    pub fn sizes(&self) -> &[usize] {
        &self.sizes
    }

    /// The hidden activation.
    pub fn activation(&self) -> Activation {
        self.activation
    }

    /// Number of linear layers.
    pub fn num_layers(&self) -> usize {
        self.sizes.len().saturating_sub(1)
    }

    /// Input width.
    pub fn input_dim(&self) -> usize {
        self.sizes.first().copied().unwrap_or(0)
    }

    /// Output width.
    pub fn output_dim(&self) -> usize {
        self.sizes.last().copied().unwrap_or(0)
    }

    /// All parameters, in the layout of the module docs.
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

    /// Weight (`in × out`, row-major) and bias of layer `l`.
    pub fn layer(&self, l: usize) -> (&[f32], &[f32]) {
        let (din, dout, o) = (self.sizes[l], self.sizes[l + 1], self.offsets[l]);
        let (w, b) = self.params[o..o + din * dout + dout].split_at(din * dout);
        (w, b)
    }

    /// Replaces all parameters; `params` must have [`Self::params`]'s length.
    pub fn set_params(&mut self, params: &[f32]) -> CoreResult<()> {
        if params.len() != self.params.len() {
            return Err(CoreError::Shape(format!(
                "{} parameters given, the MLP {:?} has {}",
                params.len(),
                self.sizes,
                self.params.len()
            )));
        }
        self.params.copy_from_slice(params);
        Ok(())
    }

    fn rows(&self, x: &[f32]) -> usize {
        let din = self.input_dim().max(1);
        assert!(
            x.len().is_multiple_of(din),
            "input of length {} is not a multiple of the input width {din}",
            x.len()
        );
        x.len() / din
    }

    /// One layer: `out = act(x · W + b)` (no activation on the last layer).
    fn layer_forward(&self, l: usize, x: &[f32], out: &mut Vec<f32>, batch: usize) {
        let (din, dout) = (self.sizes[l], self.sizes[l + 1]);
        let (w, b) = self.layer(l);
        out.resize(batch * dout, 0.0);
        matmul(
            out,
            MatRef::row_major(x, batch, din),
            MatRef::row_major(w, din, dout),
            false,
        );
        let act = (l + 1 < self.num_layers()).then_some(self.activation);
        bias_act(out, b, act);
    }

    /// Inference on a row-major `batch × input` slice; returns `batch × output` (valid until the next call).
    /// Reuses internal buffers: no allocation once they have grown to the batch size.
    pub fn forward(&mut self, x: &[f32]) -> &[f32] {
        let batch = self.rows(x);
        let mut scratch = std::mem::take(&mut self.scratch);
        for l in 0..self.num_layers() {
            let (done, rest) = scratch.split_at_mut(l + 1);
            let input = if l == 0 { x } else { &done[l] };
            self.layer_forward(l, input, &mut rest[0], batch);
        }
        self.scratch = scratch;
        self.scratch.last().map_or(&[], |v| v.as_slice())
    }

    /// Forward pass that keeps every layer's activation for [`Self::backward`]; returns `batch × output`.
    pub fn forward_train(&mut self, x: &[f32]) -> &[f32] {
        let batch = self.rows(x);
        let mut acts = std::mem::take(&mut self.acts);
        acts[0].clear();
        acts[0].extend_from_slice(x);
        for l in 0..self.num_layers() {
            let (done, rest) = acts.split_at_mut(l + 1);
            self.layer_forward(l, &done[l], &mut rest[0], batch);
        }
        self.acts = acts;
        self.batch = batch;
        self.acts.last().map_or(&[], |v| v.as_slice())
    }

    /// Back-propagates `d_out` (∂loss/∂output, `batch × output`) through the last [`Self::forward_train`]:
    /// adds ∂loss/∂params to [`Self::grads`] and, if `d_input` is given, writes ∂loss/∂input into it.
    pub fn backward(&mut self, d_out: &[f32], d_input: Option<&mut Vec<f32>>) {
        let batch = self.batch;
        assert_eq!(d_out.len(), batch * self.output_dim(), "d_out shape");
        let [mut cur, mut next] = std::mem::take(&mut self.delta);
        let mut grads = std::mem::take(&mut self.grads);
        let n = self.num_layers();
        let want_input = d_input.is_some();
        for l in (0..n).rev() {
            let (din, dout, off) = (self.sizes[l], self.sizes[l + 1], self.offsets[l]);
            let d: &[f32] = if l + 1 == n { d_out } else { &cur };
            let (gw, gb) = grads[off..off + din * dout + dout].split_at_mut(din * dout);
            let x = MatRef::row_major(&self.acts[l], batch, din);
            let dm = MatRef::row_major(d, batch, dout);
            matmul(gw, x.t(), dm, true);
            add_column_sums(gb, d);
            if l > 0 || want_input {
                let (w, _) = self.layer(l);
                next.resize(batch * din, 0.0);
                matmul(&mut next, dm, MatRef::row_major(w, din, dout).t(), false);
                if l > 0 {
                    act_backward(&mut next, &self.acts[l], self.activation);
                }
                std::mem::swap(&mut cur, &mut next);
            }
        }
        if let Some(out) = d_input {
            out.clear();
            out.extend_from_slice(&cur);
        }
        self.grads = grads;
        self.delta = [cur, next];
    }

    /// The Jacobian-vector product of the last [`Self::forward_train`]: d output / d params · `v` (`v` in the
    /// layout of [`Self::params`]), the forward-mode (R-operator, Pearlmutter 1994) pass through the kept
    /// activations. Written into `out` (`batch × output`); the inputs are held fixed. TRPO's Fisher-vector product
    /// is this followed by [`Self::backward`].
    pub fn jvp(&mut self, v: &[f32], out: &mut Vec<f32>) {
        assert_eq!(v.len(), self.params.len(), "tangent length");
        let batch = self.batch;
        let n = self.num_layers();
        let [mut cur, mut next] = std::mem::take(&mut self.delta);
        for l in 0..n {
            let (din, dout, off) = (self.sizes[l], self.sizes[l + 1], self.offsets[l]);
            let (vw, vb) = v[off..off + din * dout + dout].split_at(din * dout);
            next.resize(batch * dout, 0.0);
            // R(z) = x · V_W + V_b + R(x) · W, with R(x) = 0 at the input.
            let x = MatRef::row_major(&self.acts[l], batch, din);
            matmul(&mut next, x, MatRef::row_major(vw, din, dout), false);
            if l > 0 {
                let (w, _) = self.layer(l);
                let rx = MatRef::row_major(&cur, batch, din);
                matmul(&mut next, rx, MatRef::row_major(w, din, dout), true);
            }
            bias_act(&mut next, vb, None);
            if l + 1 < n {
                act_backward(&mut next, &self.acts[l + 1], self.activation);
            }
            std::mem::swap(&mut cur, &mut next);
        }
        out.clear();
        out.extend_from_slice(&cur);
        self.delta = [cur, next];
    }
}
