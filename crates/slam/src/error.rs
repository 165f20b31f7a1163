//! Errors of the SLAM crate.

/// A configuration value that cannot be used; `field` is its path in `slam.toml`.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("slam config: {field}: {msg}")]
pub struct ConfigError {
    pub field: &'static str,
    pub msg: String,
}

impl ConfigError {
    pub fn new(field: &'static str, msg: impl Into<String>) -> Self {
        ConfigError { field, msg: msg.into() }
    }
}

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Error {
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// A scan that cannot be processed (no beams, non-finite angles, time going backwards is
    /// allowed and only disables velocity scaling).
    #[error("scan at t = {stamp_s} s: {msg}")]
    BadScan { stamp_s: f64, msg: String },
    /// A tile of the map store that does not decompress (corrupted spill).
    #[error("map tile ({tx}, {ty}): {msg}")]
    BadTile { tx: i32, ty: i32, msg: String },
}

pub type Result<T> = std::result::Result<T, Error>;
