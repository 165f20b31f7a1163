//! What the integration tests share: a seeded generator of their own (the crate's is private)
//! and the NRMSE of `slamcorr-metrics` (an implementation independent of the one model
//! selection scores with).

#![allow(dead_code)] // each test file uses a part

use slamcorr_geom::{Pose2, Trajectory};
use slamcorr_metrics as metrics;

/// SplitMix64 (Steele et al. 2014): a seeded stream for the synthetic tracks.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Rng {
        Rng(seed)
    }

    /// Uniform in [0, 1).
    pub fn next_f64(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
}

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
