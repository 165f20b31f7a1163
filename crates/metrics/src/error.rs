//! The error type of the metrics crate: every way the inputs of a metric can be unusable.

/// Why a metric could not be computed. Every variant is bad input (exit code 2 in the CLI).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Error {
    /// Reference and estimate must pair up pose by pose (associate them first).
    #[error("{what}: the reference has {reference} poses but the estimate has {estimate}; associate them first (same length needed)")]
    LengthMismatch { what: &'static str, reference: usize, estimate: usize },
    /// Not enough poses for the metric (a displacement needs two, an alignment needs two, ...).
    #[error("{what}: needs at least {needed} poses, got {got}")]
    TooFewPoses { what: &'static str, needed: usize, got: usize },
    /// A parameter out of its domain (e.g. an RPE delta of 0 frames).
    #[error("invalid parameter {name} = {value}: {why}")]
    InvalidParameter { name: &'static str, value: f64, why: &'static str },
    /// The delta selected no pose pair (evo: "produced an empty index list").
    #[error("RPE: delta = {delta} {unit} produced no pose pair among {poses} poses; try a lower delta")]
    NoPairs { delta: f64, unit: &'static str, poses: usize },
    /// The positions do not determine a rotation (all points coincide).
    #[error("SE(2) Umeyama alignment: degenerate point sets (the positions of one trajectory all coincide)")]
    DegenerateAlignment,
    /// No relation had both endpoints matched to a trajectory pose.
    #[error(
        "relations: none of the {total} relations has both endpoints within {max_diff_s} s of a trajectory timestamp"
    )]
    NoMatchedRelations { total: usize, max_diff_s: f64 },
}

pub type Result<T, E = Error> = std::result::Result<T, E>;
