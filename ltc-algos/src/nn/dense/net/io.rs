//! `DenseNet` parameters and BatchNorm running statistics as named safetensors tensors.
//!
//! Names follow PyTorch's `nn.Sequential` under the name `layers` (the layer's index in the sequence, activations
//! and the L2 normalisation counted): a Linear at index i is `{prefix}layers.{i}.weight` (`in × out`, the
//! orientation of [`super::super::DenseMlp`]) and `{prefix}layers.{i}.bias`; a BatchNorm at index i is
//! `{prefix}layers.{i}.weight` (γ), `.bias` (β), `.running_mean` and `.running_var`.

use std::path::Path;

use ltc_core::CoreResult;

use super::super::io::{NamedTensor, TensorFile, load_tensors, save_tensors};
use super::{DenseNet, Layer};

/// A tensor's name and shape, and where its values sit (`buffer`: in the buffers, else in the parameters).
struct Slot {
    name: String,
    shape: Vec<usize>,
    buffer: bool,
    start: usize,
}

impl Slot {
    fn range(&self) -> std::ops::Range<usize> {
        self.start..self.start + self.shape.iter().product::<usize>()
    }
}

fn slots(net: &DenseNet, prefix: &str) -> Vec<Slot> {
    let mut out = Vec::new();
    for (i, layer) in net.layers().iter().enumerate() {
        let (p, b) = (net.param_offsets[i], net.buffer_offsets[i]);
        let mut slot = |name: &str, shape: Vec<usize>, buffer: bool, start: usize| {
            out.push(Slot {
                name: format!("{prefix}layers.{i}.{name}"),
                shape,
                buffer,
                start,
            });
        };
        match *layer {
            Layer::Linear { input, output } => {
                slot("weight", vec![input, output], false, p);
                slot("bias", vec![output], false, p + input * output);
            }
            Layer::BatchNorm { dim } => {
                slot("weight", vec![dim], false, p);
                slot("bias", vec![dim], false, p + dim);
                slot("running_mean", vec![dim], true, b);
                slot("running_var", vec![dim], true, b + dim);
            }
            Layer::Act(_) | Layer::L2Norm { .. } => {}
        }
    }
    out
}

impl DenseNet {
    /// Parameters and running statistics as named tensors (names in the module docs).
    pub fn named_tensors(&self, prefix: &str) -> Vec<NamedTensor<'_>> {
        slots(self, prefix)
            .into_iter()
            .map(|s| {
                let src = if s.buffer {
                    &self.buffers
                } else {
                    &self.params
                };
                NamedTensor::new(s.name.clone(), s.shape.clone(), &src[s.range()])
            })
            .collect()
    }

    /// Loads the tensors written by [`Self::named_tensors`] with the same prefix; every name and shape must match.
    /// Nothing changes when one is missing or has another shape.
    pub fn load_named(&mut self, file: &TensorFile, prefix: &str) -> CoreResult<()> {
        let mut params = self.params.clone();
        let mut buffers = self.buffers.clone();
        for s in slots(self, prefix) {
            let values = file.get(&s.name, &s.shape)?;
            let dst = if s.buffer { &mut buffers } else { &mut params };
            dst[s.range()].copy_from_slice(&values);
        }
        self.params = params;
        self.buffers = buffers;
        Ok(())
    }

    /// Writes parameters and running statistics to `path` (safetensors, no prefix) atomically.
    pub fn save(&self, path: &Path) -> CoreResult<()> {
        save_tensors(path, &self.named_tensors(""), None)
    }

    /// Reads what [`Self::save`] wrote.
    pub fn load(&mut self, path: &Path) -> CoreResult<()> {
        self.load_named(&load_tensors(path)?, "")
    }
}
