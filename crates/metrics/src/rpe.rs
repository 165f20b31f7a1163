//! Relative pose error, evo-compatible (docs/design.md §3): the pair selection of
//! `evo/core/filters.py` (`filter_pairs_by_index`, `filter_pairs_by_path`) and the error of
//! `evo/core/metrics.py` (`RPE.rpe_base`), evo 1.38.1, on SE(2) poses.
//!
//! For a pair (i, j): `Q_rel = Q_i⁻¹ Q_j` (reference), `P_rel = P_i⁻¹ P_j` (estimate), and the
//! error is `E = Q_rel⁻¹ P_rel` (TUM RGB-D notation, as evo). The translation part is `‖t(E)‖`
//! (evo `translation_part`), the rotation part `|θ(E)|` (evo `rotation_angle_rad`).
//!
//! Pairs, as evo selects them:
//! - frames, consecutive: indices 0, Δ, 2Δ, … and the pairs of neighbours among them;
//! - frames, all pairs: (i, i + Δ) for every i;
//! - metres, consecutive: from index 0, the next index whose path length since the last kept
//!   index reaches Δ (`≥`), path summed pose by pose;
//! - metres, all pairs: for every i, the j > i whose path length from i is nearest to Δ (the first
//!   one on ties), kept when within `rel_delta_tol · Δ` (evo default 0.1).
//!
//! Path lengths come from the **estimate** unless `pairs_from_reference` is set (evo's default,
//! `pairs_from_reference=False`); with frames this makes no difference.

use crate::stats::{stats, Stats};
use crate::{Error, Result};
use slamcorr_geom::{Pose2, Trajectory};

/// The unit of the RPE delta (serialized as `frames` / `m`, as [`DeltaUnit::name`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum DeltaUnit {
    #[serde(rename = "frames")]
    Frames,
    #[serde(rename = "m")]
    Meters,
}

impl DeltaUnit {
    pub fn name(self) -> &'static str {
        match self {
            DeltaUnit::Frames => "frames",
            DeltaUnit::Meters => "m",
        }
    }
}

/// RPE parameters; `Default` is evo's: 1 frame, consecutive pairs.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RpeParams {
    /// Pair distance, in `unit`; a whole number ≥ 1 for frames, > 0 for metres.
    pub delta: f64,
    #[serde(rename = "delta_unit")]
    pub unit: DeltaUnit,
    /// All pairs at distance `delta` instead of consecutive ones.
    pub all_pairs: bool,
    /// Relative tolerance of the metre-based all-pairs search (evo `--delta_tol`, default 0.1).
    pub rel_delta_tol: f64,
    /// Measure path lengths on the reference instead of the estimate (evo `--pairs_from_reference`).
    pub pairs_from_reference: bool,
}

impl Default for RpeParams {
    fn default() -> Self {
        RpeParams {
            delta: 1.0,
            unit: DeltaUnit::Frames,
            all_pairs: false,
            rel_delta_tol: 0.1,
            pairs_from_reference: false,
        }
    }
}

impl RpeParams {
    /// Checks the parameters (also done by [`rpe`]).
    pub fn validate(&self) -> Result<()> {
        if !(self.delta.is_finite() && self.delta > 0.0) {
            return Err(Error::InvalidParameter { name: "delta", value: self.delta, why: "must be a positive number" });
        }
        if self.unit == DeltaUnit::Frames && (self.delta.fract() != 0.0 || self.delta > u32::MAX as f64) {
            return Err(Error::InvalidParameter {
                name: "delta",
                value: self.delta,
                why: "must be a whole number of frames",
            });
        }
        if !(self.rel_delta_tol.is_finite() && self.rel_delta_tol >= 0.0) {
            return Err(Error::InvalidParameter {
                name: "rel_delta_tol",
                value: self.rel_delta_tol,
                why: "must be ≥ 0",
            });
        }
        Ok(())
    }
}

/// RPE of every selected pair and evo's statistics of both parts.
#[derive(Clone, Debug, PartialEq)]
pub struct RpeResult {
    /// The index pairs (i, j), i < j, in evo's order.
    pub pairs: Vec<(usize, usize)>,
    /// `‖t(E)‖` per pair, metres.
    pub trans_m: Vec<f64>,
    /// `|θ(E)|` per pair, radians.
    pub rot_rad: Vec<f64>,
    pub trans: Stats,
    pub rot: Stats,
}

/// evo's RPE of `estimate` against `reference` (paired pose by pose: associate first).
pub fn rpe(reference: &Trajectory, estimate: &Trajectory, params: &RpeParams) -> Result<RpeResult> {
    params.validate()?;
    if reference.len() != estimate.len() {
        return Err(Error::LengthMismatch { what: "RPE", reference: reference.len(), estimate: estimate.len() });
    }
    if reference.len() < 2 {
        return Err(Error::TooFewPoses { what: "RPE", needed: 2, got: reference.len() });
    }
    let (gt, est) = (reference.poses(), estimate.poses());
    let pairs = match params.unit {
        DeltaUnit::Frames => pairs_by_index(gt.len(), params.delta as usize, params.all_pairs),
        DeltaUnit::Meters => {
            let poses = if params.pairs_from_reference { gt } else { est };
            pairs_by_path(poses, params.delta, params.delta * params.rel_delta_tol, params.all_pairs)
        }
    };
    if pairs.is_empty() {
        return Err(Error::NoPairs { delta: params.delta, unit: params.unit.name(), poses: gt.len() });
    }
    let mut trans_m = Vec::with_capacity(pairs.len());
    let mut rot_rad = Vec::with_capacity(pairs.len());
    for &(i, j) in &pairs {
        let q_rel = gt[j].relative_to(&gt[i]); // Q_i⁻¹ Q_j
        let p_rel = est[j].relative_to(&est[i]); // P_i⁻¹ P_j
        let e = p_rel.relative_to(&q_rel); // E = Q_rel⁻¹ P_rel
        trans_m.push(e.translation_norm());
        rot_rad.push(e.theta.abs());
    }
    Ok(RpeResult { trans: stats(&trans_m), rot: stats(&rot_rad), pairs, trans_m, rot_rad })
}

/// evo `filter_pairs_by_index`.
fn pairs_by_index(n: usize, delta: usize, all_pairs: bool) -> Vec<(usize, usize)> {
    if all_pairs {
        (0..n.saturating_sub(delta)).map(|i| (i, i + delta)).collect()
    } else {
        let ids: Vec<usize> = (0..n).step_by(delta).collect();
        ids.windows(2).map(|w| (w[0], w[1])).collect()
    }
}

/// Distance between two positions as numpy's `np.linalg.norm` of the difference computes it
/// (`sqrt(dx² + dy²)`, not `hypot`), so that threshold comparisons fall on the same side as evo's.
#[inline]
fn step_m(a: &Pose2, b: &Pose2) -> f64 {
    let (dx, dy) = (b.x - a.x, b.y - a.y);
    (dx * dx + dy * dy).sqrt()
}

/// evo `filter_pairs_by_path`.
fn pairs_by_path(poses: &[Pose2], delta_m: f64, tol_m: f64, all_pairs: bool) -> Vec<(usize, usize)> {
    let mut pairs = Vec::new();
    if all_pairs {
        // geometry.accumulated_distances: a running (sequential, as np.cumsum) sum.
        let mut dist = Vec::with_capacity(poses.len());
        let mut total = 0.0;
        dist.push(0.0);
        for w in poses.windows(2) {
            total += step_m(&w[0], &w[1]);
            dist.push(total);
        }
        for i in 0..dist.len().saturating_sub(1) {
            // evo: argmin over j > i of |(d_j − d_i) − Δ|, first index on ties. d is
            // non-decreasing, so the minimum sits at the boundary where d_j − d_i crosses Δ:
            // a binary search instead of evo's O(n) scan per i (same pair, O(log n)).
            let tail = &dist[i + 1..];
            let off = |j: usize| ((tail[j] - dist[i]) - delta_m).abs();
            let k = tail.partition_point(|&d| (d - dist[i]) < delta_m);
            let mut best = if k == tail.len() || (k > 0 && off(k - 1) <= off(k)) { k - 1 } else { k };
            while best > 0 && off(best - 1) == off(best) {
                best -= 1;
            }
            if off(best) > tol_m {
                continue;
            }
            pairs.push((i, i + 1 + best));
        }
    } else {
        let mut ids = vec![0];
        let mut current_m = 0.0;
        for i in 1..poses.len() {
            current_m += step_m(&poses[i - 1], &poses[i]);
            if current_m >= delta_m {
                ids.push(i);
                current_m = 0.0;
            }
        }
        pairs.extend(ids.windows(2).map(|w| (w[0], w[1])));
    }
    pairs
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_abs_diff_eq;

    fn line(xs: &[f64]) -> Trajectory {
        Trajectory::from_poses(xs.iter().map(|&x| Pose2::new(x, 0.0, 0.0)).collect())
    }

    #[test]
    fn index_pairs_as_evo() {
        assert_eq!(pairs_by_index(7, 3, false), vec![(0, 3), (3, 6)]);
        assert_eq!(pairs_by_index(5, 3, true), vec![(0, 3), (1, 4)]);
        assert_eq!(pairs_by_index(3, 1, false), vec![(0, 1), (1, 2)]);
        assert!(pairs_by_index(3, 3, true).is_empty());
    }

    #[test]
    fn path_pairs_as_evo() {
        // steps of 1, 1, 3, 0.5, 0.5, 1 m: cumulative 0 1 2 5 5.5 6 7
        let t = line(&[0.0, 1.0, 2.0, 5.0, 5.5, 6.0, 7.0]);
        // consecutive, Δ = 2 m: keep 0, 2 (2 ≥ 2), 3 (3 ≥ 2), 5 (1 then 1 ≥ 2? no: 0.5+0.5=1), 6 (2)
        assert_eq!(pairs_by_path(t.poses(), 2.0, 0.2, false), vec![(0, 2), (2, 3), (3, 6)]);
        // all pairs, Δ = 2 m ± 0.2: 0→2 (2), 1→? (1, 4, 4.5..: 1 is off by 1) skip, 2→? (3: off 1) skip,
        // 3→5 (1.0 off 1.0)… 3→6 is 2 exactly, 4→6 is 1.5 (off 0.5) skip, 5→6 is 1 skip.
        assert_eq!(pairs_by_path(t.poses(), 2.0, 0.2, true), vec![(0, 2), (3, 6)]);
        // ties go to the first index: from 0, Δ = 1.5 is 0.5 from both 1 m and 2 m.
        assert_eq!(pairs_by_path(t.poses(), 1.5, 0.5, true)[0], (0, 1));
    }

    #[test]
    fn known_relative_errors() {
        // Reference moves 1 m forward per frame; the estimate 1.1 m and turning 0.01 rad per frame.
        let gt = line(&[0.0, 1.0, 2.0]);
        let mut est = Trajectory::with_capacity(3);
        let mut p = Pose2::identity();
        est.push(0.0, p);
        for t in 1..3 {
            p = p.compose(&Pose2::new(1.1, 0.0, 0.01));
            est.push(t as f64, p);
        }
        let r = rpe(&gt, &est, &RpeParams::default()).unwrap();
        assert_eq!(r.pairs, vec![(0, 1), (1, 2)]);
        // E = Q_rel⁻¹ P_rel = (1,0,0)⁻¹ (1.1,0,0.01) = (0.1, 0, 0.01)
        for k in 0..2 {
            assert_abs_diff_eq!(r.trans_m[k], 0.1, epsilon = 1e-12);
            assert_abs_diff_eq!(r.rot_rad[k], 0.01, epsilon = 1e-12);
        }
        assert_abs_diff_eq!(r.trans.rmse, 0.1, epsilon = 1e-12);
        // Δ = 2 frames: Q_rel = (2,0,0), P_rel = (1.1,0,0.01) ⊕ (1.1,0,0.01)
        let r2 = rpe(&gt, &est, &RpeParams { delta: 2.0, ..Default::default() }).unwrap();
        let p_rel = Pose2::new(1.1, 0.0, 0.01).compose(&Pose2::new(1.1, 0.0, 0.01));
        assert_eq!(r2.pairs, vec![(0, 2)]);
        assert_abs_diff_eq!(r2.trans_m[0], (p_rel.x - 2.0).hypot(p_rel.y), epsilon = 1e-12);
        assert_abs_diff_eq!(r2.rot_rad[0], 0.02, epsilon = 1e-12);
    }

    #[test]
    fn bad_parameters_and_inputs_are_errors() {
        let t = line(&[0.0, 1.0]);
        for delta in [0.0, -1.0, 1.5, f64::NAN] {
            assert!(matches!(
                rpe(&t, &t, &RpeParams { delta, ..Default::default() }),
                Err(Error::InvalidParameter { .. })
            ));
        }
        let metres = RpeParams { delta: 10.0, unit: DeltaUnit::Meters, ..Default::default() };
        assert!(matches!(rpe(&t, &t, &metres), Err(Error::NoPairs { .. })));
        assert!(matches!(rpe(&t, &line(&[0.0]), &RpeParams::default()), Err(Error::LengthMismatch { .. })));
    }
}
