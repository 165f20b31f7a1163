//! The primitives of a world: obstacle edges with their height band and surface material, and
//! the arc-length parametrisation of the polylines that streets and moving objects follow.
//! Shared by the world generators, the ray caster and the moving objects.

/// How tall an obstacle is. A beam at height `z` over the ground hits an obstacle only where
/// `0 ≤ z ≤ top`; the scan plane is tilted by pitch and roll, so `z` changes along the beam.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Band {
    /// Guard rails, low walls, bollards: 0.8 m.
    Rail = 0,
    /// Parked cars, low hedges: 1.5 m.
    Car = 1,
    /// Vans, high hedges, fences: 2.3 m.
    Van = 2,
    /// Facades, walls, tree trunks, poles: taller than any beam reaches.
    Tall = 3,
}

impl Band {
    pub const ALL: [Band; 4] = [Band::Rail, Band::Car, Band::Van, Band::Tall];

    pub fn top_m(self) -> f64 {
        match self {
            Band::Rail => 0.8,
            Band::Car => 1.5,
            Band::Van => 2.3,
            Band::Tall => f64::INFINITY,
        }
    }
}

/// Surface type, which sets the return's noise and drop-out probability (see `scanner`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Material {
    Facade,
    /// Shop windows: most beams pass or reflect away (no return).
    Glass,
    /// Hedges and bushes: returns scatter in depth.
    Vegetation,
    /// Cars, rails, poles.
    Metal,
    /// Tree trunks.
    Trunk,
    /// The road surface, hit when the scan plane tilts down.
    Ground,
}

/// One obstacle edge, metres in the world frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Segment {
    pub a: [f64; 2],
    pub b: [f64; 2],
    pub band: Band,
    pub material: Material,
}

/// Arc-length parametrisation of a polyline (placing things along streets, moving objects).
#[derive(Clone, Debug)]
pub struct ArcPolyline {
    pts: Vec<[f64; 2]>,
    cum_m: Vec<f64>,
}

impl ArcPolyline {
    pub fn new(pts: Vec<[f64; 2]>) -> Self {
        assert!(pts.len() >= 2, "a polyline needs two points");
        let mut cum_m = Vec::with_capacity(pts.len());
        cum_m.push(0.0);
        for w in pts.windows(2) {
            let last = *cum_m.last().unwrap_or(&0.0);
            cum_m.push(last + (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]));
        }
        Self { pts, cum_m }
    }

    pub fn points(&self) -> &[[f64; 2]] {
        &self.pts
    }

    pub fn length_m(&self) -> f64 {
        *self.cum_m.last().unwrap_or(&0.0)
    }

    /// Point and unit tangent at arc length `s` (clamped to the polyline).
    pub fn at(&self, s: f64) -> ([f64; 2], [f64; 2]) {
        let s = s.clamp(0.0, self.length_m());
        let i = match self.cum_m.binary_search_by(|c| c.total_cmp(&s)) {
            Ok(i) => i.min(self.pts.len() - 2),
            Err(i) => i.saturating_sub(1).min(self.pts.len() - 2),
        };
        let (a, b) = (self.pts[i], self.pts[i + 1]);
        let len = (self.cum_m[i + 1] - self.cum_m[i]).max(1e-12);
        let u = (s - self.cum_m[i]) / len;
        let t = [(b[0] - a[0]) / len, (b[1] - a[1]) / len];
        ([a[0] + u * (b[0] - a[0]), a[1] + u * (b[1] - a[1])], t)
    }

    /// The point at arc length `s`, shifted `left_m` to the left of the direction of travel.
    pub fn offset(&self, s: f64, left_m: f64) -> [f64; 2] {
        let (p, t) = self.at(s);
        [p[0] - t[1] * left_m, p[1] + t[0] * left_m]
    }
}
