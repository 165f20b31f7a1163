//! `slamcorr.evaluate`: what `slamcorr eval --json` writes, as a dict. The same calls
//! (`pipeline::evaluation`) build the same `EvalReport`, serialised by the same serde_json and
//! read back by Python's `json`: the same keys and the same digits.

use std::path::PathBuf;

use pyo3::prelude::*;
use slamcorr_io::FrameSpread;
use slamcorr_metrics::{self as metrics, EvalParams};
use slamcorr_pipeline::evaluation::{self, AssociationReport, EvalReport, Input, RelationsReport};

use crate::arrays::{checked, require_finite, values, Dim};
use crate::error::{bad, to_py};
use crate::trajectory::Trajectory;

/// A trajectory argument: a `Trajectory`, or a file read in `format` (else its own extension's).
fn trajectory(obj: &Bound<'_, PyAny>, format: Option<&str>, times: Option<&PathBuf>) -> PyResult<Py<Trajectory>> {
    if let Ok(t) = obj.cast::<Trajectory>() {
        return Ok(t.clone().unbind());
    }
    let path: PathBuf =
        obj.extract().map_err(|_| bad("a trajectory is a slamcorr.Trajectory or the path of a trajectory file"))?;
    Py::new(obj.py(), Trajectory::read_file(path, format, times.cloned())?)
}

fn input(t: &Trajectory) -> Input<'_> {
    Input { trajectory: &t.inner, path: std::path::Path::new(&t.name), stamped: t.stamped }
}

/// A spread argument: the file of `slamcorr correct --spread`, or the (n, 4) array `correct` returns.
fn spreads(obj: &Bound<'_, PyAny>) -> PyResult<(Vec<FrameSpread>, PathBuf)> {
    if let Ok(path) = obj.extract::<PathBuf>() {
        return Ok((slamcorr_io::read_spread(&path).map_err(to_py)?, path));
    }
    let a = checked::<f64>(obj, "spread", "float64", &[Dim::Any, Dim::Is(4)])?;
    let v = values(&a, "spread")?;
    require_finite(v, 4, "spread")?;
    let rows = v.chunks_exact(4).map(|r| FrameSpread { stamp_s: r[0], x_m: r[1], y_m: r[2], theta_rad: r[3] });
    Ok((rows.collect(), PathBuf::from("<spread>")))
}

/// Scores an estimate against ground truth as `slamcorr eval --json` does and returns its JSON
/// as a dict: the estimate's evaluation at the top level, `association`, `corrected`,
/// `relations`, `spread`. `gt`, `est`, `corrected`: `Trajectory`s or trajectory files (`format`,
/// `gt_format`, `est_format`, `times` as the CLI's flags); `relations` a Freiburg relations file
/// (then `gt` may be None); `spread` the file of `correct --spread` or the array of `correct`.
#[pyfunction]
#[pyo3(signature = (gt, est, corrected=None, *, format=None, gt_format=None, est_format=None, times=None, t_max_diff=0.01, align="none", delta=1.0, delta_unit="f", all_pairs=false, delta_tol=0.1, pairs_from_reference=false, relations=None, relations_max_gap=0.0, spread=None))]
#[allow(clippy::too_many_arguments)]
pub fn evaluate<'py>(
    py: Python<'py>,
    gt: Option<&Bound<'py, PyAny>>,
    est: &Bound<'py, PyAny>,
    corrected: Option<&Bound<'py, PyAny>>,
    format: Option<&str>,
    gt_format: Option<&str>,
    est_format: Option<&str>,
    times: Option<PathBuf>,
    t_max_diff: f64,
    align: &str,
    delta: f64,
    delta_unit: &str,
    all_pairs: bool,
    delta_tol: f64,
    pairs_from_reference: bool,
    relations: Option<PathBuf>,
    relations_max_gap: f64,
    spread: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let unit = match delta_unit {
        "f" => metrics::DeltaUnit::Frames,
        "m" => metrics::DeltaUnit::Meters,
        other => return Err(bad(format!("delta_unit: {other:?}; expected \"f\" (frames) or \"m\" (metres)"))),
    };
    let alignment = match align {
        "none" => metrics::Alignment::None,
        "se2" => metrics::Alignment::Se2,
        other => return Err(bad(format!("align: {other:?}; expected \"none\" or \"se2\""))),
    };
    let rpe = metrics::RpeParams { delta, unit, all_pairs, rel_delta_tol: delta_tol, pairs_from_reference };
    let params = EvalParams { rpe, alignment };
    evaluation::check_params(&params, t_max_diff, relations_max_gap, str::to_string).map_err(bad)?;
    let gt = gt.filter(|g| !g.is_none());
    if gt.is_none() && relations.is_none() {
        return Err(bad("give gt, or relations"));
    }
    let est_format = est_format.or(format);
    let est = trajectory(est, est_format, times.as_ref())?;
    let corrected =
        corrected.filter(|c| !c.is_none()).map(|c| trajectory(c, est_format, times.as_ref())).transpose()?;
    let gt = gt.map(|g| trajectory(g, gt_format.or(format), times.as_ref())).transpose()?;
    let (est, corrected, gt) = (est.get(), corrected.as_ref().map(|c| c.get()), gt.as_ref().map(|g| g.get()));

    let mut scored = None;
    let mut association = None;
    if let Some(gt) = gt {
        let assoc = evaluation::associate(input(gt), input(est), corrected.map(input), t_max_diff).map_err(to_py)?;
        let (raw, corr) = evaluation::evaluate(&assoc, &params).map_err(|e| {
            let c = corrected.map(|c| format!(" (corrected {})", c.name)).unwrap_or_default();
            bad(format!("{} against the ground truth {}{c}: {e}", est.name, gt.name))
        })?;
        association = Some(AssociationReport {
            method: assoc.method,
            t_max_diff_s: t_max_diff,
            poses: assoc.gt.len(),
            gt_poses: gt.inner.len(),
            est_poses: est.inner.len(),
        });
        scored = Some((assoc, raw, corr));
    }
    let spread = match spread.filter(|s| !s.is_none()) {
        None => None,
        Some(s) => {
            let (Some((assoc, _, _)), Some(c)) = (&scored, corrected) else {
                return Err(bad("spread needs gt and corrected"));
            };
            let (rows, path) = spreads(s)?;
            Some(evaluation::spread_calibration(input(c), assoc, &rows, &path, t_max_diff).map_err(to_py)?)
        }
    };
    let relations = match &relations {
        None => None,
        Some(path) => {
            let rel = slamcorr_io::read_relations(path).map_err(to_py)?;
            let mut results = Vec::new();
            for t in std::iter::once(est).chain(corrected) {
                results
                    .push(evaluation::relations(input(t), &rel, path, t_max_diff, relations_max_gap).map_err(to_py)?);
            }
            Some(RelationsReport::new(&results[0], results.get(1)))
        }
    };
    let report = EvalReport {
        raw: scored.as_ref().map(|s| &s.1),
        association,
        corrected: scored.as_ref().and_then(|s| s.2.as_ref()),
        relations,
        spread: spread.as_ref(),
    };
    let json = serde_json::to_string(&report).map_err(|e| bad(format!("the report: {e}")))?;
    py.import("json")?.call_method1("loads", (json,))
}
