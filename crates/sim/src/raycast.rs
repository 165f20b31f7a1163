//! Ray casting against the static world (docs/design.md §5, §11: `parry2d`, a BVH over segments).
//!
//! The scan plane of a tilted sensor is not horizontal: a beam leaving at height `h` with
//! elevation `e` is at `z(d) = h + d·tan e` after a horizontal distance `d`. An obstacle of
//! [`Band`] top `T` is hit only where `0 ≤ z(d) ≤ T`, and the ground where `z(d) = 0`. Each band
//! has its own BVH (one `parry2d::shape::Polyline` of disconnected segments), and the beam is cast
//! in each band only over the interval of `d` where it is low enough to hit it, so one BVH query
//! per band gives the exact first hit; most beams need only the `Tall` band.
//!
//! Obstacles are walls without roofs: a beam that sinks into a low band above an obstacle's
//! footprint meets its far wall from inside (at most a car length late). That needs a steep tilt
//! a few metres from a car, so it is rare, and documented rather than modelled.

use parry2d::math::Vector;
use parry2d::query::{Ray, RayCast};
use parry2d::shape::{CompositeShapeRef, Polyline};

use crate::world::{Band, Material, Segment};

/// One beam in the horizontal projection: origin and unit direction in the world, metres.
#[derive(Clone, Copy, Debug)]
pub struct Beam {
    pub origin: [f64; 2],
    pub dir: [f64; 2],
    /// Height of the sensor over the ground, metres.
    pub height_m: f64,
    /// Tangent of the beam's elevation (negative: pointing down).
    pub tan_elevation: f64,
    /// Longest horizontal distance considered, metres.
    pub max_distance_m: f64,
}

impl Beam {
    /// Height of the beam over the ground after `distance_m`.
    #[inline]
    pub fn height_at(&self, distance_m: f64) -> f64 {
        self.height_m + distance_m * self.tan_elevation
    }

    /// The horizontal distances at which the beam is within `[0, top_m]` of height, clipped
    /// to `[0, limit_m]`; `None` when empty.
    #[inline]
    pub fn interval_below(&self, top_m: f64, limit_m: f64) -> Option<(f64, f64)> {
        let (h, te) = (self.height_m, self.tan_elevation);
        let (mut lo, mut hi) = (0.0f64, limit_m);
        if te >= 0.0 {
            if h > top_m {
                return None;
            }
            if te > 0.0 {
                hi = hi.min((top_m - h) / te);
            }
        } else {
            if h > top_m {
                lo = (h - top_m) / -te;
            }
            hi = hi.min(h / -te); // the ground
        }
        (lo < hi).then_some((lo, hi))
    }

    /// Where the beam meets the ground, if within `limit_m`.
    #[inline]
    pub fn ground_distance(&self, limit_m: f64) -> Option<f64> {
        (self.tan_elevation < 0.0).then(|| self.height_m / -self.tan_elevation).filter(|&d| d < limit_m)
    }
}

/// A return: horizontal distance, surface, and the cosine of the incidence angle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Hit {
    pub distance_m: f64,
    pub material: Material,
    pub cos_incidence: f64,
}

struct BandIndex {
    band: Band,
    shape: Option<Polyline>,
    materials: Vec<Material>,
}

/// The static obstacles, indexed per height band.
pub struct Geometry {
    bands: Vec<BandIndex>,
}

impl Geometry {
    pub fn new(segments: &[Segment]) -> Geometry {
        let bands = Band::ALL
            .iter()
            .map(|&band| {
                let mine: Vec<&Segment> = segments.iter().filter(|s| s.band == band).collect();
                let mut vertices = Vec::with_capacity(2 * mine.len());
                let mut indices = Vec::with_capacity(mine.len());
                for (i, s) in mine.iter().enumerate() {
                    vertices.push(Vector::new(s.a[0] as f32, s.a[1] as f32));
                    vertices.push(Vector::new(s.b[0] as f32, s.b[1] as f32));
                    indices.push([2 * i as u32, 2 * i as u32 + 1]);
                }
                let materials = mine.iter().map(|s| s.material).collect();
                let shape = (!indices.is_empty()).then(|| Polyline::new(vertices, Some(indices)));
                BandIndex { band, shape, materials }
            })
            .collect();
        Geometry { bands }
    }

    /// The first static obstacle or ground point the beam hits within `beam.max_distance_m`.
    pub fn cast(&self, beam: &Beam) -> Option<Hit> {
        self.cast_coherent(beam, &mut CastCache::default())
    }

    /// [`Geometry::cast`] for a sweep of neighbouring beams: the segment that the previous beam
    /// hit in each band is tested first, and its distance bounds the BVH query, which then only
    /// visits nodes nearer than that hit. Same result as `cast` (tested); on a city scan it cut
    /// the CPU samples of `slamcorr bench sim` by 12 % (perf), the BVH's box tests still dominate.
    pub fn cast_coherent(&self, beam: &Beam, cache: &mut CastCache) -> Option<Hit> {
        let mut best: Option<Hit> = beam.ground_distance(beam.max_distance_m).map(|d| Hit {
            distance_m: d,
            material: Material::Ground,
            cos_incidence: (-beam.tan_elevation).atan().sin(),
        });
        let dir = Vector::new(beam.dir[0] as f32, beam.dir[1] as f32);
        // Tall first: it is hit by almost every beam and bounds the casts in the low bands.
        for bi in self.bands.iter().rev() {
            let Some(shape) = &bi.shape else { continue };
            let limit = best.map_or(beam.max_distance_m, |h| h.distance_m);
            let Some((lo, hi)) = beam.interval_below(bi.band.top_m(), limit) else { continue };
            let origin =
                Vector::new((beam.origin[0] + lo * beam.dir[0]) as f32, (beam.origin[1] + lo * beam.dir[1]) as f32);
            let ray = Ray::new(origin, dir);
            let slot = &mut cache.last[bi.band as usize];
            let mut bound = (hi - lo) as f32;
            let mut found: Option<(u32, parry2d::query::RayIntersection)> = None;
            if let Some(seg) = *slot {
                if let Some(h) = shape.segment(seg).cast_local_ray_and_get_normal(&ray, bound, true) {
                    bound = h.time_of_impact;
                    found = Some((seg, h));
                }
            }
            // Anything nearer than the cached hit (a hair beyond it, so ties keep the BVH's pick).
            let query = if found.is_some() { bound * (1.0 + 1e-6) + 1e-6 } else { bound };
            if let Some((seg, h)) = CompositeShapeRef(shape).cast_local_ray_and_get_normal(&ray, query, true) {
                if found.is_none_or(|(_, f)| h.time_of_impact < f.time_of_impact) {
                    found = Some((seg, h));
                }
            }
            *slot = found.map(|f| f.0);
            if let Some((seg, hit)) = found {
                let n = hit.normal;
                let cos_inc = (n.x as f64 * beam.dir[0] + n.y as f64 * beam.dir[1]).abs();
                best = Some(Hit {
                    distance_m: lo + hit.time_of_impact as f64,
                    material: bi.materials[seg as usize],
                    cos_incidence: cos_inc,
                });
            }
        }
        best
    }
}

/// The segment each band's previous beam hit (see [`Geometry::cast_coherent`]).
#[derive(Clone, Debug, Default)]
pub struct CastCache {
    last: [Option<u32>; 4],
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::WorldBuilder;

    fn flat(origin: [f64; 2], bearing: f64) -> Beam {
        Beam { origin, dir: [bearing.cos(), bearing.sin()], height_m: 1.73, tan_elevation: 0.0, max_distance_m: 80.0 }
    }

    /// A 20 m × 10 m room of facades around the origin, a parked car and a tree.
    fn room() -> Geometry {
        let mut b = WorldBuilder::default();
        b.add_polygon(&[[-10.0, -5.0], [10.0, -5.0], [10.0, 5.0], [-10.0, 5.0]], Band::Tall, Material::Facade);
        b.add_box([5.0, 2.0], 0.0, 2.2, 0.9, Band::Car, Material::Metal);
        b.add_circle([-6.0, 0.0], 0.5, Band::Tall, Material::Trunk);
        Geometry::new(&b.segments)
    }

    #[test]
    fn hits_walls_at_known_ranges() {
        let g = room();
        let cases = [(0.0, 10.0), (std::f64::consts::FRAC_PI_2, 5.0), (-std::f64::consts::FRAC_PI_2, 5.0)];
        for (bearing, want) in cases {
            let h = g.cast(&flat([0.0, 0.0], bearing)).expect("a wall");
            assert!((h.distance_m - want).abs() < 1e-4, "bearing {bearing}: {} vs {want}", h.distance_m);
            assert_eq!(h.material, Material::Facade);
            assert!((h.cos_incidence - 1.0).abs() < 1e-6);
        }
        // 45°: the corner wall y = 5 at x = 5... but the car's roof is below the beam.
        let h = g.cast(&flat([0.0, 0.0], std::f64::consts::FRAC_PI_4)).expect("a wall");
        assert!((h.distance_m - 5.0 * 2f64.sqrt()).abs() < 1e-4, "{}", h.distance_m);
        assert!((h.cos_incidence - 0.5f64.sqrt()).abs() < 1e-5);
        // The tree trunk, mean radius 0.5 m, at 6 m: front face at 5.5 m ± the 16-gon's sagitta.
        let h = g.cast(&flat([0.0, 0.0], std::f64::consts::PI)).expect("the trunk");
        assert_eq!(h.material, Material::Trunk);
        assert!((h.distance_m - 5.5).abs() < 0.01, "{}", h.distance_m);
        // Out of range: 80 m limit, walls at 10 m from a point 75 m away cannot be seen.
        let mut far = flat([-95.0, 0.0], std::f64::consts::PI);
        far.max_distance_m = 80.0;
        assert!(g.cast(&far).is_none());
    }

    #[test]
    fn low_obstacles_are_hit_only_by_low_or_tilted_beams() {
        let g = room();
        // Along y = 2 the car's rear face is at x = 2.8: a roof-mounted flat beam passes over it.
        let high = flat([0.0, 2.0], 0.0);
        assert!((g.cast(&high).unwrap().distance_m - 10.0).abs() < 1e-4);
        // A bumper-height beam hits it.
        let low = Beam { height_m: 0.5, ..high };
        let h = g.cast(&low).unwrap();
        assert!((h.distance_m - 2.8).abs() < 1e-4 && h.material == Material::Metal);
        // A roof beam pitched down by 5°: at 2.8 m it is at 1.73 − 0.245 = 1.485 m < 1.5 m: hit.
        let pitched = Beam { tan_elevation: -(5f64.to_radians()).tan(), ..high };
        assert!((g.cast(&pitched).unwrap().distance_m - 2.8).abs() < 1e-4);
        // Pitched down 2°: above the roof at the car's rear (1.63 m), below 1.5 m only from
        // d = 0.23/tan 2° = 6.59 m, inside the car. Obstacles have no roofs (documented): the
        // beam meets the car's front face from inside, at 7.2 m, where it is 1.48 m high.
        let tilt = Beam { tan_elevation: -(2f64.to_radians()).tan(), ..high };
        let d = g.cast(&tilt).unwrap().distance_m;
        assert!((d - 7.2).abs() < 1e-3, "{d}");
    }

    #[test]
    fn tilted_beam_hits_the_ground() {
        let g = Geometry::new(&[]);
        let b = Beam { tan_elevation: -(1.5f64.to_radians()).tan(), ..flat([0.0, 0.0], 0.3) };
        let h = g.cast(&b).expect("ground");
        assert_eq!(h.material, Material::Ground);
        assert!((h.distance_m - 1.73 / 1.5f64.to_radians().tan()).abs() < 1e-9);
        let up = Beam { tan_elevation: 0.01, ..b };
        assert!(g.cast(&up).is_none());
    }
}
