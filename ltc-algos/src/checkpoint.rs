//! Saving and loading: module weights as safetensors, small state as JSON, both written atomically.

use std::path::Path;

use burn::module::Module;
use burn::store::{ModuleSnapshot, SafetensorsStore};
use serde::Serialize;
use serde::de::DeserializeOwned;

use ltc_core::{CoreError, CoreResult, write_atomic, write_atomic_with};

/// Writes `module`'s parameters to `path` (safetensors) atomically.
pub fn save_module<M: Module + ModuleSnapshot>(module: &M, path: &Path) -> CoreResult<()> {
    write_atomic_with(path, |tmp| {
        let mut store = SafetensorsStore::from_file(tmp).overwrite(true);
        module
            .save_into(&mut store)
            .map_err(|e| CoreError::Checkpoint {
                path: path.to_owned(),
                message: format!("{e:?}"),
            })
    })
}

/// Loads parameters saved by [`save_module`] into `module`; every tensor must be present.
pub fn load_module<M: Module + ModuleSnapshot>(mut module: M, path: &Path) -> CoreResult<M> {
    if !path.exists() {
        return Err(CoreError::Checkpoint {
            path: path.to_owned(),
            message: "file not found".into(),
        });
    }
    let mut store = SafetensorsStore::from_file(path);
    let result = module
        .load_from(&mut store)
        .map_err(|e| CoreError::Checkpoint {
            path: path.to_owned(),
            message: format!("{e:?}"),
        })?;
    if !result.missing.is_empty() {
        return Err(CoreError::Checkpoint {
            path: path.to_owned(),
            message: format!("missing tensors {:?}", result.missing),
        });
    }
    Ok(module)
}

/// Writes `value` as pretty JSON to `path` atomically.
pub fn save_json<T: Serialize>(path: &Path, value: &T) -> CoreResult<()> {
    let text = serde_json::to_vec_pretty(value).map_err(|e| CoreError::Checkpoint {
        path: path.to_owned(),
        message: e.to_string(),
    })?;
    write_atomic(path, &text)
}

/// Reads JSON written by [`save_json`].
pub fn load_json<T: DeserializeOwned>(path: &Path) -> CoreResult<T> {
    let text = std::fs::read(path).map_err(|e| CoreError::io(path, e))?;
    serde_json::from_slice(&text).map_err(|e| CoreError::Checkpoint {
        path: path.to_owned(),
        message: e.to_string(),
    })
}
