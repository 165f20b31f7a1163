//! The hot loops of the perceptron ([`crate::mlp`], paper section IV-A): the forward pass of one
//! row and the fused forward + backward pass of a block of rows, on a lane-padded parameter
//! layout, in fused multiply-adds, compiled twice: for AVX2 + FMA (chosen at run time with
//! `is_x86_feature_detected!`) and portable; the gradient and the ensemble's forward passes
//! have a third copy in AVX-512 intrinsics (`packed512.rs`, [`Simd`]).
//!
//! Hand-written because this is the measured hot loop of both training and online correction
//! (DESIGN §11: frameworks lose on nets this small): the hidden layer lives in registers as
//! `[f32; L]` (`L` = λ rounded up to 8, at most [`MAX_HIDDEN`]), every input adds one broadcast
//! multiply-add per 8 hidden units.
//!
//! Packed layout (`L` lanes, padding zero): `W1` `I × L` (input-major), `b1` `L`, `W2` `O × L`
//! (output-major, so each output is one dot product), `b2` `O`. Zero padding stays zero under
//! training: its gradient is exactly 0 (the padded units' activation `tanh(0) = 0` and their
//! outgoing weights are 0), and Adam's and L-BFGS's updates of a zero gradient are 0.
//!
//! Determinism: every sum is a fixed sequence of `f32::mul_add` (IEEE 754 fused multiply-add,
//! exactly rounded) per lane; lanes mix only in the fixed reduction tree of `dot_lanes`. So the
//! AVX2 path, the portable path (a software `fma` on x86-64 CPUs without FMA: same bits, slower)
//! and any vector width the compiler picks give the same bits on every machine.

use crate::mlp::{tanh_fast, MlpShape};

/// Calls `$f::<L>` for a lane count (a multiple of 8 up to [`MAX_HIDDEN`]).
macro_rules! by_lanes {
    ($lanes:expr, $f:ident, ($($a:expr),*)) => {
        match $lanes {
            8 => $f::<8>($($a),*),
            16 => $f::<16>($($a),*),
            24 => $f::<24>($($a),*),
            32 => $f::<32>($($a),*),
            40 => $f::<40>($($a),*),
            48 => $f::<48>($($a),*),
            56 => $f::<56>($($a),*),
            64 => $f::<64>($($a),*),
            l => unreachable!("{l} lanes"),
        }
    };
}

/// Calls `$f::<V>` for `V` registers of 16 lanes (1–4: `packed512.rs`).
#[cfg(target_arch = "x86_64")]
macro_rules! by_vectors {
    ($v:expr, $($f:ident)::+, ($($a:expr),*)) => {
        match $v {
            1 => $($f)::+::<1>($($a),*),
            2 => $($f)::+::<2>($($a),*),
            3 => $($f)::+::<3>($($a),*),
            4 => $($f)::+::<4>($($a),*),
            v => unreachable!("{v} registers"),
        }
    };
}

/// Largest hidden layer the kernels support (lanes are dispatched at compile time).
pub const MAX_HIDDEN: usize = 64;

/// Rows per partial gradient sum (`f32` sums over at most this many rows, then added up).
const BLOCK_ROWS: usize = 256;

/// Offsets of the packed parameter vector of a shape.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Packing {
    pub shape: MlpShape,
    /// λ rounded up to a multiple of 8.
    pub lanes: usize,
}

impl Packing {
    pub fn new(shape: MlpShape) -> Packing {
        assert!(
            (1..=MAX_HIDDEN).contains(&shape.hidden),
            "{} hidden units (kernels support 1..={MAX_HIDDEN})",
            shape.hidden
        );
        assert!((1..=MAX_OUTPUTS).contains(&shape.outputs), "{} outputs", shape.outputs);
        Packing { shape, lanes: shape.hidden.div_ceil(8) * 8 }
    }
    pub fn len(&self) -> usize {
        let (ni, no, l) = (self.shape.inputs, self.shape.outputs, self.lanes);
        ni * l + l + no * l + no
    }
    pub fn is_empty(&self) -> bool {
        false
    }
    fn b1(&self) -> usize {
        self.shape.inputs * self.lanes
    }
    fn w2(&self) -> usize {
        self.b1() + self.lanes
    }
    fn b2(&self) -> usize {
        self.w2() + self.shape.outputs * self.lanes
    }
    /// The packed ranges of the weights (`W1`, `W2`: penalised by L2).
    pub fn weight_ranges(&self) -> [std::ops::Range<usize>; 2] {
        [0..self.b1(), self.w2()..self.b2()]
    }
    /// The packed ranges of the biases (`b1`, `b2`).
    pub fn bias_ranges(&self) -> [std::ops::Range<usize>; 2] {
        [self.b1()..self.w2(), self.b2()..self.len()]
    }
    /// Whether packed index `i` is a weight (penalised by L2), not a bias.
    pub fn is_weight(&self, i: usize) -> bool {
        i < self.b1() || (self.w2()..self.b2()).contains(&i)
    }

    /// Numpy layout ([`crate::mlp`]: `W1` I × λ, `b1`, `W2` λ × O, `b2`) → packed.
    pub fn pack(&self, params: &[f32]) -> Vec<f32> {
        let (ni, nh, no, l) = (self.shape.inputs, self.shape.hidden, self.shape.outputs, self.lanes);
        assert_eq!(params.len(), self.shape.n_params());
        let mut p = vec![0f32; self.len()];
        for i in 0..ni {
            p[i * l..i * l + nh].copy_from_slice(&params[i * nh..(i + 1) * nh]);
        }
        let (ub1, uw2, ub2) = (ni * nh, ni * nh + nh, ni * nh + nh + nh * no);
        p[self.b1()..self.b1() + nh].copy_from_slice(&params[ub1..ub1 + nh]);
        for h in 0..nh {
            for o in 0..no {
                p[self.w2() + o * l + h] = params[uw2 + h * no + o];
            }
        }
        p[self.b2()..].copy_from_slice(&params[ub2..]);
        p
    }

    /// Packed → numpy layout (drops the padding).
    pub fn unpack(&self, p: &[f32]) -> Vec<f32> {
        let (ni, nh, no, l) = (self.shape.inputs, self.shape.hidden, self.shape.outputs, self.lanes);
        assert_eq!(p.len(), self.len());
        let mut params = Vec::with_capacity(self.shape.n_params());
        for i in 0..ni {
            params.extend_from_slice(&p[i * l..i * l + nh]);
        }
        params.extend_from_slice(&p[self.b1()..self.b1() + nh]);
        for h in 0..nh {
            for o in 0..no {
                params.push(p[self.w2() + o * l + h]);
            }
        }
        params.extend_from_slice(&p[self.b2()..]);
        params
    }

    /// Forward pass of one input row into `out` (O values).
    #[inline]
    pub fn forward(&self, p: &[f32], x: &[f32], out: &mut [f32]) {
        debug_assert_eq!(p.len(), self.len());
        assert_eq!(x.len(), self.shape.inputs);
        let no = self.shape.outputs;
        by_lanes!(self.lanes, forward_sel, (p, x, &mut out[..no]))
    }

    /// [`Packing::forward`] of several perceptrons of this shape stored back to back in `p`
    /// (`members × len()` values) on the same row; `out` gets `members × O` values, member-major.
    /// Same bits as [`Packing::forward`] member by member, faster.
    #[inline]
    pub fn forward_many(&self, p: &[f32], x: &[f32], out: &mut [f32]) {
        assert!(!p.is_empty() && p.len() % self.len() == 0, "{} values for perceptrons of {}", p.len(), self.len());
        assert_eq!(x.len(), self.shape.inputs);
        let n = p.len() / self.len() * self.shape.outputs;
        #[cfg(target_arch = "x86_64")]
        if self.lanes % 16 == 0 && simd_level() == Simd::Avx512 {
            // SAFETY: the CPU has AVX-512F and FMA (`simd_level`); `p` is whole packings of this
            // shape (asserted), `x` has its inputs, `out[..n]` its outputs.
            return unsafe {
                by_vectors!(self.lanes / 16, crate::packed512::forward_many, (p, self.len(), x, &mut out[..n]))
            };
        }
        by_lanes!(self.lanes, forward_many_sel, (p, self.len(), x, &mut out[..n]))
    }

    /// [`Packing::forward`] through the portable copy (tests: both copies give the same bits).
    #[cfg(test)]
    pub(crate) fn forward_portable(&self, p: &[f32], x: &[f32], out: &mut [f32]) {
        let no = self.shape.outputs;
        by_lanes!(self.lanes, forward_impl, (p, x, &mut out[..no]))
    }

    /// `Σ_r ‖f(x_r) − y_r‖²` over `rows`, and its half-gradient sum `Σ_r ∂(½‖e_r‖²)/∂p` written
    /// into `grad` (packed, overwritten). No averaging, no L2: [`crate::mlp`] adds those.
    pub fn sq_error_grad(&self, p: &[f32], x: &[f32], y: &[f32], rows: &[u32], grad: &mut [f32]) -> f64 {
        self.sq_error_grad_with(p, x, y, rows, grad, simd_level())
    }

    /// [`Packing::sq_error_grad`] through the copy `level` (at most the CPU's: tests compare
    /// every copy the CPU runs).
    fn sq_error_grad_with(&self, p: &[f32], x: &[f32], y: &[f32], rows: &[u32], grad: &mut [f32], level: Simd) -> f64 {
        let level = level.min(simd_level());
        assert_eq!(p.len(), self.len());
        assert_eq!(grad.len(), self.len());
        grad.fill(0.0);
        let mut block = vec![0f32; self.len()];
        let mut total = 0f64;
        for rows in rows.chunks(BLOCK_ROWS) {
            block.fill(0.0);
            total += self.grad_block(level, p, x, y, rows, &mut block);
            for (g, b) in grad.iter_mut().zip(&block) {
                *g += b;
            }
        }
        total
    }

    /// One block of [`Packing::sq_error_grad_with`] (`block` zeroed) through the copy `level`.
    fn grad_block(&self, level: Simd, p: &[f32], x: &[f32], y: &[f32], rows: &[u32], block: &mut [f32]) -> f64 {
        let (ni, no) = (self.shape.inputs, self.shape.outputs);
        #[cfg(target_arch = "x86_64")]
        match level {
            // SAFETY (both): the CPU runs `level` (capped by `simd_level`); `p` and `block` are
            // packings of this shape (asserted by the caller); rows out of `x` or `y` panic in
            // the kernels' slicing.
            Simd::Avx512 if self.lanes % 16 == 0 => {
                return unsafe { by_vectors!(self.lanes / 16, crate::packed512::grad, (p, x, y, rows, ni, no, block)) };
            }
            Simd::Avx512 | Simd::Avx2 => {
                return unsafe { by_lanes!(self.lanes, grad_fma, (p, x, y, rows, ni, no, block)) }
            }
            Simd::Portable => {}
        }
        by_lanes!(self.lanes, grad_impl, (p, x, y, rows, ni, no, block))
    }

    /// `Σ_r ‖f(x_r) − y_r‖²` over `rows`.
    pub fn sq_error(&self, p: &[f32], x: &[f32], y: &[f32], rows: &[u32]) -> f64 {
        assert_eq!(p.len(), self.len());
        let (ni, no) = (self.shape.inputs, self.shape.outputs);
        by_lanes!(self.lanes, loss_sel, (p, x, y, rows, ni, no))
    }
}

pub(crate) const MAX_OUTPUTS: usize = 8;

/// Which copy of the kernels runs (all give the same bits). Ordered: a CPU that runs a copy runs
/// the ones before it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Simd {
    /// Portable code (`f32::mul_add`: a hardware fma on aarch64, a software one on x86-64
    /// CPUs without FMA).
    Portable,
    /// x86-64 with AVX2 and FMA (Haswell, 2013, and later): the lane loops, vectorised by the
    /// compiler.
    Avx2,
    /// x86-64 with AVX-512F as well (Skylake-SP, 2017, and later): the gradient and the
    /// ensemble's forward passes of hidden layers of 16, 32, 48 or 64 lanes in intrinsics
    /// (`packed512.rs`; the compiler's own AVX-512 vectorisation of the lane loops gathers
    /// and scatters, 3.5× slower than the AVX2 copy); the AVX2 copy for the other widths.
    Avx512,
}

/// The detected copy; the environment variable `SLAMCORR_SIMD=portable` or `avx2` caps it
/// (benchmarks, and checking that all give the same bits). Read once.
#[inline]
pub fn simd_level() -> Simd {
    static LEVEL: std::sync::OnceLock<Simd> = std::sync::OnceLock::new();
    *LEVEL.get_or_init(|| {
        let cap = match std::env::var("SLAMCORR_SIMD").as_deref() {
            Ok("portable") => Simd::Portable,
            Ok("avx2") => Simd::Avx2,
            _ => Simd::Avx512,
        };
        #[cfg(target_arch = "x86_64")]
        {
            if std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma") {
                let top = if std::is_x86_feature_detected!("avx512f") { Simd::Avx512 } else { Simd::Avx2 };
                return top.min(cap);
            }
        }
        Simd::Portable
    })
}

#[inline(always)]
fn lanes<const L: usize>(v: &[f32]) -> &[f32; L] {
    v[..L].try_into().expect("L lanes")
}

/// Hidden pre-activations `b1 + Σ_i x_i W1[i]` (then `a = tanh(·)`, padding 0). Two partial sums (even and odd
/// inputs, `h = (b1 + Σ_even) + Σ_odd`) halve the chain of dependent multiply-adds, which bounds
/// the latency of a row.
#[inline(always)]
fn preact_impl<const L: usize>(p: &[f32], x: &[f32]) -> [f32; L] {
    let ni = x.len();
    let (w1, rest) = p.split_at(ni * L);
    let mut h = *lanes::<L>(rest);
    let mut odd = [0f32; L];
    // Pairs of inputs as exact chunks: the indices are provably in bounds (no checks in the loop).
    let (wp, xp) = (w1.chunks_exact(2 * L), x.chunks_exact(2));
    let (w_last, x_last) = (wp.remainder(), xp.remainder());
    for (w, xq) in wp.zip(xp) {
        let (x0, x1) = (xq[0], xq[1]);
        for j in 0..L {
            h[j] = w[j].mul_add(x0, h[j]);
            odd[j] = w[L + j].mul_add(x1, odd[j]);
        }
    }
    if let [xl] = x_last {
        for j in 0..L {
            h[j] = w_last[j].mul_add(*xl, h[j]);
        }
    }
    for j in 0..L {
        h[j] += odd[j];
    }
    h
}

#[inline(always)]
fn hidden_impl<const L: usize>(p: &[f32], x: &[f32]) -> [f32; L] {
    let mut h = preact_impl::<L>(p, x);
    for v in h.iter_mut() {
        *v = tanh_fast(*v);
    }
    h
}

/// `w · a` over `L` lanes: eight per-lane sums over the blocks of 8, then a fixed tree.
#[inline(always)]
fn dot_lanes<const L: usize>(w: &[f32; L], a: &[f32; L]) -> f32 {
    let mut s = [0f32; 8];
    for b in 0..L / 8 {
        for k in 0..8 {
            s[k] = w[8 * b + k].mul_add(a[8 * b + k], s[k]);
        }
    }
    ((s[0] + s[4]) + (s[2] + s[6])) + ((s[1] + s[5]) + (s[3] + s[7]))
}

/// Linear outputs `out_o = b2_o + W2[o] · a`.
#[inline(always)]
fn output_impl<const L: usize>(p: &[f32], ni: usize, a: &[f32; L], out: &mut [f32]) {
    let w2 = ni * L + L;
    let b2 = w2 + out.len() * L;
    for (o, v) in out.iter_mut().enumerate() {
        *v = p[b2 + o] + dot_lanes(lanes::<L>(&p[w2 + o * L..]), a);
    }
}

#[inline(always)]
fn forward_impl<const L: usize>(p: &[f32], x: &[f32], out: &mut [f32]) {
    let a = hidden_impl::<L>(p, x);
    output_impl::<L>(p, x.len(), &a, out);
}

/// [`forward_impl`] of `members` perceptrons stored back to back (`stride` values each) on the
/// same row, outputs member-major. The tanh of up to eight members runs as one batch: its
/// polynomial is a long chain of dependent operations, which one member's two or four vectors
/// cannot hide. Same bits as [`forward_impl`] member by member.
#[inline(always)]
fn forward_many_impl<const L: usize>(p: &[f32], stride: usize, x: &[f32], out: &mut [f32]) {
    let ni = x.len();
    let members = p.len() / stride;
    let no = out.len() / members;
    let mut start = 0;
    while start < members {
        let count = (members - start).min(8);
        let mut h = [[0f32; L]; 8];
        for k in 0..count {
            h[k] = preact_impl::<L>(&p[(start + k) * stride..(start + k + 1) * stride], x);
        }
        for hk in h.iter_mut().take(count) {
            for v in hk.iter_mut() {
                *v = tanh_fast(*v);
            }
        }
        for k in 0..count {
            let m = start + k;
            output_impl::<L>(&p[m * stride..(m + 1) * stride], ni, &h[k], &mut out[m * no..(m + 1) * no]);
        }
        start += count;
    }
}

#[inline(always)]
fn loss_impl<const L: usize>(p: &[f32], x: &[f32], y: &[f32], rows: &[u32], ni: usize, no: usize) -> f64 {
    let mut out = [0f32; MAX_OUTPUTS];
    let mut total = 0f64;
    for &r in rows {
        let r = r as usize;
        forward_impl::<L>(p, &x[r * ni..(r + 1) * ni], &mut out[..no]);
        let mut row = 0f32;
        for o in 0..no {
            let e = out[o] - y[r * no + o];
            row = e.mul_add(e, row);
        }
        total += row as f64;
    }
    total
}

/// Forward and backward pass of each row, gradients of `½‖e‖²` summed into `g` (packed):
/// `∂b2 = e`, `∂W2[o] = e_o a`, `δ = (W2ᵀ e) ⊙ (1 − a²)`, `∂b1 = δ`, `∂W1[i] = x_i δ`.
#[inline(always)]
fn grad_impl<const L: usize>(
    p: &[f32],
    x: &[f32],
    y: &[f32],
    rows: &[u32],
    ni: usize,
    no: usize,
    g: &mut [f32],
) -> f64 {
    let (ob1, ow2) = (ni * L, ni * L + L);
    let ob2 = ow2 + no * L;
    let mut out = [0f32; MAX_OUTPUTS];
    let mut total = 0f64;
    for &r in rows {
        let r = r as usize;
        let xr = &x[r * ni..(r + 1) * ni];
        let a = hidden_impl::<L>(p, xr);
        output_impl::<L>(p, ni, &a, &mut out[..no]);
        let mut row = 0f32;
        let mut back = [0f32; L];
        for o in 0..no {
            let e = out[o] - y[r * no + o];
            row = e.mul_add(e, row);
            g[ob2 + o] += e;
            let w = lanes::<L>(&p[ow2 + o * L..]);
            let gw: &mut [f32; L] = (&mut g[ow2 + o * L..ow2 + (o + 1) * L]).try_into().expect("L lanes");
            for j in 0..L {
                gw[j] = e.mul_add(a[j], gw[j]);
                back[j] = w[j].mul_add(e, back[j]);
            }
        }
        total += row as f64;
        let mut delta = [0f32; L];
        for j in 0..L {
            delta[j] = back[j] * (-a[j]).mul_add(a[j], 1.0);
        }
        let gb: &mut [f32; L] = (&mut g[ob1..ob1 + L]).try_into().expect("L lanes");
        for j in 0..L {
            gb[j] += delta[j];
        }
        for (gw, xi) in g[..ni * L].chunks_exact_mut(L).zip(xr) {
            let gw: &mut [f32; L] = gw.try_into().expect("L lanes");
            for j in 0..L {
                gw[j] = delta[j].mul_add(*xi, gw[j]);
            }
        }
    }
    total
}

macro_rules! selector {
    ($sel:ident, $fast:ident, $imp:ident, ($($a:ident: $t:ty),*) -> $r:ty) => {
        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = "avx2,fma")]
        unsafe fn $fast<const L: usize>($($a: $t),*) -> $r {
            $imp::<L>($($a),*)
        }

        fn $sel<const L: usize>($($a: $t),*) -> $r {
            #[cfg(target_arch = "x86_64")]
            {
                if simd_level() >= Simd::Avx2 {
                    // SAFETY: the CPU has the features `$fast` is compiled for (`simd_level`).
                    return unsafe { $fast::<L>($($a),*) };
                }
            }
            $imp::<L>($($a),*)
        }
    };
}

selector!(forward_sel, forward_fma, forward_impl, (p: &[f32], x: &[f32], out: &mut [f32]) -> ());
selector!(forward_many_sel, forward_many_fma, forward_many_impl, (p: &[f32], stride: usize, x: &[f32], out: &mut [f32]) -> ());
selector!(loss_sel, loss_fma, loss_impl, (p: &[f32], x: &[f32], y: &[f32], rows: &[u32], ni: usize, no: usize) -> f64);
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn grad_fma<const L: usize>(
    p: &[f32],
    x: &[f32],
    y: &[f32],
    rows: &[u32],
    ni: usize,
    no: usize,
    g: &mut [f32],
) -> f64 {
    grad_impl::<L>(p, x, y, rows, ni, no, g)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::SplitMix64;

    #[test]
    fn pack_unpack_round_trips_and_pads_with_zeros() {
        let shape = MlpShape { inputs: 3, hidden: 5, outputs: 2 };
        let pk = Packing::new(shape);
        assert_eq!(pk.lanes, 8);
        let params: Vec<f32> = (0..shape.n_params()).map(|i| i as f32 + 1.0).collect();
        let p = pk.pack(&params);
        assert_eq!(p.iter().filter(|v| **v == 0.0).count(), pk.len() - shape.n_params());
        assert_eq!(pk.unpack(&p), params);
        // W2 is output-major in the packed layout: W2[h = 1][o = 0] (numpy index 15 + 2)
        assert_eq!(p[pk.w2() + 1], params[3 * 5 + 5 + 2]);
    }

    #[test]
    fn fma_and_portable_copies_give_the_same_bits() {
        let mut r = SplitMix64::new(3);
        for hidden in [4usize, 25, 64] {
            let shape = MlpShape { inputs: 30, hidden, outputs: 2 };
            let pk = Packing::new(shape);
            let params: Vec<f32> = (0..shape.n_params()).map(|_| (r.next_f64() - 0.5) as f32).collect();
            let p = pk.pack(&params);
            let n = 600;
            let x: Vec<f32> = (0..n * 30).map(|_| (4.0 * r.next_f64() - 2.0) as f32).collect();
            let y: Vec<f32> = (0..n * 2).map(|_| (r.next_f64() - 0.5) as f32).collect();
            let rows: Vec<u32> = (0..n as u32).rev().collect();
            let (mut a, mut b) = ([0f32; 2], [0f32; 2]);
            pk.forward(&p, &x[..30], &mut a);
            pk.forward_portable(&p, &x[..30], &mut b);
            assert_eq!(a, b, "hidden {hidden}");
            // nine members (a batch of eight and one) equal nine single passes
            let all: Vec<f32> = (0..9).flat_map(|m| p.iter().map(move |v| v * (1.0 + m as f32 * 0.1))).collect();
            let mut many = vec![0f32; 18];
            pk.forward_many(&all, &x[30..60], &mut many);
            for m in 0..9 {
                pk.forward(&all[m * pk.len()..(m + 1) * pk.len()], &x[30..60], &mut a);
                assert_eq!(a, many[2 * m..2 * m + 2], "member {m}");
            }
            let mut gb = vec![0f32; pk.len()];
            let lb = pk.sq_error_grad_with(&p, &x, &y, &rows, &mut gb, Simd::Portable);
            for level in [Simd::Avx2, Simd::Avx512] {
                let mut ga = vec![0f32; pk.len()];
                let la = pk.sq_error_grad_with(&p, &x, &y, &rows, &mut ga, level);
                assert_eq!(la, lb, "{level:?}");
                assert_eq!(ga, gb, "hidden {hidden}, {level:?}");
            }
            assert!((lb - pk.sq_error(&p, &x, &y, &rows)).abs() <= 1e-12 * lb);
        }
    }
}
