//! Per-frame errors of the seed paper (section III, eq. 1–2; docs/design.md §3).
//!
//! With `δ_t = x_t ⊖ x_{t−1}` the ground-truth displacement and `δ̂_t` the estimated one, the frame
//! error is `ε_t = δ_t ⊖ δ̂_t` (eq. 1–2): the true motion seen from the estimated motion, so that
//! the correction `δ'_t = δ̂_t ⊕ ε_t` (eq. 3) gives back `δ_t`. Its parts are `ε_d = ε_t.x`
//! (along-track, signed, metres), `ε_θ = ε_t.θ` (signed, radians) and the lateral `ε_t.y`.

use crate::{Error, Result};
use slamcorr_geom::{Pose2, Trajectory};

/// The frame errors `ε_t`, t = 1..N−1, of an estimate against its reference.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct FrameErrors {
    /// `errors[t − 1] = ε_t = δ_t ⊖ δ̂_t`.
    pub errors: Vec<Pose2>,
}

impl FrameErrors {
    /// Along-track errors `ε_d = ε.x`, metres (docs/design.md §3).
    pub fn lin_m(&self) -> Vec<f64> {
        self.errors.iter().map(|e| e.x).collect()
    }

    /// Heading errors `ε_θ = ε.θ`, radians.
    pub fn rot_rad(&self) -> Vec<f64> {
        self.errors.iter().map(|e| e.theta).collect()
    }

    /// Lateral errors `ε.y`, metres.
    pub fn lateral_m(&self) -> Vec<f64> {
        self.errors.iter().map(|e| e.y).collect()
    }

    /// Number of frame errors (poses − 1).
    pub fn len(&self) -> usize {
        self.errors.len()
    }

    pub fn is_empty(&self) -> bool {
        self.errors.is_empty()
    }
}

/// Frame errors of `estimate` against `reference`, pose `i` of one paired with pose `i` of the
/// other (associate timestamped trajectories first, see [`crate::associate`]).
pub fn frame_errors(reference: &Trajectory, estimate: &Trajectory) -> Result<FrameErrors> {
    if reference.len() != estimate.len() {
        return Err(Error::LengthMismatch {
            what: "frame errors",
            reference: reference.len(),
            estimate: estimate.len(),
        });
    }
    if reference.len() < 2 {
        return Err(Error::TooFewPoses { what: "frame errors", needed: 2, got: reference.len() });
    }
    let (gt, est) = (reference.poses(), estimate.poses());
    let errors = (1..gt.len())
        .map(|t| {
            let delta = gt[t].relative_to(&gt[t - 1]); // δ_t
            let delta_hat = est[t].relative_to(&est[t - 1]); // δ̂_t
            delta.relative_to(&delta_hat) // eq. 1–2: ε_t = δ_t ⊖ δ̂_t
        })
        .collect();
    Ok(FrameErrors { errors })
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_abs_diff_eq;
    use std::f64::consts::FRAC_PI_2;

    #[test]
    fn three_pose_trajectory_with_known_errors() {
        // Ground truth: 1 m forward, then 1 m forward and a 90° left turn.
        let gt = Trajectory::from_poses(vec![
            Pose2::new(0.0, 0.0, 0.0),
            Pose2::new(1.0, 0.0, 0.0),
            Pose2::new(2.0, 0.0, FRAC_PI_2),
        ]);
        // Estimate: 0.9 m forward (10 cm short); then 1.0 m forward with 0.1 m drift to the left
        // and a turn 0.05 rad short. The estimate starts elsewhere: frame errors do not care.
        let start = Pose2::new(5.0, -3.0, 1.0);
        let est = Trajectory::from_poses(vec![
            start,
            start.compose(&Pose2::new(0.9, 0.0, 0.0)),
            start.compose(&Pose2::new(0.9, 0.0, 0.0)).compose(&Pose2::new(1.0, 0.1, FRAC_PI_2 - 0.05)),
        ]);
        let e = frame_errors(&gt, &est).unwrap();
        assert_eq!(e.len(), 2);
        // ε_1 = (1,0,0) ⊖ (0.9,0,0) = (0.1, 0, 0): the estimate fell 10 cm short.
        assert_abs_diff_eq!(e.lin_m()[0], 0.1, epsilon = 1e-12);
        assert_abs_diff_eq!(e.lateral_m()[0], 0.0, epsilon = 1e-12);
        assert_abs_diff_eq!(e.rot_rad()[0], 0.0, epsilon = 1e-12);
        // ε_2 = (1,0,π/2) ⊖ (1,0.1,π/2−0.05): seen from the estimated pose (heading π/2−0.05), the
        // true pose lies at (0, −0.1) rotated by −(π/2−0.05); hand-computed below.
        let (s, c) = (FRAC_PI_2 - 0.05f64).sin_cos();
        let (dx, dy) = (0.0, -0.1);
        assert_abs_diff_eq!(e.lin_m()[1], c * dx + s * dy, epsilon = 1e-12);
        assert_abs_diff_eq!(e.lateral_m()[1], -s * dx + c * dy, epsilon = 1e-12);
        assert_abs_diff_eq!(e.rot_rad()[1], 0.05, epsilon = 1e-12);
        // eq. 3: δ̂_t ⊕ ε_t = δ_t
        let back = est.displacements()[1].compose(&e.errors[1]);
        assert_abs_diff_eq!(back.x, 1.0, epsilon = 1e-12);
        assert_abs_diff_eq!(back.y, 0.0, epsilon = 1e-12);
        assert_abs_diff_eq!(back.theta, FRAC_PI_2, epsilon = 1e-12);
    }

    #[test]
    fn perfect_estimate_has_zero_errors() {
        let gt = Trajectory::from_poses(vec![Pose2::new(0.0, 0.0, 0.3), Pose2::new(1.0, 2.0, -2.0)]);
        let est = gt.transformed(&Pose2::new(10.0, 0.0, 2.0));
        let e = frame_errors(&gt, &est).unwrap();
        assert!(e.errors[0].x.abs() < 1e-12 && e.errors[0].y.abs() < 1e-12 && e.errors[0].theta.abs() < 1e-12);
    }

    #[test]
    fn rejects_mismatched_and_short_inputs() {
        let two = Trajectory::from_poses(vec![Pose2::identity(); 2]);
        let three = Trajectory::from_poses(vec![Pose2::identity(); 3]);
        let one = Trajectory::from_poses(vec![Pose2::identity()]);
        assert!(matches!(frame_errors(&two, &three), Err(Error::LengthMismatch { reference: 2, estimate: 3, .. })));
        assert!(matches!(frame_errors(&one, &one), Err(Error::TooFewPoses { got: 1, .. })));
    }
}
