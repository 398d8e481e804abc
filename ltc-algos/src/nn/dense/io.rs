//! Named `f32` tensors in a safetensors file (little-endian, shapes in the JSON header), written atomically.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use safetensors::tensor::{Dtype, SafeTensors, TensorView};

use ltc_core::{CoreError, CoreResult, write_atomic};

/// One tensor to save: name, shape and row-major values.
#[derive(Debug, Clone)]
pub struct NamedTensor<'a> {
    /// Name in the file.
    pub name: String,
    /// Shape (the product must equal `data.len()`).
    pub shape: Vec<usize>,
    /// Values, row-major.
    pub data: &'a [f32],
}

impl<'a> NamedTensor<'a> {
    /// A tensor named `name`.
    pub fn new(name: impl Into<String>, shape: Vec<usize>, data: &'a [f32]) -> Self {
        Self {
            name: name.into(),
            shape,
            data,
        }
    }
}

fn bad(path: &Path, message: impl Into<String>) -> CoreError {
    CoreError::Checkpoint {
        path: path.to_owned(),
        message: message.into(),
    }
}

/// Writes `tensors` (and one optional metadata entry) to `path` as safetensors, atomically.
pub fn save_tensors(
    path: &Path,
    tensors: &[NamedTensor<'_>],
    metadata: Option<(&str, String)>,
) -> CoreResult<()> {
    let bytes: Vec<Vec<u8>> = tensors
        .iter()
        .map(|t| t.data.iter().flat_map(|v| v.to_le_bytes()).collect())
        .collect();
    let views = tensors
        .iter()
        .zip(&bytes)
        .map(|(t, b)| {
            TensorView::new(Dtype::F32, t.shape.clone(), b)
                .map(|v| (t.name.clone(), v))
                .map_err(|e| bad(path, format!("tensor `{}`: {e}", t.name)))
        })
        .collect::<CoreResult<Vec<_>>>()?;
    // One entry at most, so the header's bytes do not depend on a hash map's order.
    let info = metadata.map(|(k, v)| HashMap::from([(k.to_owned(), v)]));
    let buffer = safetensors::serialize(views, info).map_err(|e| bad(path, e.to_string()))?;
    write_atomic(path, &buffer)
}

/// The contents of a safetensors file read by [`load_tensors`].
#[derive(Debug)]
pub struct TensorFile {
    path: PathBuf,
    bytes: Vec<u8>,
}

/// Reads a safetensors file (checked when a tensor is taken out with [`TensorFile::get`]).
pub fn load_tensors(path: &Path) -> CoreResult<TensorFile> {
    let bytes = std::fs::read(path).map_err(|e| CoreError::io(path, e))?;
    SafeTensors::deserialize(&bytes).map_err(|e| bad(path, e.to_string()))?;
    Ok(TensorFile {
        path: path.to_owned(),
        bytes,
    })
}

impl TensorFile {
    fn parsed(&self) -> CoreResult<SafeTensors<'_>> {
        SafeTensors::deserialize(&self.bytes).map_err(|e| bad(&self.path, e.to_string()))
    }

    /// The `f32` tensor `name`, which must have shape `shape`.
    pub fn get(&self, name: &str, shape: &[usize]) -> CoreResult<Vec<f32>> {
        let st = self.parsed()?;
        let t = st
            .tensor(name)
            .map_err(|e| bad(&self.path, format!("tensor `{name}`: {e}")))?;
        if t.dtype() != Dtype::F32 || t.shape() != shape {
            return Err(bad(
                &self.path,
                format!(
                    "tensor `{name}` is {:?} {:?}, expected F32 {shape:?}",
                    t.dtype(),
                    t.shape()
                ),
            ));
        }
        Ok(t.data()
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect())
    }

    /// Whether the file holds a tensor named `name`.
    pub fn contains(&self, name: &str) -> bool {
        self.parsed().is_ok_and(|st| st.tensor(name).is_ok())
    }

    /// The metadata entry `key`.
    pub fn metadata(&self, key: &str) -> CoreResult<String> {
        let (_, meta) =
            SafeTensors::read_metadata(&self.bytes).map_err(|e| bad(&self.path, e.to_string()))?;
        meta.metadata()
            .as_ref()
            .and_then(|m| m.get(key).cloned())
            .ok_or_else(|| bad(&self.path, format!("metadata `{key}` missing")))
    }
}

impl super::DenseMlp {
    /// This MLP's parameters as tensors `{prefix}layers.{l}.weight` (`in × out`) and `{prefix}layers.{l}.bias`
    /// (burn's `Mlp` names and orientation).
    pub fn named_tensors(&self, prefix: &str) -> Vec<NamedTensor<'_>> {
        let s = self.sizes();
        (0..self.num_layers())
            .flat_map(|l| {
                let (w, b) = self.layer(l);
                [
                    NamedTensor::new(
                        format!("{prefix}layers.{l}.weight"),
                        vec![s[l], s[l + 1]],
                        w,
                    ),
                    NamedTensor::new(format!("{prefix}layers.{l}.bias"), vec![s[l + 1]], b),
                ]
            })
            .collect()
    }

    /// Loads the tensors written by [`Self::named_tensors`] with the same prefix; every shape must match.
    pub fn load_named(&mut self, file: &TensorFile, prefix: &str) -> CoreResult<()> {
        let s = self.sizes().to_vec();
        let mut params = Vec::with_capacity(self.params().len());
        for l in 0..self.num_layers() {
            params.extend(file.get(&format!("{prefix}layers.{l}.weight"), &[s[l], s[l + 1]])?);
            params.extend(file.get(&format!("{prefix}layers.{l}.bias"), &[s[l + 1]])?);
        }
        self.set_params(&params)
    }

    /// Writes the parameters to `path` (safetensors, no prefix) atomically.
    pub fn save(&self, path: &Path) -> CoreResult<()> {
        save_tensors(path, &self.named_tensors(""), None)
    }

    /// Reads parameters written by [`Self::save`].
    pub fn load(&mut self, path: &Path) -> CoreResult<()> {
        self.load_named(&load_tensors(path)?, "")
    }
}
