//! Scoring trajectory files (what `slamcorr eval` does, docs/design.md §3): the association of a
//! ground truth, an estimate and its corrected estimate, the evaluation of each, the Freiburg
//! relations, the calibration of the correction's spread (`eval --spread`), and the JSON report
//! (`eval --json`).
//!
//! Association (`metrics::pair_frames`): inputs without timestamps of their own (KITTI without
//! `--times`) pair by index and must have the same length; otherwise poses pair by nearest
//! timestamp within `t_max_diff_s` (evo's rule: estimated poses without ground truth are left
//! out). A corrected estimate has one pose per estimated pose, paired the same way.

use std::path::Path;

use slamcorr_geom::units::DEG_PER_RAD;
use slamcorr_geom::{Pose2, Relation, Trajectory};
use slamcorr_io::FrameSpread;
use slamcorr_learn::CorrectedPose;
use slamcorr_metrics::{
    self as metrics, EvalParams, Evaluation, MeanStd, Pairing, RelationsResult, SpreadCalibration, Unmatched,
};

use crate::{bad_input, Context, Error, Result};

/// A trajectory file as read: its poses, its path (for messages) and whether its poses carry
/// timestamps of their own.
#[derive(Clone, Copy)]
pub struct Input<'a> {
    pub trajectory: &'a Trajectory,
    pub path: &'a Path,
    pub stamped: bool,
}

/// Ground truth, estimate and corrected estimate restricted to their associated frames.
pub struct Associated {
    pub gt: Trajectory,
    pub est: Trajectory,
    pub corrected: Option<Trajectory>,
    /// `index` or `timestamp`.
    pub method: &'static str,
}

/// A pairing error of `file` against `reference`, both files named.
fn pairing_error(e: metrics::Error, file: &Path, what: &str, reference: &Path) -> Error {
    let hint = if matches!(e, metrics::Error::IndexPairing { .. }) { " (or give --times)" } else { "" };
    Error::BadInput(format!("{}: {e}{hint}; the reference is {what} {}", file.display(), reference.display()))
}

/// Pairs the estimate with the ground truth and the corrected estimate with the estimate.
pub fn associate(gt: Input, est: Input, corrected: Option<Input>, t_max_diff_s: f64) -> Result<Associated> {
    let pairing = Pairing::for_inputs(gt.stamped, est.stamped, t_max_diff_s, Unmatched::Skip);
    let a = metrics::pair_frames(gt.trajectory, est.trajectory, pairing)
        .map_err(|e| pairing_error(e, est.path, "the ground truth", gt.path))?;
    if a.len() < 2 {
        bad_input!(
            "{}: only {} poses pair with the ground truth {} within {t_max_diff_s} s; nothing to evaluate",
            est.path.display(),
            a.len(),
            gt.path.display(),
        );
    }
    let (gt_sel, est_sel) = a.select(gt.trajectory, est.trajectory);
    let corrected_sel = match corrected {
        None => None,
        Some(c) => {
            // Every estimated pose has its corrected pose: equal lengths, and each corrected frame
            // pairs with its own estimated frame.
            if c.trajectory.len() != est.trajectory.len() {
                bad_input!(
                    "{}: {} poses, but the estimate {} has {}; a corrected estimate has one pose per estimated pose",
                    c.path.display(),
                    c.trajectory.len(),
                    est.path.display(),
                    est.trajectory.len()
                );
            }
            let pairing = Pairing::for_inputs(est.stamped, c.stamped, t_max_diff_s, Unmatched::Error);
            let by_corrected = metrics::pair_frames(est.trajectory, c.trajectory, pairing)
                .map_err(|e| pairing_error(e, c.path, "the estimate", est.path))?;
            // Equal lengths and no shared partner: a one-to-one map, inverted here.
            let mut corrected_of = vec![0; est.trajectory.len()];
            for (k, &i) in by_corrected.reference.iter().enumerate() {
                corrected_of[i] = k;
            }
            let ids: Vec<usize> = a.estimate.iter().map(|&i| corrected_of[i]).collect();
            Some(c.trajectory.select(&ids))
        }
    };
    Ok(Associated { gt: gt_sel, est: est_sel, corrected: corrected_sel, method: pairing.method() })
}

/// Checks the evaluation's parameters before anything is read, naming each as the caller spells
/// it: `name("delta_tol")` is `--delta-tol` for the CLI and `delta_tol` for Python.
pub fn check_params(
    params: &EvalParams,
    t_max_diff_s: f64,
    relations_max_gap_s: f64,
    name: impl Fn(&str) -> String,
) -> std::result::Result<(), String> {
    for (field, v) in [("t_max_diff", t_max_diff_s), ("relations_max_gap", relations_max_gap_s)] {
        if !(v >= 0.0 && v.is_finite()) {
            return Err(format!("{} must be a non-negative number of seconds, got {v}", name(field)));
        }
    }
    params.rpe.validate().map_err(|e| match e {
        metrics::Error::InvalidParameter { name: field, value, why } => {
            let field = if field == "rel_delta_tol" { "delta_tol" } else { field };
            format!("{} {why}, got {value}", name(field))
        }
        other => other.to_string(),
    })
}

/// The evaluation of the associated estimate and of its correction (relative to the estimate's).
pub fn evaluate(a: &Associated, params: &EvalParams) -> Result<(Evaluation, Option<Evaluation>)> {
    let raw = metrics::evaluate(&a.gt, &a.est, None, params)?;
    let corrected = match &a.corrected {
        Some(c) => Some(metrics::evaluate(&a.gt, c, Some(&raw), params)?),
        None => None,
    };
    Ok((raw, corrected))
}

/// The Freiburg relation errors of `input` (docs/design.md §3); endpoints interpolated across
/// gaps of at most `max_gap_s` (0: never).
pub fn relations(
    input: Input,
    relations: &[Relation],
    relations_path: &Path,
    t_max_diff_s: f64,
    max_gap_s: f64,
) -> Result<RelationsResult> {
    metrics::relations_error(input.trajectory, relations, t_max_diff_s, max_gap_s)
        .context(|| format!("relations {} on {}", relations_path.display(), input.path.display()))
}

/// Quantile bins of the spread in `eval --spread`.
pub const SPREAD_BINS: usize = 10;

/// The calibration of a correction's spread (`eval --spread`, docs/design.md §6): the spread
/// file's frames (`slamcorr_io::spread`, one line per corrected frame: the last ones of the
/// corrected estimate `corrected`, as read) against the frame errors of the associated corrected
/// estimate. A frame counts when it has a spread line and its associated predecessor is the frame
/// before it in the file (its error is then that frame's); lin is the spread's x against `|ε.x|`,
/// rot θ against `|ε.θ|`.
pub fn spread_calibration(
    corrected: Input,
    a: &Associated,
    spreads: &[FrameSpread],
    spread_path: &Path,
    t_max_diff_s: f64,
) -> Result<SpreadCalibration> {
    let Some(sel) = &a.corrected else {
        bad_input!("{}: a spread needs the corrected estimate it was written with", spread_path.display());
    };
    let stamps = corrected.trajectory.stamps();
    let (n, k) = (stamps.len(), spreads.len());
    if k >= n {
        bad_input!(
            "{}: {k} frames, but the corrected estimate {} has {n} poses; a spread file has a line per corrected frame, never the first",
            spread_path.display(),
            corrected.path.display()
        );
    }
    // The corrected frames are the last k of the estimate (those after the model's first inputs).
    let first = n - k;
    for (j, sp) in spreads.iter().enumerate() {
        let t = stamps[first + j];
        if (sp.stamp_s - t).abs() > t_max_diff_s {
            bad_input!(
                "{}: frame {} of the file is stamped {}, but the corrected estimate {} has {t} there (its pose {}); a spread file has a line for each of the estimate's last frames, stamped as the estimate it was written with (the same --times)",
                spread_path.display(),
                j + 1,
                sp.stamp_s,
                corrected.path.display(),
                first + j
            );
        }
    }
    // Index in the file of each associated frame (its stamps are copies of the file's).
    let index_of = |t: f64| stamps.binary_search_by(|s| s.total_cmp(&t)).ok();
    let file_ids: Vec<Option<usize>> = sel.stamps().iter().map(|&t| index_of(t)).collect();
    let errors = metrics::frame_errors(&a.gt, sel)?;
    let mut pairs = SpreadPairs::default();
    for (t, e) in (1..sel.len()).zip(&errors.errors) {
        let (Some(i), Some(prev)) = (file_ids[t], file_ids[t - 1]) else { continue };
        if i < first || prev + 1 != i {
            continue;
        }
        pairs.push(e, spreads[i - first].x_m, spreads[i - first].theta_rad);
    }
    if pairs.len() < 2 {
        bad_input!(
            "{}: only {} of its {k} frames are corrected frames with ground truth; nothing to calibrate",
            spread_path.display(),
            pairs.len()
        );
    }
    pairs.calibration()
}

/// The calibration of a correction's spread frame by frame (`learn::correct`'s output `out` for
/// the poses of `corrected`, paired by index with `reference`), as `eval --spread` scores it;
/// `None` when no frame has a spread (a baseline model).
pub fn correction_spread(
    reference: &Trajectory,
    corrected: &Trajectory,
    out: &[CorrectedPose],
) -> Result<Option<SpreadCalibration>> {
    if !out.iter().any(|c| c.uncertainty.x > 0.0 || c.uncertainty.theta > 0.0) {
        return Ok(None);
    }
    let errors = metrics::frame_errors(reference, corrected)?;
    let mut pairs = SpreadPairs::default();
    for (c, e) in out.iter().skip(1).zip(&errors.errors).filter(|(c, _)| c.corrected) {
        pairs.push(e, c.uncertainty.x, c.uncertainty.theta);
    }
    pairs.calibration().map(Some)
}

/// Errors left in corrected frames beside the spreads of their corrections, per component.
#[derive(Default)]
struct SpreadPairs {
    lin: (Vec<f64>, Vec<f64>),
    rot: (Vec<f64>, Vec<f64>),
}

impl SpreadPairs {
    /// The error `e` (`ε_t`) of a corrected frame and its correction's spread along track and in heading.
    fn push(&mut self, e: &Pose2, spread_x_m: f64, spread_theta_rad: f64) {
        self.lin.0.push(e.x.abs());
        self.lin.1.push(spread_x_m);
        self.rot.0.push(e.theta.abs());
        self.rot.1.push(spread_theta_rad);
    }

    fn len(&self) -> usize {
        self.lin.0.len()
    }

    fn calibration(&self) -> Result<SpreadCalibration> {
        Ok(SpreadCalibration {
            frames: self.len(),
            lin_m: metrics::calibration(&self.lin.0, &self.lin.1, SPREAD_BINS)?,
            rot_rad: metrics::calibration(&self.rot.0, &self.rot.1, SPREAD_BINS)?,
        })
    }
}

/// How the ground truth and the estimate were paired (`association` in the JSON).
#[derive(serde::Serialize)]
pub struct AssociationReport {
    pub method: &'static str,
    pub t_max_diff_s: f64,
    /// Paired poses.
    pub poses: usize,
    pub gt_poses: usize,
    pub est_poses: usize,
}

/// Mean and standard deviation, as the JSON writes them.
#[derive(serde::Serialize)]
struct MeanStdReport {
    mean: f64,
    std: f64,
}

fn scaled(m: &MeanStd, scale: f64) -> MeanStdReport {
    MeanStdReport { mean: m.mean * scale, std: m.std * scale }
}

/// The relation errors of a trajectory in the JSON: metres and degrees.
#[derive(serde::Serialize)]
pub struct RelationsReport {
    count: usize,
    unmatched: usize,
    /// Matched relations with an interpolated endpoint (`eval --relations-max-gap`).
    interpolated: usize,
    trans_abs_m: MeanStdReport,
    trans_sq_m2: MeanStdReport,
    rot_abs_deg: MeanStdReport,
    rot_sq_deg2: MeanStdReport,
    /// The corrected estimate's, beside the estimate's.
    #[serde(skip_serializing_if = "Option::is_none")]
    corrected: Option<Box<RelationsReport>>,
}

impl RelationsReport {
    pub fn new(r: &RelationsResult, corrected: Option<&RelationsResult>) -> RelationsReport {
        RelationsReport {
            count: r.count,
            unmatched: r.unmatched,
            interpolated: r.interpolated,
            trans_abs_m: scaled(&r.trans_abs_m, 1.0),
            trans_sq_m2: scaled(&r.trans_sq_m2, 1.0),
            rot_abs_deg: scaled(&r.rot_abs_rad, DEG_PER_RAD),
            rot_sq_deg2: scaled(&r.rot_sq_rad2, DEG_PER_RAD * DEG_PER_RAD),
            corrected: corrected.map(|c| Box::new(RelationsReport::new(c, None))),
        }
    }
}

/// What `eval --json` writes: the estimate's evaluation at the top level, then the association,
/// the corrected estimate's evaluation (relative to the estimate's), the relations and the
/// spread's calibration.
#[derive(serde::Serialize)]
pub struct EvalReport<'a> {
    #[serde(flatten)]
    pub raw: Option<&'a Evaluation>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub association: Option<AssociationReport>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub corrected: Option<&'a Evaluation>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub relations: Option<RelationsReport>,
    /// The calibration of the correction's spread (`eval --spread`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub spread: Option<&'a SpreadCalibration>,
}

impl EvalReport<'_> {
    /// Writes the report as pretty JSON (complete or absent).
    pub fn write(&self, path: &Path) -> Result<()> {
        crate::json::write_pretty(path, self)
    }
}
