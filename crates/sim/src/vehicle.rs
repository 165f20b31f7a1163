//! The vehicle (docs/design.md §5): kinematic bicycle model steered by pure pursuit along the route,
//! the speed following the route's profile through a first-order lag with bounded
//! acceleration, stops with a dwell, and the body's pitch and roll as second-order suspension
//! responses to the longitudinal and lateral accelerations, plus the slope of the road ahead.
//!
//! Bicycle model (rear-axle reference, wheelbase L, steering δ):
//! `ẋ = v cos θ`, `ẏ = v sin θ`, `θ̇ = v tan δ / L`. Pure pursuit: `δ = atan(2 L sin α / L_d)`
//! with α the bearing of the route point `L_d` ahead. Suspension: `φ̈ = ω²(k a − φ) − 2ζω φ̇`.

use slamcorr_geom::Pose2;

use crate::rng::Rng;
use crate::route::{Route, DS_M};

#[derive(Clone, Debug)]
pub struct VehicleConfig {
    pub wheelbase_m: f64,
    pub dt_s: f64,
    pub max_steer_rad: f64,
    pub steer_rate_radps: f64,
    /// Speed tracking time constant, s.
    pub speed_lag_s: f64,
    pub max_accel_mps2: f64,
    pub max_brake_mps2: f64,
    /// Slowest rolling speed (approaching a stop), m/s.
    pub creep_mps: f64,
    /// Static pitch per m/s² of deceleration (nose down positive), rad.
    pub pitch_per_mps2: f64,
    /// Static roll per m/s² of lateral acceleration (right side down positive), rad.
    pub roll_per_mps2: f64,
    pub pitch_hz: f64,
    pub pitch_damping: f64,
    pub roll_hz: f64,
    pub roll_damping: f64,
    /// Amplitude of the road's slope changes (road ahead vs under the car), rad.
    pub terrain_pitch_rad: f64,
    /// Dwell at a stop, s (uniform in the range).
    pub dwell_s: (f64, f64),
}

impl Default for VehicleConfig {
    fn default() -> Self {
        Self {
            wheelbase_m: 2.71,
            dt_s: 0.005,
            max_steer_rad: 0.6,
            steer_rate_radps: 0.8,
            speed_lag_s: 0.4,
            max_accel_mps2: 2.0,
            max_brake_mps2: 3.5,
            creep_mps: 0.4,
            pitch_per_mps2: 0.30f64.to_radians(),
            roll_per_mps2: 0.45f64.to_radians(),
            pitch_hz: 1.4,
            pitch_damping: 0.4,
            roll_hz: 1.1,
            roll_damping: 0.5,
            terrain_pitch_rad: 0.25f64.to_radians(),
            dwell_s: (3.0, 15.0),
        }
    }
}

/// The vehicle at one instant (rear-axle frame).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct State {
    pub t_s: f64,
    pub pose: Pose2,
    pub v_mps: f64,
    pub yaw_rate_radps: f64,
    /// Longitudinal acceleration, m/s².
    pub accel_mps2: f64,
    /// Scan-plane pitch: body pitch plus the road's slope change, nose down positive, rad.
    pub pitch_rad: f64,
    /// Body roll, right side down positive, rad.
    pub roll_rad: f64,
    /// Distance travelled, metres.
    pub s_m: f64,
}

/// The drive: states every `dt_s` from t = 0.
#[derive(Clone, Debug)]
pub struct Drive {
    pub dt_s: f64,
    pub states: Vec<State>,
}

impl Drive {
    pub fn duration_s(&self) -> f64 {
        self.states.last().map_or(0.0, |s| s.t_s)
    }

    /// The state at `t_s`, linearly interpolated (heading along the shorter arc).
    #[inline]
    pub fn at(&self, t_s: f64) -> State {
        let u = (t_s / self.dt_s).clamp(0.0, (self.states.len() - 1) as f64);
        let i = (u as usize).min(self.states.len().saturating_sub(2));
        let f = u - i as f64;
        let (a, b) = (&self.states[i], &self.states[(i + 1).min(self.states.len() - 1)]);
        let lerp = |x: f64, y: f64| x + f * (y - x);
        let dth = slamcorr_geom::wrap_angle(b.pose.theta - a.pose.theta);
        State {
            t_s,
            pose: Pose2::new(lerp(a.pose.x, b.pose.x), lerp(a.pose.y, b.pose.y), a.pose.theta + f * dth),
            v_mps: lerp(a.v_mps, b.v_mps),
            yaw_rate_radps: lerp(a.yaw_rate_radps, b.yaw_rate_radps),
            accel_mps2: lerp(a.accel_mps2, b.accel_mps2),
            pitch_rad: lerp(a.pitch_rad, b.pitch_rad),
            roll_rad: lerp(a.roll_rad, b.roll_rad),
            s_m: lerp(a.s_m, b.s_m),
        }
    }
}

/// A stop on the route: arc length and dwell time.
#[derive(Clone, Copy, Debug)]
pub struct Stop {
    pub s_m: f64,
    pub dwell_s: f64,
}

/// Drives `route` following `profile` (target speed per route sample) until `length_m` has
/// been travelled, stopping at `stops` (sorted by arc length).
pub fn drive(
    route: &Route,
    profile: &[f64],
    stops: &[Stop],
    length_m: f64,
    cfg: &VehicleConfig,
    rng: &mut Rng,
) -> Drive {
    assert_eq!(profile.len(), route.len(), "one target speed per route sample");
    let dt = cfg.dt_s;
    let l = cfg.wheelbase_m;
    // Slope of the road ahead relative to the car: three modes over distance.
    let modes: Vec<(f64, f64, f64)> = [(180.0, 0.6), (70.0, 0.3), (30.0, 0.15)]
        .iter()
        .map(|&(wl, w)| (std::f64::consts::TAU / (wl * rng.range(0.8, 1.25)), rng.range(0.0, 6.3), w))
        .collect();
    let terrain = |s: f64| cfg.terrain_pitch_rad * modes.iter().map(|&(k, p, w)| w * (k * s + p).sin()).sum::<f64>();
    let target = |s: f64| {
        let u = (s / DS_M).clamp(0.0, (profile.len() - 1) as f64);
        let i = (u as usize).min(profile.len().saturating_sub(2));
        let f = u - i as f64;
        profile[i] + f * (profile[(i + 1).min(profile.len() - 1)] - profile[i])
    };
    let p0 = route.points[0];
    let mut pose = Pose2::new(p0[0], p0[1], route.heading_rad[0]);
    let (mut v, mut s, mut t, mut steer) = (target(0.0), 0.0, 0.0, 0.0);
    let (mut pitch, mut pitch_rate, mut roll, mut roll_rate) = (0.0, 0.0, 0.0, 0.0);
    let (wp, wr) = (std::f64::consts::TAU * cfg.pitch_hz, std::f64::consts::TAU * cfg.roll_hz);
    let mut next_stop = 0;
    let mut dwell_left = 0.0;
    let mut states = Vec::with_capacity((length_m / 5.0 / dt) as usize);
    let mut accel = 0.0;
    let mut yaw_rate = 0.0;
    loop {
        states.push(State {
            t_s: t,
            pose,
            v_mps: v,
            yaw_rate_radps: yaw_rate,
            accel_mps2: accel,
            pitch_rad: pitch + terrain(s),
            roll_rad: roll,
            s_m: s,
        });
        if s >= length_m || states.len() > 50_000_000 {
            break;
        }
        // Longitudinal.
        let v_old = v;
        if dwell_left > 0.0 {
            dwell_left -= dt;
            v = 0.0;
        } else if next_stop < stops.len() && s >= stops[next_stop].s_m - 0.05 {
            dwell_left = stops[next_stop].dwell_s;
            next_stop += 1;
            v = 0.0;
        } else {
            let mut want = target(s).max(cfg.creep_mps);
            if next_stop < stops.len() {
                // Brake to the stop line at the driver's profile, creeping over the last metres.
                let gap = (stops[next_stop].s_m - s).max(0.0);
                want = want.min((2.0 * 2.0 * gap).sqrt().max(cfg.creep_mps));
            }
            let a = ((want - v) / cfg.speed_lag_s).clamp(-cfg.max_brake_mps2, cfg.max_accel_mps2);
            v = (v + a * dt).max(0.0);
        }
        accel = (v - v_old) / dt;
        // Lateral: pure pursuit.
        let ld = (2.0 + 0.6 * v).clamp(3.0, 15.0);
        let goal = route.at(s + ld);
        let local = slamcorr_geom::Pose2::new(goal[0], goal[1], 0.0).relative_to(&pose);
        let alpha = local.y.atan2(local.x);
        let want_steer = (2.0 * l * alpha.sin() / ld).atan().clamp(-cfg.max_steer_rad, cfg.max_steer_rad);
        let max_step = cfg.steer_rate_radps * dt;
        steer += (want_steer - steer).clamp(-max_step, max_step);
        yaw_rate = v * steer.tan() / l;
        // Integrate the bicycle model (midpoint heading).
        let th_mid = pose.theta + 0.5 * yaw_rate * dt;
        pose = Pose2::new(pose.x + v * th_mid.cos() * dt, pose.y + v * th_mid.sin() * dt, pose.theta + yaw_rate * dt);
        s += v * dt;
        t += dt;
        // Suspension (semi-implicit Euler): nose down under braking, right side down in left turns.
        let pitch_acc = wp * wp * (-cfg.pitch_per_mps2 * accel - pitch) - 2.0 * cfg.pitch_damping * wp * pitch_rate;
        pitch_rate += pitch_acc * dt;
        pitch += pitch_rate * dt;
        let roll_acc = wr * wr * (cfg.roll_per_mps2 * v * yaw_rate - roll) - 2.0 * cfg.roll_damping * wr * roll_rate;
        roll_rate += roll_acc * dt;
        roll += roll_rate * dt;
    }
    Drive { dt_s: dt, states }
}

/// Time to drive `length_m` of the profile, stops included (for choosing a cruise speed).
pub fn estimated_duration_s(profile: &[f64], stops: &[Stop], length_m: f64, creep_mps: f64) -> f64 {
    let n = ((length_m / DS_M).ceil() as usize).min(profile.len().saturating_sub(1));
    let moving: f64 = (0..n).map(|i| DS_M / (0.5 * (profile[i] + profile[i + 1])).max(creep_mps)).sum();
    moving + stops.iter().filter(|s| s.s_m < length_m).map(|s| s.dwell_s).sum::<f64>()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::route::{speed_profile, DriverLimits};

    #[test]
    fn follows_a_straight_route_at_the_profile_speed_and_stops() {
        let route = Route::new(&[[0.0, 0.0], [400.0, 0.0]], 10.0);
        let profile = speed_profile(&route, 10.0, &[400], &DriverLimits::default(), &mut Rng::new(2));
        let stops = [Stop { s_m: 200.0, dwell_s: 5.0 }];
        let cfg = VehicleConfig::default();
        let d = drive(&route, &profile, &stops, 350.0, &cfg, &mut Rng::new(3));
        let last = d.states.last().unwrap();
        assert!(last.s_m >= 350.0 && last.s_m < 350.1);
        assert!(d.states.iter().all(|s| s.pose.y.abs() < 1e-6 && s.pose.theta.abs() < 1e-6));
        // Stands still for the dwell at 200 m.
        let still = d.states.iter().filter(|s| s.v_mps == 0.0).count() as f64 * cfg.dt_s;
        assert!((still - 5.0).abs() < 0.05, "{still}");
        let stop_x = d.states.iter().find(|s| s.v_mps == 0.0).unwrap().pose.x;
        assert!((stop_x - 200.0).abs() < 0.2, "{stop_x}");
        // Braking into the stop pitches the nose down (positive), accelerating away lifts it.
        let max_pitch = d.states.iter().map(|s| s.pitch_rad).fold(f64::MIN, f64::max);
        assert!(max_pitch > 0.2f64.to_radians(), "{}", max_pitch.to_degrees());
        let est = estimated_duration_s(&profile, &stops, 350.0, cfg.creep_mps);
        assert!((d.duration_s() - est).abs() / est < 0.1, "{} vs {est}", d.duration_s());
    }

    #[test]
    fn a_left_turn_rolls_right_side_down_and_tracks_the_arc() {
        let route = Route::new(&[[0.0, 0.0], [100.0, 0.0], [100.0, 100.0]], 15.0);
        let profile = vec![8.0; route.len()];
        let cfg = VehicleConfig { terrain_pitch_rad: 0.0, ..VehicleConfig::default() };
        let d = drive(&route, &profile, &[], 180.0, &cfg, &mut Rng::new(3));
        let last = d.states.last().unwrap();
        assert!((last.pose.theta - std::f64::consts::FRAC_PI_2).abs() < 0.05, "{}", last.pose.theta);
        assert!((last.pose.x - 100.0).abs() < 0.5, "{:?}", last.pose);
        let max_roll = d.states.iter().map(|s| s.roll_rad).fold(f64::MIN, f64::max);
        // a_lat = v²/R = 64/15 = 4.3 m/s² → ~1.9° static roll.
        assert!(max_roll > 1.0f64.to_radians(), "{}", max_roll.to_degrees());
    }
}
