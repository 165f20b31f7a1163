//! Correction models of the seed paper's section IV (DESIGN §6): predict the per-frame error of
//! a 2D SLAM from its own raw output, and apply the correction a posteriori (eq. 3).
//!
//! - Features ([`features`]): `dS` (last n displacements), `ML` (likelihoods on k principal
//!   components, [`pca`]; of the current frame as in the paper, or of the current and the
//!   previous frame, the two ends of the displacement whose error is predicted: `ml_frames`;
//!   the candidate offsets turned into the vehicle's axes by default: `ml_axes`),
//!   `dSML` (both), standardised with training statistics ([`Scaler`]).
//! - Predictors: the Ensemble MLP ([`ensemble`], base learner [`mlp`], optimisers [`optim`]: Adam,
//!   L-BFGS, Adam then L-BFGS) and the baselines ([`baselines`]: constant bias, ridge).
//! - [`Trainer`] (`Trainer::new(cfg)?.fit(&tracks)? -> Model`), model selection ([`select()`]),
//!   the model file (safetensors + JSON metadata).
//! - Correction: offline [`correct`] and the online [`Corrector`], equal bit for bit; the
//!   [`DriftGuard`] keeps the correction's low frequencies from turning into drift ([`guard`]);
//!   the out-of-fold gain ([`shrink`], on by default) scales every prediction by how much of it
//!   carried over to held-out training tracks, so that a model no better than none is applied
//!   at (close to) zero strength.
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
//! let mut cfg = TrainConfig::default(); // +dS, 5 × [6 × 4 × 2]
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

pub mod baselines;
mod correct;
pub mod ensemble;
mod error;
pub mod features;
pub mod file;
pub mod guard;
pub mod layout;
pub mod mlp;
mod model;
pub mod optim;
pub mod packed;
#[cfg(target_arch = "x86_64")]
mod packed512;
pub mod pca;
#[cfg(target_arch = "x86_64")]
mod pca512;
pub mod rng;
pub mod select;
pub mod shrink;
mod trainer;

pub use correct::{correct, CorrectedPose, Corrector, Frame};
pub use ensemble::{Ensemble, EnsembleConfig};
pub use error::{Error, Result};
pub use features::{FeatureSpec, Features, MlAxes, Outputs, Scaler};
pub use guard::{DriftGuard, Filter};
pub use layout::{CandidateLayout, CandidateOrder, QuarterTurns};
pub use model::{Model, ModelKind, Predictor, TrainInfo, Workspace};
pub use optim::{LrSchedule, OptimConfig, Optimizer};
pub use select::{guard_ladder, select, Scored, SelectConfig};
pub use shrink::Shrink;
pub use trainer::{
    check_frames, check_likelihoods, check_track, Design, Likelihoods, TrainConfig, TrainTrack, Trainer,
};
