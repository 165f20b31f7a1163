//! The pipeline's error: the failing library's own error, or bad input found by a stage, each
//! with the context of the stage that met it ("SLAM on test-01-city: ...").

use std::fmt;

pub type Result<T, E = Error> = std::result::Result<T, E>;

#[derive(Debug, thiserror::Error)]
pub enum Error {
    #[error(transparent)]
    Io(#[from] slamcorr_io::Error),
    #[error(transparent)]
    Sim(#[from] slamcorr_sim::Error),
    #[error(transparent)]
    Slam(#[from] slamcorr_slam::Error),
    #[error(transparent)]
    Learn(#[from] slamcorr_learn::Error),
    #[error(transparent)]
    Metrics(#[from] slamcorr_metrics::Error),
    #[error(transparent)]
    Report(#[from] slamcorr_report::Error),
    /// A problem with the user's input or configuration found by a stage itself.
    #[error("{0}")]
    BadInput(String),
    /// An output could not be written, or an internal step failed.
    #[error("{0}")]
    Failed(String),
    /// `what` failed because of `cause`. The cause is part of the message and deliberately not
    /// an error `source`: a chain printer (`anyhow`'s `{:#}`) would print it a second time.
    #[error("{what}: {cause}")]
    Context { what: String, cause: Box<Error> },
}

impl Error {
    /// True when the cause is the user's input (exit code 2 in the CLI), false for failures to
    /// write outputs and internal failures.
    pub fn is_bad_input(&self) -> bool {
        match self {
            Error::Io(e) => e.is_bad_input(),
            Error::Sim(_) | Error::Learn(_) | Error::Metrics(_) | Error::BadInput(_) => true,
            Error::Slam(e) => !matches!(e, slamcorr_slam::Error::BadTile { .. }),
            Error::Report(_) | Error::Failed(_) => false,
            Error::Context { cause, .. } => cause.is_bad_input(),
        }
    }
}

/// `.context(|| ...)` on any result whose error converts into [`Error`].
pub trait Context<T> {
    fn context<S: fmt::Display>(self, what: impl FnOnce() -> S) -> Result<T>;
}

impl<T, E: Into<Error>> Context<T> for std::result::Result<T, E> {
    fn context<S: fmt::Display>(self, what: impl FnOnce() -> S) -> Result<T> {
        self.map_err(|e| Error::Context { what: what().to_string(), cause: Box::new(e.into()) })
    }
}

/// `bad_input!("{}: ...", path.display())` returns an [`Error::BadInput`].
#[macro_export]
macro_rules! bad_input {
    ($($arg:tt)*) => { return Err($crate::Error::BadInput(format!($($arg)*))) };
}
