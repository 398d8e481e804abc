//! Saving and loading small state as JSON, written atomically.

use std::path::Path;

use serde::Serialize;
use serde::de::DeserializeOwned;

use ltc_core::{CoreError, CoreResult, write_atomic};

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
