//! The log-likelihood field the candidates are scored on (docs/design.md §4.3; the "likelihood field"
//! beam model of Thrun, Burgard and Fox, Probabilistic Robotics §6.4, on an occupancy grid).
//!
//! For a cell `c`: `G(c) = max_n occ(n) · exp(−|n − c|² / 2σ²)` over the cells `n` within
//! `ceil(2σ)` cells, with `occ = clamp(l / l_max, 0, 1)` from the log-odds `l`, and the stored
//! value is `F(c) = ln(z_rand + (1 − z_rand) · G(c))`. A beam endpoint on a confirmed obstacle
//! scores 0, one in free or unknown space `ln z_rand`. The max over a small kernel (rather than an
//! exact distance transform) keeps the field local: a change of one cell changes `F` only within
//! the kernel radius, which is what lets `grid.rs` keep the field up to date scan by scan.
//!
//! Storage: the scorer reads `F` quantised to 13 bits above the floor, `q = round((F − ln z_rand)
//! / (−ln z_rand) · 8191)` (a step of 0.00037 in per-beam log-likelihood for `z_rand` 0.05), so
//! that its bilinear interpolation is exact integer arithmetic (`matcher.rs`).
//!
//! Since `x ↦ quantise(ln(z_rand + (1 − z_rand)·x))` is non-decreasing, `q(c)` is the max over the
//! kernel of per-neighbour terms `T[d²][l(n)]`, tabulated once (`table`): no logarithm per update,
//! and a cell that gains log-odds only raises its neighbours to its own term (a "max splat"),
//! which is how `grid.rs` updates the field without recomputing whole neighbourhoods.

use crate::config::{FieldConfig, LOG_ODDS_SCALE};

#[derive(Clone, Debug)]
pub struct FieldKernel {
    pub radius_cells: usize,
    /// `(dx, dy, class)` for every cell of the kernel disc; `class` indexes the distinct `d²`.
    pub(crate) offsets: Vec<(i32, i32, u8)>,
    /// Kernel weight `exp(−d²/2σ²)` per class.
    weights: Vec<f32>,
    z_rand: f32,
    /// `ln z_rand`: the value of a cell with no obstacle nearby.
    pub floor: f32,
    /// `1 / l_max` in fixed-point units.
    inv_max: f32,
    /// `FIELD_QMAX / (−floor)`: quantisation steps per unit of log-likelihood.
    q_per_unit: f32,
    /// Largest log-odds (fixed point) of the table.
    max_l: usize,
    /// `table[class · (max_l + 1) + l]`: the quantised `F` of one obstacle of log-odds `l`.
    table: Vec<u16>,
}

/// The quantised field value of a confirmed obstacle (`F = 0`); the floor quantises to 0.
pub const FIELD_QMAX: u16 = 8191;

impl FieldKernel {
    pub fn new(cfg: &FieldConfig, cell_m: f64, log_odds_max: f64) -> FieldKernel {
        let sigma_cells = cfg.sigma_m / cell_m;
        let radius = (2.0 * sigma_cells).ceil().max(1.0) as i32;
        let mut d2s: Vec<i32> = Vec::new();
        for dy in -radius..=radius {
            for dx in -radius..=radius {
                let d2 = dx * dx + dy * dy;
                if d2 <= radius * radius && !d2s.contains(&d2) {
                    d2s.push(d2);
                }
            }
        }
        d2s.sort_unstable();
        assert!(d2s.len() <= 256, "kernel classes fit a u8");
        let mut offsets = Vec::new();
        for dy in -radius..=radius {
            for dx in -radius..=radius {
                if let Some(class) = d2s.iter().position(|&d2| d2 == dx * dx + dy * dy) {
                    offsets.push((dx, dy, class as u8));
                }
            }
        }
        let weights: Vec<f32> =
            d2s.iter().map(|&d2| (-f64::from(d2) / (2.0 * sigma_cells * sigma_cells)).exp() as f32).collect();
        let max_l = (log_odds_max * LOG_ODDS_SCALE).round().max(0.0) as usize;
        let mut k = FieldKernel {
            radius_cells: radius as usize,
            offsets,
            weights,
            z_rand: cfg.z_rand as f32,
            floor: (cfg.z_rand as f32).ln(),
            inv_max: (1.0 / (log_odds_max * LOG_ODDS_SCALE)) as f32,
            q_per_unit: f32::from(FIELD_QMAX) / -(cfg.z_rand as f32).ln(),
            max_l,
            table: Vec::new(),
        };
        let mut table = Vec::with_capacity(k.weights.len() * (max_l + 1));
        for &w in &k.weights {
            for l in 0..=max_l {
                table.push(k.quantize(k.value_of(k.occupancy(l as i16) * w)));
            }
        }
        k.table = table;
        k
    }

    #[inline]
    fn occupancy(&self, l: i16) -> f32 {
        if l > 0 {
            (f32::from(l) * self.inv_max).min(1.0)
        } else {
            0.0
        }
    }

    fn value_of(&self, g: f32) -> f32 {
        (self.z_rand + (1.0 - self.z_rand) * g).ln()
    }

    /// `F` quantised: `round((F − floor) · FIELD_QMAX / (−floor))`, in `0..=FIELD_QMAX`.
    pub fn quantize(&self, f: f32) -> u16 {
        ((f - self.floor) * self.q_per_unit).round().clamp(0.0, f32::from(FIELD_QMAX)) as u16
    }

    /// The log-likelihood a quantised value stands for.
    pub fn dequantize(&self, q: u16) -> f32 {
        self.floor + f32::from(q) / self.q_per_unit
    }

    /// The quantised term of a neighbour of log-odds `l` (fixed point) in kernel class `class`.
    #[inline]
    pub(crate) fn term(&self, class: u8, l: i16) -> u16 {
        if l <= 0 {
            return 0;
        }
        self.table[usize::from(class) * (self.max_l + 1) + (l as usize).min(self.max_l)]
    }

    /// Where kernel class `class` starts in the table (for [`FieldKernel::term_in_row`]).
    pub(crate) fn row(&self, class: u8) -> usize {
        usize::from(class) * (self.max_l + 1)
    }

    /// [`FieldKernel::term`] of the class whose row starts at `row`, without branches: entry 0
    /// of a row, the term of log-odds 0, is 0 like that of every free or unknown cell.
    #[inline(always)]
    pub(crate) fn term_in_row(&self, row: usize, l: i16) -> u16 {
        self.table[row + (l.max(0) as usize).min(self.max_l)]
    }

    /// `F` at cell `(cx, cy)` of a `w × w` log-odds window, in `f32` from the definition (the
    /// reference for [`FieldKernel::quantized_at`]); cells outside count as unknown.
    pub fn value_at(&self, log_odds: &[i16], w: usize, cx: usize, cy: usize) -> f32 {
        let mut g = 0.0f32;
        self.for_each_neighbour(w, cx, cy, |c, class| {
            g = g.max(self.occupancy(log_odds[c]) * self.weights[usize::from(class)])
        });
        self.value_of(g)
    }

    /// The quantised `F` at cell `(cx, cy)`: the max of the tabulated terms.
    pub fn quantized_at(&self, log_odds: &[i16], w: usize, cx: usize, cy: usize) -> u16 {
        let mut q = 0u16;
        self.for_each_neighbour(w, cx, cy, |c, class| q = q.max(self.term(class, log_odds[c])));
        q
    }

    #[inline]
    fn for_each_neighbour(&self, w: usize, cx: usize, cy: usize, mut f: impl FnMut(usize, u8)) {
        let (cx, cy, wi) = (cx as i64, cy as i64, w as i64);
        for &(dx, dy, class) in &self.offsets {
            let (x, y) = (cx + i64::from(dx), cy + i64::from(dy));
            if x >= 0 && y >= 0 && x < wi && y < wi {
                f((y * wi + x) as usize, class);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn field_is_zero_on_a_saturated_cell_and_floor_far_away() {
        let cfg = FieldConfig { sigma_m: 0.05, z_rand: 0.05, temperature: 0.02 };
        let k = FieldKernel::new(&cfg, 0.05, 3.5);
        assert_eq!(k.radius_cells, 2);
        let w = 8;
        let mut lo = vec![0i16; w * w];
        lo[3 * w + 3] = 3500;
        assert!(k.value_at(&lo, w, 3, 3).abs() < 1e-6);
        // One cell away: ln(z + (1 − z)·e^{−1/2}).
        let expect = (0.05f32 + 0.95 * (-0.5f32).exp()).ln();
        assert!((k.value_at(&lo, w, 4, 3) - expect).abs() < 1e-6);
        assert!((k.value_at(&lo, w, 7, 7) - 0.05f32.ln()).abs() < 1e-6);
        // Free (negative) cells do not count as obstacles.
        lo[3 * w + 3] = -2000;
        assert!((k.value_at(&lo, w, 3, 3) - 0.05f32.ln()).abs() < 1e-6);
    }

    #[test]
    fn quantisation_spans_floor_to_zero_within_half_a_step() {
        let cfg = FieldConfig { sigma_m: 0.1, z_rand: 0.05, temperature: 0.02 };
        let k = FieldKernel::new(&cfg, 0.05, 3.5);
        assert_eq!(k.quantize(0.05f32.ln()), 0);
        assert_eq!(k.quantize(0.0), FIELD_QMAX);
        assert_eq!(k.quantize(-10.0), 0);
        let step = -0.05f32.ln() / f32::from(FIELD_QMAX);
        for i in 0..=1000 {
            let f = 0.05f32.ln() * i as f32 / 1000.0;
            assert!((k.dequantize(k.quantize(f)) - f).abs() <= 0.5 * step + 1e-6, "{f}");
        }
    }

    #[test]
    fn the_branch_free_term_equals_the_term() {
        let k = FieldKernel::new(&FieldConfig::default(), 0.05, 3.5);
        for &(_, _, class) in &k.offsets {
            for l in (i16::MIN..=i16::MAX).step_by(7).chain([-1, 0, 1, 3499, 3500, 3501]) {
                assert_eq!(k.term_in_row(k.row(class), l), k.term(class, l), "class {class}, l {l}");
            }
        }
    }

    #[test]
    fn the_tabulated_max_equals_the_quantised_definition() {
        let cfg = FieldConfig { sigma_m: 0.1, z_rand: 0.05, temperature: 0.02 };
        let k = FieldKernel::new(&cfg, 0.05, 3.5);
        let w = 24;
        // A fixed pseudo-random pattern of free, unknown and occupied cells (splitmix64).
        let mut state = 7u64;
        let lo: Vec<i16> = (0..w * w)
            .map(|_| {
                state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
                let z = (state ^ (state >> 31)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
                let r = (z >> 40) % 100;
                if r < 90 {
                    -(r as i16) * 20
                } else {
                    ((z >> 20) % 3501) as i16
                }
            })
            .collect();
        for cy in 0..w {
            for cx in 0..w {
                assert_eq!(k.quantized_at(&lo, w, cx, cy), k.quantize(k.value_at(&lo, w, cx, cy)), "cell {cx} {cy}");
            }
        }
    }
}
