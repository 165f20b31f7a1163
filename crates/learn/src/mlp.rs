//! The base learner of the paper's Ensemble MLP (section IV-A): one `[I × λ × O]` perceptron with a
//! tanh hidden layer and linear outputs, on flat `f32` arrays.
//!
//! Hand-written (docs/design.md §11): frameworks lose on nets this small. The hot loops (forward pass,
//! fused forward + backward) are in the crate's kernels (`kernels/`), on a lane-padded copy of
//! the parameters with fused multiply-adds (AVX2 + FMA or AVX-512 chosen at run time, same bits
//! on every machine). Gradients are checked against central finite differences in the tests.
//!
//! Parameter layout (also the layout of the model file, numpy style `h = tanh(x @ W1 + b1)`,
//! `y = h @ W2 + b2`): `W1` (I × λ, row-major), `b1` (λ), `W2` (λ × O, row-major), `b2` (O).
//!
//! `tanh` is Eigen's rational approximation (max error ~1e-7 on f32), used in
//! training and prediction alike: libm's `tanhf` cost 20–40 ns a call, more than the rest of a
//! [30 × 25 × 2] forward pass.
//!
//! Loss on rows `R` (standardised targets `y`): `L = 1/(2|R|) Σ_r ‖f(x_r) − y_r‖² +
//! l2/(2|R|) (‖W1‖² + ‖W2‖²)`, the scikit-learn `MLPRegressor` loss (up to the constant factor O).

use crate::kernels::{self, Batch, Packing};
use serde::{Deserialize, Serialize};
use slamcorr_geom::SplitMix64;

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
    /// Numpy layout (see the module doc).
    params: Vec<f32>,
    /// The same parameters in the kernels' layout.
    packed: Vec<f32>,
    packing: Packing,
}

impl Mlp {
    /// A perceptron from parameters in numpy layout. Panics unless `params` has
    /// `shape.n_params()` values, `1 ≤ λ ≤ 64` and `1 ≤ O ≤ 8` (callers validate user data).
    pub fn new(shape: MlpShape, params: Vec<f32>) -> Mlp {
        let packing = Packing::new(shape.inputs, shape.hidden, shape.outputs);
        let packed = packing.pack(&params);
        Mlp { shape, params, packed, packing }
    }

    /// From parameters in the kernels' layout.
    pub(crate) fn from_packed(packing: Packing, packed: Vec<f32>) -> Mlp {
        let params = packing.unpack(&packed);
        let shape = MlpShape { inputs: packing.inputs, hidden: packing.hidden, outputs: packing.outputs };
        Mlp { shape, params, packed, packing }
    }

    /// Glorot-uniform weights (bound `sqrt(6 / (fan_in + fan_out))`, as scikit-learn for tanh),
    /// biases drawn the same way.
    pub(crate) fn init(shape: MlpShape, rng: &mut SplitMix64) -> Mlp {
        let mut params = vec![0f32; shape.n_params()];
        let (_, w2, _) = shape.offsets();
        let bound1 = (6.0 / (shape.inputs + shape.hidden) as f64).sqrt();
        let bound2 = (6.0 / (shape.hidden + shape.outputs) as f64).sqrt();
        for (i, p) in params.iter_mut().enumerate() {
            let bound = if i < w2 { bound1 } else { bound2 };
            *p = ((2.0 * rng.next_f64() - 1.0) * bound) as f32;
        }
        Mlp::new(shape, params)
    }

    /// Parameters in numpy layout.
    pub fn params(&self) -> &[f32] {
        &self.params
    }

    /// Parameters in the kernels' layout.
    pub(crate) fn packed(&self) -> &[f32] {
        &self.packed
    }

    pub(crate) fn packing(&self) -> Packing {
        self.packing
    }

    /// Forward pass of one input row (`I` values) into `out` (`O` values).
    #[inline]
    pub fn predict_into(&self, x: &[f32], out: &mut [f32]) {
        self.packing.forward(&self.packed, x, out);
    }
}

/// Loss `L` (module doc) and its gradient (overwritten into `grad`), both in the packed layout of
/// `pk`, on the batch `b` ([`Packing::batch`]; the tests' reference: training reads the two parts
/// where it needs them).
#[cfg(test)]
pub(crate) fn loss_grad(pk: &Packing, params: &[f32], b: Batch, l2: f32, grad: &mut [f32]) -> f64 {
    let sq = self::grad(pk, params, b, l2, grad);
    penalised_loss(pk, params, sq, l2, b.rows.len())
}

/// The gradient of the loss `L` alone (Adam's minibatches, which never read the loss: the
/// penalty's sum of squares is a chain of dependent `f64` additions over every weight); returns
/// the rows' sum of squared errors.
pub(crate) fn grad(pk: &Packing, params: &[f32], b: Batch, l2: f32, grad: &mut [f32]) -> f64 {
    assert!(!b.rows.is_empty(), "loss on no rows");
    let sq = pk.sq_error_grad(params, b, grad);
    finish_grad(pk, params, l2, b.rows.len(), grad);
    sq
}

/// The loss `L` from the rows' sum of squared errors `sq` over `n` rows (module doc).
pub(crate) fn penalised_loss(pk: &Packing, params: &[f32], sq: f64, l2: f32, n: usize) -> f64 {
    let mut weight_sq = 0f64;
    if l2 > 0.0 {
        for range in pk.weight_ranges() {
            for w in &params[range] {
                weight_sq += (*w as f64).powi(2);
            }
        }
    }
    0.5 * sq / n as f64 + 0.5 * l2 as f64 * weight_sq / n as f64
}

/// Turns the half-gradient sum of `n` rows (packed) into the gradient of `L`: the average, plus
/// the penalty's gradient on the weights.
pub(crate) fn finish_grad(pk: &Packing, params: &[f32], l2: f32, n: usize, grad: &mut [f32]) {
    let inv_n = 1.0 / n as f32;
    let penalty = if l2 > 0.0 { Some(l2 * inv_n) } else { None };
    for range in pk.weight_ranges() {
        kernels::scale(&mut grad[range.clone()], inv_n, penalty.map(|c| (c, &params[range])));
    }
    for range in pk.bias_ranges() {
        kernels::scale(&mut grad[range], inv_n, None);
    }
}

/// Loss without the penalty (validation, line searches), packed parameters.
pub(crate) fn loss(pk: &Packing, params: &[f32], b: Batch) -> f64 {
    0.5 * pk.sq_error(params, b) / b.rows.len().max(1) as f64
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
        // I = 2, λ = 1, O = 1: out = w2 · tanh(w1·x + b1) + b2 (layout W1 I × λ: [0.5, -1.0])
        let shape = MlpShape { inputs: 2, hidden: 1, outputs: 1 };
        let mlp = Mlp::new(shape, vec![0.5, -1.0, 0.25, 2.0, -0.5]);
        let mut o = [0f32; 1];
        mlp.predict_into(&[1.0, 0.5], &mut o);
        let expect = 2.0 * (0.5f64 * 1.0 - 1.0 * 0.5 + 0.25).tanh() - 0.5;
        assert!((o[0] as f64 - expect).abs() < 1e-6, "{} vs {expect}", o[0]);
    }

    #[test]
    fn gradient_matches_central_finite_differences() {
        let shape = MlpShape { inputs: 5, hidden: 4, outputs: 3 };
        let (x, y) = data(40, &shape, 3);
        let mut rng = SplitMix64::new(11);
        let mlp = Mlp::init(shape, &mut rng);
        let rows: Vec<u32> = (0..40).collect();
        let l2 = 0.3;
        let pk = mlp.packing();
        let mut grad = vec![0f32; pk.len()];
        loss_grad(&pk, mlp.packed(), pk.batch(&x, &y, &rows), l2, &mut grad);
        let f = |p: &[f32]| {
            let mut g = vec![0f32; p.len()];
            loss_grad(&pk, p, pk.batch(&x, &y, &rows), l2, &mut g)
        };
        let eps = 1e-2f32;
        let mut worst = 0f64;
        for i in 0..pk.len() {
            let mut p = mlp.packed().to_vec();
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
    fn weights_are_input_major() {
        // I = 2, λ = 2, O = 1 with only W1[1][0] set: h0 = tanh(x1), h1 = 0; y = W2[0][0] h0.
        let shape = MlpShape { inputs: 2, hidden: 2, outputs: 1 };
        let mut params = vec![0f32; shape.n_params()];
        params[2] = 0.7; // W1[1][0]
        params[6] = 2.0; // W2[0][0]
        let mlp = Mlp::new(shape, params);
        let mut o = [0f32; 1];
        mlp.predict_into(&[5.0, 0.5], &mut o);
        assert!((o[0] as f64 - 2.0 * 0.35f64.tanh()).abs() < 1e-6, "{o:?}");
    }

    #[test]
    fn loss_without_l2_equals_loss_grad() {
        let shape = MlpShape { inputs: 3, hidden: 6, outputs: 2 };
        let (x, y) = data(300, &shape, 5);
        let mlp = Mlp::init(shape, &mut SplitMix64::new(2));
        let rows: Vec<u32> = (0..300).collect();
        let pk = mlp.packing();
        let mut g = vec![0f32; pk.len()];
        let batch = pk.batch(&x, &y, &rows);
        let a = loss_grad(&pk, mlp.packed(), batch, 0.0, &mut g);
        let b = loss(&pk, mlp.packed(), batch);
        assert!((a - b).abs() < 1e-5 * b, "{a} vs {b}");
    }
}
