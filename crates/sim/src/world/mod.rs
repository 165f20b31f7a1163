//! Worlds of the simulator (docs/design.md §5): 2D obstacle geometry with a height class per obstacle,
//! a street graph, moving objects, and the route the vehicle drives.
//!
//! A world is made from a seed by one of the generators (`city`, `residential`, `road`,
//! `circuit`). Every obstacle is a set of segments (circles become 16-gons) with a [`Band`] (how
//! tall it is: a beam passes above a parked car but not above a facade) and a [`Material`] (how it
//! reflects: glass drops returns, leaves scatter them).

mod builder;
mod circuit;
mod graph;
mod roadside;
mod shapes;

pub use graph::{Edge, StreetGraph};

use crate::error::Result;
use crate::movers::Mover;
use crate::raycast::Geometry;
use crate::rng::Rng;
pub use builder::{box_corners, Plan, WorldBuilder, WorldKind};
pub use shapes::{ArcPolyline, Band, Material, Segment};

/// A generated world: static geometry (indexed for ray casts) and the plan of the drive.
pub struct World {
    pub kind: WorldKind,
    pub seed: u64,
    pub segments: Vec<Segment>,
    pub geometry: Geometry,
    pub plan: Plan,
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
        Ok(World { kind, seed, segments: b.segments, geometry, plan })
    }
}

impl World {
    /// A hand-built world (tests, users' own scenes): the given obstacles and movers, a straight
    /// route along `route_m`, no intersections. `kind` is only a label here.
    pub fn hand_built(kind: WorldKind, segments: Vec<Segment>, movers: Vec<Mover>, route_m: Vec<[f64; 2]>) -> World {
        let geometry = Geometry::new(&segments);
        let plan = Plan {
            graph: StreetGraph::default(),
            movers,
            route_m,
            corner_radius_m: 10.0,
            cruise_mps: 10.0,
            stop_probability: 0.0,
            intersections_m: Vec::new(),
        };
        World { kind, seed: 0, segments, geometry, plan }
    }
}
