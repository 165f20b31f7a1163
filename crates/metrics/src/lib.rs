//! Error metrics of slamcorr (DESIGN §3): pure functions from trajectories to numbers, no I/O.
//!
//! - Frame level, the seed paper's eq. 1–2: [`frame_errors`] gives `ε_t = δ_t ⊖ δ̂_t`;
//!   [`error_table`] its MAE / RMSE / MSD per component (the paper's Tables II–V), and
//!   [`compare`] a corrected estimate against the raw one (NMAE, NRMSE, dMSD).
//! - Trajectory level, so that a per-frame gain that makes the path drift is seen:
//!   [`rpe`] and [`ape`] with the semantics of evo 1.38.1 (pair selection in frames or metres,
//!   consecutive or all pairs; [`stats`]: rmse mean median std min max sse; [`umeyama_se2`]
//!   alignment), the KITTI odometry segment metric [`kitti_segments`], and the Freiburg relations
//!   metric [`relations_error`].
//! - [`associate`]: evo's nearest-timestamp association, for TUM / CSV inputs; every other
//!   function pairs poses by index.
//!
//! Units are SI inside (metres, radians); reports convert to cm / degrees.
//!
//! ```
//! use slamcorr_geom::{Pose2, Trajectory};
//! use slamcorr_metrics::{error_table, frame_errors, rpe, RpeParams};
//!
//! let gt = Trajectory::from_poses(vec![Pose2::new(0.0, 0.0, 0.0), Pose2::new(1.0, 0.0, 0.0), Pose2::new(2.0, 0.0, 0.0)]);
//! let est = Trajectory::from_poses(vec![Pose2::new(0.0, 0.0, 0.0), Pose2::new(0.9, 0.0, 0.0), Pose2::new(1.8, 0.0, 0.0)]);
//! let errors = frame_errors(&gt, &est)?;
//! let table = error_table(&errors);
//! assert_eq!(table.frames, 2);
//! assert!((table.lin_m.msd - 0.1).abs() < 1e-12); // the estimate falls 10 cm short per frame
//! let r = rpe(&gt, &est, &RpeParams::default())?;
//! assert!((r.trans.rmse - 0.1).abs() < 1e-12);
//! # Ok::<(), slamcorr_metrics::Error>(())
//! ```

mod ape;
mod error;
mod frame;
mod kitti;
mod relations;
mod rpe;
mod stats;
mod sync;
mod table;

pub use ape::{ape, umeyama_se2, Alignment, ApeResult};
pub use error::{Error, Result};
pub use frame::{frame_errors, FrameErrors};
pub use kitti::{kitti_segments, KittiLength, KittiResult, KITTI_LENGTHS_M, KITTI_STEP_FRAMES};
pub use relations::{relations_error, MeanStd, RelationsResult};
pub use rpe::{rpe, DeltaUnit, RpeParams, RpeResult};
pub use stats::{stats, Stats};
pub use sync::{associate, Association};
pub use table::{compare, component_stats, error_table, ComponentStats, ErrorTable, Relative};
