//! Motion models for the prediction around which the candidates are laid (DESIGN §4.1), and
//! odometry interpolation at scan stamps.

use slamcorr_geom::{Odometry, Pose2};

use crate::config::MotionModel;

/// What the predictor remembers between scans.
#[derive(Clone, Debug, Default)]
pub struct MotionState {
    /// `(stamp, world_from_robot)` of the last two estimates, newest last.
    last: Option<(f64, Pose2)>,
    prev: Option<(f64, Pose2)>,
    last_odom: Option<Pose2>,
    /// Scans predicted by constant velocity although the model is odometry (no odometry given).
    pub odometry_fallbacks: u64,
}

impl MotionState {
    /// The predicted pose at `stamp_s` (`None` before the first estimate).
    pub fn predict(&mut self, model: MotionModel, stamp_s: f64, odom_from_robot: Option<&Pose2>) -> Option<Pose2> {
        let (t1, x1) = self.last?;
        if model == MotionModel::Odometry {
            if let (Some(o_now), Some(o_last)) = (odom_from_robot, self.last_odom.as_ref()) {
                // x̂_t = x_{t−1} ⊕ (o_t ⊖ o_{t−1})
                return Some(x1.compose(&o_now.relative_to(o_last)));
            }
            self.odometry_fallbacks += 1;
        }
        let Some((t0, x0)) = self.prev else { return Some(x1) };
        let delta = x1.relative_to(&x0);
        let (dt_prev, dt_now) = (t1 - t0, stamp_s - t1);
        // Constant velocity: scale the last displacement by the time ratio, when both are sane.
        let ratio = if dt_prev > 1e-6 && dt_now >= 0.0 { (dt_now / dt_prev).min(3.0) } else { 1.0 };
        Some(x1.compose(&Pose2::new(delta.x * ratio, delta.y * ratio, delta.theta * ratio)))
    }

    /// Records the estimate (and the odometry) of the scan just processed.
    pub fn update(&mut self, stamp_s: f64, world_from_robot: Pose2, odom_from_robot: Option<&Pose2>) {
        self.prev = self.last;
        self.last = Some((stamp_s, world_from_robot));
        self.last_odom = odom_from_robot.copied().or(self.last_odom);
        if odom_from_robot.is_none() {
            // Without odometry for this scan the next odometry delta would span two scans.
            self.last_odom = None;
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
    let (pa, pb) = (a.odom_from_robot, b.odom_from_robot);
    let dth = slamcorr_geom::wrap_angle(pb.theta - pa.theta);
    Some(Pose2::new(pa.x + f * (pb.x - pa.x), pa.y + f * (pb.y - pa.y), slamcorr_geom::wrap_angle(pa.theta + f * dth)))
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
        assert!((p.x - 1.0).abs() < 1e-12 && (p.y - 1.5).abs() < 1e-12);
        assert!((p.theta - (std::f64::consts::FRAC_PI_2 + 0.1)).abs() < 1e-12);
    }

    #[test]
    fn constant_velocity_scales_with_time() {
        let mut m = MotionState::default();
        m.update(0.0, Pose2::new(0.0, 0.0, 0.0), None);
        m.update(0.1, Pose2::new(0.2, 0.0, 0.0), None);
        let p = m.predict(MotionModel::ConstantVelocity, 0.3, None).unwrap();
        assert!((p.x - 0.6).abs() < 1e-12, "{p:?}");
        // Odometry model without odometry falls back and counts it.
        let _ = m.predict(MotionModel::Odometry, 0.3, None);
        assert_eq!(m.odometry_fallbacks, 1);
    }

    #[test]
    fn odometry_is_interpolated_across_the_angle_wrap() {
        let o = |t, th| Odometry { stamp_s: t, odom_from_robot: Pose2::new(t, 0.0, th), linear_mps: None, angular_radps: None };
        let odom = [o(0.0, 3.1), o(1.0, -3.1)];
        let p = odometry_at(&odom, 0.5).unwrap();
        assert!((p.x - 0.5).abs() < 1e-12 && (p.theta.abs() - std::f64::consts::PI).abs() < 1e-9, "{p:?}");
        assert!(odometry_at(&odom, 1.5).is_none());
        assert_eq!(odometry_at(&odom, 1.0).unwrap().theta, -3.1);
    }
}
