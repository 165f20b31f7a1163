//! `Pose2`: an element of SE(2) with the composition operators of docs/design.md §3 (the seed paper's
//! `⊕` / `⊖`, section III, used by its equations 1–3).

use std::f64::consts::{PI, TAU};

/// Wraps an angle in radians to (−π, π].
///
/// Angles already in range are returned unchanged (bit for bit), so wrapping never adds
/// round-off to the small angles that dominate per-frame errors.
#[inline]
pub fn wrap_angle(theta_rad: f64) -> f64 {
    if theta_rad > -PI && theta_rad <= PI {
        return theta_rad;
    }
    let r = theta_rad.rem_euclid(TAU); // [0, 2π)
    if r > PI {
        r - TAU
    } else {
        r
    }
}

/// A rigid motion of the plane: translation `(x, y)` in metres and heading `theta` in radians,
/// kept wrapped to (−π, π]. As a transform `frame_from_body`, it maps a point in the body frame
/// to the frame: `p_frame = R(θ) p_body + (x, y)`.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Pose2 {
    pub x: f64,
    pub y: f64,
    pub theta: f64,
}

impl Pose2 {
    /// A pose; `theta_rad` is wrapped to (−π, π].
    #[inline]
    pub fn new(x: f64, y: f64, theta_rad: f64) -> Self {
        Self { x, y, theta: wrap_angle(theta_rad) }
    }

    #[inline]
    pub fn identity() -> Self {
        Self { x: 0.0, y: 0.0, theta: 0.0 }
    }

    /// `self ⊕ other`: `other` expressed in `self`'s frame (`a_from_c = a_from_b ⊕ b_from_c`).
    #[inline]
    pub fn compose(&self, other: &Pose2) -> Pose2 {
        let (s, c) = self.theta.sin_cos();
        Pose2::new(self.x + c * other.x - s * other.y, self.y + s * other.x + c * other.y, self.theta + other.theta)
    }

    /// The inverse transform: `self ⊕ self.inverse() = identity`.
    #[inline]
    pub fn inverse(&self) -> Pose2 {
        let (s, c) = self.theta.sin_cos();
        Pose2::new(-c * self.x - s * self.y, s * self.x - c * self.y, -self.theta)
    }

    /// `self ⊖ base = base⁻¹ ⊕ self`: this pose seen from `base`.
    ///
    /// Computed directly (not as two compositions) so that the rotation is applied once.
    #[inline]
    pub fn relative_to(&self, base: &Pose2) -> Pose2 {
        let (s, c) = base.theta.sin_cos();
        let dx = self.x - base.x;
        let dy = self.y - base.y;
        Pose2::new(c * dx + s * dy, -s * dx + c * dy, self.theta - base.theta)
    }

    /// Applies the transform to a point: `p_frame = self * p_body`.
    #[inline]
    pub fn transform_point(&self, point: [f64; 2]) -> [f64; 2] {
        let (s, c) = self.theta.sin_cos();
        [self.x + c * point[0] - s * point[1], self.y + s * point[0] + c * point[1]]
    }

    /// Signed travelled distance of a displacement: `sign(x) · hypot(x, y)` (docs/design.md §3).
    /// A displacement with `x = 0` counts as forward.
    #[inline]
    pub fn lin(&self) -> f64 {
        let d = self.x.hypot(self.y);
        if self.x < 0.0 {
            -d
        } else {
            d
        }
    }

    /// Rotation of a displacement, radians in (−π, π].
    #[inline]
    pub fn rot(&self) -> f64 {
        self.theta
    }

    /// Length of the translation part, metres.
    #[inline]
    pub fn translation_norm(&self) -> f64 {
        self.x.hypot(self.y)
    }

    /// Mirror image across the x axis (`y → −y`, `θ → −θ`): a left turn becomes a right turn.
    #[inline]
    pub fn mirrored(&self) -> Pose2 {
        Pose2::new(self.x, -self.y, -self.theta)
    }

    /// The pose a fraction `f` of the way from `self` to `other`: position linear, heading along
    /// the shorter arc (`f = 0` is `self`, `f = 1` is `other`).
    #[inline]
    pub fn interpolate(&self, other: &Pose2, f: f64) -> Pose2 {
        let dth = wrap_angle(other.theta - self.theta);
        Pose2::new(self.x + f * (other.x - self.x), self.y + f * (other.y - self.y), self.theta + f * dth)
    }

    /// The SE(2) exponential: the pose reached from the identity by moving with the constant
    /// body-frame twist `[vx, vy, ω]` for unit time (an arc, not a chord: `[1, 0, θ]` ends on the
    /// circle of radius `1/θ`).
    pub fn exp(twist: [f64; 3]) -> Pose2 {
        let [vx, vy, w] = twist;
        let (a, b) = arc_terms(w);
        Pose2::new(a * vx - b * vy, b * vx + a * vy, w)
    }

    /// The SE(2) logarithm, the inverse of [`Pose2::exp`] for headings in (−π, π): the twist
    /// `[vx, vy, ω]` that reaches this pose in unit time.
    pub fn log(&self) -> [f64; 3] {
        let w = self.theta;
        let (a, b) = arc_terms(w);
        // Inverse of [[a, −b], [b, a]].
        let det = a * a + b * b;
        [(a * self.x + b * self.y) / det, (a * self.y - b * self.x) / det, w]
    }

    /// True when every component is finite.
    #[inline]
    pub fn is_finite(&self) -> bool {
        self.x.is_finite() && self.y.is_finite() && self.theta.is_finite()
    }
}

/// `sin θ / θ` and `(1 − cos θ) / θ`, by their series near 0 (where the quotients cancel).
#[inline]
fn arc_terms(w: f64) -> (f64, f64) {
    if w.abs() < 1e-4 {
        (1.0 - w * w / 6.0, w / 2.0 - w * w * w / 24.0)
    } else {
        (w.sin() / w, (1.0 - w.cos()) / w)
    }
}

impl std::ops::Mul for Pose2 {
    type Output = Pose2;
    /// `a * b = a ⊕ b`, for code written in the `frame_from_body` style.
    #[inline]
    fn mul(self, rhs: Pose2) -> Pose2 {
        self.compose(&rhs)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_abs_diff_eq;
    use proptest::prelude::*;

    #[test]
    fn exp_follows_the_arc_and_log_inverts_it() {
        // A quarter turn at unit speed ends on the circle of radius 2/π around (0, 2/π).
        let p = Pose2::exp([1.0, 0.0, std::f64::consts::FRAC_PI_2]);
        let r = 2.0 / std::f64::consts::PI;
        assert_abs_diff_eq!(p.x, r, epsilon = 1e-12);
        assert_abs_diff_eq!(p.y, r, epsilon = 1e-12);
        // Composing two halves is the whole: the twist is constant along the arc.
        let half = Pose2::exp([0.5, 0.0, std::f64::consts::FRAC_PI_4]);
        let whole = half.compose(&half);
        assert_abs_diff_eq!(whole.x, p.x, epsilon = 1e-12);
        assert_abs_diff_eq!(whole.y, p.y, epsilon = 1e-12);
        // Straight motion, and both sides of the series' threshold agree.
        assert_eq!(Pose2::exp([2.0, -1.0, 0.0]), Pose2::new(2.0, -1.0, 0.0));
        let (below, above) = (Pose2::exp([1.0, 0.3, 0.99e-4]), Pose2::exp([1.0, 0.3, 1.01e-4]));
        assert_abs_diff_eq!(below.y, above.y, epsilon = 2e-6);
        for t in [[1.0, 0.5, 0.0], [1.0, 0.5, 1e-6], [-3.0, 0.2, 2.5], [0.0, 0.0, -1.0]] {
            let back = Pose2::exp(t).log();
            for k in 0..3 {
                assert_abs_diff_eq!(back[k], t[k], epsilon = 1e-12);
            }
        }
    }
    use proptest::test_runner::RngSeed;

    fn close(a: &Pose2, b: &Pose2, tol: f64) -> bool {
        (a.x - b.x).abs() < tol && (a.y - b.y).abs() < tol && wrap_angle(a.theta - b.theta).abs() < tol
    }

    fn pose() -> impl Strategy<Value = Pose2> {
        (-1e3..1e3f64, -1e3..1e3f64, -10.0..10.0f64).prop_map(|(x, y, t)| Pose2::new(x, y, t))
    }

    #[test]
    fn wrap_keeps_the_half_open_interval() {
        assert_eq!(wrap_angle(PI), PI);
        assert_eq!(wrap_angle(-PI), PI);
        assert_abs_diff_eq!(wrap_angle(3.0 * PI), PI, epsilon = 1e-12);
        assert_abs_diff_eq!(wrap_angle(-3.0 * PI), PI, epsilon = 1e-12);
        assert_abs_diff_eq!(wrap_angle(PI + 0.1), -PI + 0.1, epsilon = 1e-12);
        assert_abs_diff_eq!(wrap_angle(-PI - 0.1), PI - 0.1, epsilon = 1e-12);
        assert_abs_diff_eq!(wrap_angle(TAU + 0.25), 0.25, epsilon = 1e-12);
        // in-range angles are untouched, bit for bit
        assert_eq!(wrap_angle(-0.1), -0.1);
        assert_eq!(wrap_angle(1e-300), 1e-300);
    }

    #[test]
    fn compose_hand_example() {
        // a at (1, 2) facing +y; b one metre ahead of a and turned 90° left.
        let a = Pose2::new(1.0, 2.0, PI / 2.0);
        let b = Pose2::new(1.0, 0.0, PI / 2.0);
        let ab = a.compose(&b);
        assert_abs_diff_eq!(ab.x, 1.0, epsilon = 1e-12);
        assert_abs_diff_eq!(ab.y, 3.0, epsilon = 1e-12);
        assert_abs_diff_eq!(ab.theta, PI, epsilon = 1e-12);
        assert!(ab.theta <= PI);
    }

    #[test]
    fn lin_is_signed_and_rot_is_theta() {
        assert_abs_diff_eq!(Pose2::new(3.0, 4.0, 0.2).lin(), 5.0, epsilon = 1e-12);
        assert_abs_diff_eq!(Pose2::new(-3.0, 4.0, 0.2).lin(), -5.0, epsilon = 1e-12);
        assert_abs_diff_eq!(Pose2::new(0.0, 2.0, 0.0).lin(), 2.0, epsilon = 1e-12);
        assert_eq!(Pose2::new(1.0, 0.0, -0.3).rot(), -0.3);
    }

    #[test]
    fn transform_point_matches_compose() {
        let a = Pose2::new(0.5, -1.0, 0.7);
        let p = a.transform_point([2.0, 3.0]);
        let q = a.compose(&Pose2::new(2.0, 3.0, 0.0));
        assert_abs_diff_eq!(p[0], q.x, epsilon = 1e-12);
        assert_abs_diff_eq!(p[1], q.y, epsilon = 1e-12);
    }

    // A fixed seed: every run tests the same cases.
    proptest! {
        #![proptest_config(ProptestConfig { rng_seed: RngSeed::Fixed(0x5eed_0001), ..ProptestConfig::default() })]

        #[test]
        fn relative_then_compose_gives_back(a in pose(), b in pose()) {
            // b ⊕ (a ⊖ b) = a
            let back = b.compose(&a.relative_to(&b));
            prop_assert!(close(&back, &a, 1e-8), "{back:?} vs {a:?}");
        }

        #[test]
        fn compose_with_inverse_is_identity(a in pose()) {
            prop_assert!(close(&a.compose(&a.inverse()), &Pose2::identity(), 1e-9));
            prop_assert!(close(&a.inverse().compose(&a), &Pose2::identity(), 1e-9));
        }

        #[test]
        fn relative_is_inverse_compose(a in pose(), b in pose()) {
            // a ⊖ b = b⁻¹ ⊕ a
            prop_assert!(close(&a.relative_to(&b), &b.inverse().compose(&a), 1e-8));
        }

        #[test]
        fn compose_is_associative(a in pose(), b in pose(), c in pose()) {
            let left = a.compose(&b).compose(&c);
            let right = a.compose(&b.compose(&c));
            prop_assert!(close(&left, &right, 1e-7));
        }

        #[test]
        fn wrap_lands_in_range_and_preserves_the_angle(t in -100.0..100.0f64) {
            let w = wrap_angle(t);
            prop_assert!(w > -PI && w <= PI);
            prop_assert!((w.sin() - t.sin()).abs() < 1e-9 && (w.cos() - t.cos()).abs() < 1e-9);
        }

        #[test]
        fn mirror_is_an_involution_and_flips_turns(a in pose()) {
            prop_assert!(close(&a.mirrored().mirrored(), &a, 1e-12));
            prop_assert!(close(&a.mirrored(), &Pose2::new(a.x, -a.y, -a.theta), 1e-12));
        }

        #[test]
        fn mirroring_commutes_with_compose(a in pose(), b in pose()) {
            let m = a.mirrored().compose(&b.mirrored());
            prop_assert!(close(&m, &a.compose(&b).mirrored(), 1e-8));
        }
    }
}
