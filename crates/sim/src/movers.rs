//! Moving objects (docs/design.md §5): cars driving up and down a street and pedestrians walking on the
//! pavement. The SLAM wrongly maps them, as a real one does.
//!
//! Each mover goes back and forth along a polyline at constant speed (cars keep to the right,
//! so they change lanes when they turn round). For a scan, the movers near the sensor are frozen
//! into [`ActiveMover`]s moving in a straight line during the sweep, and every beam is tested
//! against them at its own time with an analytic ray–box or ray–circle test (a handful of
//! objects per scan: an index would cost more than it saves).

use crate::raycast::{Beam, Hit};
use crate::world::{ArcPolyline, Band, Material};

#[derive(Clone, Copy, Debug, PartialEq)]
pub enum MoverShape {
    Car { half_length_m: f64, half_width_m: f64, band: Band },
    Pedestrian { radius_m: f64 },
}

impl MoverShape {
    pub fn top_m(&self) -> f64 {
        match self {
            MoverShape::Car { band, .. } => band.top_m(),
            MoverShape::Pedestrian { .. } => 1.75,
        }
    }

    pub fn bounding_radius_m(&self) -> f64 {
        match *self {
            MoverShape::Car { half_length_m, half_width_m, .. } => half_length_m.hypot(half_width_m),
            MoverShape::Pedestrian { radius_m } => radius_m,
        }
    }
}

#[derive(Clone, Debug)]
pub struct Mover {
    pub path: ArcPolyline,
    /// Offset to the left of the path's forward direction when going forward (mirrored back).
    pub lateral_m: f64,
    pub speed_mps: f64,
    pub phase_m: f64,
    pub shape: MoverShape,
}

impl Mover {
    /// Centre and heading at time `t_s`.
    pub fn pose_at(&self, t_s: f64) -> ([f64; 2], f64) {
        let len = self.path.length_m().max(1e-6);
        let u = (self.phase_m + self.speed_mps * t_s).rem_euclid(2.0 * len);
        let (s, forward) = if u < len { (u, true) } else { (2.0 * len - u, false) };
        let (_, t) = self.path.at(s);
        let lateral = if forward { self.lateral_m } else { -self.lateral_m };
        let p = self.path.offset(s, lateral);
        let yaw = t[1].atan2(t[0]) + if forward { 0.0 } else { std::f64::consts::PI };
        (p, yaw)
    }
}

/// A mover frozen for one scan: straight-line motion from its pose at `t0_s`.
#[derive(Clone, Copy, Debug)]
pub struct ActiveMover {
    t0_s: f64,
    centre0: [f64; 2],
    velocity: [f64; 2],
    cos_yaw: f64,
    sin_yaw: f64,
    shape: MoverShape,
    radius_m: f64,
}

/// The movers that can be seen from `sensor_xy` during `[t0_s, t1_s]` within `range_m`.
/// Movers that overlap the ego vehicle (it would have hit them) are left out.
pub fn activate(movers: &[Mover], sensor_xy: [f64; 2], t0_s: f64, t1_s: f64, range_m: f64, out: &mut Vec<ActiveMover>) {
    out.clear();
    for m in movers {
        let (c0, yaw0) = m.pose_at(t0_s);
        let (c1, _) = m.pose_at(t1_s);
        let r = m.shape.bounding_radius_m();
        let dist = (c0[0] - sensor_xy[0]).hypot(c0[1] - sensor_xy[1]);
        if dist > range_m + r + 5.0 || dist < r + 2.5 {
            continue;
        }
        let dt = (t1_s - t0_s).max(1e-9);
        let (sin_yaw, cos_yaw) = yaw0.sin_cos();
        out.push(ActiveMover {
            t0_s,
            centre0: c0,
            velocity: [(c1[0] - c0[0]) / dt, (c1[1] - c0[1]) / dt],
            cos_yaw,
            sin_yaw,
            shape: m.shape,
            radius_m: r,
        });
    }
}

/// The nearest mover hit by `beam` at time `t_s`, closer than `limit_m`.
pub fn cast(active: &[ActiveMover], beam: &Beam, t_s: f64, limit_m: f64) -> Option<Hit> {
    let mut best: Option<Hit> = None;
    for a in active {
        let dt = t_s - a.t0_s;
        let c = [a.centre0[0] + a.velocity[0] * dt, a.centre0[1] + a.velocity[1] * dt];
        let rel = [c[0] - beam.origin[0], c[1] - beam.origin[1]];
        let along = rel[0] * beam.dir[0] + rel[1] * beam.dir[1];
        let across = rel[0] * beam.dir[1] - rel[1] * beam.dir[0];
        let limit = best.map_or(limit_m, |h| h.distance_m);
        if across.abs() > a.radius_m || along + a.radius_m < 0.0 || along - a.radius_m > limit {
            continue;
        }
        // The ray in the mover's frame.
        let o = [-rel[0], -rel[1]];
        let lo = [a.cos_yaw * o[0] + a.sin_yaw * o[1], -a.sin_yaw * o[0] + a.cos_yaw * o[1]];
        let ld =
            [a.cos_yaw * beam.dir[0] + a.sin_yaw * beam.dir[1], -a.sin_yaw * beam.dir[0] + a.cos_yaw * beam.dir[1]];
        let hit = match a.shape {
            MoverShape::Car { half_length_m, half_width_m, .. } => ray_box(lo, ld, half_length_m, half_width_m),
            MoverShape::Pedestrian { radius_m } => ray_circle(lo, ld, radius_m),
        };
        if let Some((d, cos_inc)) = hit {
            let z = beam.height_at(d);
            if d < limit && z >= 0.0 && z <= a.shape.top_m() {
                best = Some(Hit { distance_m: d, material: Material::Metal, cos_incidence: cos_inc });
            }
        }
    }
    best
}

/// Slab test of a ray (origin `o`, unit direction `d`) against the box `|x| ≤ hl, |y| ≤ hw`;
/// the entry distance and |cos| of incidence, for rays starting outside.
fn ray_box(o: [f64; 2], d: [f64; 2], hl: f64, hw: f64) -> Option<(f64, f64)> {
    let (mut t_in, mut t_out, mut axis) = (f64::NEG_INFINITY, f64::INFINITY, 0usize);
    for (k, half) in [(0usize, hl), (1usize, hw)] {
        if d[k].abs() < 1e-12 {
            if o[k].abs() > half {
                return None;
            }
            continue;
        }
        let t1 = (-half - o[k]) / d[k];
        let t2 = (half - o[k]) / d[k];
        let (a, b) = if t1 < t2 { (t1, t2) } else { (t2, t1) };
        if a > t_in {
            t_in = a;
            axis = k;
        }
        t_out = t_out.min(b);
    }
    (t_in <= t_out && t_in > 0.0).then(|| (t_in, d[axis].abs()))
}

fn ray_circle(o: [f64; 2], d: [f64; 2], r: f64) -> Option<(f64, f64)> {
    let b = o[0] * d[0] + o[1] * d[1];
    let c = o[0] * o[0] + o[1] * o[1] - r * r;
    let disc = b * b - c;
    if disc < 0.0 || c < 0.0 {
        return None;
    }
    let t = -b - disc.sqrt();
    (t > 0.0).then(|| {
        let p = [o[0] + t * d[0], o[1] + t * d[1]];
        (t, ((p[0] * d[0] + p[1] * d[1]) / r).abs())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ray_box_and_circle_known_hits() {
        let (d, c) = ray_box([-10.0, 0.0], [1.0, 0.0], 2.0, 1.0).unwrap();
        assert!((d - 8.0).abs() < 1e-12 && (c - 1.0).abs() < 1e-12);
        assert!(ray_box([-10.0, 1.5], [1.0, 0.0], 2.0, 1.0).is_none());
        let (d, _) = ray_circle([0.0, -5.0], [0.0, 1.0], 0.5).unwrap();
        assert!((d - 4.5).abs() < 1e-12);
    }

    #[test]
    fn a_walking_pedestrian_is_hit_where_it_is_at_the_beam_time() {
        let m = Mover {
            path: ArcPolyline::new(vec![[0.0, 10.0], [100.0, 10.0]]),
            lateral_m: 0.0,
            speed_mps: 1.5,
            phase_m: 0.0,
            shape: MoverShape::Pedestrian { radius_m: 0.3 },
        };
        let mut active = Vec::new();
        activate(&[m], [3.0, 0.0], 0.0, 0.1, 80.0, &mut active);
        assert_eq!(active.len(), 1);
        let beam =
            Beam { origin: [3.0, 0.0], dir: [0.0, 1.0], height_m: 1.73, tan_elevation: 0.0, max_distance_m: 80.0 };
        // At t = 0 the pedestrian is at x = 0: a beam along x = 3 misses; at t = 2 s it is at 3.
        assert!(cast(&active, &beam, 0.0, 80.0).is_none());
        let h = cast(&active, &beam, 2.0, 80.0).expect("pedestrian");
        assert!((h.distance_m - 9.7).abs() < 1e-9);
    }
}
