//! The relations metric of the Freiburg SLAM benchmark (Kümmerle et al. 2009, "On measuring the
//! accuracy of SLAM algorithms"; docs/design.md §3).
//!
//! Each ground-truth relation gives the motion `δ_gt = x(t2) ⊖ x(t1)`. The trajectory's poses at
//! `t1` and `t2` are the ones with the nearest timestamp within `max_diff_s` (the rule of
//! [`crate::associate`]), giving `δ_est = x̂(t2) ⊖ x̂(t1)`, and the relation's error is
//! `E = δ_gt ⊖ δ_est`. Reported as in the paper: mean ± sample standard deviation (n − 1) of
//! `‖t(E)‖`, `‖t(E)‖²`, `|θ(E)|` and `θ(E)²`.
//!
//! **Interpolated endpoints**: a trajectory that skips scans (a SLAM run on every Nth scan of a
//! log) has no pose near most relation endpoints. With `max_gap_s > 0`, an endpoint with no pose
//! within `max_diff_s` takes the pose interpolated between the two poses around it (position
//! linear, heading along the shorter arc), when those are at most `max_gap_s` apart; such
//! relations are counted in [`RelationsResult::interpolated`]. `max_gap_s = 0` (the default of
//! `slamcorr eval`) is the benchmark's rule: nearest pose only.
//!
//! **Unmatched endpoints**: a relation with an endpoint that has no pose this way is
//! skipped and counted in [`RelationsResult::unmatched`]; it never contributes a zero error.
//! When no relation matches, the result is an error. With one matched relation the standard
//! deviations are 0.

use crate::sync::StampIndex;
use crate::{Error, Result};
use slamcorr_geom::{Pose2, Relation, Trajectory};

/// Mean and sample standard deviation (n − 1; 0 for a single value).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeanStd {
    pub mean: f64,
    pub std: f64,
}

impl MeanStd {
    pub fn of(values: &[f64]) -> MeanStd {
        let n = values.len() as f64;
        let mean = values.iter().sum::<f64>() / n;
        let std = if values.len() < 2 {
            0.0
        } else {
            (values.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / (n - 1.0)).sqrt()
        };
        MeanStd { mean, std }
    }
}

/// The relations metric of one trajectory.
#[derive(Clone, Debug, PartialEq)]
pub struct RelationsResult {
    /// Relations with both endpoints matched (the ones in the statistics).
    pub count: usize,
    /// Relations skipped because an endpoint had no pose within `max_diff_s` (nor an
    /// interpolated one).
    pub unmatched: usize,
    /// Matched relations with at least one interpolated endpoint (0 when `max_gap_s = 0`).
    pub interpolated: usize,
    pub trans_abs_m: MeanStd,
    pub trans_sq_m2: MeanStd,
    pub rot_abs_rad: MeanStd,
    pub rot_sq_rad2: MeanStd,
    /// `E = δ_gt ⊖ δ_est` of each matched relation, in input order.
    pub errors: Vec<Pose2>,
}

/// Scores `trajectory` on ground-truth `relations`; endpoints are interpolated across gaps of at
/// most `max_gap_s` (module doc; 0: never).
pub fn relations_error(
    trajectory: &Trajectory,
    relations: &[Relation],
    max_diff_s: f64,
    max_gap_s: f64,
) -> Result<RelationsResult> {
    if max_diff_s.is_nan() || max_diff_s < 0.0 {
        return Err(Error::InvalidParameter { name: "max_diff_s", value: max_diff_s, why: "must be ≥ 0" });
    }
    if !(max_gap_s.is_finite() && max_gap_s >= 0.0) {
        return Err(Error::InvalidParameter { name: "max_gap_s", value: max_gap_s, why: "must be ≥ 0 and finite" });
    }
    let index = StampIndex::new(trajectory.stamps());
    let pose_at = |t: f64| -> Option<(Pose2, bool)> {
        if let Some(i) = index.nearest(t, max_diff_s) {
            return Some((trajectory.poses()[i], false));
        }
        let (k, f) = index.bracket(t, max_gap_s)?;
        Some((trajectory.poses()[k].interpolate(&trajectory.poses()[k + 1], f), true))
    };
    let mut errors = Vec::with_capacity(relations.len());
    let (mut unmatched, mut interpolated) = (0, 0);
    for rel in relations {
        let (Some((p1, i1)), Some((p2, i2))) = (pose_at(rel.t1_s), pose_at(rel.t2_s)) else {
            unmatched += 1;
            continue;
        };
        interpolated += usize::from(i1 || i2);
        let delta_est = p2.relative_to(&p1);
        errors.push(rel.delta.relative_to(&delta_est)); // E = δ_gt ⊖ δ_est
    }
    if errors.is_empty() {
        return Err(Error::NoMatchedRelations { total: relations.len(), max_diff_s });
    }
    let trans: Vec<f64> = errors.iter().map(Pose2::translation_norm).collect();
    let rot: Vec<f64> = errors.iter().map(|e| e.theta.abs()).collect();
    let sq = |v: &[f64]| v.iter().map(|x| x * x).collect::<Vec<_>>();
    Ok(RelationsResult {
        count: errors.len(),
        unmatched,
        interpolated,
        trans_abs_m: MeanStd::of(&trans),
        trans_sq_m2: MeanStd::of(&sq(&trans)),
        rot_abs_rad: MeanStd::of(&rot),
        rot_sq_rad2: MeanStd::of(&sq(&rot)),
        errors,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_abs_diff_eq;
    use std::f64::consts::FRAC_PI_2;

    /// A robot at t = 0, 1, 2, 3 s: (0,0,0), (1,0,0), (1,1,π/2), (0,1,π).
    fn square_walk() -> Trajectory {
        Trajectory::new(
            vec![0.0, 1.0, 2.0, 3.0],
            vec![
                Pose2::new(0.0, 0.0, 0.0),
                Pose2::new(1.0, 0.0, 0.0),
                Pose2::new(1.0, 1.0, FRAC_PI_2),
                Pose2::new(0.0, 1.0, std::f64::consts::PI),
            ],
        )
    }

    #[test]
    fn hand_computed_relation_errors_with_an_unmatched_endpoint() {
        let relations = [
            // 0 → 1: the robot moved (1, 0, 0); ground truth says (1.2, 0, 0): E = (0.2, 0, 0).
            Relation { t1_s: 0.0, t2_s: 1.0, delta: Pose2::new(1.2, 0.0, 0.0) },
            // 1 → 2 (stamps off by 4 ms, within 10 ms): moved (1, 0... seen from pose 1: (0, 1, π/2).
            // Ground truth (0, 1, π/2 + 0.1): E = δ_gt ⊖ δ_est = (0, 0, 0.1).
            Relation { t1_s: 1.004, t2_s: 1.996, delta: Pose2::new(0.0, 1.0, FRAC_PI_2 + 0.1) },
            // 2 → 3: from (1,1,π/2) the robot went to (0,1,π): δ_est = (0, 1, π/2).
            // Ground truth (0.3, 1.4, π/2): E = δ_est⁻¹ δ_gt: rotate (0.3, 0.4) by −π/2 → (0.4, −0.3).
            Relation { t1_s: 2.0, t2_s: 3.0, delta: Pose2::new(0.3, 1.4, FRAC_PI_2) },
            // t2 = 3.5 s has no pose within 10 ms: skipped and counted.
            Relation { t1_s: 0.0, t2_s: 3.5, delta: Pose2::new(9.0, 9.0, 0.0) },
        ];
        let r = relations_error(&square_walk(), &relations, 0.01, 0.0).unwrap();
        assert_eq!((r.count, r.unmatched), (3, 1));
        let expected = [(0.2, 0.0, 0.0), (0.0, 0.0, 0.1), (0.4, -0.3, 0.0)];
        for (e, (x, y, t)) in r.errors.iter().zip(expected) {
            assert_abs_diff_eq!(e.x, x, epsilon = 1e-12);
            assert_abs_diff_eq!(e.y, y, epsilon = 1e-12);
            assert_abs_diff_eq!(e.theta, t, epsilon = 1e-12);
        }
        // |trans| = 0.2, 0, 0.5: mean 0.7/3, sample std sqrt(((0.2−m)² + m² + (0.5−m)²)/2)
        let m = 0.7 / 3.0;
        assert_abs_diff_eq!(r.trans_abs_m.mean, m, epsilon = 1e-12);
        let sd = (((0.2 - m) * (0.2 - m) + m * m + (0.5 - m) * (0.5 - m)) / 2.0f64).sqrt();
        assert_abs_diff_eq!(r.trans_abs_m.std, sd, epsilon = 1e-12);
        // trans² = 0.04, 0, 0.25: mean 0.29/3
        assert_abs_diff_eq!(r.trans_sq_m2.mean, 0.29 / 3.0, epsilon = 1e-12);
        // |rot| = 0, 0.1, 0: mean 0.1/3, sample std sqrt((2·(0.1/3)² + (0.2/3)²)/2) = 0.1/sqrt(3)
        assert_abs_diff_eq!(r.rot_abs_rad.mean, 0.1 / 3.0, epsilon = 1e-12);
        assert_abs_diff_eq!(r.rot_abs_rad.std, 0.1 / 3f64.sqrt(), epsilon = 1e-12);
        assert_abs_diff_eq!(r.rot_sq_rad2.mean, 0.01 / 3.0, epsilon = 1e-12);
    }

    #[test]
    fn no_match_is_an_error_and_one_match_has_zero_std() {
        let rel = |t1_s, t2_s| Relation { t1_s, t2_s, delta: Pose2::new(1.0, 0.0, 0.0) };
        assert!(matches!(
            relations_error(&square_walk(), &[rel(5.0, 6.0)], 0.01, 0.0),
            Err(Error::NoMatchedRelations { total: 1, .. })
        ));
        let r = relations_error(&square_walk(), &[rel(0.0, 1.0)], 0.01, 0.0).unwrap();
        assert_eq!(r.count, 1);
        assert_eq!(r.trans_abs_m, MeanStd { mean: 0.0, std: 0.0 });
    }

    #[test]
    fn endpoints_between_poses_are_interpolated_only_across_short_gaps() {
        // 0.5 s is halfway between (0,0,0) and (1,0,0); 2.5 s halfway between (1,1,π/2) and
        // (0,1,π): (0.5, 1, 3π/4). Moved, seen from (0.5,0,0): (0, 1, 3π/4).
        let rel = Relation { t1_s: 0.5, t2_s: 2.5, delta: Pose2::new(0.0, 1.0, 0.75 * std::f64::consts::PI) };
        assert!(matches!(relations_error(&square_walk(), &[rel], 0.01, 0.0), Err(Error::NoMatchedRelations { .. })));
        // Gaps are 1 s: a 0.9 s limit refuses them, 1 s takes them.
        assert!(relations_error(&square_walk(), &[rel], 0.01, 0.9).is_err());
        let r = relations_error(&square_walk(), &[rel], 0.01, 1.0).unwrap();
        assert_eq!((r.count, r.unmatched, r.interpolated), (1, 0, 1));
        assert_abs_diff_eq!(r.trans_abs_m.mean, 0.0, epsilon = 1e-12);
        assert_abs_diff_eq!(r.rot_abs_rad.mean, 0.0, epsilon = 1e-12);
        // A matched endpoint stays the nearest pose: 1.004 → pose at 1 s, not interpolated.
        let exact = Relation { t1_s: 1.004, t2_s: 2.5, delta: Pose2::identity() };
        let r = relations_error(&square_walk(), &[exact], 0.01, 1.0).unwrap();
        assert_eq!(r.interpolated, 1);
        let e = r.errors[0];
        // δ_est from (1,0,0) to (0.5,1,3π/4) is (−0.5, 1, 3π/4); E = δ_est⁻¹.
        let inv = Pose2::new(-0.5, 1.0, 0.75 * std::f64::consts::PI).inverse();
        assert_abs_diff_eq!(e.x, inv.x, epsilon = 1e-12);
        assert_abs_diff_eq!(e.y, inv.y, epsilon = 1e-12);
    }
}
