//! The one error type of the `io` crate: every message names the file, and for text formats the
//! line (1-based) and the field, so a user can open the file at the right place.

use std::path::{Path, PathBuf};

pub type Result<T, E = Error> = std::result::Result<T, E>;

#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The file could not be opened or read.
    #[error("{}: {cause}", path.display())]
    Read { path: PathBuf, cause: std::io::Error },
    /// The file could not be written (or the temporary file renamed into place).
    #[error("{}: cannot write: {cause}", path.display())]
    Write { path: PathBuf, cause: std::io::Error },
    /// A text line is malformed.
    #[error("{}:{line}: {msg}", path.display())]
    Line { path: PathBuf, line: usize, msg: String },
    /// A binary record is malformed at a byte offset.
    #[error("{}: byte {offset}: {msg}", path.display())]
    Offset { path: PathBuf, offset: u64, msg: String },
    /// The file as a whole is unusable (empty, inconsistent with another file, ...).
    #[error("{}: {msg}", path.display())]
    File { path: PathBuf, msg: String },
}

impl Error {
    pub fn line(path: &Path, line: usize, msg: impl Into<String>) -> Self {
        Error::Line { path: path.to_path_buf(), line, msg: msg.into() }
    }

    pub fn file(path: &Path, msg: impl Into<String>) -> Self {
        Error::File { path: path.to_path_buf(), msg: msg.into() }
    }

    pub fn offset(path: &Path, offset: u64, msg: impl Into<String>) -> Self {
        Error::Offset { path: path.to_path_buf(), offset, msg: msg.into() }
    }

    /// True when the error comes from the input (exit code 2 in the CLI), false for failures to
    /// write outputs.
    pub fn is_bad_input(&self) -> bool {
        !matches!(self, Error::Write { .. })
    }
}
