//! A fixed, built-in synthetic scene for the SLAM's tests and `slamcorr bench slam`: walls as
//! line segments, bucketed along x, and an exact ray caster. Not the simulator (`crates/sim`):
//! no noise model, no vehicle; just enough geometry to exercise the SLAM deterministically.

use slamcorr_geom::{Pose2, Scan};

const BUCKET_M: f64 = 8.0;

#[derive(Clone, Debug)]
pub struct Scene {
    segments: Vec<[f64; 4]>,
    /// Segment indices per 8 m slice of x, starting at `x0`.
    buckets: Vec<Vec<u32>>,
    x0: f64,
}

impl Scene {
    pub fn from_segments(segments: Vec<[f64; 4]>) -> Scene {
        let x0 = segments.iter().map(|s| s[0].min(s[2])).fold(f64::INFINITY, f64::min);
        let x1 = segments.iter().map(|s| s[0].max(s[2])).fold(f64::NEG_INFINITY, f64::max);
        let x0 = if x0.is_finite() { x0 } else { 0.0 };
        let n = (((x1 - x0) / BUCKET_M).floor().max(0.0) as usize) + 1;
        let mut buckets = vec![Vec::new(); n];
        for (k, s) in segments.iter().enumerate() {
            let a = ((s[0].min(s[2]) - x0) / BUCKET_M) as usize;
            let b = ((s[0].max(s[2]) - x0) / BUCKET_M) as usize;
            for bucket in &mut buckets[a..=b.min(n - 1)] {
                bucket.push(k as u32);
            }
        }
        Scene { segments, buckets, x0 }
    }

    /// A 24 m × 16 m hall with recesses, pillars and a few boxes: structure in every direction.
    pub fn hall() -> Scene {
        let mut s = Vec::new();
        let mut poly = |pts: &[(f64, f64)]| {
            for w in pts.windows(2) {
                s.push([w[0].0, w[0].1, w[1].0, w[1].1]);
            }
        };
        poly(&[
            (-12.0, -8.0),
            (-2.0, -8.0),
            (-2.0, -9.0),
            (1.0, -9.0),
            (1.0, -8.0),
            (12.0, -8.0),
            (12.0, 3.0),
            (13.5, 3.0),
            (13.5, 5.0),
            (12.0, 5.0),
            (12.0, 8.0),
            (-5.0, 8.0),
            (-5.0, 9.5),
            (-8.0, 9.5),
            (-8.0, 8.0),
            (-12.0, 8.0),
            (-12.0, -8.0),
        ]);
        for &(cx, cy, h) in &[(-6.0, -3.0, 0.3), (5.0, 2.5, 0.25), (7.5, -4.0, 0.6), (-3.0, 4.0, 0.4), (2.0, -5.5, 0.2)]
        {
            poly(&[(cx - h, cy - h), (cx + h, cy - h), (cx + h, cy + h), (cx - h, cy + h), (cx - h, cy - h)]);
        }
        poly(&[(-10.0, 1.0), (-7.5, 2.2)]);
        Scene::from_segments(s)
    }

    /// A straight street `length_m` long along +x, 12 m wide, with facades whose depth and gaps
    /// follow a fixed pseudo-random sequence: for long runs (memory figures).
    pub fn street(length_m: f64) -> Scene {
        let mut s = Vec::new();
        let mut state = 0x9E37_79B9_7F4A_7C15u64;
        let mut next = || {
            // splitmix64
            state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = state;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
        };
        for side in [-1.0, 1.0] {
            let mut x = -20.0;
            while x < length_m + 20.0 {
                let len = 3.0 + 9.0 * next();
                let depth = 6.0 + 2.0 * next();
                s.push([x, side * depth, x + len, side * depth]);
                let next_depth = 6.0 + 2.0 * next();
                s.push([x + len, side * depth, x + len, side * next_depth]);
                x += len;
                if next() < 0.3 {
                    s.push([x - 0.4, side * 5.0, x, side * 5.0]); // a post near the kerb
                }
            }
        }
        Scene::from_segments(s)
    }

    /// Range along a ray from `(x, y)` with direction `(dx, dy)` (unit), up to `max_m`.
    pub fn cast(&self, x: f64, y: f64, dx: f64, dy: f64, max_m: f64) -> f64 {
        let mut best = max_m;
        let (xa, xb) = (x.min(x + dx * max_m), x.max(x + dx * max_m));
        let a = ((xa - self.x0) / BUCKET_M).floor().max(0.0) as usize;
        let b = ((xb - self.x0) / BUCKET_M).floor().max(0.0) as usize;
        for bucket in self.buckets.iter().take(b + 1).skip(a) {
            for &k in bucket {
                let [x1, y1, x2, y2] = self.segments[k as usize];
                let (ex, ey) = (x2 - x1, y2 - y1);
                let den = dx * ey - dy * ex;
                if den.abs() < 1e-12 {
                    continue;
                }
                let (wx, wy) = (x1 - x, y1 - y);
                let t = (wx * ey - wy * ex) / den;
                let u = (wx * dy - wy * dx) / den;
                if t > 1e-9 && t < best && (0.0..=1.0).contains(&u) {
                    best = t;
                }
            }
        }
        best
    }

    /// A noiseless scan of `beams` beams over `fov_rad` centred ahead, taken at `world_from_robot`;
    /// no return within `range_max_m` reads exactly `range_max_m`.
    pub fn scan(&self, world_from_robot: &Pose2, stamp_s: f64, beams: usize, fov_rad: f64, range_max_m: f32) -> Scan {
        let inc = fov_rad / beams as f64;
        let angle_min = -fov_rad / 2.0 + inc / 2.0;
        let ranges_m = (0..beams)
            .map(|i| {
                let a = world_from_robot.theta + angle_min + i as f64 * inc;
                self.cast(world_from_robot.x, world_from_robot.y, a.cos(), a.sin(), f64::from(range_max_m)) as f32
            })
            .collect();
        Scan {
            stamp_s,
            angle_min_rad: angle_min,
            angle_increment_rad: inc,
            range_min_m: 0.05,
            range_max_m,
            ranges_m,
            time_offsets_s: None,
            robot_from_sensor: Pose2::identity(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rays_hit_the_nearest_wall() {
        let hall = Scene::hall();
        assert!((hall.cast(0.0, 0.0, 1.0, 0.0, 50.0) - 12.0).abs() < 1e-9);
        assert!((hall.cast(0.0, 0.0, 0.0, 1.0, 50.0) - 8.0).abs() < 1e-9);
        assert!((hall.cast(0.0, 0.0, 0.0, -1.0, 50.0) - 9.0).abs() < 1e-9, "recess at x in (-2, 1)");
        assert_eq!(hall.cast(0.0, 0.0, 1.0, 0.0, 5.0), 5.0);
        let street = Scene::street(100.0);
        let r = street.cast(50.0, 0.0, 0.0, 1.0, 30.0);
        assert!((5.0..=8.0).contains(&r), "{r}");
    }
}
