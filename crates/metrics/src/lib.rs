//! Error metrics of slamcorr (docs/design.md §3): pure functions from trajectories to numbers, no I/O.
//!
//! - [`evaluate`]: everything below for one estimate in one serde type, [`Evaluation`] (what
//!   `slamcorr eval --json` writes and `results.json` holds), with [`EvalParams`]; relative to a
//!   raw estimate's evaluation when one is given.
//! - [`pair_frames`]: the reference pose of each estimate frame, by index or by nearest
//!   timestamp ([`Pairing`]), with errors that name the frame without a partner; every metric
//!   below pairs poses by index, so this comes first.
//! - Frame level, the seed paper's eq. 1–2: [`frame_errors`] gives `ε_t = δ_t ⊖ δ̂_t`;
//!   [`error_table`] its MAE / RMSE / MSD per component (the paper's Tables II–V), and
//!   [`compare`] a corrected estimate against the raw one (NMAE, NRMSE, dMSD).
//! - Trajectory level, so that a per-frame gain that makes the path drift is seen:
//!   [`rpe`] and [`ape`] with the semantics of evo 1.38.1 (pair selection in frames or metres,
//!   consecutive or all pairs; [`stats`]: rmse mean median std min max sse; [`umeyama_se2`]
//!   alignment, or first-pose anchoring), the KITTI odometry segment metric [`kitti_segments`],
//!   and the Freiburg relations metric [`relations_error`].
//! - Uncertainty: [`calibration`] of a correction's predicted spread against the error left in
//!   the corrected frame ([`spearman`] rank correlation, quantile bins; [`SpreadCalibration`]
//!   per component).
//! - [`associate`]: evo's nearest-timestamp association ([`Unmatched::Skip`] of [`pair_frames`]).
//!
//! Units are SI inside (metres, radians) and in the serialized field names; reports convert to
//! cm / degrees with `slamcorr_geom::units`.
//!
//! ```
//! use slamcorr_geom::{Pose2, Trajectory};
//! use slamcorr_metrics::{evaluate, pair_frames, EvalParams, Pairing};
//!
//! let gt = Trajectory::from_poses(vec![Pose2::new(0.0, 0.0, 0.0), Pose2::new(1.0, 0.0, 0.0), Pose2::new(2.0, 0.0, 0.0)]);
//! let est = Trajectory::from_poses(vec![Pose2::new(0.0, 0.0, 0.0), Pose2::new(0.9, 0.0, 0.0), Pose2::new(1.8, 0.0, 0.0)]);
//! let (gt, est) = pair_frames(&gt, &est, Pairing::Index)?.select(&gt, &est);
//! let e = evaluate(&gt, &est, None, &EvalParams::default())?;
//! assert_eq!(e.frames, 2);
//! assert!((e.lin.msd_m - 0.1).abs() < 1e-12); // the estimate falls 10 cm short per frame
//! assert!((e.rpe.trans_m.rmse - 0.1).abs() < 1e-12);
//! assert!((e.ape.trans_m.max - 0.2).abs() < 1e-12); // 20 cm behind after two frames
//! # Ok::<(), slamcorr_metrics::Error>(())
//! ```

mod ape;
mod calibration;
mod error;
mod evaluate;
mod frame;
mod kitti;
mod pairing;
mod relations;
mod rpe;
mod stats;
mod sync;
mod table;

pub use ape::{aligned, ape, umeyama_se2, Alignment, ApeResult};
pub use calibration::{calibration, spearman, Calibration, CalibrationBin, SpreadCalibration};
pub use error::{Error, Result};
pub use evaluate::{evaluate, AngularErrors, ApeSummary, EvalParams, Evaluation, LinearErrors, RpeSummary};
pub use frame::{frame_errors, FrameErrors};
pub use kitti::{kitti_segments, KittiLength, KittiResult, KITTI_LENGTHS_M, KITTI_STEP_FRAMES};
pub use pairing::{pair_frames, Pairing, Unmatched};
pub use relations::{relations_error, MeanStd, RelationsResult};
pub use rpe::{rpe, DeltaUnit, RpeParams, RpeResult};
pub use stats::{stats, Stats};
pub use sync::{associate, Association};
pub use table::{compare, component_stats, error_table, ComponentStats, ErrorTable, Relative};
