//! The KITTI odometry segment metric (Geiger et al. 2012; devkit `evaluate_odometry.cpp`,
//! `calcSequenceErrors`), on SE(2) poses (docs/design.md §3).
//!
//! Devkit rules, followed exactly: path lengths are accumulated on the **ground truth**
//! (`trajectoryDistances`); a segment starts at every 10th frame (`step_size = 10`) for each length
//! of 100, 200, …, 800 m; its last frame is the first frame whose distance exceeds (`>`) the start
//! distance plus the length (`lastFrameFromSegmentLength`), and a segment with no such frame is
//! dropped. The error is `E = (Δ_est)⁻¹ Δ_gt` with `Δ = x_first⁻¹ x_last`; the segment's
//! translation error is `‖t(E)‖ / length` and its rotation error `angle(E) / length`, where in the
//! plane `angle(E) = |θ(E)|` (the devkit's `acos((tr R − 1)/2)`). Averages are over all segments of
//! all lengths (the devkit's sequence figure); t_err is reported in %, r_err in deg/100 m (as
//! kitti-odom-eval prints them).
//!
//! One deliberate difference: the devkit accumulates distances in `float`; here they are `f64`
//! (on SiMpLE 08 float32 lengths give t_err 0.603925 % instead of 0.603911 %, the same 2812
//! segments; see `tests/golden/kitti_independent`).

use crate::{Error, Result};
use slamcorr_geom::Trajectory;

/// The devkit's segment lengths, metres.
pub const KITTI_LENGTHS_M: [f64; 8] = [100.0, 200.0, 300.0, 400.0, 500.0, 600.0, 700.0, 800.0];
/// The devkit's stride between first frames.
pub const KITTI_STEP_FRAMES: usize = 10;

/// Averages over the segments of one length.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct KittiLength {
    pub length_m: f64,
    pub segments: usize,
    pub t_err_pct: f64,
    pub r_err_deg_per_100m: f64,
}

/// The segment metric of one sequence.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct KittiResult {
    /// Number of segments over all lengths.
    pub segments: usize,
    /// Mean translation error over all segments, % of the segment length.
    pub t_err_pct: f64,
    /// Mean rotation error over all segments, degrees per 100 m.
    pub r_err_deg_per_100m: f64,
    /// The same averages per segment length (lengths with at least one segment), ascending.
    pub per_length: Vec<KittiLength>,
}

/// The KITTI segment metric of `estimate` against `reference` (paired by index). `None` when the
/// ground-truth path is too short for any segment (shorter than 100 m).
pub fn kitti_segments(reference: &Trajectory, estimate: &Trajectory) -> Result<Option<KittiResult>> {
    if reference.len() != estimate.len() {
        return Err(Error::LengthMismatch {
            what: "KITTI segments",
            reference: reference.len(),
            estimate: estimate.len(),
        });
    }
    if reference.len() < 2 {
        return Err(Error::TooFewPoses { what: "KITTI segments", needed: 2, got: reference.len() });
    }
    let (gt, est) = (reference.poses(), estimate.poses());
    let dist = reference.path_lengths_m(); // trajectoryDistances
                                           // Per length: (segments, Σ t_err [1/1], Σ r_err [rad/m]).
    let mut sums = [(0usize, 0.0f64, 0.0f64); KITTI_LENGTHS_M.len()];
    for first in (0..gt.len()).step_by(KITTI_STEP_FRAMES) {
        for (k, &len_m) in KITTI_LENGTHS_M.iter().enumerate() {
            // lastFrameFromSegmentLength: the first i ≥ first with dist[i] > dist[first] + len.
            // dist never decreases, so a binary search finds the same frame as the devkit's scan.
            let target_m = dist[first] + len_m;
            let last = first + dist[first..].partition_point(|&d| d <= target_m);
            if last == dist.len() {
                break; // no longer length fits either
            }
            let delta_gt = gt[last].relative_to(&gt[first]);
            let delta_est = est[last].relative_to(&est[first]);
            let e = delta_gt.relative_to(&delta_est); // E = (Δ_est)⁻¹ Δ_gt
            sums[k].0 += 1;
            sums[k].1 += e.translation_norm() / len_m;
            sums[k].2 += e.theta.abs() / len_m;
        }
    }
    let segments: usize = sums.iter().map(|s| s.0).sum();
    if segments == 0 {
        return Ok(None);
    }
    let pct = |t: f64, n: usize| 100.0 * t / n as f64;
    let deg100 = |r: f64, n: usize| (r / n as f64).to_degrees() * 100.0;
    let per_length = KITTI_LENGTHS_M
        .iter()
        .zip(&sums)
        .filter(|(_, s)| s.0 > 0)
        .map(|(&length_m, s)| KittiLength {
            length_m,
            segments: s.0,
            t_err_pct: pct(s.1, s.0),
            r_err_deg_per_100m: deg100(s.2, s.0),
        })
        .collect();
    let (t_sum, r_sum) = sums.iter().fold((0.0, 0.0), |(t, r), s| (t + s.1, r + s.2));
    Ok(Some(KittiResult {
        segments,
        t_err_pct: pct(t_sum, segments),
        r_err_deg_per_100m: deg100(r_sum, segments),
        per_length,
    }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_abs_diff_eq;
    use slamcorr_geom::Pose2;

    fn straight(n: usize, step_m: f64) -> Trajectory {
        Trajectory::from_poses((0..n).map(|i| Pose2::new(i as f64 * step_m, 0.0, 0.0)).collect())
    }

    #[test]
    fn short_paths_have_no_segment() {
        let gt = straight(11, 10.0); // exactly 100 m: no frame *exceeds* 100 m
        assert_eq!(kitti_segments(&gt, &gt).unwrap(), None);
    }

    #[test]
    fn segments_and_errors_by_hand() {
        // 31 frames 5 m apart: 150 m. Segments of 100 m start at frames 0 and 10 (last frames 21
        // and 31 → 31 does not exist): from 0 the first frame beyond 100 m is 21 (105 m).
        // From 10 (50 m) the first beyond 150 m does not exist. So exactly one segment.
        let gt = straight(31, 5.0);
        // Estimate 1 % longer in every step and turning 0.001 rad per frame.
        let mut est = Trajectory::with_capacity(31);
        let mut p = Pose2::identity();
        est.push(0.0, p);
        for i in 1..31 {
            p = p.compose(&Pose2::new(5.05, 0.0, 0.001));
            est.push(i as f64, p);
        }
        let r = kitti_segments(&gt, &est).unwrap().unwrap();
        assert_eq!(r.segments, 1);
        assert_eq!(r.per_length.len(), 1);
        assert_eq!(r.per_length[0].length_m, 100.0);
        // Hand computation of E for frames 0 → 21: Δ_gt = (105, 0, 0); Δ_est = est[21] ⊖ est[0].
        let delta_est = est.poses()[21];
        let e = Pose2::new(105.0, 0.0, 0.0).relative_to(&delta_est);
        assert_abs_diff_eq!(e.theta, -0.021, epsilon = 1e-12);
        assert_abs_diff_eq!(r.t_err_pct, e.translation_norm(), epsilon = 1e-12); // /100 m · 100 %
        assert_abs_diff_eq!(r.r_err_deg_per_100m, 0.021f64.to_degrees(), epsilon = 1e-10);
    }

    #[test]
    fn perfect_estimate_scores_zero_and_counts_devkit_segments() {
        // 1000 frames 1 m apart (999 m). For length L, a first frame f has a segment when
        // f + L + 1 ≤ 999, i.e. f ≤ 998 − L; f runs over multiples of 10.
        let gt = straight(1000, 1.0);
        let r = kitti_segments(&gt, &gt).unwrap().unwrap();
        let expected: Vec<usize> = (1..=8).map(|k| (998 - 100 * k) / 10 + 1).collect();
        let got: Vec<usize> = r.per_length.iter().map(|l| l.segments).collect();
        assert_eq!(got, expected);
        assert_eq!(r.segments, expected.iter().sum::<usize>());
        assert!(r.t_err_pct.abs() < 1e-9 && r.r_err_deg_per_100m.abs() < 1e-9);
    }
}
