//! Variable projection (Golub & Pereyra 1973, Kaufman 1975) for the separable least-squares
//! structure of one perceptron (DESIGN §6; BENCHMARKS.md, "Training 5 × [30 × 25 × 2] on 17k
//! frames"): the outputs are linear in `θ = (W2, b2)` given the hidden activations, so every
//! evaluation of the objective first solves `θ` exactly and L-BFGS ([`crate::optim`]) runs on
//! `W1, b1` alone over the reduced objective `L̃(W1, b1) = min_θ L(W1, b1, θ)`.
//!
//! With `Ã = [tanh(X W1 + b1), 1]` (the fitting rows `R`, `λ + 1` columns) the minimiser of the
//! trainer's loss ([`crate::mlp`]: squared error plus `l2/(2|R|)` times the squared weights, `W2`
//! penalised and `b2` not) solves `(ÃᵀÃ + l2 D) θ = ÃᵀY`, `D = diag(1, …, 1, 0)`: an
//! `(λ + 1) × (λ + 1)` system per evaluation, `ÃᵀÃ` an `f32` faer product, the Cholesky
//! factorisation in `f64`. Since `∂L/∂θ = 0` at the minimiser, the gradient of `L̃` equals the
//! full gradient with respect to `W1, b1` there (Kaufman's result), so the packed kernel computes
//! it unchanged and the output-layer entries are dropped. Deterministic: every product and
//! factorisation runs sequentially in a fixed order.

use crate::mlp::tanh_fast;
use crate::packed::Packing;
use faer::dyn_stack::{MemBuffer, MemStack, StackReq};
use faer::linalg::cholesky::llt::{factor, solve};
use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, MatRef, Par};

/// The exact output layer of one member's fitting rows.
pub(crate) struct OutputSolve {
    pk: Packing,
    l2: f64,
    /// The fitting rows' inputs (`|R| × I`) and targets (`|R| × O`), column-major.
    xs: Mat<f32>,
    ys: Mat<f32>,
    /// `Ã`, `|R| × (λ + 1)`.
    a: Mat<f32>,
    gram: Mat<f32>,
    rhs32: Mat<f32>,
    m: Mat<f64>,
    rhs: Mat<f64>,
    buf: MemBuffer,
}

impl OutputSolve {
    /// For the rows `rows` of the row-major `x` (N × I) and `y` (N × O).
    pub(crate) fn new(pk: Packing, x: &[f32], y: &[f32], rows: &[u32], l2: f32) -> OutputSolve {
        let (ni, nh, no) = (pk.shape.inputs, pk.shape.hidden, pk.shape.outputs);
        let n = rows.len();
        let xs = Mat::from_fn(n, ni, |r, i| x[rows[r] as usize * ni + i]);
        let ys = Mat::from_fn(n, no, |r, o| y[rows[r] as usize * no + o]);
        let mut a = Mat::zeros(n, nh + 1);
        a.col_mut(nh).fill(1.0);
        let scratch = factor::cholesky_in_place_scratch::<f64>(nh + 1, Par::Seq, Default::default())
            .or(solve::solve_in_place_scratch::<f64>(nh + 1, no, Par::Seq));
        OutputSolve {
            pk,
            l2: l2 as f64,
            xs,
            ys,
            a,
            gram: Mat::zeros(nh + 1, nh + 1),
            rhs32: Mat::zeros(nh + 1, no),
            m: Mat::zeros(nh + 1, nh + 1),
            rhs: Mat::zeros(nh + 1, no),
            buf: MemBuffer::new(scratch.or(StackReq::EMPTY)),
        }
    }

    /// First packed index of the output layer (`W2`, `b2` and their padding follow it).
    pub(crate) fn output_start(&self) -> usize {
        (self.pk.shape.inputs + 1) * self.pk.lanes
    }

    /// Overwrites the output layer of the packed parameters `p` with the minimiser of the loss
    /// given their `W1, b1` (module doc); leaves it unchanged when the system is not positive
    /// definite (non-finite activations).
    pub(crate) fn solve(&mut self, p: &mut [f32]) {
        let (ni, nh, no) = (self.pk.shape.inputs, self.pk.shape.hidden, self.pk.shape.outputs);
        let mut w = self.pk.unpack(p);
        let w1 = MatRef::from_column_major_slice(&w[..ni * nh], nh, ni).transpose();
        matmul(self.a.as_mut().subcols_mut(0, nh), Accum::Replace, self.xs.as_ref(), w1, 1.0, Par::Seq);
        for h in 0..nh {
            let col = self.a.col_mut(h).try_as_col_major_mut().expect("contiguous column").as_slice_mut();
            activate(col, w[ni * nh + h]);
        }
        matmul(self.gram.as_mut(), Accum::Replace, self.a.transpose(), self.a.as_ref(), 1.0, Par::Seq);
        matmul(self.rhs32.as_mut(), Accum::Replace, self.a.transpose(), self.ys.as_ref(), 1.0, Par::Seq);
        for j in 0..=nh {
            for i in 0..=nh {
                self.m[(i, j)] = self.gram[(i, j)] as f64;
            }
            if j < nh {
                self.m[(j, j)] += self.l2;
            }
            for o in 0..no {
                self.rhs[(j, o)] = self.rhs32[(j, o)] as f64;
            }
        }
        if factor::cholesky_in_place(
            self.m.as_mut(),
            Default::default(),
            Par::Seq,
            MemStack::new(&mut self.buf),
            Default::default(),
        )
        .is_err()
        {
            return;
        }
        solve::solve_in_place(self.m.as_ref(), self.rhs.as_mut(), Par::Seq, MemStack::new(&mut self.buf));
        let uw2 = ni * nh + nh;
        for h in 0..=nh {
            for o in 0..no {
                let v = self.rhs[(h, o)];
                if !v.is_finite() {
                    return;
                }
                w[uw2 + h * no + o] = v as f32;
            }
        }
        p.copy_from_slice(&self.pk.pack(&w));
    }
}

/// `v ← tanh(v + b)` ([`tanh_fast`]), in fused multiply-adds instructions when the machine has
/// them (the same bits as the portable `mul_add`, which is a library call without them).
fn activate(v: &mut [f32], b: f32) {
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma") {
        #[target_feature(enable = "avx2,fma")]
        unsafe fn fma(v: &mut [f32], b: f32) {
            v.iter_mut().for_each(|x| *x = tanh_fast(*x + b));
        }
        // SAFETY: the features were detected at run time.
        return unsafe { fma(v, b) };
    }
    v.iter_mut().for_each(|x| *x = tanh_fast(*x + b));
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mlp::{loss_grad, Mlp, MlpShape};
    use crate::rng::SplitMix64;

    fn setup() -> (Packing, Vec<f32>, Vec<f32>, Vec<u32>, Vec<f32>) {
        let shape = MlpShape { inputs: 4, hidden: 5, outputs: 2 };
        let mut r = SplitMix64::new(6);
        let x: Vec<f32> = (0..60 * 4).map(|_| (2.0 * r.next_f64() - 1.0) as f32).collect();
        let y: Vec<f32> = (0..60 * 2).map(|_| (2.0 * r.next_f64() - 1.0) as f32).collect();
        let rows: Vec<u32> = (0..60).map(|_| r.below(60) as u32).collect();
        let mlp = Mlp::init(shape, &mut r);
        (mlp.packing(), x, y, rows, mlp.packed().to_vec())
    }

    #[test]
    fn the_solved_output_layer_zeroes_its_gradient() {
        let (pk, x, y, rows, mut p) = setup();
        let l2 = 0.5;
        let mut vp = OutputSolve::new(pk, &x, &y, &rows, l2);
        let mut g = vec![0f32; p.len()];
        let before = loss_grad(&pk, &p, &x, &y, &rows, l2, &mut g);
        vp.solve(&mut p);
        let after = loss_grad(&pk, &p, &x, &y, &rows, l2, &mut g);
        assert!(after < before, "{after} after {before}");
        let worst = g[vp.output_start()..].iter().fold(0f32, |m, v| m.max(v.abs()));
        assert!(worst < 1e-5, "output-layer gradient {worst}");
    }

    #[test]
    fn reduced_gradient_matches_central_finite_differences() {
        let (pk, x, y, rows, p0) = setup();
        let l2 = 0.5;
        let mut vp = OutputSolve::new(pk, &x, &y, &rows, l2);
        let mut reduced = |p: &[f32], g: &mut [f32]| {
            let mut q = p.to_vec();
            vp.solve(&mut q);
            loss_grad(&pk, &q, &x, &y, &rows, l2, g)
        };
        let mut g = vec![0f32; p0.len()];
        reduced(&p0, &mut g);
        let mut scratch = vec![0f32; p0.len()];
        let eps = 1e-2f32;
        let mut worst = 0f64;
        for i in 0..(pk.shape.inputs + 1) * pk.lanes {
            if i % pk.lanes >= pk.shape.hidden {
                continue; // padding
            }
            let mut p = p0.clone();
            p[i] += eps;
            let up = reduced(&p, &mut scratch);
            p[i] -= 2.0 * eps;
            let down = reduced(&p, &mut scratch);
            let fd = (up - down) / (2.0 * eps as f64);
            worst = worst.max((fd - g[i] as f64).abs() / (1e-3 + fd.abs().max(g[i].abs() as f64)));
        }
        assert!(worst < 5e-3, "worst relative reduced-gradient error {worst}");
    }
}
