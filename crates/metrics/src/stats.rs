//! Summary statistics of an error array with the semantics of evo's `PE.get_all_statistics`
//! (evo 1.38.1, `evo/core/metrics.py`): rmse, mean, median, std, min, max, sse, where `std` is
//! numpy's `np.std` (population, ddof = 0) and `median` is numpy's (mean of the two middle values
//! for an even count).

/// evo's statistics of one error array (units of the array).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Stats {
    pub n: usize,
    /// `sqrt(sse / n)`.
    pub rmse: f64,
    pub mean: f64,
    pub median: f64,
    /// Population standard deviation (numpy `np.std`, ddof = 0).
    pub std: f64,
    pub min: f64,
    pub max: f64,
    /// Sum of squared errors.
    pub sse: f64,
}

/// evo's statistics of `values`. An empty slice gives `n = 0` and NaN everywhere (as numpy does);
/// the metrics of this crate never produce one.
pub fn stats(values: &[f64]) -> Stats {
    let n = values.len();
    if n == 0 {
        return Stats {
            n,
            rmse: f64::NAN,
            mean: f64::NAN,
            median: f64::NAN,
            std: f64::NAN,
            min: f64::NAN,
            max: f64::NAN,
            sse: f64::NAN,
        };
    }
    let nf = n as f64;
    let sse: f64 = values.iter().map(|v| v * v).sum();
    let mean = values.iter().sum::<f64>() / nf;
    let var = values.iter().map(|v| (v - mean) * (v - mean)).sum::<f64>() / nf;
    let mut min = f64::INFINITY;
    let mut max = f64::NEG_INFINITY;
    for &v in values {
        min = min.min(v);
        max = max.max(v);
    }
    Stats { n, rmse: (sse / nf).sqrt(), mean, median: median(values), std: var.sqrt(), min, max, sse }
}

/// numpy's median: the middle value, or the mean of the two middle values for an even count.
/// NaNs sort last (`total_cmp`), as numpy's sort does.
fn median(values: &[f64]) -> f64 {
    let mut sorted = values.to_vec();
    sorted.sort_by(f64::total_cmp);
    let n = sorted.len();
    if n % 2 == 1 {
        sorted[n / 2]
    } else {
        (sorted[n / 2 - 1] + sorted[n / 2]) / 2.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_abs_diff_eq;

    #[test]
    fn hand_computed_statistics() {
        // values 1, 2, 4, 5: mean 3, deviations ±1, ±2 → var (1+1+4+4)/4 = 2.5, sse 46.
        let s = stats(&[4.0, 1.0, 5.0, 2.0]);
        assert_eq!(s.n, 4);
        assert_abs_diff_eq!(s.mean, 3.0, epsilon = 1e-15);
        assert_abs_diff_eq!(s.median, 3.0, epsilon = 1e-15);
        assert_abs_diff_eq!(s.std, 2.5f64.sqrt(), epsilon = 1e-15);
        assert_abs_diff_eq!(s.sse, 46.0, epsilon = 1e-12);
        assert_abs_diff_eq!(s.rmse, (46.0f64 / 4.0).sqrt(), epsilon = 1e-15);
        assert_eq!((s.min, s.max), (1.0, 5.0));
    }

    #[test]
    fn odd_count_median_is_the_middle_value() {
        let s = stats(&[3.0, -1.0, 10.0]);
        assert_eq!(s.median, 3.0);
        assert_abs_diff_eq!(s.mean, 4.0, epsilon = 1e-15);
    }

    #[test]
    fn empty_is_nan_not_a_panic() {
        let s = stats(&[]);
        assert_eq!(s.n, 0);
        assert!(s.rmse.is_nan() && s.median.is_nan());
    }
}
