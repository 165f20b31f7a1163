//! Absolute pose error with optional SE(2) alignment, evo-compatible (docs/design.md §3; evo 1.38.1
//! `evo/core/metrics.py` `APE`, `evo/core/geometry.py` `umeyama_alignment` without scale).
//!
//! - Alignment (Umeyama 1991, eq. 34–41, scale fixed to 1): the rigid motion `reference_from_estimate`
//!   minimising `Σ ‖y_i − (R x_i + t)‖²` over the positions `x` of the estimate and `y` of the
//!   reference. In the plane the SVD of the 2 × 2 cross-covariance reduces to a closed form:
//!   `θ = atan2(Σ₁₀ − Σ₀₁, Σ₀₀ + Σ₁₁)`, `t = μ_y − R(θ) μ_x`, the same optimum evo's 3-D SVD finds
//!   for planar inputs.
//! - First-pose anchoring (not in evo): the rigid motion `x_ref,0 ⊕ x_est,0⁻¹` that puts the
//!   estimate's first pose on the reference's. A SLAM starts at the identity and the ground truth
//!   in its world frame; anchored, the APE measures the drift from the common start.
//! - Translation part: `‖p_est − p_ref‖` (evo `translation_part`); rotation part: the angle of
//!   `x_est⁻¹ x_ref` (evo `rotation_angle_rad`), after the estimate is aligned.

use crate::stats::{stats, Stats};
use crate::{Error, Result};
use slamcorr_geom::{Pose2, Trajectory};

/// Whether the estimate is aligned to the reference before the APE (serialized as `none`, `se2`,
/// `first_pose`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Alignment {
    /// Compare in the given frames (evo without `--align`).
    #[default]
    None,
    /// SE(2) Umeyama alignment on the positions (evo `--align`, no scale).
    Se2,
    /// Move the estimate rigidly so that its first pose is the reference's first pose.
    FirstPose,
}

impl Alignment {
    /// The rigid motion applied to the estimate, `reference_from_estimate`.
    pub fn reference_from_estimate(self, reference: &Trajectory, estimate: &Trajectory) -> Result<Pose2> {
        match self {
            Alignment::None => Ok(Pose2::identity()),
            Alignment::Se2 => umeyama_se2(reference, estimate),
            Alignment::FirstPose => match (reference.poses().first(), estimate.poses().first()) {
                (Some(reference_0), Some(estimate_0)) => Ok(reference_0.compose(&estimate_0.inverse())),
                _ => Err(Error::TooFewPoses {
                    what: "first-pose alignment",
                    needed: 1,
                    got: reference.len().min(estimate.len()),
                }),
            },
        }
    }
}

/// `estimate` moved by `alignment` into the reference's frame (for figures; [`ape`] does the same
/// internally).
pub fn aligned(reference: &Trajectory, estimate: &Trajectory, alignment: Alignment) -> Result<Trajectory> {
    Ok(estimate.transformed(&alignment.reference_from_estimate(reference, estimate)?))
}

/// The least-squares rigid motion taking the estimate's positions onto the reference's
/// (`p_ref ≈ reference_from_estimate · p_est`), poses paired by index.
pub fn umeyama_se2(reference: &Trajectory, estimate: &Trajectory) -> Result<Pose2> {
    if reference.len() != estimate.len() {
        return Err(Error::LengthMismatch {
            what: "Umeyama alignment",
            reference: reference.len(),
            estimate: estimate.len(),
        });
    }
    let n = reference.len();
    if n < 2 {
        return Err(Error::TooFewPoses { what: "Umeyama alignment", needed: 2, got: n });
    }
    let nf = n as f64;
    let mean = |t: &Trajectory| {
        let (sx, sy) = t.poses().iter().fold((0.0, 0.0), |(a, b), p| (a + p.x, b + p.y));
        (sx / nf, sy / nf)
    };
    let (mx, my) = mean(estimate); // eq. 34
    let (rx, ry) = mean(reference); // eq. 35
                                    // Cross-covariance Σ_xy = 1/n Σ (y − μ_y)(x − μ_x)ᵀ, eq. 38 (the 1/n does not move the optimum).
    let (mut c00, mut c01, mut c10, mut c11) = (0.0, 0.0, 0.0, 0.0);
    let mut spread = 0.0;
    for (p, q) in estimate.poses().iter().zip(reference.poses()) {
        let (ex, ey) = (p.x - mx, p.y - my);
        let (gx, gy) = (q.x - rx, q.y - ry);
        c00 += gx * ex;
        c01 += gx * ey;
        c10 += gy * ex;
        c11 += gy * ey;
        spread += (ex * ex + ey * ey).sqrt() * (gx * gx + gy * gy).sqrt();
    }
    // eq. 39–40 in the plane: R(θ) maximises tr(Rᵀ Σ) = cos θ (c00 + c11) + sin θ (c10 − c01).
    let (sin_part, cos_part) = (c10 - c01, c00 + c11);
    let norm = sin_part.hypot(cos_part);
    if spread == 0.0 || norm.is_nan() || norm <= 1e-12 * spread {
        return Err(Error::DegenerateAlignment);
    }
    let theta = sin_part.atan2(cos_part);
    let (s, c) = theta.sin_cos();
    // eq. 41 (c = 1): t = μ_y − R μ_x
    Ok(Pose2::new(rx - (c * mx - s * my), ry - (s * mx + c * my), theta))
}

/// APE of every pose and evo's statistics of both parts.
#[derive(Clone, Debug, PartialEq)]
pub struct ApeResult {
    /// The alignment applied to the estimate (identity for [`Alignment::None`]).
    pub reference_from_estimate: Pose2,
    /// Position error per pose, metres.
    pub trans_m: Vec<f64>,
    /// |heading error| per pose, radians.
    pub rot_rad: Vec<f64>,
    pub trans: Stats,
    pub rot: Stats,
}

/// evo's APE of `estimate` against `reference` (paired pose by pose: associate first).
pub fn ape(reference: &Trajectory, estimate: &Trajectory, alignment: Alignment) -> Result<ApeResult> {
    if reference.len() != estimate.len() {
        return Err(Error::LengthMismatch { what: "APE", reference: reference.len(), estimate: estimate.len() });
    }
    if reference.is_empty() {
        return Err(Error::TooFewPoses { what: "APE", needed: 1, got: 0 });
    }
    let reference_from_estimate = alignment.reference_from_estimate(reference, estimate)?;
    let mut trans_m = Vec::with_capacity(reference.len());
    let mut rot_rad = Vec::with_capacity(reference.len());
    for (q, p) in reference.poses().iter().zip(estimate.poses()) {
        let p = reference_from_estimate.compose(p);
        trans_m.push((p.x - q.x).hypot(p.y - q.y));
        rot_rad.push(q.relative_to(&p).theta.abs()); // E = P⁻¹ Q (evo ape_base)
    }
    Ok(ApeResult { reference_from_estimate, trans: stats(&trans_m), rot: stats(&rot_rad), trans_m, rot_rad })
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_abs_diff_eq;

    fn square() -> Trajectory {
        Trajectory::from_poses(vec![
            Pose2::new(0.0, 0.0, 0.0),
            Pose2::new(2.0, 0.0, 0.5),
            Pose2::new(2.0, 1.0, 1.0),
            Pose2::new(0.0, 1.0, -0.5),
        ])
    }

    #[test]
    fn recovers_a_known_rigid_motion() {
        // The estimate is the reference moved by the inverse of (3, −1, 30°): aligning must find
        // reference_from_estimate = (3, −1, 30°) and leave zero error.
        let truth = Pose2::new(3.0, -1.0, 30f64.to_radians());
        let gt = square();
        let est = gt.transformed(&truth.inverse());
        let t = umeyama_se2(&gt, &est).unwrap();
        assert_abs_diff_eq!(t.x, 3.0, epsilon = 1e-12);
        assert_abs_diff_eq!(t.y, -1.0, epsilon = 1e-12);
        assert_abs_diff_eq!(t.theta, 30f64.to_radians(), epsilon = 1e-12);
        let r = ape(&gt, &est, Alignment::Se2).unwrap();
        assert!(r.trans.max < 1e-12 && r.rot.max < 1e-12);
    }

    #[test]
    fn least_squares_rotation_of_a_symmetric_error() {
        // Reference points (±1, 0); estimate points (±1, ∓0.1)... i.e. rotated by −atan(0.1) about
        // the origin and stretched: the best rotation is +atan(0.1), translation 0.
        let gt = Trajectory::from_poses(vec![Pose2::new(1.0, 0.0, 0.0), Pose2::new(-1.0, 0.0, 0.0)]);
        let est = Trajectory::from_poses(vec![Pose2::new(1.0, -0.1, 0.0), Pose2::new(-1.0, 0.1, 0.0)]);
        let t = umeyama_se2(&gt, &est).unwrap();
        assert_abs_diff_eq!(t.theta, 0.1f64.atan(), epsilon = 1e-14);
        assert_abs_diff_eq!(t.x, 0.0, epsilon = 1e-14);
        assert_abs_diff_eq!(t.y, 0.0, epsilon = 1e-14);
        // Residual: the rotated estimate point lies at (hypot(1, 0.1), 0): error hypot(1,0.1) − 1.
        let r = ape(&gt, &est, Alignment::Se2).unwrap();
        assert_abs_diff_eq!(r.trans_m[0], 1.01f64.sqrt() - 1.0, epsilon = 1e-14);
        assert_abs_diff_eq!(r.rot_rad[1], 0.1f64.atan(), epsilon = 1e-14);
    }

    #[test]
    fn unaligned_ape_by_hand() {
        let gt = Trajectory::from_poses(vec![Pose2::new(0.0, 0.0, 0.0), Pose2::new(1.0, 0.0, 3.0)]);
        let est = Trajectory::from_poses(vec![Pose2::new(3.0, 4.0, 0.2), Pose2::new(1.0, 0.0, -3.0)]);
        let r = ape(&gt, &est, Alignment::None).unwrap();
        assert_eq!(r.reference_from_estimate, Pose2::identity());
        assert_abs_diff_eq!(r.trans_m[0], 5.0, epsilon = 1e-15);
        assert_abs_diff_eq!(r.rot_rad[0], 0.2, epsilon = 1e-15);
        // headings 3 and −3 differ by 2π − 6 across ±π
        assert_abs_diff_eq!(r.rot_rad[1], std::f64::consts::TAU - 6.0, epsilon = 1e-12);
        assert_abs_diff_eq!(r.trans.rmse, 12.5f64.sqrt(), epsilon = 1e-12);
    }

    #[test]
    fn first_pose_anchoring_by_hand() {
        // The ground truth starts at (1, 2) facing +y; the estimate at the origin facing +x and
        // overshoots the 1 m step by 10 cm. Anchored, the estimate's step points along +y too:
        // its second pose is (1, 3.1, π/2), 0.1 m from the ground truth's (1, 3, π/2).
        let gt = Trajectory::from_poses(vec![
            Pose2::new(1.0, 2.0, std::f64::consts::FRAC_PI_2),
            Pose2::new(1.0, 3.0, std::f64::consts::FRAC_PI_2),
        ]);
        let est = Trajectory::from_poses(vec![Pose2::new(0.0, 0.0, 0.0), Pose2::new(1.1, 0.0, 0.0)]);
        let moved = aligned(&gt, &est, Alignment::FirstPose).unwrap();
        assert_abs_diff_eq!(moved.poses()[1].x, 1.0, epsilon = 1e-12);
        assert_abs_diff_eq!(moved.poses()[1].y, 3.1, epsilon = 1e-12);
        let r = ape(&gt, &est, Alignment::FirstPose).unwrap();
        assert_abs_diff_eq!(r.trans_m[0], 0.0, epsilon = 1e-12);
        assert_abs_diff_eq!(r.trans_m[1], 0.1, epsilon = 1e-12);
        assert_abs_diff_eq!(r.rot.max, 0.0, epsilon = 1e-12);
        let empty = Trajectory::default();
        assert!(matches!(aligned(&empty, &est, Alignment::FirstPose), Err(Error::TooFewPoses { got: 0, .. })));
    }

    #[test]
    fn degenerate_alignment_is_an_error() {
        let point = Trajectory::from_poses(vec![Pose2::new(1.0, 1.0, 0.0); 3]);
        assert_eq!(umeyama_se2(&point, &square().select(&[0, 1, 2])), Err(Error::DegenerateAlignment));
        assert!(matches!(ape(&point, &square(), Alignment::Se2), Err(Error::LengthMismatch { .. })));
    }
}
