//! `Network`: the plain MLP ([`DenseMlp`]) or the LTC paper's normalised network ([`DenseNet::ltc`]) behind one
//! type, so that an agent holds either as its configuration says.

use ltc_core::{CoreResult, SeedStream};

use super::io::{NamedTensor, TensorFile};
use super::{DenseMlp, DenseNet};
use crate::nn::Activation;

/// An actor, critic or other network of an agent.
#[derive(Debug, Clone)]
pub enum Network {
    /// Linear → activation blocks and a Linear output.
    Mlp(DenseMlp),
    /// Linear → BatchNorm1d → ELU blocks, the penultimate L2 normalisation and a Linear output (boxed: it holds
    /// more scratch than the MLP).
    Ltc(Box<DenseNet>),
}

impl Network {
    /// With `normalization`, the LTC shape ([`super::ltc_layers`]; `activation` is ignored there, the callers'
    /// configs require ELU); else [`DenseMlp::new`] with sizes `input, hidden…, output`. Linear weights orthogonal
    /// with gain `hidden_gain` (hidden) and `out_gain` (output): both draw the same weights from `rng`.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        input: usize,
        hidden: &[usize],
        output: usize,
        activation: Activation,
        normalization: bool,
        hidden_gain: f32,
        out_gain: f32,
        rng: &mut SeedStream,
    ) -> Self {
        if normalization {
            Self::ltc_net(input, hidden, output, true, (hidden_gain, out_gain), rng)
        } else {
            let mut sizes = vec![input];
            sizes.extend_from_slice(hidden);
            sizes.push(output);
            Network::Mlp(DenseMlp::new(
                &sizes,
                activation,
                hidden_gain,
                out_gain,
                rng,
            ))
        }
    }

    /// Whether this is the normalised network (BatchNorm: training and evaluation modes differ).
    pub fn is_normalized(&self) -> bool {
        matches!(self, Network::Ltc(_))
    }

    /// The normalised network ([`super::ltc_layers_with`]: with `batch_norm = false` without its BatchNorm1d
    /// layers), Linear weights orthogonal with gains `(hidden, output)` drawn from `rng` in layer order.
    pub fn ltc_net(
        input: usize,
        hidden: &[usize],
        output: usize,
        batch_norm: bool,
        (hidden_gain, out_gain): (f32, f32),
        rng: &mut SeedStream,
    ) -> Self {
        let layers = super::ltc_layers_with(input, hidden, output, batch_norm);
        Network::Ltc(Box::new(DenseNet::new(
            input,
            layers,
            hidden_gain,
            out_gain,
            rng,
        )))
    }

    /// The normalised network with its penultimate rows of length `scale` ([`DenseNet::set_l2_scale`]); the plain
    /// MLP unchanged (it has no L2 normalisation; configs reject a scale other than 1 there).
    pub fn with_l2_scale(mut self, scale: f32) -> Self {
        if let Network::Ltc(n) = &mut self {
            n.set_l2_scale(scale);
        }
        self
    }

    /// Whether the network has BatchNorm1d layers (what its saved files hold running statistics for).
    pub fn has_batch_norm(&self) -> bool {
        match self {
            Network::Mlp(_) => false,
            Network::Ltc(n) => n.has_batch_norm(),
        }
    }

    /// Input width.
    pub fn input_dim(&self) -> usize {
        match self {
            Network::Mlp(n) => n.input_dim(),
            Network::Ltc(n) => n.input_dim(),
        }
    }

    /// Output width.
    pub fn output_dim(&self) -> usize {
        match self {
            Network::Mlp(n) => n.output_dim(),
            Network::Ltc(n) => n.output_dim(),
        }
    }

    /// Evaluation-mode inference (BatchNorm with its running statistics).
    pub fn forward(&mut self, x: &[f32]) -> &[f32] {
        match self {
            Network::Mlp(n) => n.forward(x),
            Network::Ltc(n) => n.forward(x),
        }
    }

    /// Training-mode forward pass kept for [`Self::backward`] (BatchNorm with the batch's statistics, running
    /// statistics moved).
    pub fn forward_train(&mut self, x: &[f32]) -> &[f32] {
        match self {
            Network::Mlp(n) => n.forward_train(x),
            Network::Ltc(n) => n.forward_train(x),
        }
    }

    /// Training mode's output without moving any running statistic or replacing the kept pass
    /// ([`DenseNet::forward_batch_stats`]; the plain MLP's [`DenseMlp::forward`]).
    pub fn forward_batch_stats(&mut self, x: &[f32]) -> &[f32] {
        match self {
            Network::Mlp(n) => n.forward(x),
            Network::Ltc(n) => n.forward_batch_stats(x),
        }
    }

    /// Back-propagates through the last [`Self::forward_train`] (see [`DenseMlp::backward`]).
    pub fn backward(&mut self, d_out: &[f32], d_input: Option<&mut Vec<f32>>) {
        match self {
            Network::Mlp(n) => n.backward(d_out, d_input),
            Network::Ltc(n) => n.backward(d_out, d_input),
        }
    }

    /// The Jacobian-vector product of the last [`Self::forward_train`] ([`DenseMlp::jvp`]); the normalised network
    /// has none (its BatchNorm couples the rows of a batch), which is an error.
    pub fn jvp(&mut self, v: &[f32], out: &mut Vec<f32>) -> CoreResult<()> {
        match self {
            Network::Mlp(n) => {
                n.jvp(v, out);
                Ok(())
            }
            Network::Ltc(_) => Err(ltc_core::CoreError::Agent(
                "the Jacobian-vector product is implemented for plain MLPs only, not the normalised network".into(),
            )),
        }
    }

    /// Replaces all trained parameters (same length as [`Self::params`]).
    pub fn set_params(&mut self, params: &[f32]) -> CoreResult<()> {
        match self {
            Network::Mlp(n) => n.set_params(params),
            Network::Ltc(n) => {
                let (p, _) = n.params_and_grads();
                if p.len() != params.len() {
                    return Err(ltc_core::CoreError::Shape(format!(
                        "{} parameters given, the network has {}",
                        params.len(),
                        p.len()
                    )));
                }
                p.copy_from_slice(params);
                Ok(())
            }
        }
    }

    /// All trained parameters.
    pub fn params(&self) -> &[f32] {
        match self {
            Network::Mlp(n) => n.params(),
            Network::Ltc(n) => n.params(),
        }
    }

    /// Accumulated gradients.
    pub fn grads(&self) -> &[f32] {
        match self {
            Network::Mlp(n) => n.grads(),
            Network::Ltc(n) => n.grads(),
        }
    }

    /// Parameters and gradients at once (for an optimiser step).
    pub fn params_and_grads(&mut self) -> (&mut [f32], &mut [f32]) {
        match self {
            Network::Mlp(n) => n.params_and_grads(),
            Network::Ltc(n) => n.params_and_grads(),
        }
    }

    /// Sets every gradient to zero.
    pub fn zero_grad(&mut self) {
        match self {
            Network::Mlp(n) => n.zero_grad(),
            Network::Ltc(n) => n.zero_grad(),
        }
    }

    /// Parameters (and BatchNorm statistics) as named tensors.
    pub fn named_tensors(&self, prefix: &str) -> Vec<NamedTensor<'_>> {
        match self {
            Network::Mlp(n) => n.named_tensors(prefix),
            Network::Ltc(n) => n.named_tensors(prefix),
        }
    }

    /// Loads what [`Self::named_tensors`] wrote with the same prefix.
    pub fn load_named(&mut self, file: &TensorFile, prefix: &str) -> CoreResult<()> {
        match self {
            Network::Mlp(n) => n.load_named(file, prefix),
            Network::Ltc(n) => n.load_named(file, prefix),
        }
    }
}
