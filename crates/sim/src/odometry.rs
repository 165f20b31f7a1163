//! Wheel/gyro odometry with realistic errors (docs/design.md §5): the rear-wheel encoders measure the
//! distance travelled with a per-track scale error (tyre radius, load) and tick quantisation;
//! a MEMS gyro measures the yaw rate with a scale error, a turn-on bias that random-walks, and
//! white noise. Dead reckoning integrates both at the vehicle's step; one sample per scan.

use slamcorr_geom::{Odometry, Pose2};

use crate::rng::Rng;
use crate::vehicle::Drive;

#[derive(Clone, Debug)]
pub struct OdometryConfig {
    /// Standard deviation of the wheel scale error (0.005 = 0.5 %).
    pub wheel_scale_sigma: f64,
    /// Encoder resolution, metres per tick.
    pub tick_m: f64,
    pub gyro_scale_sigma: f64,
    /// Standard deviation of the turn-on gyro bias, rad/s.
    pub gyro_bias_sigma_radps: f64,
    /// Bias random walk, rad/s per √s.
    pub gyro_bias_walk: f64,
    /// Gyro white-noise density, rad/s per √Hz.
    pub gyro_noise_density: f64,
}

impl Default for OdometryConfig {
    fn default() -> Self {
        Self {
            // Automotive wheel-speed sensors and MEMS yaw-rate sensor (ESP class), after the
            // usual standstill bias calibration.
            wheel_scale_sigma: 0.005,
            tick_m: 0.02,
            gyro_scale_sigma: 0.005,
            gyro_bias_sigma_radps: 0.05f64.to_radians(),
            gyro_bias_walk: 0.004f64.to_radians(),
            gyro_noise_density: 0.015f64.to_radians(),
        }
    }
}

/// Dead-reckoned odometry sampled at `stamps_s`, starting at the identity.
pub fn odometry(drive: &Drive, stamps_s: &[f64], cfg: &OdometryConfig, rng: &mut Rng) -> Vec<Odometry> {
    let dt = drive.dt_s;
    let wheel_scale = 1.0 + cfg.wheel_scale_sigma * rng.normal();
    let gyro_scale = 1.0 + cfg.gyro_scale_sigma * rng.normal();
    let mut bias = cfg.gyro_bias_sigma_radps * rng.normal();
    let (mut pose, mut wheel_m, mut ticks) = (Pose2::identity(), 0.0f64, 0i64);
    let mut out = Vec::with_capacity(stamps_s.len());
    let mut next = 0;
    let (mut last_v, mut last_w) = (0.0, 0.0);
    // The odometry of every stamp up to `until`: the integrated pose and the last rates.
    let emit = |out: &mut Vec<Odometry>, next: &mut usize, until: f64, pose: Pose2, v: f64, w: f64| {
        while *next < stamps_s.len() && stamps_s[*next] <= until {
            out.push(Odometry {
                stamp_s: stamps_s[*next],
                odom_from_robot: pose,
                linear_mps: Some(v),
                angular_radps: Some(w),
            });
            *next += 1;
        }
    };
    for (i, st) in drive.states.iter().enumerate() {
        emit(&mut out, &mut next, st.t_s + 0.5 * dt, pose, last_v, last_w);
        if i + 1 == drive.states.len() {
            break;
        }
        // Measurements over [t_i, t_i+1].
        let nxt = &drive.states[i + 1];
        wheel_m += (nxt.s_m - st.s_m) * wheel_scale;
        let new_ticks = (wheel_m / cfg.tick_m).floor() as i64;
        let dist = (new_ticks - ticks) as f64 * cfg.tick_m;
        ticks = new_ticks;
        bias += cfg.gyro_bias_walk * dt.sqrt() * rng.normal();
        let true_w = slamcorr_geom::wrap_angle(nxt.pose.theta - st.pose.theta) / dt;
        let w = true_w * gyro_scale + bias + cfg.gyro_noise_density / dt.sqrt() * rng.normal();
        let dth = w * dt;
        pose = pose.compose(&Pose2::new(dist * (0.5 * dth).cos(), dist * (0.5 * dth).sin(), dth));
        last_v = dist / dt;
        last_w = w;
    }
    // The stamps after the drive's last state.
    emit(&mut out, &mut next, f64::INFINITY, pose, last_v, last_w);
    out
}
