//! The `circuit` world (docs/design.md §5, the paper's 9 km Bordeaux-lake validation loop): one closed
//! peri-urban loop whose perimeter is the requested length, driven once, counter-clockwise, with
//! the lake inside. Its sections alternate city, residential, road and open roadsides, so one
//! drive meets every kind of structure, with traffic lights (stops) along it.

use super::builder::WorldBuilder;
use super::graph::{offset_polyline, polyline_length, Edge, StreetGraph};
use super::roadside::{add_movers, fill, Side, Style, LANE_OFFSET_M};
use super::shapes::ArcPolyline;
use super::Plan;
use crate::rng::Rng;

const WIDTH_M: f64 = 11.0;

pub(crate) fn generate(rng: &mut Rng, b: &mut WorldBuilder, length_m: f64) -> Plan {
    let perimeter_m = length_m.max(600.0);
    // Corners on a perturbed circle, then bent sides; scaled so the loop has the perimeter.
    let k = 12;
    let (a1, a2, a3) = (rng.range(0.0, 6.3), rng.range(0.0, 6.3), rng.range(0.0, 6.3));
    let radius =
        |phi: f64| 1.0 + 0.18 * (2.0 * phi + a1).sin() + 0.08 * (3.0 * phi + a2).sin() + 0.04 * (5.0 * phi + a3).sin();
    let corners: Vec<[f64; 2]> = (0..k)
        .map(|i| {
            let phi = (i as f64 + rng.range(-0.25, 0.25)) * std::f64::consts::TAU / k as f64;
            [radius(phi) * phi.cos(), radius(phi) * phi.sin()]
        })
        .collect();
    let mut unit_loop: Vec<[f64; 2]> = Vec::new();
    for i in 0..k {
        let (a, c) = (corners[i], corners[(i + 1) % k]);
        let n = 24;
        let bend = rng.range(-0.03, 0.03);
        for j in 0..n {
            let u = j as f64 / n as f64;
            let nrm = [-(c[1] - a[1]), c[0] - a[0]];
            let off = bend * (std::f64::consts::PI * u).sin();
            unit_loop.push([a[0] + u * (c[0] - a[0]) + off * nrm[0], a[1] + u * (c[1] - a[1]) + off * nrm[1]]);
        }
    }
    unit_loop.push(unit_loop[0]);
    let scale = perimeter_m / polyline_length(&unit_loop);
    let centre: Vec<[f64; 2]> = unit_loop.iter().map(|p| [p[0] * scale, p[1] * scale]).collect();
    let loop_line = ArcPolyline::new(centre.clone());
    let total = loop_line.length_m();

    // Sections of 300–1100 m, each side with its own style; the inside (left) is often open.
    let mut movers = Vec::new();
    let mut fill_rng = rng.fork("roadside");
    let mut s = 0.0;
    while s < total {
        let end = (s + fill_rng.range(300.0, 1100.0)).min(total);
        let outside = match fill_rng.uniform() {
            u if u < 0.3 => Style::City,
            u if u < 0.6 => Style::Residential,
            _ => Style::Road,
        };
        let inside = if fill_rng.chance(0.45) { Style::Open } else { outside };
        for (style, side) in [(inside, 1.0), (outside, -1.0)] {
            let sd = Side { street: &loop_line, s0: s, s1: end, side, width_m: WIDTH_M };
            fill(style, &sd, &mut fill_rng, b);
        }
        let piece: Vec<[f64; 2]> =
            (0..=((end - s) / 10.0).ceil() as usize).map(|j| loop_line.at((s + 10.0 * j as f64).min(end)).0).collect();
        if piece.len() >= 2 {
            add_movers(&ArcPolyline::new(piece), WIDTH_M, outside, &mut fill_rng, &mut movers);
        }
        s = end;
    }

    // Traffic lights every 150–500 m; the drive goes once round and 80 m beyond the start.
    let mut lights = Vec::new();
    let mut t = fill_rng.range(100.0, 400.0);
    while t < total {
        lights.push(t);
        t += fill_rng.range(150.0, 500.0);
    }
    let mut drive = centre.clone();
    let extra: Vec<[f64; 2]> = (1..=8).map(|j| loop_line.at(10.0 * j as f64).0).collect();
    drive.extend(extra);
    let route_m = offset_polyline(&drive, -LANE_OFFSET_M);

    let nodes: Vec<[f64; 2]> = (0..k).map(|i| centre[i * 24]).collect();
    let edges = (0..k)
        .map(|i| {
            let end = if i + 1 == k { centre.len() - 1 } else { (i + 1) * 24 };
            Edge { a: i, b: (i + 1) % k, points: centre[i * 24..=end].to_vec(), width_m: WIDTH_M }
        })
        .collect();
    Plan {
        graph: StreetGraph::new(nodes, edges),
        movers,
        route_m,
        corner_radius_m: 20.0,
        cruise_mps: 11.0,
        stop_probability: 0.6,
        intersections_m: lights,
    }
}
