//! Worlds of the simulator (DESIGN §5): 2D obstacle geometry with a height class per obstacle,
//! a street graph, moving objects, and the route the vehicle drives.
//!
//! A world is made from a seed by one of the generators (`city`, `residential`, `road`,
//! `circuit`). Every obstacle is a set of segments (circles become 16-gons) with a [`Band`] (how
//! tall it is: a beam passes above a parked car but not above a facade) and a [`Material`] (how it
//! reflects: glass drops returns, leaves scatter them).

mod circuit;
mod graph;
mod roadside;

pub use graph::{Edge, StreetGraph};

use crate::error::{Error, Result};
use crate::movers::Mover;
use crate::raycast::Geometry;
use crate::rng::Rng;

/// The kinds of world of DESIGN §5.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum WorldKind {
    /// Dense blocks, facades with recesses, narrow streets, many turns.
    City,
    /// Detached houses, hedges, trees, parked vehicles, gaps.
    Residential,
    /// Sparse structure, long straights, guard rails, tree lines.
    Road,
    /// A peri-urban loop (~9 km by default) mixing all of the above with open areas.
    Circuit,
}

impl WorldKind {
    pub const ALL: [WorldKind; 4] = [WorldKind::City, WorldKind::Residential, WorldKind::Road, WorldKind::Circuit];

    pub fn name(self) -> &'static str {
        match self {
            WorldKind::City => "city",
            WorldKind::Residential => "residential",
            WorldKind::Road => "road",
            WorldKind::Circuit => "circuit",
        }
    }
}

impl std::fmt::Display for WorldKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for WorldKind {
    type Err = Error;
    fn from_str(s: &str) -> Result<Self> {
        WorldKind::ALL.into_iter().find(|k| k.name() == s).ok_or_else(|| Error::Unknown {
            field: "world",
            value: s.to_string(),
            expected: "city, residential, road, circuit",
        })
    }
}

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

/// Collects obstacles as segments while a generator runs.
#[derive(Default)]
pub struct WorldBuilder {
    pub segments: Vec<Segment>,
}

impl WorldBuilder {
    pub fn add_segment(&mut self, a: [f64; 2], b: [f64; 2], band: Band, material: Material) {
        if (a[0] - b[0]).hypot(a[1] - b[1]) > 1e-6 {
            self.segments.push(Segment { a, b, band, material });
        }
    }

    /// A closed polygon (last point joins the first).
    pub fn add_polygon(&mut self, points: &[[f64; 2]], band: Band, material: Material) {
        for i in 0..points.len() {
            self.add_segment(points[i], points[(i + 1) % points.len()], band, material);
        }
    }

    /// An oriented box: centre, heading, half length along the heading, half width.
    pub fn add_box(&mut self, c: [f64; 2], yaw_rad: f64, hl: f64, hw: f64, band: Band, m: Material) {
        self.add_polygon(&box_corners(c, yaw_rad, hl, hw), band, m);
    }

    /// A circle as a 16-gon whose edges are tangent-corrected: the polygon's mean radius
    /// equals `radius_m` (chord sagitta at r = 0.3 m is 6 mm, below the range noise).
    pub fn add_circle(&mut self, c: [f64; 2], radius_m: f64, band: Band, m: Material) {
        const N: usize = 16;
        let r = radius_m / (0.5 * (1.0 + (std::f64::consts::PI / N as f64).cos()));
        let pts: Vec<[f64; 2]> = (0..N)
            .map(|i| {
                let a = (i as f64 + 0.5) * std::f64::consts::TAU / N as f64;
                [c[0] + r * a.cos(), c[1] + r * a.sin()]
            })
            .collect();
        self.add_polygon(&pts, band, m);
    }
}

pub fn box_corners(c: [f64; 2], yaw_rad: f64, hl: f64, hw: f64) -> [[f64; 2]; 4] {
    let (s, co) = yaw_rad.sin_cos();
    let p = |u: f64, v: f64| [c[0] + co * u - s * v, c[1] + s * u + co * v];
    [p(hl, hw), p(-hl, hw), p(-hl, -hw), p(hl, -hw)]
}

/// A generated world: static geometry (indexed for ray casts), streets, moving objects, and
/// the centreline of the drive (in the driving lane, corners not yet rounded).
pub struct World {
    pub kind: WorldKind,
    pub seed: u64,
    pub graph: StreetGraph,
    pub segments: Vec<Segment>,
    pub geometry: Geometry,
    pub movers: Vec<Mover>,
    /// The drive's lane centreline, metres; at least the requested length.
    pub route_m: Vec<[f64; 2]>,
    /// Radius used to round the route's corners, metres.
    pub corner_radius_m: f64,
    /// Cruise speed a driver would choose here, m/s.
    pub cruise_mps: f64,
    /// Chance that the driver stops at an intersection on the route.
    pub stop_probability: f64,
    /// Route arc lengths (metres) of the intersections passed.
    pub intersections_m: Vec<f64>,
}

impl World {
    /// Generates a world of the given kind whose route is at least `length_m` long.
    pub fn generate(kind: WorldKind, seed: u64, length_m: f64) -> Result<World> {
        crate::error::check_range("length_m", length_m, 10.0, 100_000.0)?;
        let rng = Rng::new(seed).fork(kind.name());
        let mut b = WorldBuilder::default();
        let plan = match kind {
            WorldKind::Circuit => circuit::generate(&mut rng.fork("circuit"), &mut b, length_m),
            _ => roadside::generate_grid_world(kind, &mut rng.fork("grid"), &mut b, length_m),
        };
        let geometry = Geometry::new(&b.segments);
        Ok(World {
            kind,
            seed,
            graph: plan.graph,
            segments: b.segments,
            geometry,
            movers: plan.movers,
            route_m: plan.route_m,
            corner_radius_m: plan.corner_radius_m,
            cruise_mps: plan.cruise_mps,
            stop_probability: plan.stop_probability,
            intersections_m: plan.intersections_m,
        })
    }
}

impl World {
    /// A hand-built world (tests, users' own scenes): the given obstacles and movers, a straight
    /// route along `route_m`, no intersections. `kind` is only a label here.
    pub fn hand_built(kind: WorldKind, segments: Vec<Segment>, movers: Vec<Mover>, route_m: Vec<[f64; 2]>) -> World {
        let geometry = Geometry::new(&segments);
        World {
            kind,
            seed: 0,
            graph: StreetGraph::default(),
            segments,
            geometry,
            movers,
            route_m,
            corner_radius_m: 10.0,
            cruise_mps: 10.0,
            stop_probability: 0.0,
            intersections_m: Vec::new(),
        }
    }
}

/// What a generator hands back besides the obstacles.
pub(crate) struct Plan {
    pub graph: StreetGraph,
    pub movers: Vec<Mover>,
    pub route_m: Vec<[f64; 2]>,
    pub corner_radius_m: f64,
    pub cruise_mps: f64,
    pub stop_probability: f64,
    pub intersections_m: Vec<f64>,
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
