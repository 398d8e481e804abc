//! A multilayer perceptron built from config sizes.

use burn::module::{Module, Param};
use burn::nn::{Linear, LinearConfig};
use burn::tensor::activation::{elu, relu, tanh};
use burn::tensor::{Device, Tensor};
use serde::{Deserialize, Serialize};

use ltc_core::SeedStream;

use super::init::orthogonal;
use super::tensor::{from_rows, vector};

/// Hidden-layer activation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Activation {
    /// ELU with α = 1 (Bi-DexHands' choice).
    Elu,
    /// tanh (SB3's default for PPO).
    Tanh,
    /// ReLU.
    Relu,
}

impl Activation {
    /// Applies the activation.
    pub fn apply<const D: usize>(self, x: Tensor<D>) -> Tensor<D> {
        match self {
            Activation::Elu => elu(x, 1.0),
            Activation::Tanh => tanh(x),
            Activation::Relu => relu(x),
        }
    }
}

/// Linear layers with an activation between them (none after the last).
#[derive(Module, Debug)]
pub struct Mlp {
    /// The layers, input to output.
    pub layers: Vec<Linear>,
    /// The hidden activation.
    #[module(skip)]
    pub activation: Activation,
}

impl Mlp {
    /// An MLP with layer sizes `sizes` (input, hidden..., output), orthogonally initialised with gain
    /// `hidden_gain` on hidden layers and `out_gain` on the last one; biases start at zero.
    pub fn new(
        sizes: &[usize],
        activation: Activation,
        hidden_gain: f32,
        out_gain: f32,
        rng: &mut SeedStream,
        device: &Device,
    ) -> Self {
        let n = sizes.len().saturating_sub(1);
        let layers = (0..n)
            .map(|i| {
                let (din, dout) = (sizes[i], sizes[i + 1]);
                let gain = if i + 1 == n { out_gain } else { hidden_gain };
                // PyTorch's weight is (out, in); burn's Linear stores (in, out): transpose.
                let w_out_in = orthogonal(dout, din, gain, rng);
                let mut w = vec![0.0f32; din * dout];
                for o in 0..dout {
                    for k in 0..din {
                        w[k * dout + o] = w_out_in[o * din + k];
                    }
                }
                let mut lin = LinearConfig::new(din, dout).init(device);
                lin.weight = Param::from_tensor(from_rows(&w, din, dout, device));
                lin.bias = Some(Param::from_tensor(vector(&vec![0.0; dout], device)));
                lin
            })
            .collect();
        Self { layers, activation }
    }

    /// Forward pass on a batch (`batch × input`).
    pub fn forward(&self, mut x: Tensor<2>) -> Tensor<2> {
        let last = self.layers.len().saturating_sub(1);
        for (i, layer) in self.layers.iter().enumerate() {
            x = layer.forward(x);
            if i < last {
                x = self.activation.apply(x);
            }
        }
        x
    }

    /// Input dimension.
    pub fn input_dim(&self) -> usize {
        self.layers.first().map_or(0, |l| l.weight.val().dims()[0])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::nn::{cpu_device, to_vec};
    use ltc_core::rng_for;

    #[test]
    fn same_seed_same_network_and_shapes() {
        let dev = cpu_device();
        let build = || {
            let mut rng = rng_for(1, "init", 0);
            Mlp::new(
                &[3, 8, 2],
                Activation::Tanh,
                2f32.sqrt(),
                0.01,
                &mut rng,
                &dev,
            )
        };
        let (a, b) = (build(), build());
        let x = from_rows(&[0.1, -0.2, 0.3, 1.0, 2.0, 3.0], 2, 3, &dev);
        let ya = to_vec(a.forward(x.clone())).expect("ya");
        let yb = to_vec(b.forward(x)).expect("yb");
        assert_eq!(ya.len(), 4);
        assert_eq!(ya, yb);
        assert_eq!(a.input_dim(), 3);
    }
}
