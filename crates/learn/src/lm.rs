//! Levenberg–Marquardt training of one perceptron (Levenberg 1944, Marquardt 1963, with
//! Nielsen's 1999 damping update): the second-order optimiser issue 6 asks to measure beside
//! Adam and L-BFGS (DESIGN §6; BENCHMARKS.md, "Training 5 × [30 × 25 × 2] on 17k frames").
//!
//! Each iteration, with the parameters `w` in numpy layout ([`crate::mlp`], no padding, `n`
//! values):
//! 1. the full-batch loss `L` and gradient `g` on the fitting rows `R` (the packed kernels);
//! 2. the Gauss–Newton matrix `H = JₛᵀJₛ / |S| + l2/|R|` (the penalty on the weights only), `Jₛ`
//!    the Jacobian of the outputs on a subsample `S` of `lm_rows` fitting rows drawn from the
//!    member's generator (all of `R`, in order, when it has no more rows). `JₛᵀJₛ` is the lower
//!    triangle of an `f32` matrix product by faer (the cost, `|S| · O · n²`, is why the curvature
//!    is subsampled: the gradient is cheap, the curvature is not);
//! 3. the step solves `(H + μ diag H) δ = −g` by a Cholesky factorisation in `f64` (faer,
//!    sequential: members already train in parallel); `w + δ` is taken when the loss falls, and
//!    the damping follows the ratio `ρ` of the actual to the predicted decrease
//!    `−(gᵀδ + ½ δᵀHδ)`: `μ ← μ · max(1/3, 1 − (2ρ − 1)³)` on success, `μ ← μν, ν ← 2ν` and a new
//!    factorisation of the same `H` on failure (at most [`MAX_TRIALS`] per iteration).
//!
//! One iteration counts as one epoch for early stopping. Deterministic for a seed: the subsample
//! comes from the member's generator, every product and factorisation runs in a fixed order.

use crate::mlp::{loss_grad, tanh_fast, Mlp, MlpShape};
use crate::optim::{MemberReport, OptimConfig, Stopper};
use crate::rng::SplitMix64;
use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::cholesky::llt::{factor, solve};
use faer::linalg::matmul::triangular::{matmul, BlockStructure};
use faer::{Accum, Mat, MatRef, Par};

/// Damping increases tried per iteration before giving up.
pub const MAX_TRIALS: usize = 12;

/// Starting damping `μ` (relative to `diag H`).
const MU0: f64 = 1e-3;

/// Row `k · O + o` of `jt` (row-major, `n` values a row: `Jᵀ` column-major) gets the gradient of
/// output `o` of row `rows[k]` with respect to the numpy-layout parameters `w`:
/// `∂W1[i][h] = x_i d_h`, `∂b1[h] = d_h` with `d_h = W2[h][o] (1 − a_h²)`, `∂W2[h][o] = a_h`,
/// `∂b2[o] = 1`, every other entry 0.
pub fn jacobian(shape: MlpShape, w: &[f32], x: &[f32], rows: &[u32], jt: &mut [f32]) {
    let (ni, nh, no) = (shape.inputs, shape.hidden, shape.outputs);
    let n = shape.n_params();
    let (ub1, uw2, ub2) = (ni * nh, ni * nh + nh, ni * nh + nh + nh * no);
    assert_eq!(jt.len(), rows.len() * no * n);
    jt.fill(0.0);
    let mut a = vec![0f32; nh];
    for (k, &r) in rows.iter().enumerate() {
        let xr = &x[r as usize * ni..(r as usize + 1) * ni];
        a.copy_from_slice(&w[ub1..ub1 + nh]);
        for (i, xi) in xr.iter().enumerate() {
            for (ah, wh) in a.iter_mut().zip(&w[i * nh..(i + 1) * nh]) {
                *ah += xi * *wh;
            }
        }
        a.iter_mut().for_each(|v| *v = tanh_fast(*v));
        for o in 0..no {
            let row = &mut jt[(k * no + o) * n..(k * no + o + 1) * n];
            for h in 0..nh {
                let d = w[uw2 + h * no + o] * (1.0 - a[h] * a[h]);
                row[ub1 + h] = d;
                row[uw2 + h * no + o] = a[h];
            }
            let (w1, rest) = row.split_at_mut(ni * nh);
            for (i, xi) in xr.iter().enumerate() {
                for h in 0..nh {
                    w1[i * nh + h] = xi * rest[h];
                }
            }
            row[ub2 + o] = 1.0;
        }
    }
}

/// The damped Gauss–Newton matrix of a subsample and its Cholesky factor (module doc, step 2
/// and 3), in numpy layout; shared by [`levenberg_marquardt`] and the preconditioned L-BFGS
/// ([`crate::optim::Optimizer::LbfgsGn`]).
pub(crate) struct Curvature {
    shape: MlpShape,
    /// Unpacked index → packed index.
    to_packed: Vec<usize>,
    is_weight: Vec<bool>,
    penalty: f64,
    rows: Vec<u32>,
    jt: Vec<f32>,
    h32: Mat<f32>,
    /// `diag H` (penalty included).
    diag: Vec<f64>,
    a: Mat<f64>,
    rhs: Mat<f64>,
    buf: MemBuffer,
}

impl Curvature {
    pub(crate) fn new(init: &Mlp, fit_rows: usize, lm_rows: usize, l2: f32) -> Curvature {
        let (shape, pk) = (init.shape, init.packing());
        let n = shape.n_params();
        let marks: Vec<f32> = (1..=n).map(|j| j as f32).collect();
        let mut to_packed = vec![0usize; n];
        for (pi, v) in pk.pack(&marks).iter().enumerate() {
            if *v > 0.0 {
                to_packed[*v as usize - 1] = pi;
            }
        }
        let is_weight = to_packed.iter().map(|&pi| pk.is_weight(pi)).collect();
        let sub = lm_rows.clamp(1, fit_rows.max(1));
        Curvature {
            shape,
            to_packed,
            is_weight,
            penalty: l2 as f64 / fit_rows.max(1) as f64,
            rows: vec![0; sub],
            jt: vec![0f32; sub * shape.outputs * n],
            h32: Mat::zeros(n, n),
            diag: vec![0f64; n],
            a: Mat::zeros(n, n),
            rhs: Mat::zeros(n, 1),
            buf: MemBuffer::new(
                factor::cholesky_in_place_scratch::<f64>(n, Par::Seq, Default::default()).or(StackReq::EMPTY),
            ),
        }
    }

    /// `H` at the numpy-layout parameters `w` on a fresh subsample of `fit_rows` (all of them,
    /// in order, when there are no more than `lm_rows`).
    pub(crate) fn compute(&mut self, w: &[f32], x: &[f32], fit_rows: &[u32], rng: &mut SplitMix64) {
        let sub = self.rows.len();
        if sub < fit_rows.len() {
            for r in self.rows.iter_mut() {
                *r = fit_rows[rng.below(fit_rows.len())];
            }
        } else {
            self.rows.copy_from_slice(&fit_rows[..sub]);
        }
        let n = self.shape.n_params();
        jacobian(self.shape, w, x, &self.rows, &mut self.jt);
        let jtr = MatRef::from_column_major_slice(&self.jt, n, sub * self.shape.outputs);
        matmul(
            self.h32.as_mut(),
            BlockStructure::TriangularLower,
            Accum::Replace,
            jtr,
            BlockStructure::Rectangular,
            jtr.transpose(),
            BlockStructure::Rectangular,
            1.0 / sub as f32,
            Par::Seq,
        );
        for i in 0..n {
            self.diag[i] = self.h32[(i, i)] as f64 + if self.is_weight[i] { self.penalty } else { 0.0 };
        }
    }

    /// Factors `H + μ diag H`; false when it is not positive definite.
    pub(crate) fn factor(&mut self, mu: f64) -> bool {
        let n = self.diag.len();
        let floor = 1e-9 * self.diag.iter().copied().fold(0.0, f64::max).max(1e-30);
        for j in 0..n {
            for i in j + 1..n {
                self.a[(i, j)] = self.h32[(i, j)] as f64;
            }
            self.a[(j, j)] = self.diag[j] + mu * self.diag[j].max(floor);
        }
        factor::cholesky_in_place(
            self.a.as_mut(),
            Default::default(),
            Par::Seq,
            MemStack::new(&mut self.buf),
            Default::default(),
        )
        .is_ok()
    }

    /// `v ← (H + μ diag H)⁻¹ v` with the last factorisation; `v` in numpy layout, or in the
    /// packed layout (padding untouched) when `packed`.
    pub(crate) fn solve(&mut self, v: &mut [f64], packed: bool) {
        let n = self.diag.len();
        for j in 0..n {
            self.rhs[(j, 0)] = v[if packed { self.to_packed[j] } else { j }];
        }
        solve::solve_in_place(self.a.as_ref(), self.rhs.as_mut(), Par::Seq, MemStack::new(&mut self.buf));
        for j in 0..n {
            v[if packed { self.to_packed[j] } else { j }] = self.rhs[(j, 0)];
        }
    }

    /// `δᵀHδ` (undamped, penalty included).
    fn quad(&self, d: &[f64]) -> f64 {
        let mut quad = 0f64;
        for j in 0..d.len() {
            let mut col = 0f64;
            for i in j + 1..d.len() {
                col += self.h32[(i, j)] as f64 * d[i];
            }
            quad += d[j] * (2.0 * col + self.diag[j] * d[j]);
        }
        quad
    }
}

/// Trains one perceptron from `init` on `fit_rows` (see the module doc), keeping the parameters
/// with the lowest loss on `val_rows` (or the last ones when `val_rows` is empty).
pub fn levenberg_marquardt(
    init: Mlp,
    x: &[f32],
    y: &[f32],
    fit_rows: &[u32],
    val_rows: &[u32],
    cfg: &OptimConfig,
    rng: &mut SplitMix64,
) -> (Mlp, MemberReport) {
    let (mlp, report, _) = lm_phase(init, x, y, fit_rows, val_rows, cfg, rng);
    (mlp, report)
}

/// [`levenberg_marquardt`], also returning the last damping `μ`.
pub(crate) fn lm_phase(
    init: Mlp,
    x: &[f32],
    y: &[f32],
    fit_rows: &[u32],
    val_rows: &[u32],
    cfg: &OptimConfig,
    rng: &mut SplitMix64,
) -> (Mlp, MemberReport, f64) {
    let pk = init.packing();
    let n = init.shape.n_params();
    let mut curv = Curvature::new(&init, fit_rows.len(), cfg.lm_rows, cfg.l2);
    let mut w = init.params().to_vec();
    let mut gp = vec![0f32; pk.len()];
    let mut p = pk.pack(&w);
    let mut f = loss_grad(&pk, &p, x, y, fit_rows, cfg.l2, &mut gp);
    let mut g = pk.unpack(&gp);
    let (mut mu, mut nu) = (MU0, 2.0f64);
    let mut stop = Stopper::new(&p);
    let mut trial = vec![0f32; n];
    let mut d = vec![0f64; n];
    let mut epochs = 0;
    'outer: for iter in 1..=cfg.max_epochs {
        epochs = iter;
        curv.compute(&w, x, fit_rows, rng);
        let mut accepted = false;
        for _ in 0..MAX_TRIALS {
            if !curv.factor(mu) {
                mu *= nu;
                nu *= 2.0;
                continue;
            }
            for (di, gi) in d.iter_mut().zip(&g) {
                *di = -(*gi as f64);
            }
            curv.solve(&mut d, false);
            let predicted = -(d.iter().zip(&g).map(|(di, gi)| di * *gi as f64).sum::<f64>() + 0.5 * curv.quad(&d));
            for ((t, wi), di) in trial.iter_mut().zip(&w).zip(&d) {
                *t = (*wi as f64 + di) as f32;
            }
            let pt = pk.pack(&trial);
            let f_new = loss_grad(&pk, &pt, x, y, fit_rows, cfg.l2, &mut gp);
            if f_new.is_finite() && f_new < f && predicted > 0.0 {
                let rho = (f - f_new) / predicted;
                mu *= (1.0 - (2.0 * rho - 1.0).powi(3)).max(1.0 / 3.0);
                nu = 2.0;
                std::mem::swap(&mut w, &mut trial);
                p = pt;
                g = pk.unpack(&gp);
                let converged = (f - f_new) <= 1e-12 * f.abs().max(1e-12);
                f = f_new;
                accepted = true;
                if converged {
                    stop.check(&pk, &p, x, y, val_rows, iter, cfg);
                    break 'outer;
                }
                break;
            }
            mu *= nu;
            nu *= 2.0;
        }
        if !accepted || stop.check(&pk, &p, x, y, val_rows, iter, cfg) {
            break;
        }
    }
    stop.finish(&pk, x, y, val_rows, fit_rows);
    let report = MemberReport { epochs, best_epoch: stop.best_epoch, best_val_loss: stop.best_loss };
    (Mlp::from_packed(pk, stop.best), report, mu)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mlp::loss;

    #[test]
    fn jacobian_matches_central_finite_differences() {
        let shape = MlpShape { inputs: 4, hidden: 5, outputs: 2 };
        let mut r = SplitMix64::new(4);
        let x: Vec<f32> = (0..3 * 4).map(|_| (2.0 * r.next_f64() - 1.0) as f32).collect();
        let mlp = Mlp::init(shape, &mut r);
        let n = shape.n_params();
        let rows = [2u32, 0, 1];
        let mut jt = vec![0f32; rows.len() * 2 * n];
        jacobian(shape, mlp.params(), &x, &rows, &mut jt);
        let out = |w: &[f32], k: usize| {
            let m = Mlp::new(shape, w.to_vec());
            let mut o = [0f32; 2];
            m.predict_into(&x[rows[k] as usize * 4..rows[k] as usize * 4 + 4], &mut o);
            o
        };
        let eps = 1e-2f32;
        let mut worst = 0f64;
        for k in 0..rows.len() {
            for j in 0..n {
                let mut w = mlp.params().to_vec();
                w[j] += eps;
                let up = out(&w, k);
                w[j] -= 2.0 * eps;
                let down = out(&w, k);
                for o in 0..2 {
                    let fd = (up[o] as f64 - down[o] as f64) / (2.0 * eps as f64);
                    let an = jt[(k * 2 + o) * n + j] as f64;
                    worst = worst.max((fd - an).abs() / (1e-3 + fd.abs().max(an.abs())));
                }
            }
        }
        assert!(worst < 2e-3, "worst relative Jacobian error {worst}");
    }

    fn problem() -> (Vec<f32>, Vec<f32>, MlpShape) {
        let mut r = SplitMix64::new(9);
        let (mut x, mut y) = (Vec::new(), Vec::new());
        for _ in 0..1200 {
            let a = (4.0 * r.next_f64() - 2.0) as f32;
            let b = (2.0 * r.next_f64() - 1.0) as f32;
            x.extend([a, b]);
            y.extend([a.sin() * b, a * b]);
        }
        (x, y, MlpShape { inputs: 2, hidden: 8, outputs: 2 })
    }

    fn run(lm_rows: usize, seed: u64, epochs: usize) -> (Mlp, MemberReport) {
        let (x, y, shape) = problem();
        let fit: Vec<u32> = (0..1000).collect();
        let val: Vec<u32> = (1000..1200).collect();
        let cfg = OptimConfig { max_epochs: epochs, patience: 20, lm_rows, ..Default::default() };
        let mut rng = SplitMix64::new(seed);
        let init = Mlp::init(shape, &mut rng);
        levenberg_marquardt(init, &x, &y, &fit, &val, &cfg, &mut rng)
    }

    #[test]
    fn fits_a_smooth_function_full_and_subsampled() {
        let (x, y, _) = problem();
        let val: Vec<u32> = (1000..1200).collect();
        for lm_rows in [5000, 300] {
            let (mlp, rep) = run(lm_rows, 1, 100);
            let l = loss(&mlp.packing(), mlp.packed(), &x, &y, &val);
            assert!(l < 2e-3, "lm_rows {lm_rows}: val loss {l} ({rep:?})");
        }
    }

    #[test]
    fn the_training_loss_falls_every_iteration() {
        let (x, y, shape) = problem();
        let fit: Vec<u32> = (0..1000).collect();
        let mut last = f64::INFINITY;
        for epochs in 1..8 {
            let cfg = OptimConfig { max_epochs: epochs, lm_rows: 200, ..Default::default() };
            let mut rng = SplitMix64::new(3);
            let init = Mlp::init(shape, &mut rng);
            let (mlp, _) = levenberg_marquardt(init, &x, &y, &fit, &[], &cfg, &mut rng);
            let l = loss(&mlp.packing(), mlp.packed(), &x, &y, &fit);
            assert!(l < last, "epoch {epochs}: {l} after {last}");
            last = l;
        }
    }

    #[test]
    fn is_deterministic_for_a_seed() {
        let a = run(300, 7, 15);
        let b = run(300, 7, 15);
        assert_eq!(a.0.params(), b.0.params());
        assert_eq!(a.1, b.1);
        assert_ne!(run(300, 8, 15).0.params(), a.0.params());
    }
}
