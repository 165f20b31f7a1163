//! The street graph of a world (docs/design.md §5): intersections, streets as polylines, and the random
//! drive through them that becomes a track's route.

use crate::rng::Rng;

#[derive(Clone, Debug)]
pub struct Edge {
    pub a: usize,
    pub b: usize,
    /// Centreline from node `a` to node `b`, metres.
    pub points: Vec<[f64; 2]>,
    pub width_m: f64,
}

#[derive(Clone, Debug, Default)]
pub struct StreetGraph {
    pub nodes: Vec<[f64; 2]>,
    pub edges: Vec<Edge>,
    /// For each node, the incident edges (sorted, so walks are deterministic).
    pub incident: Vec<Vec<usize>>,
}

impl StreetGraph {
    pub fn new(nodes: Vec<[f64; 2]>, edges: Vec<Edge>) -> Self {
        let mut incident = vec![Vec::new(); nodes.len()];
        for (i, e) in edges.iter().enumerate() {
            incident[e.a].push(i);
            incident[e.b].push(i);
        }
        Self { nodes, edges, incident }
    }

    /// A jittered `nx × ny` grid with `spacing_m` between intersections; with `wiggle_m > 0`
    /// the streets bend (two sine modes across the street, sampled every 20 m).
    pub fn grid(
        rng: &mut Rng,
        nx: usize,
        ny: usize,
        spacing_m: [f64; 2],
        jitter_m: f64,
        width_m: f64,
        wiggle_m: f64,
    ) -> Self {
        let mut nodes = Vec::with_capacity(nx * ny);
        for j in 0..ny {
            for i in 0..nx {
                nodes.push([
                    i as f64 * spacing_m[0] + rng.range(-jitter_m, jitter_m),
                    j as f64 * spacing_m[1] + rng.range(-jitter_m, jitter_m),
                ]);
            }
        }
        let mut edges = Vec::new();
        for j in 0..ny {
            for i in 0..nx {
                let n = j * nx + i;
                let mut link = |m: usize, rng: &mut Rng| {
                    let points = bent(nodes[n], nodes[m], wiggle_m, rng);
                    let w = width_m * rng.range(0.85, 1.2);
                    edges.push(Edge { a: n, b: m, points, width_m: w });
                };
                if i + 1 < nx {
                    link(n + 1, rng);
                }
                if j + 1 < ny {
                    link(n + nx, rng);
                }
            }
        }
        StreetGraph::new(nodes, edges)
    }

    /// A random drive from `start` of at least `length_m`: at each intersection it prefers
    /// streets not yet driven, goes straight with probability `1 − turn_probability` when it
    /// can, and never turns back unless at a dead end. Returns (edge, forward) pairs.
    pub fn walk(&self, rng: &mut Rng, start: usize, length_m: f64, turn_probability: f64) -> Vec<(usize, bool)> {
        let mut visited = vec![false; self.edges.len()];
        let mut route = Vec::new();
        let (mut node, mut came_from, mut heading, mut total) = (start, usize::MAX, None::<f64>, 0.0);
        while total < length_m && route.len() < 100_000 {
            let options: Vec<usize> = self.incident[node].iter().copied().filter(|&e| e != came_from).collect();
            let options = if options.is_empty() { vec![came_from] } else { options };
            let weights: Vec<f64> = options
                .iter()
                .map(|&e| {
                    let (dir, _) = self.leaving(e, node);
                    let turn = heading.map_or(0.0, |h| slamcorr_geom::wrap_angle(dir - h).abs());
                    let straight = turn < 0.5;
                    let w_turn = if straight { 1.0 - turn_probability } else { turn_probability };
                    w_turn.max(0.02) * if visited[e] { 0.05 } else { 1.0 }
                })
                .collect();
            let sum: f64 = weights.iter().sum();
            let mut u = rng.uniform() * sum;
            let mut pick = options[options.len() - 1];
            for (&e, &w) in options.iter().zip(&weights) {
                if u < w {
                    pick = e;
                    break;
                }
                u -= w;
            }
            let forward = self.edges[pick].a == node;
            visited[pick] = true;
            route.push((pick, forward));
            total += polyline_length(&self.edges[pick].points);
            let (_, arrive) = self.leaving(pick, node);
            heading = Some(arrive);
            came_from = pick;
            node = if forward { self.edges[pick].b } else { self.edges[pick].a };
        }
        route
    }

    /// Heading leaving `node` along edge `e`, and heading when arriving at its other end.
    fn leaving(&self, e: usize, node: usize) -> (f64, f64) {
        let p = &self.edges[e].points;
        let n = p.len();
        let ang = |a: [f64; 2], b: [f64; 2]| (b[1] - a[1]).atan2(b[0] - a[0]);
        if self.edges[e].a == node {
            (ang(p[0], p[1]), ang(p[n - 2], p[n - 1]))
        } else {
            (ang(p[n - 1], p[n - 2]), ang(p[1], p[0]))
        }
    }

    /// The centreline of a walk, shifted `right_m` to the right of the direction of travel,
    /// and the arc length of each intersection passed.
    pub fn route_polyline(&self, walk: &[(usize, bool)], right_m: f64) -> (Vec<[f64; 2]>, Vec<f64>) {
        let mut centre: Vec<[f64; 2]> = Vec::new();
        let mut at_nodes = Vec::new();
        for &(e, forward) in walk {
            let mut pts = self.edges[e].points.clone();
            if !forward {
                pts.reverse();
            }
            let skip = usize::from(!centre.is_empty());
            if skip == 1 {
                at_nodes.push(centre.len() - 1);
            }
            centre.extend_from_slice(&pts[skip..]);
        }
        let out = offset_polyline(&centre, -right_m);
        let mut cum = vec![0.0];
        for w in out.windows(2) {
            let l = *cum.last().unwrap_or(&0.0);
            cum.push(l + (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]));
        }
        (out, at_nodes.into_iter().map(|i| cum[i]).collect())
    }
}

pub fn polyline_length(p: &[[f64; 2]]) -> f64 {
    p.windows(2).map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1])).sum()
}

/// The polyline shifted `left_m` to its left, with mitred joins (miter clamped at 3×).
pub fn offset_polyline(p: &[[f64; 2]], left_m: f64) -> Vec<[f64; 2]> {
    let n = p.len();
    let normal = |a: [f64; 2], b: [f64; 2]| {
        let l = (b[0] - a[0]).hypot(b[1] - a[1]).max(1e-12);
        [-(b[1] - a[1]) / l, (b[0] - a[0]) / l]
    };
    (0..n)
        .map(|i| {
            let n0 = if i > 0 { normal(p[i - 1], p[i]) } else { normal(p[0], p[1]) };
            let n1 = if i + 1 < n { normal(p[i], p[i + 1]) } else { n0 };
            let m = [n0[0] + n1[0], n0[1] + n1[1]];
            let ml = m[0].hypot(m[1]);
            if ml < 1e-9 {
                return [p[i][0] + n0[0] * left_m, p[i][1] + n0[1] * left_m];
            }
            let m = [m[0] / ml, m[1] / ml];
            let scale = (1.0 / (m[0] * n0[0] + m[1] * n0[1]).max(1.0 / 3.0)) * left_m;
            [p[i][0] + m[0] * scale, p[i][1] + m[1] * scale]
        })
        .collect()
}

/// A street from `a` to `b`, straight or bent by two sine modes of total amplitude `wiggle_m`.
fn bent(a: [f64; 2], b: [f64; 2], wiggle_m: f64, rng: &mut Rng) -> Vec<[f64; 2]> {
    let len = (b[0] - a[0]).hypot(b[1] - a[1]);
    if wiggle_m <= 0.0 || len < 60.0 {
        return vec![a, b];
    }
    let n = (len / 20.0).ceil() as usize;
    let (a1, a2) = (rng.range(-1.0, 1.0) * wiggle_m * 0.7, rng.range(-1.0, 1.0) * wiggle_m * 0.3);
    let nrm = [-(b[1] - a[1]) / len, (b[0] - a[0]) / len];
    (0..=n)
        .map(|k| {
            let u = k as f64 / n as f64;
            let off = a1 * (std::f64::consts::PI * u).sin() + a2 * (std::f64::consts::TAU * u).sin();
            [a[0] + u * (b[0] - a[0]) + off * nrm[0], a[1] + u * (b[1] - a[1]) + off * nrm[1]]
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_walk_is_long_enough_and_connected() {
        let mut rng = Rng::new(3);
        let g = StreetGraph::grid(&mut rng, 5, 5, [80.0, 80.0], 5.0, 10.0, 0.0);
        assert_eq!(g.nodes.len(), 25);
        assert_eq!(g.edges.len(), 2 * 5 * 4);
        let walk = g.walk(&mut rng, 12, 700.0, 0.5);
        let (poly, nodes) = g.route_polyline(&walk, 2.5);
        assert!(polyline_length(&poly) >= 650.0);
        assert_eq!(nodes.len(), walk.len() - 1);
        // Consecutive edges share a node.
        for w in walk.windows(2) {
            let end = if w[0].1 { g.edges[w[0].0].b } else { g.edges[w[0].0].a };
            let start = if w[1].1 { g.edges[w[1].0].a } else { g.edges[w[1].0].b };
            assert_eq!(end, start);
        }
    }

    #[test]
    fn offset_of_a_straight_line_is_parallel() {
        let p = offset_polyline(&[[0.0, 0.0], [10.0, 0.0], [20.0, 0.0]], 2.0);
        assert!(p.iter().all(|q| (q[1] - 2.0).abs() < 1e-12));
        // A right-angle corner: the mitre puts the corner at (10 − 2, 2) for a left turn.
        let p = offset_polyline(&[[0.0, 0.0], [10.0, 0.0], [10.0, 10.0]], 2.0);
        assert!((p[1][0] - 8.0).abs() < 1e-9 && (p[1][1] - 2.0).abs() < 1e-9, "{:?}", p[1]);
    }
}
