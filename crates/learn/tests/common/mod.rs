//! What the integration tests share: the seeded generator and the NRMSE of `slamcorr-metrics` (an implementation independent of the one model
//! selection scores with).

#![allow(dead_code)] // each test file uses a part

use slamcorr_geom::{Pose2, Trajectory};
use slamcorr_metrics as metrics;

/// The workspace's seeded generator, for the synthetic tracks.
pub use slamcorr_geom::SplitMix64 as Rng;

/// Frame-level NRMSE corrected / raw of the along-track and the heading error, in percent
/// (`slamcorr_metrics`: `frame_errors`, `error_table`, `compare`).
pub fn nrmse_pct(reference: &[Pose2], raw: &[Pose2], corrected: &[Pose2]) -> [f64; 2] {
    let table = |est: &[Pose2]| {
        let errors =
            metrics::frame_errors(&Trajectory::from_poses(reference.to_vec()), &Trajectory::from_poses(est.to_vec()))
                .expect("frame-aligned trajectories");
        metrics::error_table(&errors)
    };
    let (r, c) = (table(raw), table(corrected));
    [metrics::compare(&r.lin_m, &c.lin_m).nrmse_pct, metrics::compare(&r.rot_rad, &c.rot_rad).nrmse_pct]
}
