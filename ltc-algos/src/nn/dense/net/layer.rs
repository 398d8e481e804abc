//! The layers a [`super::DenseNet`] is made of, and the LTC paper's layer sequence.

use crate::nn::Activation;

/// One layer, on row-major `batch × width` activations.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Layer {
    /// y = x · W + b, W an `input × output` row-major matrix (the orientation of [`super::super::DenseMlp`] and
    /// burn's `Linear`); parameters W then b.
    Linear {
        /// Input width.
        input: usize,
        /// Output width.
        output: usize,
    },
    /// BatchNorm1d over `dim` features ([`super::batchnorm`]): parameters γ then β; buffers (saved, not trained)
    /// running mean then running variance.
    BatchNorm {
        /// Features.
        dim: usize,
    },
    /// An element-wise activation (ELU with α = 1, tanh or ReLU).
    Act(Activation),
    /// Division of each row by its L2 norm ([`super::l2norm`]), the penultimate normalisation of Bjorck et al. 2021.
    L2Norm {
        /// Features.
        dim: usize,
    },
}

impl Layer {
    /// Output width given the input width.
    pub fn output_dim(&self, input: usize) -> usize {
        match *self {
            Layer::Linear { output, .. } => output,
            Layer::BatchNorm { dim } | Layer::L2Norm { dim } => dim,
            Layer::Act(_) => input,
        }
    }

    /// The input width this layer requires, where it fixes one.
    pub fn input_dim(&self) -> Option<usize> {
        match *self {
            Layer::Linear { input, .. } => Some(input),
            Layer::BatchNorm { dim } | Layer::L2Norm { dim } => Some(dim),
            Layer::Act(_) => None,
        }
    }

    /// Trained parameters (in the network's flat parameter vector).
    pub fn num_params(&self) -> usize {
        match *self {
            Layer::Linear { input, output } => input * output + output,
            Layer::BatchNorm { dim } => 2 * dim,
            Layer::Act(_) | Layer::L2Norm { .. } => 0,
        }
    }

    /// Saved but untrained values (BatchNorm's running statistics).
    pub fn num_buffers(&self) -> usize {
        match *self {
            Layer::BatchNorm { dim } => 2 * dim,
            _ => 0,
        }
    }
}

/// The LTC paper's network (Section 5, after Bjorck et al. 2021): for every hidden width a block
/// Linear → BatchNorm1d → ELU, then the L2 normalisation of the last hidden features, then a Linear output.
/// Without hidden layers, the single Linear layer.
pub fn ltc_layers(input: usize, hidden: &[usize], output: usize) -> Vec<Layer> {
    ltc_layers_with(input, hidden, output, true)
}

/// [`ltc_layers`], or with `batch_norm = false` the same without the BatchNorm1d layers (Linear → ELU blocks, the
/// penultimate L2 normalisation, a Linear output; a study variant, `algo.ppo.batch_norm`).
pub fn ltc_layers_with(
    input: usize,
    hidden: &[usize],
    output: usize,
    batch_norm: bool,
) -> Vec<Layer> {
    let mut layers = Vec::with_capacity(3 * hidden.len() + 2);
    let mut width = input;
    for &h in hidden {
        layers.push(Layer::Linear {
            input: width,
            output: h,
        });
        if batch_norm {
            layers.push(Layer::BatchNorm { dim: h });
        }
        layers.push(Layer::Act(Activation::Elu));
        width = h;
    }
    if !hidden.is_empty() {
        layers.push(Layer::L2Norm { dim: width });
    }
    layers.push(Layer::Linear {
        input: width,
        output,
    });
    layers
}

/// The plain MLP as layers: Linear → `activation` per hidden width, then a Linear output (the layers of
/// [`super::super::DenseMlp`]).
pub fn mlp_layers(sizes: &[usize], activation: Activation) -> Vec<Layer> {
    let n = sizes.len().saturating_sub(1);
    let mut layers = Vec::with_capacity(2 * n);
    for (l, w) in sizes.windows(2).enumerate() {
        layers.push(Layer::Linear {
            input: w[0],
            output: w[1],
        });
        if l + 1 < n {
            layers.push(Layer::Act(activation));
        }
    }
    layers
}
