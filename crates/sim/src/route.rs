//! The route the vehicle drives (docs/design.md §5): the lane centreline with its corners rounded to
//! circular arcs, resampled every 0.5 m with heading and curvature, and the speed profile a
//! driver keeps along it: a cruise speed that drifts with traffic, the curve limit
//! `v ≤ √(a_lat / |κ|)`, stops at intersections, and forward/backward passes that bound
//! acceleration and braking (`v_i² ≤ v_{i−1}² + 2 a Δs`).

use slamcorr_geom::wrap_angle;

use crate::rng::Rng;

/// Spacing of the route's samples, metres.
pub const DS_M: f64 = 0.5;

#[derive(Clone, Debug)]
pub struct Route {
    pub points: Vec<[f64; 2]>,
    pub heading_rad: Vec<f64>,
    /// Signed curvature (positive: left turn), 1/m, smoothed over ±2 m.
    pub curvature: Vec<f64>,
}

impl Route {
    /// Rounds the corners of `raw` with arcs of `corner_radius_m` (smaller where the straight
    /// parts are too short) and resamples it every [`DS_M`].
    pub fn new(raw: &[[f64; 2]], corner_radius_m: f64) -> Route {
        assert!(raw.len() >= 2, "a route needs two points");
        let rounded = fillet(raw, corner_radius_m);
        Route::from_samples(resample(&rounded, DS_M))
    }

    /// The same route with a driver's lane-keeping wander: a lateral offset made of two slow
    /// sine modes (wavelengths 60–150 m, total amplitude `amplitude_m`), faded in over the
    /// first 20 m. It gives the yaw-rate ripple (~0.5°/s at 11 m/s for 0.2 m) of real driving.
    pub fn with_wander(&self, amplitude_m: f64, rng: &mut Rng) -> Route {
        let modes: Vec<(f64, f64, f64)> = [0.6, 0.4]
            .iter()
            .map(|&w| (std::f64::consts::TAU / rng.range(60.0, 150.0), rng.range(0.0, 6.3), w * amplitude_m))
            .collect();
        let points = self
            .points
            .iter()
            .enumerate()
            .map(|(i, p)| {
                let s = i as f64 * DS_M;
                let fade = (s / 20.0).min(1.0);
                let off = fade * modes.iter().map(|&(k, ph, a)| a * (k * s + ph).sin()).sum::<f64>();
                let (sn, cs) = self.heading_rad[i].sin_cos();
                [p[0] - sn * off, p[1] + cs * off]
            })
            .collect();
        Route::from_samples(points)
    }

    fn from_samples(points: Vec<[f64; 2]>) -> Route {
        let n = points.len();
        let heading_rad: Vec<f64> = (0..n)
            .map(|i| {
                let (a, b) = (points[i.saturating_sub(1)], points[(i + 1).min(n - 1)]);
                (b[1] - a[1]).atan2(b[0] - a[0])
            })
            .collect();
        let raw_k: Vec<f64> = (0..n)
            .map(|i| {
                let (a, b) = (i.saturating_sub(1), (i + 1).min(n - 1));
                if b > a {
                    wrap_angle(heading_rad[b] - heading_rad[a]) / ((b - a) as f64 * DS_M)
                } else {
                    0.0
                }
            })
            .collect();
        let w = 4;
        let curvature = (0..n)
            .map(|i| {
                let (a, b) = (i.saturating_sub(w), (i + w).min(n - 1));
                raw_k[a..=b].iter().sum::<f64>() / (b - a + 1) as f64
            })
            .collect();
        Route { points, heading_rad, curvature }
    }

    pub fn len(&self) -> usize {
        self.points.len()
    }

    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    pub fn length_m(&self) -> f64 {
        (self.points.len() - 1) as f64 * DS_M
    }

    /// The point at arc length `s`, interpolated, clamped to the route.
    pub fn at(&self, s: f64) -> [f64; 2] {
        let u = (s / DS_M).clamp(0.0, (self.points.len() - 1) as f64);
        let i = (u.floor() as usize).min(self.points.len().saturating_sub(2));
        let f = u - i as f64;
        let (a, b) = (self.points[i], self.points[(i + 1).min(self.points.len() - 1)]);
        [a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1])]
    }
}

/// Acceleration limits of the driver, m/s².
#[derive(Clone, Copy, Debug)]
pub struct DriverLimits {
    pub accel_mps2: f64,
    pub brake_mps2: f64,
    pub lateral_mps2: f64,
}

impl Default for DriverLimits {
    fn default() -> Self {
        Self { accel_mps2: 1.3, brake_mps2: 2.2, lateral_mps2: 2.2 }
    }
}

/// Target speed at each route sample; zero at the sample indices in `stops`.
pub fn speed_profile(
    route: &Route,
    cruise_mps: f64,
    stops: &[usize],
    limits: &DriverLimits,
    rng: &mut Rng,
) -> Vec<f64> {
    let n = route.len();
    let (p1, p2) = (rng.range(0.0, 6.3), rng.range(0.0, 6.3));
    let (l1, l2) = (rng.range(250.0, 400.0), rng.range(100.0, 160.0));
    let mut v: Vec<f64> = (0..n)
        .map(|i| {
            let s = i as f64 * DS_M;
            let traffic = 1.0
                + 0.12 * (std::f64::consts::TAU * s / l1 + p1).sin()
                + 0.08 * (std::f64::consts::TAU * s / l2 + p2).sin();
            let curve = (limits.lateral_mps2 / route.curvature[i].abs().max(1e-6)).sqrt();
            (cruise_mps * traffic).min(curve)
        })
        .collect();
    for &i in stops {
        if i < n {
            v[i] = 0.0;
        }
    }
    for i in 1..n {
        v[i] = v[i].min((v[i - 1] * v[i - 1] + 2.0 * limits.accel_mps2 * DS_M).sqrt());
    }
    for i in (0..n - 1).rev() {
        v[i] = v[i].min((v[i + 1] * v[i + 1] + 2.0 * limits.brake_mps2 * DS_M).sqrt());
    }
    v
}

fn fillet(raw: &[[f64; 2]], radius_m: f64) -> Vec<[f64; 2]> {
    let mut out = vec![raw[0]];
    for i in 1..raw.len() - 1 {
        let (a, p, b) = (raw[i - 1], raw[i], raw[i + 1]);
        let (li, lo) = ((p[0] - a[0]).hypot(p[1] - a[1]), (b[0] - p[0]).hypot(b[1] - p[1]));
        if li < 1e-9 || lo < 1e-9 {
            continue;
        }
        let ui = [(p[0] - a[0]) / li, (p[1] - a[1]) / li];
        let uo = [(b[0] - p[0]) / lo, (b[1] - p[1]) / lo];
        let turn = wrap_angle(uo[1].atan2(uo[0]) - ui[1].atan2(ui[0]));
        if turn.abs() < 1e-3 || turn.abs() > 3.0 {
            out.push(p);
            continue;
        }
        let tan_half = (turn.abs() / 2.0).tan();
        let t = (radius_m * tan_half).min(0.45 * li.min(lo));
        let r = t / tan_half;
        let start = [p[0] - t * ui[0], p[1] - t * ui[1]];
        let sign = turn.signum();
        let centre = [start[0] - sign * ui[1] * r, start[1] + sign * ui[0] * r];
        let a0 = (start[1] - centre[1]).atan2(start[0] - centre[0]);
        let steps = ((turn.abs() / 0.05).ceil() as usize).max(1);
        for k in 0..=steps {
            let ang = a0 + turn * k as f64 / steps as f64;
            out.push([centre[0] + r * ang.cos(), centre[1] + r * ang.sin()]);
        }
    }
    out.push(raw[raw.len() - 1]);
    out
}

fn resample(p: &[[f64; 2]], ds: f64) -> Vec<[f64; 2]> {
    let mut out = vec![p[0]];
    let mut carry = 0.0; // distance already walked since the last output sample
    for w in p.windows(2) {
        let (a, b) = (w[0], w[1]);
        let len = (b[0] - a[0]).hypot(b[1] - a[1]);
        let mut s = ds - carry;
        while s <= len {
            let u = s / len;
            out.push([a[0] + u * (b[0] - a[0]), a[1] + u * (b[1] - a[1])]);
            s += ds;
        }
        carry = len - (s - ds);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_right_angle_becomes_an_arc_of_the_radius() {
        let r = Route::new(&[[0.0, 0.0], [100.0, 0.0], [100.0, 100.0]], 10.0);
        // Curvature 1/10 in the middle of the arc (left turn), ~0 on the straights.
        let mid = r.points.iter().position(|p| p[0] > 95.0 && p[1] > 2.0).unwrap();
        assert!((r.curvature[mid] - 0.1).abs() < 0.01, "{}", r.curvature[mid]);
        assert!(r.curvature[20].abs() < 1e-9);
        // Length: two straights of 90 m plus a quarter circle of radius 10.
        let want = 180.0 + std::f64::consts::FRAC_PI_2 * 10.0;
        assert!((r.length_m() - want).abs() < 1.0, "{} vs {want}", r.length_m());
    }

    #[test]
    #[allow(clippy::needless_range_loop)] // indices mirror the speed profile's and the curvature's
    fn profile_respects_curves_stops_and_accelerations() {
        let r = Route::new(&[[0.0, 0.0], [100.0, 0.0], [100.0, 100.0]], 10.0);
        let lim = DriverLimits::default();
        let v = speed_profile(&r, 12.0, &[50], &lim, &mut Rng::new(1));
        assert_eq!(v[50], 0.0);
        for i in 0..r.len() {
            assert!(v[i] <= (lim.lateral_mps2 / r.curvature[i].abs().max(1e-6)).sqrt() + 1e-9);
        }
        for i in 1..r.len() {
            let a = (v[i] * v[i] - v[i - 1] * v[i - 1]) / (2.0 * DS_M);
            assert!(a <= lim.accel_mps2 + 1e-9 && a >= -lim.brake_mps2 - 1e-9, "a = {a} at {i}");
        }
    }
}
