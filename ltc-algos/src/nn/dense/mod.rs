//! A hand-written dense network engine on plain `f32` slices: the plain MLP ([`DenseMlp`]), layer sequences with
//! BatchNorm1d and the penultimate L2 normalisation ([`DenseNet`], the LTC paper's shape in [`DenseNet::ltc`]),
//! either behind [`Network`]; products through `gemm` (or small loops for tiny shapes), a manual backward pass,
//! Adam over flat slices with global norm clipping, and safetensors I/O.
//!
//! Determinism: the same inputs on the same CPU give the same bits, on one thread or several
//! ([`set_matmul_threads`]).

mod act;
mod adam;
mod io;
mod matmul;
mod mlp;
mod net;
mod network;
#[cfg(test)]
mod tests;

pub use act::{exp, tanh};
pub use adam::{Adam, AdamHyper, clip_grad_norm};
pub use io::{NamedTensor, TensorFile, load_tensors, save_tensors};
pub use matmul::{
    Kernel, MatRef, SMALL_PRODUCT, matmul, matmul_threads, matmul_with, set_matmul_threads,
};
pub use mlp::DenseMlp;
pub use net::{
    BN_EPS, BN_MOMENTUM, DenseNet, L2_EPS, LTC_HIDDEN_GAIN, Layer, ltc_layers, ltc_layers_with,
    mlp_layers,
};
pub use network::Network;
