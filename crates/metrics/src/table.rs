//! The seed paper's error table (Tables II–V, VII; docs/design.md §3): per component MAE, RMSE and the
//! signed mean MSD, and, for a corrected estimate against the raw one on the same track,
//! NMAE = MAE′/MAE, NRMSE = RMSE′/RMSE (in %) and dMSD = |MSD′| − |MSD|.

use crate::FrameErrors;

/// MAE, RMSE and MSD of one error component (units of the input, SI in this crate).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ComponentStats {
    pub n: usize,
    /// mean |e|
    pub mae: f64,
    /// sqrt(mean e²)
    pub rmse: f64,
    /// mean e (signed: the bias)
    pub msd: f64,
}

/// MAE, RMSE and MSD of `values`; NaN for an empty slice.
pub fn component_stats(values: &[f64]) -> ComponentStats {
    let n = values.len();
    let nf = n as f64;
    let (mut abs, mut sq, mut sum) = (0.0, 0.0, 0.0);
    for &v in values {
        abs += v.abs();
        sq += v * v;
        sum += v;
    }
    ComponentStats { n, mae: abs / nf, rmse: (sq / nf).sqrt(), msd: sum / nf }
}

/// The paper's table for one estimate: along-track (`ε.x`), heading and lateral components.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ErrorTable {
    /// Number of frame errors (poses − 1).
    pub frames: usize,
    pub lin_m: ComponentStats,
    pub rot_rad: ComponentStats,
    pub lateral_m: ComponentStats,
}

pub fn error_table(errors: &FrameErrors) -> ErrorTable {
    ErrorTable {
        frames: errors.len(),
        lin_m: component_stats(&errors.lin_m()),
        rot_rad: component_stats(&errors.rot_rad()),
        lateral_m: component_stats(&errors.lateral_m()),
    }
}

/// A corrected estimate against the raw one (same track, same component).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Relative {
    /// 100 · MAE′ / MAE
    pub nmae_pct: f64,
    /// 100 · RMSE′ / RMSE
    pub nrmse_pct: f64,
    /// |MSD′| − |MSD|, in the unit of the stats (negative: the correction reduced the bias).
    pub dmsd: f64,
}

/// `corrected` relative to `raw`. A raw MAE or RMSE of 0 gives an infinite or NaN ratio.
pub fn compare(raw: &ComponentStats, corrected: &ComponentStats) -> Relative {
    Relative {
        nmae_pct: 100.0 * corrected.mae / raw.mae,
        nrmse_pct: 100.0 * corrected.rmse / raw.rmse,
        dmsd: corrected.msd.abs() - raw.msd.abs(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_abs_diff_eq;
    use slamcorr_geom::Pose2;

    #[test]
    fn component_stats_by_hand() {
        // e = 3, −4, 1: MAE 8/3, RMSE sqrt(26/3), MSD 0.
        let s = component_stats(&[3.0, -4.0, 1.0]);
        assert_eq!(s.n, 3);
        assert_abs_diff_eq!(s.mae, 8.0 / 3.0, epsilon = 1e-15);
        assert_abs_diff_eq!(s.rmse, (26.0f64 / 3.0).sqrt(), epsilon = 1e-15);
        assert_abs_diff_eq!(s.msd, 0.0, epsilon = 1e-15);
    }

    #[test]
    fn table_uses_x_theta_and_y() {
        let errors = FrameErrors { errors: vec![Pose2::new(0.1, 0.01, -0.002), Pose2::new(-0.3, 0.03, 0.004)] };
        let t = error_table(&errors);
        assert_eq!(t.frames, 2);
        assert_abs_diff_eq!(t.lin_m.mae, 0.2, epsilon = 1e-15);
        assert_abs_diff_eq!(t.lin_m.msd, -0.1, epsilon = 1e-15);
        assert_abs_diff_eq!(t.lateral_m.msd, 0.02, epsilon = 1e-15);
        assert_abs_diff_eq!(t.rot_rad.rmse, (0.00001f64).sqrt(), epsilon = 1e-15);
    }

    #[test]
    fn compare_reproduces_table_ii_dmsd() {
        // docs/design.md §3: SLAM MSD −0.13, +dS MSD 0.021 gives dMSD −0.109.
        let raw = ComponentStats { n: 1, mae: 2.0, rmse: 4.0, msd: -0.13 };
        let corrected = ComponentStats { n: 1, mae: 1.0, rmse: 3.0, msd: 0.021 };
        let r = compare(&raw, &corrected);
        assert_abs_diff_eq!(r.dmsd, -0.109, epsilon = 1e-15);
        assert_abs_diff_eq!(r.nmae_pct, 50.0, epsilon = 1e-12);
        assert_abs_diff_eq!(r.nrmse_pct, 75.0, epsilon = 1e-12);
    }
}
