//! Model files on disk: the bytes are `slamcorr-learn`'s model file format (safetensors with
//! JSON metadata, `Model::to_bytes` / `Model::from_bytes`), written atomically.

use std::path::Path;

use slamcorr_learn::Model;

use crate::{Context, Error, Result};

/// Reads and checks a model file; every problem is bad input naming the file.
pub fn load_model(path: &Path) -> Result<Model> {
    let bytes = std::fs::read(path).map_err(|e| Error::BadInput(format!("{}: {e}", path.display())))?;
    Model::from_bytes(&bytes).map_err(|e| Error::BadInput(format!("{}: {e}", path.display())))
}

/// Writes `model` to `path` atomically.
pub fn save_model(path: &Path, model: &Model) -> Result<()> {
    let bytes = model.to_bytes().context(|| "serialising the model")?;
    slamcorr_io::write_bytes_atomic(path, &bytes)?;
    Ok(())
}
