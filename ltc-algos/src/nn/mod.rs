//! The neural-network layer: the only module that names the NN backend (burn 0.22, `flex` CPU backend), and the
//! hand-written dense engine ([`dense`]) that PPO trains with.
//!
//! Everything random here (weight initialisation) draws from ltc's own seeded streams, not from the backend's
//! generator, so the same seed gives the same network on every machine.

mod bench;
pub mod dense;
mod grad;
mod init;
mod mlp;
mod tensor;

pub use bench::{DenseBench, MlpBench, NnTiming, time_dense_ltc, time_dense_mlp, time_mlp};
pub use burn::module::{Module, Param};
pub use burn::tensor::{Device, Tensor, TensorData};
pub use grad::clip_grad_norm;
pub use init::orthogonal;
pub use mlp::{Activation, Mlp};
pub use tensor::{from_rows, to_vec, vector};

/// The CPU device used for inference.
pub fn cpu_device() -> Device {
    Device::flex()
}

/// The CPU device with automatic differentiation, used for training.
pub fn train_device() -> Device {
    Device::flex().autodiff()
}
