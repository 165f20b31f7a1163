//! The relations metric of the Freiburg SLAM benchmark (Kümmerle et al. 2009, "On measuring the
//! accuracy of SLAM algorithms"; docs/design.md §3).
//!
//! Each ground-truth relation gives the motion `δ_gt = x(t2) ⊖ x(t1)`. The trajectory's poses at
//! `t1` and `t2` are the ones with the nearest timestamp within `max_diff_s` (the rule of
//! [`crate::associate`]), giving `δ_est = x̂(t2) ⊖ x̂(t1)`, and the relation's error is
//! `E = δ_gt ⊖ δ_est`. Reported as in the paper: mean ± sample standard deviation (n − 1) of
//! `‖t(E)‖`, `‖t(E)‖²`, `|θ(E)|` and `θ(E)²`.
//!
//! **Unmatched endpoints**: a relation with an endpoint that has no pose within `max_diff_s` is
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
    /// Relations skipped because an endpoint had no pose within `max_diff_s`.
    pub unmatched: usize,
    pub trans_abs_m: MeanStd,
    pub trans_sq_m2: MeanStd,
    pub rot_abs_rad: MeanStd,
    pub rot_sq_rad2: MeanStd,
    /// `E = δ_gt ⊖ δ_est` of each matched relation, in input order.
    pub errors: Vec<Pose2>,
}

/// Scores `trajectory` on ground-truth `relations`.
pub fn relations_error(trajectory: &Trajectory, relations: &[Relation], max_diff_s: f64) -> Result<RelationsResult> {
    if max_diff_s.is_nan() || max_diff_s < 0.0 {
        return Err(Error::InvalidParameter { name: "max_diff_s", value: max_diff_s, why: "must be ≥ 0" });
    }
    let (index, poses) = (StampIndex::new(trajectory.stamps()), trajectory.poses());
    let mut errors = Vec::with_capacity(relations.len());
    let mut unmatched = 0;
    for rel in relations {
        let (Some(i), Some(j)) = (index.nearest(rel.t1_s, max_diff_s), index.nearest(rel.t2_s, max_diff_s)) else {
            unmatched += 1;
            continue;
        };
        let delta_est = poses[j].relative_to(&poses[i]);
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
        let r = relations_error(&square_walk(), &relations, 0.01).unwrap();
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
            relations_error(&square_walk(), &[rel(5.0, 6.0)], 0.01),
            Err(Error::NoMatchedRelations { total: 1, .. })
        ));
        let r = relations_error(&square_walk(), &[rel(0.0, 1.0)], 0.01).unwrap();
        assert_eq!(r.count, 1);
        assert_eq!(r.trans_abs_m, MeanStd { mean: 0.0, std: 0.0 });
    }
}
