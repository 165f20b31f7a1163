//! The log-likelihood field the candidates are scored on (DESIGN §4.3; the "likelihood field"
//! beam model of Thrun, Burgard and Fox, Probabilistic Robotics §6.4, on an occupancy grid).
//!
//! For a cell `c`: `G(c) = max_n occ(n) · exp(−|n − c|² / 2σ²)` over the cells `n` within
//! `ceil(2σ)` cells, with `occ = clamp(l / l_max, 0, 1)` from the log-odds `l`, and the stored
//! value is `F(c) = ln(z_rand + (1 − z_rand) · G(c))`. A beam endpoint on a confirmed obstacle
//! scores 0, one in free or unknown space `ln z_rand`. The max over a small kernel (rather than an
//! exact distance transform) keeps the field local: a change of one cell changes `F` only within
//! the kernel radius, which is what lets `grid.rs` keep the field up to date scan by scan.

use crate::config::FieldConfig;
use crate::grid::LOG_ODDS_SCALE;

#[derive(Clone, Debug)]
pub struct FieldKernel {
    pub radius_cells: usize,
    /// `(dx, dy, weight)` for every cell of the kernel disc.
    offsets: Vec<(i32, i32, f32)>,
    z_rand: f32,
    /// `ln z_rand`: the value of a cell with no obstacle nearby.
    pub floor: f32,
    /// `1 / l_max` in fixed-point units.
    inv_max: f32,
}

impl FieldKernel {
    pub fn new(cfg: &FieldConfig, cell_m: f64, log_odds_max: f64) -> FieldKernel {
        let sigma_cells = cfg.sigma_m / cell_m;
        let radius = (2.0 * sigma_cells).ceil().max(1.0) as i32;
        let mut offsets = Vec::new();
        for dy in -radius..=radius {
            for dx in -radius..=radius {
                let d2 = f64::from(dx * dx + dy * dy);
                if d2 <= f64::from(radius * radius) {
                    offsets.push((dx, dy, (-d2 / (2.0 * sigma_cells * sigma_cells)).exp() as f32));
                }
            }
        }
        FieldKernel {
            radius_cells: radius as usize,
            offsets,
            z_rand: cfg.z_rand as f32,
            floor: (cfg.z_rand as f32).ln(),
            inv_max: (1.0 / (log_odds_max * LOG_ODDS_SCALE)) as f32,
        }
    }

    /// `F` at cell `(cx, cy)` of a `w × w` log-odds window; cells outside count as unknown.
    pub fn value_at(&self, log_odds: &[i16], w: usize, cx: usize, cy: usize) -> f32 {
        let mut g = 0.0f32;
        let (cx, cy, wi) = (cx as i64, cy as i64, w as i64);
        for &(dx, dy, k) in &self.offsets {
            let (x, y) = (cx + i64::from(dx), cy + i64::from(dy));
            if x < 0 || y < 0 || x >= wi || y >= wi {
                continue;
            }
            let l = log_odds[(y * wi + x) as usize];
            if l > 0 {
                g = g.max((f32::from(l) * self.inv_max).min(1.0) * k);
            }
        }
        (self.z_rand + (1.0 - self.z_rand) * g).ln()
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
}
