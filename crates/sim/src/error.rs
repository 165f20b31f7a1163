//! Errors of the simulator: every one names the field that was wrong and why.

/// A bad simulator setting (the only way the simulator fails: it reads no files).
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum Error {
    /// A named world, sensor, protocol or scale that does not exist.
    #[error("unknown {field} `{value}` (expected one of: {expected})")]
    Unknown { field: &'static str, value: String, expected: &'static str },
    /// A number outside its valid range.
    #[error("{field} = {value} is invalid: {why}")]
    Invalid { field: &'static str, value: f64, why: String },
    /// Drawing or encoding the world picture failed.
    #[error("rendering the world picture failed: {0}")]
    Render(String),
}

pub type Result<T> = std::result::Result<T, Error>;

/// `Err(Invalid)` unless `value` is finite and within `[lo, hi]`.
pub(crate) fn check_range(field: &'static str, value: f64, lo: f64, hi: f64) -> Result<()> {
    if !value.is_finite() {
        return Err(Error::Invalid { field, value, why: "not a finite number".into() });
    }
    if value < lo {
        return Err(Error::Invalid { field, value, why: format!("must be at least {lo}") });
    }
    if value > hi {
        return Err(Error::Invalid { field, value, why: format!("must be at most {hi}") });
    }
    Ok(())
}
