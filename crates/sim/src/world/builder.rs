//! What the world generators build with: the kind of world, the builder that collects obstacle
//! segments, and the plan a generator hands back besides them.

use super::graph::StreetGraph;
use super::shapes::{Band, Material, Segment};
use crate::error::{Error, Result};
use crate::movers::Mover;

/// The kinds of world of docs/design.md §5.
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

/// What a world's generator plans besides the obstacles: streets, moving objects, and the
/// centreline of the drive (in the driving lane, corners not yet rounded).
pub struct Plan {
    pub graph: StreetGraph,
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
