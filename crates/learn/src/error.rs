//! The error type of the `learn` crate.

pub type Result<T, E = Error> = std::result::Result<T, E>;

#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// An invalid configuration (checked once, at construction).
    #[error("invalid configuration: {0}")]
    Config(String),
    /// Training or correction data with inconsistent sizes.
    #[error("{0}")]
    Shape(String),
    /// Not enough data for what was asked.
    #[error("{0}")]
    TooFew(String),
    /// A numerical failure (non-finite input, failed decomposition).
    #[error("{0}")]
    Numeric(String),
    /// A model file that cannot be used, with what is wrong in it.
    #[error("model file: {0}")]
    Model(String),
}
