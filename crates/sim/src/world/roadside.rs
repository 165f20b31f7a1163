//! What stands beside a street, per style (docs/design.md §5), and the grid worlds built from it:
//! `city` (continuous facades with recesses, shop windows, poles, parked cars), `residential`
//! (detached houses set back behind hedges and trees, gaps between them) and `road` (long bent
//! streets lined by stretches of trees, guard rails, a few far buildings, or nothing at all).
//!
//! Everything is placed in street coordinates: `s` along the street's centreline, `d` to one
//! side, then mapped to the world with [`ArcPolyline::offset`], so the same code lines straight
//! city streets and bent country roads.

use super::builder::{WorldBuilder, WorldKind};
use super::graph::{polyline_length, StreetGraph};
use super::shapes::{ArcPolyline, Band, Material};
use super::Plan;
use crate::movers::{Mover, MoverShape};
use crate::rng::Rng;

/// Lateral offset of the driving lane's centre from the street's centreline, metres.
pub const LANE_OFFSET_M: f64 = 1.75;

/// The styles of roadside.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Style {
    City,
    Residential,
    Road,
    /// Open ground (the lake side of the circuit): nothing within 30 m, a few far trees.
    Open,
}

/// One side of a street between arc lengths `s0` and `s1`; `side` is +1 (left) or −1 (right).
pub struct Side<'a> {
    pub street: &'a ArcPolyline,
    pub s0: f64,
    pub s1: f64,
    pub side: f64,
    pub width_m: f64,
}

impl Side<'_> {
    fn at(&self, s: f64, d: f64) -> [f64; 2] {
        self.street.offset(s, self.side * d)
    }

    /// A polygon given in (s, d) street coordinates.
    fn polygon(&self, b: &mut WorldBuilder, sd: &[[f64; 2]], band: Band, m: Material) {
        let pts: Vec<[f64; 2]> = sd.iter().map(|p| self.at(p[0], p[1])).collect();
        b.add_polygon(&pts, band, m);
    }

    /// A rectangle `s ∈ [sa, sb]`, `d ∈ [da, db]`.
    #[allow(clippy::too_many_arguments)]
    fn rect(&self, b: &mut WorldBuilder, sa: f64, sb: f64, da: f64, db: f64, band: Band, m: Material) {
        self.polygon(b, &[[sa, da], [sb, da], [sb, db], [sa, db]], band, m);
    }

    fn heading(&self, s: f64) -> f64 {
        let (_, t) = self.street.at(s);
        t[1].atan2(t[0])
    }
}

pub fn fill(style: Style, side: &Side, rng: &mut Rng, b: &mut WorldBuilder) {
    match style {
        Style::City => city(side, rng, b),
        Style::Residential => residential(side, rng, b),
        Style::Road => road(side, rng, b),
        Style::Open => open(side, rng, b),
    }
}

fn parked_car(side: &Side, s: f64, rng: &mut Rng, b: &mut WorldBuilder) {
    let (hl, band) = if rng.chance(0.15) { (2.6, Band::Van) } else { (rng.range(2.0, 2.4), Band::Car) };
    let d = side.width_m / 2.0 - 1.0;
    b.add_box(side.at(s, d), side.heading(s) + rng.range(-0.03, 0.03), hl, 0.9, band, Material::Metal);
}

fn city(side: &Side, rng: &mut Rng, b: &mut WorldBuilder) {
    let front = side.width_m / 2.0 + rng.range(2.5, 4.5);
    let mut s = side.s0;
    while s < side.s1 - 4.0 {
        if rng.chance(0.08) {
            s += rng.range(3.0, 8.0); // an alley or a gate
            continue;
        }
        let bw = rng.range(8.0, 28.0).min(side.s1 - s);
        let d0 = front + if rng.chance(0.25) { rng.range(0.3, 1.5) } else { 0.0 };
        let d1 = d0 + rng.range(12.0, 22.0);
        let glass = rng.chance(0.25);
        let front_m = if glass { Material::Glass } else { Material::Facade };
        let mut face = vec![[s, d0]];
        if bw > 6.0 && rng.chance(0.5) {
            // A recess (doorway, arcade) in the facade.
            let nw = rng.range(2.0, 5.0).min(bw - 2.0);
            let n0 = s + rng.range(1.0, bw - nw - 1.0);
            let nd = d0 + rng.range(0.6, 1.5);
            face.extend_from_slice(&[[n0, d0], [n0, nd], [n0 + nw, nd], [n0 + nw, d0]]);
        }
        face.push([s + bw, d0]);
        for w in face.windows(2) {
            b.add_segment(side.at(w[0][0], w[0][1]), side.at(w[1][0], w[1][1]), Band::Tall, front_m);
        }
        side.polygon(b, &[[s + bw, d0], [s + bw, d1], [s, d1], [s, d0]], Band::Tall, Material::Facade);
        b.segments.pop(); // the closing edge is the front, already added
        s += bw;
    }
    let curb = side.width_m / 2.0;
    let mut s = side.s0 + rng.range(0.0, 20.0);
    while s < side.s1 {
        b.add_circle(side.at(s, curb + 0.4), 0.1, Band::Tall, Material::Metal);
        s += rng.range(25.0, 40.0);
    }
    let mut s = side.s0 + 6.0;
    while s < side.s1 - 6.0 {
        if rng.chance(0.3) {
            b.add_circle(side.at(s, curb + 1.5), rng.range(0.18, 0.35), Band::Tall, Material::Trunk);
        }
        s += 12.0;
    }
    if side.width_m > 9.5 {
        let mut s = side.s0 + 5.0;
        while s < side.s1 - 5.0 {
            if rng.chance(0.35) {
                parked_car(side, s, rng, b);
            }
            s += 6.0;
        }
    }
}

fn residential(side: &Side, rng: &mut Rng, b: &mut WorldBuilder) {
    let front = side.width_m / 2.0 + 2.0;
    let mut s = side.s0;
    while s < side.s1 - 8.0 {
        let lot = rng.range(16.0, 26.0).min(side.s1 - s);
        if rng.chance(0.88) {
            let hw = rng.range(8.0, 14.0).min(lot - 3.0);
            let sa = s + rng.range(1.0, (lot - hw - 1.0).max(1.01));
            let da = front + rng.range(5.0, 10.0);
            let db = da + rng.range(8.0, 12.0);
            side.rect(b, sa, sa + hw, da, db, Band::Tall, Material::Facade);
            if rng.chance(0.3) {
                let ga = s + rng.range(0.5, 3.0);
                side.rect(b, ga, ga + 4.0, db + 2.0, db + 8.0, Band::Tall, Material::Facade);
            }
            if rng.chance(0.5) {
                for _ in 0..1 + rng.below(2) {
                    let ts = s + rng.range(1.0, lot - 1.0);
                    let td = front + rng.range(1.5, (da - front - 1.0).max(1.6));
                    b.add_circle(side.at(ts, td), rng.range(0.15, 0.4), Band::Tall, Material::Trunk);
                }
            }
        }
        if rng.chance(0.5) {
            let band = if rng.chance(0.6) { Band::Car } else { Band::Van };
            let gap = s + rng.range(1.0, (lot - 4.5).max(1.01));
            let d = front + 0.3;
            if gap - s > 1.0 {
                side.rect(b, s + 0.3, gap, d, d + 0.6, band, Material::Vegetation);
            }
            if s + lot - 0.3 - (gap + 3.5) > 1.0 {
                side.rect(b, gap + 3.5, s + lot - 0.3, d, d + 0.6, band, Material::Vegetation);
            }
        }
        if side.width_m > 9.4 && rng.chance(0.25) {
            parked_car(side, s + lot / 2.0, rng, b);
        }
        s += lot;
    }
}

fn road(side: &Side, rng: &mut Rng, b: &mut WorldBuilder) {
    let front = side.width_m / 2.0;
    let mut s = side.s0;
    while s < side.s1 {
        let end = (s + rng.range(150.0, 400.0)).min(side.s1);
        // Stretches: tree lines, guard rails (below a roof sensor), hedgerows and bushes,
        // sheds and noise walls, and a few with nothing at all (open fields).
        let (trees, rail, sheds, bushes) = match rng.uniform() {
            p if p < 0.08 => (false, false, false, false),
            p if p < 0.33 => (true, false, false, false),
            p if p < 0.48 => (false, true, false, true),
            p if p < 0.63 => (true, true, false, false),
            p if p < 0.85 => (false, false, false, true),
            _ => (true, false, true, false),
        };
        if bushes {
            let d = front + rng.range(3.0, 10.0);
            let mut t = s;
            let mut last: Option<[f64; 2]> = None;
            while t < end {
                if rng.chance(0.04) {
                    t += rng.range(3.0, 12.0); // a gap, a field entrance
                    last = None;
                    continue;
                }
                let p = side.at(t, d + rng.range(-0.7, 0.7));
                if let Some(q) = last {
                    b.add_segment(q, p, Band::Tall, Material::Vegetation);
                }
                last = Some(p);
                t += rng.range(1.5, 3.0);
            }
        }
        if trees {
            let d = front + rng.range(3.0, 7.0);
            let spacing = rng.range(7.0, 14.0);
            let mut t = s + rng.range(0.0, spacing);
            while t < end {
                if !rng.chance(0.1) {
                    let p = side.at(t + rng.range(-0.5, 0.5), d + rng.range(-0.4, 0.4));
                    b.add_circle(p, rng.range(0.15, 0.4), Band::Tall, Material::Trunk);
                }
                t += spacing;
            }
        }
        if rail {
            let d = front + 0.7;
            let mut t = s;
            while t < end {
                let t1 = (t + 4.0).min(end);
                b.add_segment(side.at(t, d), side.at(t1, d), Band::Rail, Material::Metal);
                t = t1;
            }
        }
        if sheds {
            if rng.chance(0.4) {
                // A noise wall or embankment face along the stretch.
                let d = front + rng.range(5.0, 12.0);
                let (a0, a1) = (s + rng.range(0.0, 30.0), end - rng.range(0.0, 30.0));
                let mut t = a0;
                while t < a1 {
                    let t1 = (t + 10.0).min(a1);
                    b.add_segment(side.at(t, d), side.at(t1, d), Band::Tall, Material::Facade);
                    t = t1;
                }
            }
            for _ in 0..1 + rng.below(3) {
                let sa = rng.range(s, end);
                let da = front + rng.range(10.0, 50.0);
                side.rect(
                    b,
                    sa,
                    sa + rng.range(10.0, 40.0),
                    da,
                    da + rng.range(8.0, 25.0),
                    Band::Tall,
                    Material::Facade,
                );
            }
        }
        s = end;
    }
    let mut s = side.s0 + rng.range(0.0, 50.0);
    while s < side.s1 {
        if rng.chance(0.6) {
            b.add_circle(side.at(s, front + 1.5), 0.12, Band::Tall, Material::Metal);
        }
        s += 50.0;
    }
}

fn open(side: &Side, rng: &mut Rng, b: &mut WorldBuilder) {
    let mut s = side.s0 + rng.range(0.0, 60.0);
    while s < side.s1 {
        b.add_circle(
            side.at(s, side.width_m / 2.0 + rng.range(30.0, 70.0)),
            rng.range(0.2, 0.5),
            Band::Tall,
            Material::Trunk,
        );
        s += rng.range(30.0, 120.0);
    }
}

/// Moving objects on one street: cars going up and down it, pedestrians on its pavements.
pub fn add_movers(street: &ArcPolyline, width_m: f64, style: Style, rng: &mut Rng, out: &mut Vec<Mover>) {
    let (p_car, p_ped, car_speed) = match style {
        Style::City => (0.5, 0.8, (4.0, 10.0)),
        Style::Residential => (0.25, 0.3, (4.0, 9.0)),
        Style::Road => (0.3, 0.0, (10.0, 20.0)),
        Style::Open => (0.0, 0.0, (0.0, 0.0)),
    };
    let len = street.length_m();
    if rng.chance(p_car) {
        let shape = if rng.chance(0.2) {
            MoverShape::Car { half_length_m: 2.6, half_width_m: 1.0, band: Band::Van }
        } else {
            MoverShape::Car { half_length_m: 2.2, half_width_m: 0.9, band: Band::Car }
        };
        let speed_mps = rng.range(car_speed.0, car_speed.1);
        out.push(Mover {
            path: street.clone(),
            lateral_m: -LANE_OFFSET_M,
            speed_mps,
            phase_m: rng.range(0.0, 2.0 * len),
            shape,
        });
    }
    if rng.chance(p_ped) {
        let speed_mps = rng.range(0.8, 1.6);
        let lateral_m = -(width_m / 2.0 + 1.2);
        let shape = MoverShape::Pedestrian { radius_m: 0.25 };
        out.push(Mover { path: street.clone(), lateral_m, speed_mps, phase_m: rng.range(0.0, 2.0 * len), shape });
    }
}

struct GridParams {
    spacing_m: [f64; 2],
    jitter_m: f64,
    width_m: f64,
    wiggle_m: f64,
    turn_probability: f64,
    corner_radius_m: f64,
    cruise_mps: f64,
    stop_probability: f64,
    style: Style,
}

/// The street grid and the driving of each kind of world, one row each.
fn params(kind: WorldKind) -> GridParams {
    #[rustfmt::skip]
    let (spacing_m, jitter_m, width_m, wiggle_m, turn_probability, corner_radius_m, cruise_mps, stop_probability, style) =
        match kind {
            //                        spacing (m)     jitter width wiggle turn  corner cruise stop
            WorldKind::Residential => ([120.0, 95.0],   10.0, 10.0,  8.0, 0.35,  8.0,  8.5, 0.2, Style::Residential),
            WorldKind::Road =>        ([900.0, 700.0], 120.0,  8.0, 60.0, 0.3,  25.0, 14.0, 0.1, Style::Road),
            _ =>                      ([90.0, 80.0],     6.0, 12.0,  0.0, 0.45,  7.0,  8.0, 0.3, Style::City),
        };
    GridParams {
        spacing_m,
        jitter_m,
        width_m,
        wiggle_m,
        turn_probability,
        corner_radius_m,
        cruise_mps,
        stop_probability,
        style,
    }
}

/// A `city`, `residential` or `road` world: a grid of streets, a drive through it, and the
/// roadside of every street within sensor range of the drive.
pub(crate) fn generate_grid_world(kind: WorldKind, rng: &mut Rng, b: &mut WorldBuilder, length_m: f64) -> Plan {
    let p = params(kind);
    let spacing = 0.5 * (p.spacing_m[0] + p.spacing_m[1]);
    let n = (((1.5 * length_m / spacing).sqrt()).ceil() as usize + 2).clamp(3, 40);
    let graph = StreetGraph::grid(&mut rng.fork("graph"), n, n, p.spacing_m, p.jitter_m, p.width_m, p.wiggle_m);
    let start = (n / 2) * n + n / 2;
    let walk = graph.walk(&mut rng.fork("walk"), start, length_m + 80.0, p.turn_probability);
    let (route_m, intersections_m) = graph.route_polyline(&walk, LANE_OFFSET_M);
    // Streets within 120 m of the drive get a roadside; the rest stays empty (never seen).
    let probe: Vec<[f64; 2]> = route_m.iter().step_by(4).copied().collect();
    let near = |pts: &[[f64; 2]]| {
        let len = polyline_length(pts);
        let street = ArcPolyline::new(pts.to_vec());
        let steps = (len / 10.0).ceil() as usize;
        (0..=steps).any(|k| {
            let q = street.at(k as f64 * len / steps.max(1) as f64).0;
            probe.iter().any(|r| (r[0] - q[0]).hypot(r[1] - q[1]) < 120.0)
        })
    };
    let mut movers = Vec::new();
    let mut fill_rng = rng.fork("roadside");
    for e in &graph.edges {
        if !near(&e.points) {
            continue;
        }
        let street = ArcPolyline::new(e.points.clone());
        let s0 = p.width_m / 2.0 + 3.0;
        let s1 = street.length_m() - s0;
        for side in [1.0, -1.0] {
            let sd = Side { street: &street, s0, s1, side, width_m: e.width_m };
            fill(p.style, &sd, &mut fill_rng, b);
        }
        add_movers(&street, e.width_m, p.style, &mut fill_rng, &mut movers);
    }
    Plan {
        graph,
        movers,
        route_m,
        corner_radius_m: p.corner_radius_m,
        cruise_mps: p.cruise_mps,
        stop_probability: p.stop_probability,
        intersections_m,
    }
}
