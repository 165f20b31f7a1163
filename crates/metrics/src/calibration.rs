//! Whether a predicted uncertainty means anything: the ensemble spread of a correction
//! (docs/design.md §6) against the error left in the corrected frame. A useful spread ranks the
//! frames by their error: [`spearman`] is the rank correlation of the two, and [`calibration`]
//! adds a binned table (quantile bins of the spread: mean spread, mean |error|, count), the data
//! of a calibration figure. A spread that predicts nothing has a rank correlation near 0 and a
//! flat table, whatever its scale; the scale itself is not judged here (the ensemble spread is
//! not a calibrated standard deviation, the bins show how far off it is).

use crate::{Error, Result};
use serde::{Deserialize, Serialize};

/// One quantile bin of the spread. Units are the component's (`lin_m`: metres, `rot_rad`:
/// radians).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CalibrationBin {
    /// Mean predicted spread of the bin's frames.
    pub mean_spread: f64,
    /// Mean |error| of the same frames.
    pub mean_abs_error: f64,
    pub count: usize,
}

/// The calibration of one component's spread.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Calibration {
    /// Spearman's rank correlation of spread and |error|; `None` when either is constant (a
    /// baseline model's spread is 0 everywhere), where it is undefined.
    pub spearman: Option<f64>,
    /// Quantile bins of the spread, from the smallest spreads up.
    pub bins: Vec<CalibrationBin>,
}

/// The calibration of a correction's spread per component (`eval --spread`, JSON key `spread`):
/// along-track (`lin_m`, the spread's x against `|ε.x|`) and heading (`rot_rad`, θ against
/// `|ε.θ|`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SpreadCalibration {
    /// Frames scored (corrected frames with ground truth).
    pub frames: usize,
    pub lin_m: Calibration,
    pub rot_rad: Calibration,
}

/// Ranks 1..=n of `v`, ties taking the average of the ranks they span.
fn ranks(v: &[f64]) -> Vec<f64> {
    let mut order: Vec<usize> = (0..v.len()).collect();
    order.sort_by(|&a, &b| v[a].total_cmp(&v[b]));
    let mut out = vec![0.0; v.len()];
    let mut i = 0;
    while i < order.len() {
        let mut j = i + 1;
        while j < order.len() && v[order[j]] == v[order[i]] {
            j += 1;
        }
        // positions i..j (0-based) hold ranks i+1..=j: their mean is (i + 1 + j) / 2
        let rank = (i + 1 + j) as f64 / 2.0;
        for &k in &order[i..j] {
            out[k] = rank;
        }
        i = j;
    }
    out
}

/// Spearman's rank correlation of `a` and `b` (equal lengths, finite values): the Pearson
/// correlation of their ranks, ties by average rank. `None` with fewer than two values or when
/// either side is constant.
pub fn spearman(a: &[f64], b: &[f64]) -> Option<f64> {
    assert_eq!(a.len(), b.len(), "spearman: the two series pair value by value");
    if a.len() < 2 {
        return None;
    }
    let (ra, rb) = (ranks(a), ranks(b));
    // Both rank series have the mean (n + 1) / 2.
    let mean = (a.len() + 1) as f64 / 2.0;
    let (mut sab, mut saa, mut sbb) = (0.0, 0.0, 0.0);
    for (x, y) in ra.iter().zip(&rb) {
        let (dx, dy) = (x - mean, y - mean);
        sab += dx * dy;
        saa += dx * dx;
        sbb += dy * dy;
    }
    (saa > 0.0 && sbb > 0.0).then(|| sab / (saa * sbb).sqrt())
}

/// The calibration of `spread` (≥ 0) as a predictor of `abs_error` (≥ 0), frame by frame:
/// Spearman's correlation and `bins` quantile bins of the spread (fewer when there are fewer
/// frames): the frames sorted by spread (ties in frame order) and cut into `bins` runs whose
/// sizes differ by at most one, so equal spreads may straddle two bins.
pub fn calibration(abs_error: &[f64], spread: &[f64], bins: usize) -> Result<Calibration> {
    let what = "spread calibration";
    if abs_error.len() != spread.len() {
        return Err(Error::LengthMismatch { what, reference: abs_error.len(), estimate: spread.len() });
    }
    if abs_error.len() < 2 {
        return Err(Error::TooFewPoses { what, needed: 2, got: abs_error.len() });
    }
    if bins == 0 {
        return Err(Error::InvalidParameter { name: "bins", value: 0.0, why: "at least one bin" });
    }
    for (v, why) in [(abs_error, "an |error| is finite and ≥ 0"), (spread, "a spread is finite and ≥ 0")] {
        if let Some(&x) = v.iter().find(|x| !(x.is_finite() && **x >= 0.0)) {
            return Err(Error::InvalidParameter { name: "spread calibration input", value: x, why });
        }
    }
    let n = spread.len();
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| spread[a].total_cmp(&spread[b]));
    let bins = bins.min(n);
    let table = (0..bins)
        .map(|i| {
            let run = &order[i * n / bins..(i + 1) * n / bins];
            let mean = |v: &[f64]| run.iter().map(|&k| v[k]).sum::<f64>() / run.len() as f64;
            CalibrationBin { mean_spread: mean(spread), mean_abs_error: mean(abs_error), count: run.len() }
        })
        .collect();
    Ok(Calibration { spearman: spearman(spread, abs_error), bins: table })
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_abs_diff_eq;

    #[test]
    fn ties_take_the_average_rank() {
        assert_eq!(ranks(&[10.0, 20.0, 20.0, 5.0, 20.0]), vec![2.0, 4.0, 4.0, 1.0, 4.0]);
    }

    #[test]
    fn spearman_of_a_hand_computed_case_with_ties() {
        // a = [1, 2, 2, 3, 4] has ranks [1, 2.5, 2.5, 4, 5]; b = [2, 1, 4, 3, 3] ranks [2, 1, 5, 3.5, 3.5].
        // Deviations from the mean rank 3: a [-2, -0.5, -0.5, 1, 2], b [-1, -2, 2, 0.5, 0.5];
        // Σ da·db = 2 + 1 − 1 + 0.5 + 1 = 3.5, Σ da² = 4 + 0.25 + 0.25 + 1 + 4 = 9.5,
        // Σ db² = 1 + 4 + 4 + 0.25 + 0.25 = 9.5: ρ = 3.5 / 9.5.
        let rho = spearman(&[1.0, 2.0, 2.0, 3.0, 4.0], &[2.0, 1.0, 4.0, 3.0, 3.0]).unwrap();
        assert_abs_diff_eq!(rho, 3.5 / 9.5, epsilon = 1e-15);
        // Without ties it is 1 − 6 Σ d² / (n (n² − 1)): ranks [1,2,3,4] and [2,1,4,3], Σ d² = 4,
        // ρ = 1 − 24 / 60 = 0.6.
        assert_abs_diff_eq!(spearman(&[1.0, 2.0, 3.0, 4.0], &[0.2, 0.1, 9.0, 5.0]).unwrap(), 0.6, epsilon = 1e-15);
        // Monotone in either direction, whatever the scale.
        assert_eq!(spearman(&[1.0, 2.0, 3.0], &[1e-9, 1.0, 1e9]), Some(1.0));
        assert_eq!(spearman(&[1.0, 2.0, 3.0], &[3.0, 2.0, 1.0]), Some(-1.0));
        // Undefined: a constant side, or a single value.
        assert_eq!(spearman(&[0.0, 0.0, 0.0], &[1.0, 2.0, 3.0]), None);
        assert_eq!(spearman(&[1.0], &[1.0]), None);
    }

    #[test]
    fn quantile_bins_of_the_spread() {
        // Seven frames into three bins of 2, 2, 3 frames (cuts at 7/3 and 14/3), by spread.
        let spread = [0.7, 0.1, 0.3, 0.2, 0.6, 0.5, 0.4];
        let error = [7.0, 1.0, 3.0, 2.0, 6.0, 5.0, 4.0];
        let c = calibration(&error, &spread, 3).unwrap();
        assert_eq!(c.spearman, Some(1.0));
        let counts: Vec<usize> = c.bins.iter().map(|b| b.count).collect();
        assert_eq!(counts, vec![2, 2, 3]);
        assert_abs_diff_eq!(c.bins[0].mean_spread, 0.15, epsilon = 1e-15);
        assert_abs_diff_eq!(c.bins[0].mean_abs_error, 1.5, epsilon = 1e-15);
        assert_abs_diff_eq!(c.bins[1].mean_abs_error, 3.5, epsilon = 1e-15);
        assert_abs_diff_eq!(c.bins[2].mean_spread, 0.6, epsilon = 1e-15);
        assert_abs_diff_eq!(c.bins[2].mean_abs_error, 6.0, epsilon = 1e-15);
        // More bins than frames: one frame a bin.
        assert_eq!(calibration(&error[..2], &spread[..2], 10).unwrap().bins.len(), 2);
    }

    #[test]
    fn unusable_inputs_are_errors() {
        assert!(matches!(calibration(&[1.0, 2.0], &[1.0], 10), Err(Error::LengthMismatch { .. })));
        assert!(matches!(calibration(&[1.0], &[1.0], 10), Err(Error::TooFewPoses { got: 1, .. })));
        assert!(matches!(calibration(&[1.0, 2.0], &[1.0, 2.0], 0), Err(Error::InvalidParameter { name: "bins", .. })));
        let e = calibration(&[1.0, 2.0], &[1.0, f64::NAN], 10).unwrap_err().to_string();
        assert!(e.contains("a spread is finite and ≥ 0"), "{e}");
        let e = calibration(&[-1.0, 2.0], &[1.0, 2.0], 10).unwrap_err().to_string();
        assert!(e.contains("an |error| is finite and ≥ 0"), "{e}");
    }
}
