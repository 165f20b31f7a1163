//! Out-of-fold shrinkage of the correction (docs/design.md §6): whatever keeps the corrected trajectory
//! from drifting more than the raw one.
//!
//! A correction model helps only as far as its predictions carry over to tracks it has not seen.
//! On a new track (another sensor, another kind of street) an ensemble trained to the noise level
//! of its training tracks can predict corrections that are partly noise; applied in full, they
//! add error. The remedy here is the classical one of stacking / post-hoc calibration: estimate,
//! on held-out *tracks*, the least-squares gain of the applied correction and multiply every
//! prediction by it.
//!
//! For each output `o` (lin, rot; or dx, dy, dθ), with `c_t` the applied correction of frame `t`
//! (drift guard included, as `correct` applies it) of a model that did not see `t`'s track, and
//! `ε_t` the true frame error (docs/design.md §3: `ε = δ ⊖ δ̂`; after correction the residual is
//! ≈ `ε_t − g c_t`):
//!
//! ```text
//!     g_o = clamp( Σ_t ε_t,o c_t,o / Σ_t c_t,o² , 0, 1 )          (least squares, no intercept)
//! ```
//!
//! The training tracks are dealt round-robin into `folds` folds (the grouping of model
//! selection, [`crate::select()`]); one model per fold is trained on the others. `g = 1` means the
//! predictions carry over in full, `g = 0` that they are no better than none: the corrected
//! residual `Σ(ε − g c)²` is then never above the raw `Σ ε²` on the held-out folds. The gain never
//! amplifies (≤ 1) nor flips (≥ 0) the model. Because the drift guard and the correction are
//! linear in the prediction, scaling the prediction scales the applied correction by the same `g`.

use crate::correct::correct;
use crate::dataset::TrainTrack;
use crate::features::{frame_error, Outputs};
use crate::model::Model;
use crate::Result;
use serde::{Deserialize, Serialize};

/// How the trainer scales the model's predictions.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Shrink {
    /// Predictions applied in full (gain 1).
    Off,
    /// Gain per output by out-of-fold least squares over `folds` folds of whole training tracks
    /// (needs at least 2 tracks; with fewer the gain stays 1 and the model's info says so).
    OutOfFold { folds: usize },
}

impl Default for Shrink {
    /// Four folds of whole tracks.
    fn default() -> Self {
        Shrink::OutOfFold { folds: 4 }
    }
}

impl Shrink {
    /// The number of folds, or `None` when off.
    pub fn folds(self) -> Option<usize> {
        match self {
            Shrink::Off => None,
            Shrink::OutOfFold { folds } => Some(folds),
        }
    }
}

/// The out-of-fold gain of each of the `outputs` (see the module docs); `None` when there are
/// fewer than two tracks (nothing to hold out). `fit` trains the (unshrunk) model of a fold's
/// training tracks.
pub(crate) fn out_of_fold_gain(
    outputs: Outputs,
    tracks: &[TrainTrack],
    folds: usize,
    fit: &dyn Fn(&[TrainTrack]) -> Result<Model>,
) -> Result<Option<Vec<f64>>> {
    if tracks.len() < 2 {
        return Ok(None);
    }
    let folds = folds.clamp(2, tracks.len());
    let no = outputs.count();
    let (mut ec, mut cc) = (vec![0f64; no], vec![0f64; no]);
    let (mut e, mut c) = (vec![0f64; no], vec![0f64; no]);
    for f in 0..folds {
        let train: Vec<TrainTrack> =
            tracks.iter().enumerate().filter(|(i, _)| i % folds != f).map(|(_, t)| t.clone()).collect();
        let model = fit(&train)?;
        for tr in tracks.iter().enumerate().filter(|(i, _)| i % folds == f).map(|(_, t)| t) {
            let out = correct(&model, &tr.name, &tr.estimate, tr.likelihoods.as_ref())?;
            for (t, p) in out.iter().enumerate().skip(1) {
                if !p.corrected {
                    continue;
                }
                outputs.target(&frame_error(&tr.reference, &tr.estimate, t), &mut e);
                outputs.target(&p.applied, &mut c);
                for o in 0..no {
                    ec[o] += e[o] * c[o];
                    cc[o] += c[o] * c[o];
                }
            }
        }
    }
    Ok(Some((0..no).map(|o| if cc[o] > 0.0 { (ec[o] / cc[o]).clamp(0.0, 1.0) } else { 1.0 }).collect()))
}
