//! Sensor data types shared by the readers (`io`), the simulator (`sim`) and the SLAM (`slam`):
//! a planar range scan, an odometry sample and a ground-truth relation. Plain data, no I/O.

use crate::Pose2;

/// One planar range scan (the `sensor_msgs/LaserScan` model).
///
/// Beam `i` points at `angle_min_rad + i · angle_increment_rad` in the sensor frame (x forward,
/// y left, counter-clockwise positive). A beam is valid when its range is finite and within
/// `[range_min_m, range_max_m)`; a range at or beyond `range_max_m` is a max-range reading (no
/// return), which a SLAM may use to clear space but never as a hit.
#[derive(Clone, Debug, PartialEq)]
pub struct Scan {
    /// Time of the first beam (or of the scan, when `time_offsets_s` is `None`), seconds.
    pub stamp_s: f64,
    pub angle_min_rad: f64,
    pub angle_increment_rad: f64,
    pub range_min_m: f32,
    pub range_max_m: f32,
    pub ranges_m: Vec<f32>,
    /// Per-beam time after `stamp_s` (motion distortion of a spinning sensor), seconds.
    pub time_offsets_s: Option<Vec<f32>>,
    /// Mounting of the sensor on the robot (identity when the log gives none).
    pub robot_from_sensor: Pose2,
}

impl Scan {
    pub fn beam_count(&self) -> usize {
        self.ranges_m.len()
    }

    /// Bearing of beam `i` in the sensor frame, radians.
    #[inline]
    pub fn angle_rad(&self, i: usize) -> f64 {
        self.angle_min_rad + i as f64 * self.angle_increment_rad
    }

    /// Whether beam `i` is a real return (finite, within `[range_min, range_max)`).
    #[inline]
    pub fn is_hit(&self, i: usize) -> bool {
        let r = self.ranges_m[i];
        r.is_finite() && r >= self.range_min_m && r < self.range_max_m
    }

    /// The endpoints of the valid beams, in the robot frame, metres.
    pub fn hits_in_robot(&self) -> impl Iterator<Item = [f64; 2]> + '_ {
        (0..self.beam_count()).filter(|&i| self.is_hit(i)).map(move |i| {
            let (s, c) = self.angle_rad(i).sin_cos();
            let r = self.ranges_m[i] as f64;
            self.robot_from_sensor.transform_point([r * c, r * s])
        })
    }
}

/// One odometry reading: the robot pose in the odometry frame, with velocities when the source
/// gives them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Odometry {
    pub stamp_s: f64,
    pub odom_from_robot: Pose2,
    /// Forward speed, m/s (`None` when the source has none).
    pub linear_mps: Option<f64>,
    /// Yaw rate, rad/s (`None` when the source has none).
    pub angular_radps: Option<f64>,
}

/// A ground-truth relation of the Freiburg benchmark (Kümmerle et al. 2009): the pose of the
/// robot at `t2_s` seen from its pose at `t1_s`, `delta = x(t2) ⊖ x(t1)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Relation {
    pub t1_s: f64,
    pub t2_s: f64,
    pub delta: Pose2,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hits_skip_invalid_beams_and_apply_the_mounting() {
        let scan = Scan {
            stamp_s: 0.0,
            angle_min_rad: -std::f64::consts::FRAC_PI_2,
            angle_increment_rad: std::f64::consts::FRAC_PI_2,
            range_min_m: 0.1,
            range_max_m: 10.0,
            ranges_m: vec![1.0, f32::NAN, 10.0, 0.05],
            time_offsets_s: None,
            robot_from_sensor: Pose2::new(0.5, 0.0, 0.0),
        };
        let hits: Vec<_> = scan.hits_in_robot().collect();
        assert_eq!(hits.len(), 1);
        assert!((hits[0][0] - 0.5).abs() < 1e-12 && (hits[0][1] + 1.0).abs() < 1e-12);
        assert!(!scan.is_hit(2), "max range is not a hit");
    }
}
