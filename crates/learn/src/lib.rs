//! Correction models of the seed paper's section IV (docs/design.md §6): predict the per-frame error of
//! a 2D SLAM from its own raw output, and apply the correction a posteriori (eq. 3).
//!
//! What goes in: [`TrainTrack`]s, the raw SLAM poses of a run with its ground truth (same
//! frames) and, for likelihood features, the SLAM's distribution over its candidate poses
//! ([`Likelihoods`], laid out as a [`CandidateLayout`] says). What comes out: a [`Model`], saved
//! and loaded as one file ([`Model::to_bytes`], [`Model::from_bytes`]; numpy reads it too), and
//! the corrected poses of any run of the same SLAM.
//!
//! - Inputs ([`FeatureSpec`], [`Features`]): `dS`, the last `n` displacements of the raw
//!   estimate; `ML`, the likelihoods projected on `k` principal components ([`Pca`]) of the
//!   current frame (as in the paper) or of the current and the previous frame (`ml_frames`),
//!   turned into the vehicle's axes by default ([`MlAxes`]); `dSML`, both. Standardised with
//!   training statistics ([`Scaler`]). Targets ([`Outputs`]): the frame error
//!   `ε_t = δ_t ⊖ δ̂_t` ([`frame_error`], eq. 1–2).
//! - Training: [`Trainer::new`] validates a [`TrainConfig`] once, [`Trainer::fit`] is pure and
//!   deterministic for its seed. The predictor is the paper's Ensemble MLP ([`Ensemble`] of
//!   [`Mlp`]s, trained by Adam, L-BFGS or Adam then L-BFGS: [`OptimConfig`]) or a baseline
//!   ([`ModelKind`]: the training mean error, ridge regression). The out-of-fold gain
//!   ([`Shrink`], on by default) scales every prediction by how much of it carried over to
//!   held-out training tracks, so that a model no better than none is applied at (close to) zero
//!   strength. Model selection ([`select()`], [`SelectConfig`]) chooses the sizes and the drift
//!   guard by cross-validation grouped by track.
//! - Correction: offline [`correct()`] and the online [`Corrector`], equal bit for bit; the
//!   [`DriftGuard`] keeps the correction's low frequencies from turning into drift.
//!
//! The numeric kernels run in AVX-512 or AVX2 + FMA where the CPU has them, with the same bits as
//! the portable code ([`simd_level`]).
//!
//! ```
//! use slamcorr_geom::Pose2;
//! use slamcorr_learn::{correct, Corrector, DriftGuard, Frame, TrainConfig, TrainTrack, Trainer};
//!
//! // A toy SLAM on a straight road that under-estimates every step by 2 %.
//! let step_m = |i: usize| 1.0 + 0.5 * (i as f64 / 20.0).sin();
//! let (mut reference, mut estimate) = (vec![Pose2::identity()], vec![Pose2::identity()]);
//! for i in 1..2000 {
//!     reference.push(reference[i - 1].compose(&Pose2::new(step_m(i), 0.0, 0.0)));
//!     estimate.push(estimate[i - 1].compose(&Pose2::new(0.98 * step_m(i), 0.0, 0.0)));
//! }
//! let track = TrainTrack { name: "toy".into(), reference, estimate: estimate.clone(), likelihoods: None };
//! let mut cfg = TrainConfig::default(); // +dS: n = 7, 5 × [14 × 8 × 2], mirror images added
//! // The default drift guard high-passes the corrections, which would (by design) drop a constant
//! // scale error like this toy's; switch it off to see the raw model at work.
//! cfg.guard = DriftGuard::OFF;
//! let model = Trainer::new(cfg)?.fit(&[track])?;
//!
//! let offline = correct(&model, "toy", &estimate, None)?;
//! let mut online = Corrector::new(model);
//! for (pose, expected) in estimate.iter().zip(&offline) {
//!     let out = online.push(Frame { pose: *pose, likelihoods: None })?;
//!     assert_eq!(out.pose, expected.pose);
//! }
//! // the corrected path is ~10 times closer to the true length than the raw estimate
//! let (truth_m, raw_m) = (estimate[1999].x / 0.98, estimate[1999].x);
//! assert!((offline[1999].pose.x - truth_m).abs() < 0.1 * (raw_m - truth_m).abs());
//! # Ok::<(), slamcorr_learn::Error>(())
//! ```

// `!(x > 0.0)` is how the checks reject NaN along with the bad values; index loops mirror the
// equations' subscripts in the numeric kernels.
#![allow(clippy::neg_cmp_op_on_partial_ord, clippy::needless_range_loop, clippy::too_many_arguments)]

mod baselines;
mod correct;
mod dataset;
mod ensemble;
mod error;
mod features;
mod guard;
mod kernels;
mod layout;
mod mlp;
mod model;
mod model_file;
mod model_selection;
mod optim;
mod out_of_fold_gain;
mod pca;
#[cfg(test)]
mod test_data;
mod trainer;

pub use correct::{correct, CorrectedPose, Corrector, Frame};
pub use dataset::{check_track, Likelihoods, TrainTrack};
pub use ensemble::{Ensemble, EnsembleConfig};
pub use error::{Error, Result};
pub use features::{frame_error, FeatureSpec, Features, MlAxes, Outputs, Scaler};
pub use guard::{DriftGuard, Filter};
pub use kernels::simd_level;
pub use layout::{CandidateLayout, CandidateOrder, QuarterTurns};
pub use mlp::{Mlp, MlpShape};
pub use model::{Model, ModelKind, Predictor, TrainInfo, Workspace};
pub use model_selection::{guard_ladder, select, Scored, SelectConfig, DRIFT_TOLERANCE};
pub use optim::{LrSchedule, MemberReport, OptimConfig, Optimizer};
pub use out_of_fold_gain::Shrink;
pub use pca::Pca;
pub use trainer::{Design, TrainConfig, Trainer};
