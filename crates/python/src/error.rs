//! The library crates' errors as Python exceptions, with the CLI's messages: bad input (what the
//! CLI exits 2 for) is a `ValueError`, a failure to write or an internal failure (exit 1) an
//! `OSError`.

use pyo3::exceptions::{PyOSError, PyValueError};
use pyo3::PyErr;

/// Any library error that the pipeline's error wraps.
pub fn to_py(e: impl Into<slamcorr_pipeline::Error>) -> PyErr {
    let e: slamcorr_pipeline::Error = e.into();
    if e.is_bad_input() {
        PyValueError::new_err(e.to_string())
    } else {
        PyOSError::new_err(e.to_string())
    }
}

/// A `ValueError` with this message.
pub fn bad(msg: impl Into<String>) -> PyErr {
    PyValueError::new_err(msg.into())
}
