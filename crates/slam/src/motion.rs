//! Motion models for the prediction around which the candidates are laid (docs/design.md §4.1), and
//! odometry interpolation at scan stamps.

use slamcorr_geom::{Odometry, Pose2};

use crate::config::MotionModel;

/// What the predictor remembers between scans.
///
/// Odometry model: the prediction is anchored at the last scan whose odometry was *fresh*,
/// `x̂_t = x_a ⊕ (o_t ⊖ o_a)`; a scan whose odometry pose equals the anchor's exactly (no new
/// reading: a stopped robot, or an odometry that stalls and later jumps, as mit-csail's does for
/// up to four scans while the robot turns at 50°/s) is predicted by constant velocity and keeps
/// the anchor, so the jump that follows is not counted twice.
#[derive(Clone, Debug, Default)]
pub struct MotionState {
    /// `(stamp, world_from_robot)` of the last two estimates, newest last.
    last: Option<(f64, Pose2)>,
    prev: Option<(f64, Pose2)>,
    /// `(world_from_robot, odom_from_robot)` at the last scan with fresh odometry.
    anchor: Option<(Pose2, Pose2)>,
    /// Scans predicted by constant velocity although the model is odometry (no odometry given,
    /// or the same odometry pose as the anchor).
    pub odometry_fallbacks: u64,
}

/// The motion model's prediction for a scan.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Prediction {
    pub pose: Pose2,
    /// A second hypothesis, for the scans to decide (`slam.rs` scores the coarse stage around
    /// it too when it lies outside half the coarse window):
    /// - beside an odometry prediction, constant velocity: odometry can be wrong by more than
    ///   the window between scans far apart (fr079 reports forward motion while the robot
    ///   reverses, 0.8 m a frame apart with every fourth scan; its relations say backward);
    /// - beside constant velocity scaled by a time ratio far from 1, the last displacement
    ///   unscaled: the stamps of the original Freiburg logs are disordered (intel: 631 backward
    ///   steps), and with every third scan of intel a scan without odometry after a 0.17 s step
    ///   was predicted 40° off.
    pub alternative: Option<Pose2>,
}

impl MotionState {
    /// The predicted pose at `stamp_s` (`None` before the first estimate).
    pub fn predict(&mut self, model: MotionModel, stamp_s: f64, odom_from_robot: Option<&Pose2>) -> Option<Prediction> {
        let (t1, x1) = self.last?;
        let constant_velocity = |r: Option<f64>| -> (Pose2, f64) {
            let Some((t0, x0)) = self.prev else { return (x1, 1.0) };
            let delta = x1.relative_to(&x0);
            let (dt_prev, dt_now) = (t1 - t0, stamp_s - t1);
            // Scale the last displacement by the time ratio, when both are sane.
            let ratio = if dt_prev > 1e-6 && dt_now >= 0.0 { (dt_now / dt_prev).min(3.0) } else { 1.0 };
            let r = r.unwrap_or(ratio);
            (x1.compose(&Pose2::new(delta.x * r, delta.y * r, delta.theta * r)), ratio)
        };
        if model == MotionModel::Odometry {
            if let (Some(o_now), Some((x_a, o_a))) = (odom_from_robot, self.anchor.as_ref()) {
                if o_now != o_a {
                    // x̂_t = x_a ⊕ (o_t ⊖ o_a)
                    let pose = x_a.compose(&o_now.relative_to(o_a));
                    let alternative = self.prev.map(|_| constant_velocity(None).0);
                    return Some(Prediction { pose, alternative });
                }
            }
            self.odometry_fallbacks += 1;
        }
        let (pose, ratio) = constant_velocity(None);
        let alternative = (!(0.8..=1.25).contains(&ratio)).then(|| constant_velocity(Some(1.0)).0);
        Some(Prediction { pose, alternative })
    }

    /// The robot's velocity towards `predicted` (the prediction for `stamp_s`) from the last
    /// estimate, the body-frame twist `[vx, vy, ω]` (m/s, rad/s) that moves one onto the other,
    /// for undoing motion distortion. With odometry it is the odometry's motion between the two
    /// scans, so an error of the matcher does not feed back into the next scan's de-skew. `None`
    /// before the first estimate or when the stamps are not 1 ms to 1 s apart (the disordered
    /// stamps of old logs).
    pub fn velocity(&self, stamp_s: f64, predicted: &Pose2) -> Option<[f64; 3]> {
        let (t1, x1) = self.last?;
        let dt = stamp_s - t1;
        if !(1e-3..=1.0).contains(&dt) {
            return None;
        }
        Some(predicted.relative_to(&x1).log().map(|v| v / dt))
    }

    /// Records the estimate (and the odometry) of the scan just processed.
    pub fn update(&mut self, stamp_s: f64, world_from_robot: Pose2, odom_from_robot: Option<&Pose2>) {
        self.prev = self.last;
        self.last = Some((stamp_s, world_from_robot));
        match (odom_from_robot, self.anchor) {
            (Some(o), Some((_, o_a))) if *o == o_a => {} // stale: keep the anchor
            (Some(o), _) => self.anchor = Some((world_from_robot, *o)),
            // Without odometry for this scan the next odometry delta would span two scans.
            (None, _) => self.anchor = None,
        }
    }
}

/// The odometry pose at `stamp_s`, linearly interpolated (heading along the shortest arc)
/// between the two samples around it; `None` outside the samples' time span. `odom` must be
/// sorted by stamp.
pub fn odometry_at(odom: &[Odometry], stamp_s: f64) -> Option<Pose2> {
    let i = odom.partition_point(|o| o.stamp_s < stamp_s);
    if i < odom.len() && odom[i].stamp_s == stamp_s {
        return Some(odom[i].odom_from_robot);
    }
    if i == 0 || i == odom.len() {
        return None;
    }
    let (a, b) = (&odom[i - 1], &odom[i]);
    let f = (stamp_s - a.stamp_s) / (b.stamp_s - a.stamp_s);
    Some(a.odom_from_robot.interpolate(&b.odom_from_robot, f))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn odometry_prediction_applies_the_odometry_delta_in_the_robot_frame() {
        let mut m = MotionState::default();
        assert!(m.predict(MotionModel::Odometry, 0.0, None).is_none());
        m.update(0.0, Pose2::new(1.0, 1.0, std::f64::consts::FRAC_PI_2), Some(&Pose2::new(5.0, 0.0, 0.0)));
        let p = m.predict(MotionModel::Odometry, 0.1, Some(&Pose2::new(5.5, 0.0, 0.1))).unwrap();
        assert_eq!(p.alternative, None, "one estimate: no constant velocity yet");
        let p = p.pose;
        assert!((p.x - 1.0).abs() < 1e-12 && (p.y - 1.5).abs() < 1e-12);
        assert!((p.theta - (std::f64::consts::FRAC_PI_2 + 0.1)).abs() < 1e-12);
    }

    #[test]
    fn constant_velocity_scales_with_time() {
        let mut m = MotionState::default();
        m.update(0.0, Pose2::new(0.0, 0.0, 0.0), None);
        m.update(0.1, Pose2::new(0.2, 0.0, 0.0), None);
        let p = m.predict(MotionModel::ConstantVelocity, 0.3, None).unwrap();
        assert!((p.pose.x - 0.6).abs() < 1e-12, "{p:?}");
        // A time ratio of 2: the unscaled displacement is the second hypothesis.
        assert!((p.alternative.unwrap().x - 0.4).abs() < 1e-12, "{p:?}");
        let p = m.predict(MotionModel::ConstantVelocity, 0.2, None).unwrap();
        assert!((p.pose.x - 0.4).abs() < 1e-12 && p.alternative.is_none(), "ratio 1: one hypothesis, {p:?}");
        // Odometry model without odometry falls back and counts it.
        let _ = m.predict(MotionModel::Odometry, 0.3, None);
        assert_eq!(m.odometry_fallbacks, 1);
    }

    #[test]
    fn a_stalled_odometry_is_not_counted_twice_when_it_jumps() {
        let mut m = MotionState::default();
        let o0 = Pose2::new(0.0, 0.0, 0.0);
        m.update(0.0, Pose2::identity(), Some(&o0));
        // Odometry stalls for two scans while the SLAM (by scan matching) moves 0.1 m each.
        for k in 1..=2 {
            let p = m.predict(MotionModel::Odometry, 0.1 * k as f64, Some(&o0)).unwrap();
            assert!(p.pose.x.abs() < 1e-12 || k == 2, "first stalled scan: constant velocity from rest");
            m.update(0.1 * k as f64, Pose2::new(0.1 * k as f64, 0.0, 0.0), Some(&o0));
        }
        assert_eq!(m.odometry_fallbacks, 2);
        // Then it reports the whole 0.3 m at once: the prediction is 0.3 m from the anchor, not
        // 0.3 m on top of the 0.2 m already matched.
        let p = m.predict(MotionModel::Odometry, 0.3, Some(&Pose2::new(0.3, 0.0, 0.0))).unwrap();
        assert!((p.pose.x - 0.3).abs() < 1e-12, "{p:?}");
    }

    #[test]
    fn odometry_is_interpolated_across_the_angle_wrap() {
        let o = |t, th| Odometry {
            stamp_s: t,
            odom_from_robot: Pose2::new(t, 0.0, th),
            linear_mps: None,
            angular_radps: None,
        };
        let odom = [o(0.0, 3.1), o(1.0, -3.1)];
        let p = odometry_at(&odom, 0.5).unwrap();
        assert!((p.x - 0.5).abs() < 1e-12 && (p.theta.abs() - std::f64::consts::PI).abs() < 1e-9, "{p:?}");
        assert!(odometry_at(&odom, 1.5).is_none());
        assert_eq!(odometry_at(&odom, 1.0).unwrap().theta, -3.1);
    }
}
