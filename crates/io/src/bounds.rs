//! The plausibility bounds every reader applies to the numbers it hands out (docs/design.md §8),
//! so that garbage that happens to parse (a negative range, a zero angle step, 1e300 m of
//! odometry, an all-zero rotation matrix) is an error naming the file and not a silent result.
//!
//! - coordinates (positions, mounting offsets): finite, |v| ≤ [`MAX_ABS_M`] (10 000 km);
//! - headings: finite, |θ| ≤ [`MAX_ABS_RAD`];
//! - timestamps: finite, |t| ≤ [`MAX_ABS_STAMP_S`] (about year 5000 as a Unix time);
//! - scan geometry: a non-zero angle step of at most a turn, `0 ≤ range_min < range_max`, both
//!   finite; ranges not negative (NaN and ±∞ are "no return", as in ROS REP 117);
//! - rotation matrices: orthonormal within [`ROTATION_TOL`] with determinant +1; quaternions of
//!   unit norm within the same tolerance.
//!
//! Each check returns the reason as a `String`; the reader adds the file and the line or byte.

/// Largest accepted |coordinate|, metres.
pub const MAX_ABS_M: f64 = 1e7;
/// Largest accepted |heading|, radians (unwrapped odometry headings may exceed 2π).
pub const MAX_ABS_RAD: f64 = 1e7;
/// Largest accepted |timestamp|, seconds.
pub const MAX_ABS_STAMP_S: f64 = 1e11;
/// Tolerance on `R Rᵀ = I` and on a quaternion's unit norm. KITTI's own ground truth is
/// orthonormal to 3e-7; 1e-3 leaves room for rounding and none for garbage.
pub const ROTATION_TOL: f64 = 1e-3;

/// `value` (named `name`) is finite and |value| ≤ `max`.
pub(crate) fn check_bounded(name: &str, value: f64, max: f64) -> Result<(), String> {
    if !value.is_finite() {
        return Err(format!("{name} {value} is not finite"));
    }
    if value.abs() > max {
        return Err(format!("{name} {value} is out of range (|{name}| ≤ {max:e})"));
    }
    Ok(())
}

pub(crate) fn check_stamp(stamp_s: f64) -> Result<(), String> {
    check_bounded("timestamp", stamp_s, MAX_ABS_STAMP_S)
}

/// A pose named `what` (`odometry`, `mounting`, ...) as raw x, y, θ, before it becomes a
/// `Pose2` (which wraps θ, hiding 1e300).
pub(crate) fn check_xy_theta(what: &str, x: f64, y: f64, theta: f64) -> Result<(), String> {
    check_bounded(&format!("{what} x"), x, MAX_ABS_M)?;
    check_bounded(&format!("{what} y"), y, MAX_ABS_M)?;
    check_bounded(&format!("{what} theta"), theta, MAX_ABS_RAD)
}

/// The geometry shared by the beams of a scan of `beams` beams.
pub(crate) fn check_scan_geometry(
    angle_min_rad: f64,
    angle_increment_rad: f64,
    beams: usize,
    range_min_m: f32,
    range_max_m: f32,
) -> Result<(), String> {
    use std::f64::consts::TAU;
    check_bounded("angle_min", angle_min_rad, 2.0 * TAU)?;
    if !angle_increment_rad.is_finite() || angle_increment_rad == 0.0 {
        return Err(format!("angle_increment {angle_increment_rad} must be finite and non-zero"));
    }
    // A full turn of n beams has a span of (n − 1)·step < 2π; allow rounding.
    let span = angle_increment_rad.abs() * beams.saturating_sub(1) as f64;
    if span > TAU * (1.0 + 1e-6) {
        return Err(format!(
            "{beams} beams of angle_increment {angle_increment_rad} rad span {span:.3} rad, more than a turn"
        ));
    }
    if !(range_min_m.is_finite() && range_min_m >= 0.0) {
        return Err(format!("range_min {range_min_m} must be finite and ≥ 0"));
    }
    if !(range_max_m.is_finite() && range_max_m > range_min_m) {
        return Err(format!("range_max {range_max_m} must be finite and above range_min {range_min_m}"));
    }
    Ok(())
}

/// The first negative (finite) range, as "range K (1-based) is -0.5".
pub(crate) fn check_ranges(ranges_m: &[f32]) -> Result<(), String> {
    match ranges_m.iter().position(|r| r.is_finite() && *r < 0.0) {
        Some(i) => Err(format!("range {} is {}: a range is never negative", i + 1, ranges_m[i])),
        None => Ok(()),
    }
}

/// A row-major 3×3 rotation matrix: orthonormal within [`ROTATION_TOL`], determinant +1.
pub(crate) fn check_rotation(r: &[[f64; 3]; 3]) -> Result<(), String> {
    for i in 0..3 {
        for k in 0..3 {
            let dot: f64 = (0..3).map(|j| r[i][j] * r[k][j]).sum();
            let want = if i == k { 1.0 } else { 0.0 };
            // The inputs are finite (the readers parse finite numbers), so dot is too.
            if (dot - want).abs() > ROTATION_TOL {
                return Err(format!(
                    "the 3×3 part is not a rotation: row {} · row {} = {dot}, expected {want} (tolerance {ROTATION_TOL})",
                    i + 1,
                    k + 1
                ));
            }
        }
    }
    let det = r[0][0] * (r[1][1] * r[2][2] - r[1][2] * r[2][1]) - r[0][1] * (r[1][0] * r[2][2] - r[1][2] * r[2][0])
        + r[0][2] * (r[1][0] * r[2][1] - r[1][1] * r[2][0]);
    if det <= 0.0 {
        return Err(format!("the 3×3 part is a reflection (determinant {det}), not a rotation"));
    }
    Ok(())
}

/// A quaternion `[qx, qy, qz, qw]` of unit norm within [`ROTATION_TOL`].
pub(crate) fn check_quaternion(q: [f64; 4]) -> Result<(), String> {
    let norm = q.iter().map(|v| v * v).sum::<f64>().sqrt();
    if (norm - 1.0).abs() > ROTATION_TOL || norm.is_nan() {
        return Err(format!("quaternion qx qy qz qw has norm {norm}, expected 1 (tolerance {ROTATION_TOL})"));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn garbage_geometry_is_refused_and_real_geometry_kept() {
        // mit-csail: 361 beams of 0.5° from −90°, 0.1 .. 80 m.
        let half_deg = 0.5f64.to_radians();
        assert!(check_scan_geometry(-std::f64::consts::FRAC_PI_2, half_deg, 361, 0.1, 80.0).is_ok());
        assert!(check_scan_geometry(0.0, 0.0, 361, 0.1, 80.0).unwrap_err().contains("angle_increment 0"));
        assert!(check_scan_geometry(0.0, half_deg, 361, 0.1, -1.0).unwrap_err().contains("range_max -1"));
        assert!(check_scan_geometry(0.0, half_deg, 361, 5.0, 1.0).unwrap_err().contains("above range_min 5"));
        assert!(check_scan_geometry(0.0, 0.1, 361, 0.1, 80.0).unwrap_err().contains("more than a turn"));
        assert_eq!(check_ranges(&[1.0, f32::NAN, -0.5]).unwrap_err(), "range 3 is -0.5: a range is never negative");
        assert!(check_ranges(&[f32::INFINITY, f32::NEG_INFINITY, f32::NAN, 0.0]).is_ok());
    }

    #[test]
    fn rotations_and_bounds() {
        let (s, c) = 0.3f64.sin_cos();
        assert!(check_rotation(&[[c, 0.0, -s], [0.0, 1.0, 0.0], [s, 0.0, c]]).is_ok());
        assert!(check_rotation(&[[0.0; 3]; 3]).unwrap_err().contains("not a rotation"));
        assert!(check_rotation(&[[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, -1.0]])
            .unwrap_err()
            .contains("reflection"));
        assert!(check_quaternion([0.0, 0.0, 0.0, 1.0]).is_ok());
        assert!(check_quaternion([0.0, 0.0, 0.0, 2.0]).unwrap_err().contains("norm 2"));
        assert!(check_xy_theta("odometry", 1e300, 0.0, 0.0).unwrap_err().contains("out of range"));
        assert!(check_stamp(f64::NAN).is_err());
        assert!(check_stamp(1.3e9).is_ok());
    }
}
