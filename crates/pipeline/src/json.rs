//! The pipeline's JSON outputs (`eval --json`, `results.json`, `stage.json`): pretty, one
//! trailing newline, written atomically (complete or absent).

use std::path::Path;

use crate::{Error, Result};

/// Writes `value` as pretty JSON to `path`.
pub(crate) fn write_pretty(path: &Path, value: &impl serde::Serialize) -> Result<()> {
    let text = serde_json::to_string_pretty(value).map_err(|e| Error::Failed(format!("{}: {e}", path.display())))?;
    slamcorr_io::write_bytes_atomic(path, (text + "\n").as_bytes())?;
    Ok(())
}
