//! Test data shared by the unit tests of the PCA and of the kernels.

use slamcorr_geom::SplitMix64;

/// A distribution shaped like a SLAM's over `dim` candidates: a peak of ~90 values above the PCA
/// floor (indices 300..390), the rest far below it, every 7th exactly 0.
pub(crate) fn peaked_likelihoods(r: &mut SplitMix64, dim: usize) -> Vec<f32> {
    (0..dim)
        .map(|d| {
            if (300..390).contains(&d) {
                r.next_f64() as f32 * 0.02
            } else if d % 7 == 0 {
                0.0
            } else {
                r.next_f64() as f32 * 1e-7
            }
        })
        .collect()
}
