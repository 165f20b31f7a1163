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
    /// No relation had both endpoints matched to a trajectory pose. (No "relations:" prefix: the
    /// caller names the relations file and the trajectory.)
    #[error("none of the {total} relations has both endpoints within {max_diff_s} s of a trajectory timestamp")]
    NoMatchedRelations { total: usize, max_diff_s: f64 },
    /// Pairing by index: the two sides differ in length. The caller names the files.
    #[error("{estimate} poses, but the reference has {reference}; without timestamps poses pair by index, so the lengths must agree")]
    IndexPairing { reference: usize, estimate: usize },
    /// Pairing by timestamp: an estimate frame has no reference pose close enough in time.
    #[error("frame {frame} (t = {stamp_s} s) has no reference pose within {max_diff_s} s")]
    NoPartner { frame: usize, stamp_s: f64, max_diff_s: f64 },
    /// Pairing by timestamp: two estimate frames found the same reference pose, so the reference
    /// displacement between them would be zero (the reference is sparser than the estimate).
    #[error("frames {first} and {second} both pair with reference pose {reference}; the reference is too sparse to pair frame by frame")]
    SharedPartner { first: usize, second: usize, reference: usize },
    /// Relative fields against a raw evaluation of another number of frames (another track).
    #[error("relative errors: the raw evaluation has {raw} frames, this one {frames}; compare on the same frames")]
    RawMismatch { raw: usize, frames: usize },
}

pub type Result<T, E = Error> = std::result::Result<T, E>;
