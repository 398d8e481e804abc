//! Conversions between plain `f32` slices and burn tensors.

use burn::tensor::{Device, Tensor, TensorData};

use ltc_core::{CoreError, CoreResult};

/// A `rows × cols` tensor from row-major data.
pub fn from_rows(data: &[f32], rows: usize, cols: usize, device: &Device) -> Tensor<2> {
    Tensor::from_data(TensorData::new(data.to_vec(), [rows, cols]), device)
}

/// A 1-D tensor.
pub fn vector(data: &[f32], device: &Device) -> Tensor<1> {
    Tensor::from_data(TensorData::new(data.to_vec(), [data.len()]), device)
}

/// The values of a tensor, row-major.
pub fn to_vec<const D: usize>(t: Tensor<D>) -> CoreResult<Vec<f32>> {
    t.into_data()
        .try_into_vec::<f32>()
        .map_err(|e| CoreError::Shape(format!("tensor to f32 vector: {e:?}")))
}
