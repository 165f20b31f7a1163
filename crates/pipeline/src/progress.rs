//! How a long stage reports its progress: the CLI draws bars, a library user may log or ignore.

/// Receives the progress of the pipeline's stages; all methods default to doing nothing.
pub trait Progress: Sync {
    /// A stage of `total` items (tracks, models, scans) starts.
    fn start(&self, _stage: &str, _total: usize) {}
    /// The item now being worked on.
    fn item(&self, _name: &str) {}
    /// `n` more items done.
    fn advance(&self, _n: usize) {}
    /// The stage is over.
    fn finish(&self) {}
}

/// Reports nothing.
pub struct Quiet;

impl Progress for Quiet {}
