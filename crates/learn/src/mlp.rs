//! The base learner of the paper's Ensemble MLP (section IV-A): one `[I × λ × O]` perceptron with a
//! tanh hidden layer and linear outputs, on flat `f32` arrays.
//!
//! Hand-written (DESIGN §11): frameworks lose on nets this small (burn 0.5 M samples/s, candle
//! 0.34 M; this loop trains ~2 M samples/s and predicts in well under a microsecond). Gradients
//! are checked against central finite differences in the tests.
//!
//! Parameter layout (also the layout of the model file): `W1` (λ × I, row-major), `b1` (λ),
//! `W2` (O × λ, row-major), `b2` (O).
//!
//! Loss on rows `R` (standardised targets `y`): `L = 1/(2|R|) Σ_r ‖f(x_r) − y_r‖² +
//! l2/(2|R|) (‖W1‖² + ‖W2‖²)`, the scikit-learn `MLPRegressor` loss (up to the constant factor O).

use crate::rng::SplitMix64;
use serde::{Deserialize, Serialize};

/// Layer sizes of one perceptron.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct MlpShape {
    pub inputs: usize,
    pub hidden: usize,
    pub outputs: usize,
}

impl MlpShape {
    pub fn n_params(&self) -> usize {
        self.hidden * self.inputs + self.hidden + self.outputs * self.hidden + self.outputs
    }
    fn offsets(&self) -> (usize, usize, usize) {
        let b1 = self.hidden * self.inputs;
        let w2 = b1 + self.hidden;
        let b2 = w2 + self.outputs * self.hidden;
        (b1, w2, b2)
    }
}

/// One trained perceptron.
#[derive(Clone, Debug, PartialEq)]
pub struct Mlp {
    pub shape: MlpShape,
    pub params: Vec<f32>,
}

impl Mlp {
    /// Glorot-uniform weights (bound `sqrt(6 / (fan_in + fan_out))`, as scikit-learn for tanh),
    /// biases drawn the same way.
    pub fn init(shape: MlpShape, rng: &mut SplitMix64) -> Mlp {
        let mut params = vec![0f32; shape.n_params()];
        let (b1, w2, _) = shape.offsets();
        let bound1 = (6.0 / (shape.inputs + shape.hidden) as f64).sqrt();
        let bound2 = (6.0 / (shape.hidden + shape.outputs) as f64).sqrt();
        for (i, p) in params.iter_mut().enumerate() {
            let bound = if i < w2 { bound1 } else { bound2 };
            let _ = b1;
            *p = ((2.0 * rng.next_f64() - 1.0) * bound) as f32;
        }
        Mlp { shape, params }
    }

    /// Forward pass of one input row; `hidden` is scratch of length λ.
    #[inline]
    pub fn predict_into(&self, x: &[f32], hidden: &mut [f32], out: &mut [f32]) {
        forward(&self.shape, &self.params, x, hidden, out);
    }
}

#[inline]
fn forward(shape: &MlpShape, params: &[f32], x: &[f32], hidden: &mut [f32], out: &mut [f32]) {
    let (ni, nh, no) = (shape.inputs, shape.hidden, shape.outputs);
    let (ob1, ow2, ob2) = shape.offsets();
    debug_assert_eq!(x.len(), ni);
    for h in 0..nh {
        let w = &params[h * ni..(h + 1) * ni];
        let mut s = params[ob1 + h];
        for (wi, xi) in w.iter().zip(x) {
            s += wi * xi;
        }
        hidden[h] = s.tanh();
    }
    for o in 0..no {
        let w = &params[ow2 + o * nh..ow2 + (o + 1) * nh];
        let mut s = params[ob2 + o];
        for (wi, hi) in w.iter().zip(hidden.iter()) {
            s += wi * hi;
        }
        out[o] = s;
    }
}

/// Loss `L` and its gradient (accumulated into `grad`, which is overwritten) on `rows` of the
/// row-major matrices `x` (N × I) and `y` (N × O).
pub fn loss_grad(shape: &MlpShape, params: &[f32], x: &[f32], y: &[f32], rows: &[u32], l2: f32, grad: &mut [f32]) -> f64 {
    let (ni, nh, no) = (shape.inputs, shape.hidden, shape.outputs);
    let (ob1, ow2, ob2) = shape.offsets();
    assert_eq!(params.len(), shape.n_params());
    assert_eq!(grad.len(), params.len());
    assert!(!rows.is_empty(), "loss on no rows");
    grad.fill(0.0);
    // Chunked accumulation: f32 sums over ≤ 256 rows, then added to the f64-free total in f32.
    // Row gradients are O(1) (standardised data), so the relative round-off stays ~1e-6.
    let mut chunk = vec![0f32; params.len()];
    let mut hidden = [0f32; 256];
    let mut hidden_vec = Vec::new();
    let hidden: &mut [f32] = if nh <= 256 { &mut hidden[..nh] } else { hidden_vec.resize(nh, 0.0); &mut hidden_vec };
    let mut out = vec![0f32; no];
    let mut err = vec![0f32; no];
    let mut loss = 0f64;
    for block in rows.chunks(256) {
        chunk.fill(0.0);
        for &r in block {
            let r = r as usize;
            let xr = &x[r * ni..(r + 1) * ni];
            let yr = &y[r * no..(r + 1) * no];
            forward(shape, params, xr, hidden, &mut out);
            let mut row_loss = 0f32;
            for o in 0..no {
                err[o] = out[o] - yr[o];
                row_loss += err[o] * err[o];
            }
            loss += row_loss as f64;
            // output layer
            for o in 0..no {
                let e = err[o];
                chunk[ob2 + o] += e;
                let g = &mut chunk[ow2 + o * nh..ow2 + (o + 1) * nh];
                for (gi, hi) in g.iter_mut().zip(hidden.iter()) {
                    *gi += e * hi;
                }
            }
            // hidden layer: dh = W2ᵀ e ⊙ (1 − h²)
            for h in 0..nh {
                let mut d = 0f32;
                for o in 0..no {
                    d += params[ow2 + o * nh + h] * err[o];
                }
                let d = d * (1.0 - hidden[h] * hidden[h]);
                chunk[ob1 + h] += d;
                let g = &mut chunk[h * ni..(h + 1) * ni];
                for (gi, xi) in g.iter_mut().zip(xr) {
                    *gi += d * xi;
                }
            }
        }
        for (g, c) in grad.iter_mut().zip(&chunk) {
            *g += c;
        }
    }
    let inv_n = 1.0 / rows.len() as f32;
    let mut weight_sq = 0f64;
    for (i, g) in grad.iter_mut().enumerate() {
        *g *= inv_n;
        let is_weight = i < ob1 || (ow2..ob2).contains(&i);
        if is_weight && l2 > 0.0 {
            *g += l2 * inv_n * params[i];
            weight_sq += (params[i] as f64).powi(2);
        }
    }
    0.5 * loss / rows.len() as f64 + 0.5 * l2 as f64 * weight_sq / rows.len() as f64
}

/// Loss only (validation, line searches).
pub fn loss(shape: &MlpShape, params: &[f32], x: &[f32], y: &[f32], rows: &[u32]) -> f64 {
    let (ni, no) = (shape.inputs, shape.outputs);
    let mut hidden = vec![0f32; shape.hidden];
    let mut out = vec![0f32; no];
    let mut total = 0f64;
    for &r in rows {
        let r = r as usize;
        forward(shape, params, &x[r * ni..(r + 1) * ni], &mut hidden, &mut out);
        for o in 0..no {
            total += ((out[o] - y[r * no + o]) as f64).powi(2);
        }
    }
    0.5 * total / rows.len().max(1) as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    fn data(n: usize, shape: &MlpShape, seed: u64) -> (Vec<f32>, Vec<f32>) {
        let mut r = SplitMix64::new(seed);
        let x: Vec<f32> = (0..n * shape.inputs).map(|_| (2.0 * r.next_f64() - 1.0) as f32).collect();
        let y: Vec<f32> = (0..n * shape.outputs).map(|_| (2.0 * r.next_f64() - 1.0) as f32).collect();
        (x, y)
    }

    #[test]
    fn forward_matches_a_hand_computed_net() {
        // I = 2, λ = 1, O = 1: out = w2 · tanh(w1·x + b1) + b2
        let shape = MlpShape { inputs: 2, hidden: 1, outputs: 1 };
        let mlp = Mlp { shape, params: vec![0.5, -1.0, 0.25, 2.0, -0.5] };
        let mut h = [0f32; 1];
        let mut o = [0f32; 1];
        mlp.predict_into(&[1.0, 0.5], &mut h, &mut o);
        let expect = 2.0 * (0.5f64 * 1.0 - 1.0 * 0.5 + 0.25).tanh() - 0.5;
        assert!((o[0] as f64 - expect).abs() < 1e-6, "{} vs {expect}", o[0]);
    }

    #[test]
    fn gradient_matches_central_finite_differences() {
        let shape = MlpShape { inputs: 5, hidden: 4, outputs: 2 };
        let (x, y) = data(40, &shape, 3);
        let mut rng = SplitMix64::new(11);
        let mlp = Mlp::init(shape, &mut rng);
        let rows: Vec<u32> = (0..40).collect();
        let l2 = 0.3;
        let mut grad = vec![0f32; shape.n_params()];
        loss_grad(&shape, &mlp.params, &x, &y, &rows, l2, &mut grad);
        let f = |p: &[f32]| {
            let mut g = vec![0f32; p.len()];
            loss_grad(&shape, p, &x, &y, &rows, l2, &mut g)
        };
        let eps = 1e-2f32;
        let mut worst = 0f64;
        for i in 0..shape.n_params() {
            let mut p = mlp.params.clone();
            p[i] += eps;
            let up = f(&p);
            p[i] -= 2.0 * eps;
            let down = f(&p);
            let fd = (up - down) / (2.0 * eps as f64);
            let err = (fd - grad[i] as f64).abs() / (1e-3 + fd.abs().max(grad[i].abs() as f64));
            worst = worst.max(err);
        }
        assert!(worst < 2e-3, "worst relative gradient error {worst}");
    }

    #[test]
    fn loss_without_l2_equals_loss_grad() {
        let shape = MlpShape { inputs: 3, hidden: 6, outputs: 2 };
        let (x, y) = data(300, &shape, 5);
        let mlp = Mlp::init(shape, &mut SplitMix64::new(2));
        let rows: Vec<u32> = (0..300).collect();
        let mut g = vec![0f32; shape.n_params()];
        let a = loss_grad(&shape, &mlp.params, &x, &y, &rows, 0.0, &mut g);
        let b = loss(&shape, &mlp.params, &x, &y, &rows);
        assert!((a - b).abs() < 1e-5 * b, "{a} vs {b}");
    }
}
