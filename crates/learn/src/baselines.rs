//! Baselines reported beside the Ensemble MLP (docs/design.md §6): the constant bias (the training mean
//! error, [`crate::Predictor::Bias`], nothing to fit) and ridge regression on the same
//! standardised inputs, fitted here in closed form.

use crate::{Error, Result};

/// Ridge regression `min ‖X w − y‖² + λ ‖w‖²` (intercept not penalised) for each output column,
/// on row-major `x` (N × I) and `y` (N × O). Returns `O × (I + 1)` weights, intercept last.
pub(crate) fn fit_ridge(x: &[f32], y: &[f32], inputs: usize, outputs: usize, lambda: f64) -> Result<Vec<f64>> {
    let n = x.len() / inputs;
    let d = inputs + 1;
    // Normal equations A = [X 1]ᵀ[X 1] + λ diag(1..1, 0), B = [X 1]ᵀ Y, accumulated in f64.
    let mut a = vec![0f64; d * d];
    let mut b = vec![0f64; d * outputs];
    let mut row = vec![0f64; d];
    for r in 0..n {
        for i in 0..inputs {
            row[i] = x[r * inputs + i] as f64;
        }
        row[inputs] = 1.0;
        for i in 0..d {
            for j in 0..d {
                a[i * d + j] += row[i] * row[j];
            }
            for o in 0..outputs {
                b[i * outputs + o] += row[i] * y[r * outputs + o] as f64;
            }
        }
    }
    for i in 0..inputs {
        a[i * d + i] += lambda;
    }
    let sol = solve_spd(&mut a, &mut b, d, outputs)?;
    let mut w = vec![0f64; outputs * d];
    for o in 0..outputs {
        for i in 0..d {
            w[o * d + i] = sol[i * outputs + o];
        }
    }
    Ok(w)
}

/// Solves `A X = B` for symmetric positive definite `A` (d × d) by Cholesky; `B` is d × m.
/// Hand-written: 30 lines for a ≤ 100 × 100 system, where faer's generic API would cost more
/// code than it saves.
fn solve_spd(a: &mut [f64], b: &mut [f64], d: usize, m: usize) -> Result<Vec<f64>> {
    for j in 0..d {
        let mut s = a[j * d + j];
        for k in 0..j {
            s -= a[j * d + k] * a[j * d + k];
        }
        if !(s > 1e-12) {
            return Err(Error::Numeric(
                "ridge normal equations are singular (constant inputs?); raise the ridge penalty".into(),
            ));
        }
        let l = s.sqrt();
        a[j * d + j] = l;
        for i in j + 1..d {
            let mut s = a[i * d + j];
            for k in 0..j {
                s -= a[i * d + k] * a[j * d + k];
            }
            a[i * d + j] = s / l;
        }
    }
    for c in 0..m {
        for i in 0..d {
            let mut s = b[i * m + c];
            for k in 0..i {
                s -= a[i * d + k] * b[k * m + c];
            }
            b[i * m + c] = s / a[i * d + i];
        }
        for i in (0..d).rev() {
            let mut s = b[i * m + c];
            for k in i + 1..d {
                s -= a[k * d + i] * b[k * m + c];
            }
            b[i * m + c] = s / a[i * d + i];
        }
    }
    Ok(b.to_vec())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ridge_recovers_a_linear_map() {
        // y0 = 2 x0 − x1 + 0.5, y1 = −3 x1 + 1, exact, tiny λ.
        let mut x = Vec::new();
        let mut y = Vec::new();
        for i in 0..50 {
            let (a, b) = ((i as f32 * 0.37).sin(), (i as f32 * 0.11).cos());
            x.extend([a, b]);
            y.extend([2.0 * a - b + 0.5, -3.0 * b + 1.0]);
        }
        let w = fit_ridge(&x, &y, 2, 2, 1e-9).unwrap();
        let expect = [2.0, -1.0, 0.5, 0.0, -3.0, 1.0];
        for (g, e) in w.iter().zip(expect) {
            assert!((g - e).abs() < 1e-4, "{w:?}");
        }
        // a large penalty shrinks the slopes but not the intercepts
        let w = fit_ridge(&x, &y, 2, 2, 1e6).unwrap();
        assert!(w[0].abs() < 1e-2 && w[1].abs() < 1e-2);
    }
}
