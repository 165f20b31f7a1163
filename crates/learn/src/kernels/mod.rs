//! The hot loops of training and correction, and the one place that picks which copy runs.
//!
//! The kernels: the perceptron's forward pass of one row, the ensemble's forward passes, the fused
//! forward + backward pass of a block of rows ([`crate::mlp`], paper section IV-A), the gradient's
//! scaling, and the dense and floored PCA projections ([`crate::pca`], section IV-C). Each exists
//! as a portable copy (`portable.rs`), the same code compiled for AVX2 + FMA (`avx2.rs`) and, for
//! the gradient, the ensemble's forward passes and the floored projection, AVX-512 intrinsics
//! (`avx512.rs`). The copies share `shared.rs` and never call each other; this file only calls
//! down into them, choosing the copy at run time ([`Simd`]).
//!
//! Hand-written because this is the measured hot loop of both training and online correction
//! (docs/design.md §11: frameworks lose on nets this small): the hidden layer lives in registers as
//! `[f32; L]` (`L` = λ rounded up to 8, at most `MAX_HIDDEN`), every input adds one broadcast
//! multiply-add per 8 hidden units.
//!
//! Packed layout ([`Packing`], `L` lanes, padding zero): `W1` `I × L` (input-major), `b1` `L`,
//! `W2` `O × L` (output-major, so each output is one dot product), `b2` `O`. Zero padding stays
//! zero under training: its gradient is exactly 0 (the padded units' activation `tanh(0) = 0` and
//! their outgoing weights are 0), and Adam's and L-BFGS's updates of a zero gradient are 0.
//!
//! Determinism: every sum is a fixed sequence of `f32::mul_add` (IEEE 754 fused multiply-add,
//! exactly rounded) per lane; lanes mix only in fixed reduction trees. So every copy (the
//! portable one uses a software `fma` on x86-64 CPUs without FMA: same bits, slower) and any
//! vector width the compiler picks give the same bits on every machine; the tests compare each
//! copy the CPU can run with the portable one.

#[cfg(target_arch = "x86_64")]
mod avx2;
#[cfg(target_arch = "x86_64")]
mod avx512;
mod portable;
mod shared;
#[cfg(test)]
mod tests;

use shared::MAX_OUTPUTS;
pub(crate) use shared::{Batch, MAX_HIDDEN};

/// Calls `$f::<L>` for a lane count (a multiple of 8 up to `MAX_HIDDEN`).
macro_rules! by_lanes {
    ($lanes:expr, $($f:ident)::+, ($($a:expr),*)) => {
        match $lanes {
            8 => $($f)::+::<8>($($a),*),
            16 => $($f)::+::<16>($($a),*),
            24 => $($f)::+::<24>($($a),*),
            32 => $($f)::+::<32>($($a),*),
            40 => $($f)::+::<40>($($a),*),
            48 => $($f)::+::<48>($($a),*),
            56 => $($f)::+::<56>($($a),*),
            64 => $($f)::+::<64>($($a),*),
            l => unreachable!("{l} lanes"),
        }
    };
}

/// Calls `$f::<V>` for `V` registers of 16 lanes (1–4: `avx512.rs`).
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

/// Rows per partial gradient sum (`f32` sums over at most this many rows, then added up).
const BLOCK_ROWS: usize = 256;

/// Which copy of the kernels runs (all give the same bits). Ordered: a CPU that runs a copy runs
/// the ones before it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub(crate) enum Simd {
    /// Portable code (`f32::mul_add`: a hardware fma on aarch64, a software one on x86-64
    /// CPUs without FMA).
    Portable,
    /// x86-64 with AVX2 and FMA (Haswell, 2013, and later): the lane loops, vectorised by the
    /// compiler.
    Avx2,
    /// x86-64 with AVX-512F as well (Skylake-SP, 2017, and later): the gradient, the ensemble's
    /// forward passes of hidden layers of 16, 32, 48 or 64 lanes and the floored projection in
    /// intrinsics; the AVX2 copy for the rest.
    Avx512,
}

impl Simd {
    pub(crate) fn name(self) -> &'static str {
        match self {
            Simd::Portable => "portable",
            Simd::Avx2 => "avx2",
            Simd::Avx512 => "avx512",
        }
    }
}

/// The copies this CPU can run: the highest one (detected once).
pub(crate) fn detected() -> Simd {
    static DETECTED: std::sync::OnceLock<Simd> = std::sync::OnceLock::new();
    *DETECTED.get_or_init(|| {
        #[cfg(target_arch = "x86_64")]
        {
            if std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma") {
                return if std::is_x86_feature_detected!("avx512f") { Simd::Avx512 } else { Simd::Avx2 };
            }
        }
        Simd::Portable
    })
}

/// The copy that runs: [`detected`], capped by the environment variable `SLAMCORR_SIMD=portable`
/// or `avx2` (benchmarks, and checking that all give the same bits). Read once.
#[inline]
pub(crate) fn level() -> Simd {
    static LEVEL: std::sync::OnceLock<Simd> = std::sync::OnceLock::new();
    *LEVEL.get_or_init(|| {
        let cap = match std::env::var("SLAMCORR_SIMD").as_deref() {
            Ok("portable") => Simd::Portable,
            Ok("avx2") => Simd::Avx2,
            _ => Simd::Avx512,
        };
        detected().min(cap)
    })
}

/// Which copy of the numeric kernels training and correction run on this machine: `"avx512"`,
/// `"avx2"` or `"portable"` (all give the same bits; `SLAMCORR_SIMD=avx2` or `portable` caps
/// it).
pub fn simd_level() -> &'static str {
    level().name()
}

/// Refuses a copy the CPU cannot run (the copies are `unsafe` to call otherwise).
#[inline]
fn check(level: Simd) {
    assert!(level <= detected(), "the {} kernels on a CPU that runs {}", level.name(), detected().name());
}

/// The packed parameter layout of one perceptron `[I × λ × O]` (module doc).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Packing {
    pub(crate) inputs: usize,
    pub(crate) hidden: usize,
    pub(crate) outputs: usize,
    /// λ rounded up to a multiple of 8.
    pub(crate) lanes: usize,
}

impl Packing {
    /// Panics unless `1 ≤ hidden ≤ MAX_HIDDEN` and `1 ≤ outputs ≤ MAX_OUTPUTS` (callers
    /// validate user data).
    pub(crate) fn new(inputs: usize, hidden: usize, outputs: usize) -> Packing {
        assert!((1..=MAX_HIDDEN).contains(&hidden), "{hidden} hidden units (kernels support 1..={MAX_HIDDEN})");
        assert!((1..=MAX_OUTPUTS).contains(&outputs), "{outputs} outputs");
        Packing { inputs, hidden, outputs, lanes: hidden.div_ceil(8) * 8 }
    }
    pub(crate) fn len(&self) -> usize {
        let (ni, no, l) = (self.inputs, self.outputs, self.lanes);
        ni * l + l + no * l + no
    }
    fn b1(&self) -> usize {
        self.inputs * self.lanes
    }
    fn w2(&self) -> usize {
        self.b1() + self.lanes
    }
    fn b2(&self) -> usize {
        self.w2() + self.outputs * self.lanes
    }
    /// The packed ranges of the weights (`W1`, `W2`: penalised by L2).
    pub(crate) fn weight_ranges(&self) -> [std::ops::Range<usize>; 2] {
        [0..self.b1(), self.w2()..self.b2()]
    }
    /// The packed ranges of the biases (`b1`, `b2`).
    pub(crate) fn bias_ranges(&self) -> [std::ops::Range<usize>; 2] {
        [self.b1()..self.w2(), self.b2()..self.len()]
    }

    /// Numpy layout ([`crate::mlp`]: `W1` I × λ, `b1`, `W2` λ × O, `b2`) → packed.
    pub(crate) fn pack(&self, params: &[f32]) -> Vec<f32> {
        let (ni, nh, no, l) = (self.inputs, self.hidden, self.outputs, self.lanes);
        assert_eq!(params.len(), ni * nh + nh + nh * no + no);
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
    pub(crate) fn unpack(&self, p: &[f32]) -> Vec<f32> {
        let (ni, nh, no, l) = (self.inputs, self.hidden, self.outputs, self.lanes);
        assert_eq!(p.len(), self.len());
        let mut params = Vec::with_capacity(ni * nh + nh + nh * no + no);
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
    pub(crate) fn forward(&self, p: &[f32], x: &[f32], out: &mut [f32]) {
        self.forward_at(level(), p, x, out)
    }

    /// [`Packing::forward`] through the copy `level` (the CPU must run it).
    #[inline]
    pub(crate) fn forward_at(&self, level: Simd, p: &[f32], x: &[f32], out: &mut [f32]) {
        check(level);
        assert_eq!(p.len(), self.len());
        assert_eq!(x.len(), self.inputs);
        let out = &mut out[..self.outputs];
        #[cfg(target_arch = "x86_64")]
        if level >= Simd::Avx2 {
            // SAFETY: the CPU has AVX2 and FMA (checked); the sizes are asserted above.
            return unsafe { by_lanes!(self.lanes, avx2::forward, (p, x, out)) };
        }
        by_lanes!(self.lanes, portable::forward, (p, x, out))
    }

    /// [`Packing::forward`] of several perceptrons of this shape stored back to back in `p`
    /// (`members × len()` values) on the same row; `out` gets `members × O` values, member-major.
    /// Same bits as [`Packing::forward`] member by member, faster.
    #[inline]
    pub(crate) fn forward_many(&self, p: &[f32], x: &[f32], out: &mut [f32]) {
        self.forward_many_at(level(), p, x, out)
    }

    /// [`Packing::forward_many`] through the copy `level` (the CPU must run it).
    #[inline]
    pub(crate) fn forward_many_at(&self, level: Simd, p: &[f32], x: &[f32], out: &mut [f32]) {
        check(level);
        assert!(
            !p.is_empty() && p.len().is_multiple_of(self.len()),
            "{} values for perceptrons of {}",
            p.len(),
            self.len()
        );
        assert_eq!(x.len(), self.inputs);
        let out = &mut out[..p.len() / self.len() * self.outputs];
        #[cfg(target_arch = "x86_64")]
        {
            if level == Simd::Avx512 && self.lanes.is_multiple_of(16) {
                // SAFETY: the CPU has AVX-512F and FMA (checked); `p` is whole packings of this
                // shape, `x` has its inputs, `out` its outputs (asserted above).
                return unsafe { by_vectors!(self.lanes / 16, avx512::forward_many, (p, self.len(), x, out)) };
            }
            if level >= Simd::Avx2 {
                // SAFETY: the CPU has AVX2 and FMA (checked); the sizes as above.
                return unsafe { by_lanes!(self.lanes, avx2::forward_many, (p, self.len(), x, out)) };
            }
        }
        by_lanes!(self.lanes, portable::forward_many, (p, self.len(), x, out))
    }

    /// The rows `rows` of the row-major matrices `x` (N × I) and `y` (N × O) of this shape, as the
    /// loss and gradient kernels read them.
    pub(crate) fn batch<'a>(&self, x: &'a [f32], y: &'a [f32], rows: &'a [u32]) -> Batch<'a> {
        Batch { x, y, rows, ni: self.inputs, no: self.outputs }
    }

    /// Asserts that `p` and the batch are of this shape: the kernels index `p` by the batch's sizes
    /// (unchecked in the AVX-512 copy).
    fn check_batch(&self, p: &[f32], b: &Batch) {
        assert_eq!(p.len(), self.len());
        assert_eq!((b.ni, b.no), (self.inputs, self.outputs), "a batch of another shape");
    }

    /// `Σ_r ‖f(x_r) − y_r‖²` over the batch's rows, and its half-gradient sum `Σ_r ∂(½‖e_r‖²)/∂p`
    /// written into `grad` (packed, overwritten). No averaging, no L2: [`crate::mlp`] adds those.
    pub(crate) fn sq_error_grad(&self, p: &[f32], b: Batch, grad: &mut [f32]) -> f64 {
        self.sq_error_grad_at(level(), p, b, grad)
    }

    /// [`Packing::sq_error_grad`] through the copy `level` (the CPU must run it).
    pub(crate) fn sq_error_grad_at(&self, level: Simd, p: &[f32], b: Batch, grad: &mut [f32]) -> f64 {
        check(level);
        self.check_batch(p, &b);
        assert_eq!(grad.len(), self.len());
        grad.fill(0.0);
        let mut block = vec![0f32; self.len()];
        let mut total = 0f64;
        for rows in b.rows.chunks(BLOCK_ROWS) {
            block.fill(0.0);
            total += self.grad_block(level, p, Batch { rows, ..b }, &mut block);
            for (g, b) in grad.iter_mut().zip(&block) {
                *g += b;
            }
        }
        total
    }

    /// One block of [`Packing::sq_error_grad_at`] (`block` zeroed) through the copy `level`.
    fn grad_block(&self, level: Simd, p: &[f32], b: Batch, block: &mut [f32]) -> f64 {
        #[cfg(target_arch = "x86_64")]
        match level {
            // SAFETY (both): the CPU runs `level` (checked by the caller); `p`, `block` and the
            // batch are of this shape (asserted by the caller); rows out of `x` or `y` panic in
            // the kernels' slicing.
            Simd::Avx512 if self.lanes.is_multiple_of(16) => {
                return unsafe { by_vectors!(self.lanes / 16, avx512::grad, (p, b, block)) };
            }
            Simd::Avx512 | Simd::Avx2 => return unsafe { by_lanes!(self.lanes, avx2::grad, (p, b, block)) },
            Simd::Portable => {}
        }
        by_lanes!(self.lanes, portable::grad, (p, b, block))
    }

    /// `Σ_r ‖f(x_r) − y_r‖²` over the batch's rows.
    pub(crate) fn sq_error(&self, p: &[f32], b: Batch) -> f64 {
        self.sq_error_at(level(), p, b)
    }

    /// [`Packing::sq_error`] through the copy `level` (the CPU must run it).
    pub(crate) fn sq_error_at(&self, level: Simd, p: &[f32], b: Batch) -> f64 {
        check(level);
        self.check_batch(p, &b);
        #[cfg(target_arch = "x86_64")]
        if level >= Simd::Avx2 {
            // SAFETY: the CPU has AVX2 and FMA (checked); rows out of `x` or `y` panic in the
            // kernel's slicing.
            return unsafe { by_lanes!(self.lanes, avx2::sq_error, (p, b)) };
        }
        by_lanes!(self.lanes, portable::sq_error, (p, b))
    }
}

/// `g ← g · s`, then `g ← c · p + g` (one fused multiply-add) with the penalty `(c, p)`; in FMA
/// instructions when the CPU has them (elsewhere `mul_add` is a library call a value: 4 % of a
/// minibatch gradient), the same bits.
pub(crate) fn scale(g: &mut [f32], s: f32, penalty: Option<(f32, &[f32])>) {
    scale_at(level(), g, s, penalty)
}

/// [`scale`] through the copy `level` (the CPU must run it).
pub(crate) fn scale_at(level: Simd, g: &mut [f32], s: f32, penalty: Option<(f32, &[f32])>) {
    check(level);
    #[cfg(target_arch = "x86_64")]
    if level >= Simd::Avx2 {
        // SAFETY: the CPU has AVX2 and FMA (checked).
        return unsafe { avx2::scale(g, s, penalty) };
    }
    portable::scale(g, s, penalty)
}

/// The dense projection `out[j] = Σ_d bt[d][j] l[d]` of a candidate-major basis `bt` (`lanes`
/// values a candidate, a multiple of 8): four partial sums over `d mod 4`, combined
/// `(s0 + s1) + (s2 + s3)`.
pub(crate) fn project(bt: &[f32], lanes: usize, l: &[f32], out: &mut [f32]) {
    project_at(level(), bt, lanes, l, out)
}

/// [`project`] through the copy `level` (the CPU must run it).
pub(crate) fn project_at(level: Simd, bt: &[f32], lanes: usize, l: &[f32], out: &mut [f32]) {
    check(level);
    if !matches!(lanes, 8 | 16 | 24 | 32) {
        return portable::project_slices(bt, lanes, l, out);
    }
    #[cfg(target_arch = "x86_64")]
    if level >= Simd::Avx2 {
        // SAFETY: the CPU has AVX2 and FMA (checked); out-of-range slices panic in the kernel.
        return unsafe {
            match lanes {
                8 => avx2::project::<8>(bt, l, out),
                16 => avx2::project::<16>(bt, l, out),
                24 => avx2::project::<24>(bt, l, out),
                _ => avx2::project::<32>(bt, l, out),
            }
        };
    }
    match lanes {
        8 => portable::project::<8>(bt, l, out),
        16 => portable::project::<16>(bt, l, out),
        24 => portable::project::<24>(bt, l, out),
        _ => portable::project::<32>(bt, l, out),
    }
}

/// The floored projection `out[j] = Σ_{d : |l_d| ≥ floor} bt[d][j] l_d` (the visited candidates
/// in order, one running sum; `|v| ≥ floor` tested on the IEEE bits, so a NaN counts as above
/// the floor and propagates).
pub(crate) fn project_floored(bt: &[f32], lanes: usize, l: &[f32], floor: f32, out: &mut [f32]) {
    project_floored_at(level(), bt, lanes, l, floor, out)
}

/// [`project_floored`] through the copy `level` (the CPU must run it).
pub(crate) fn project_floored_at(level: Simd, bt: &[f32], lanes: usize, l: &[f32], floor: f32, out: &mut [f32]) {
    check(level);
    let groups = lanes / 8;
    if !matches!(lanes, 8 | 16 | 24 | 32) {
        return portable::sparse_slices(bt, lanes, l, floor, out);
    }
    #[cfg(target_arch = "x86_64")]
    {
        if level == Simd::Avx512 && l.len() <= shared::SPARSE_MAX && bt.len() >= l.len() * lanes && out.len() >= lanes {
            // SAFETY: the CPU has AVX-512F and FMA (checked); the sizes are checked above.
            return unsafe {
                match groups {
                    1 => avx512::sparse::<1>(bt, l, floor, out),
                    2 => avx512::sparse::<2>(bt, l, floor, out),
                    3 => avx512::sparse::<3>(bt, l, floor, out),
                    _ => avx512::sparse::<4>(bt, l, floor, out),
                }
            };
        }
        if level >= Simd::Avx2 {
            // SAFETY: the CPU has AVX2 and FMA (checked); out-of-range slices panic in the kernel.
            return unsafe {
                match groups {
                    1 => avx2::sparse::<1>(bt, l, floor, out),
                    2 => avx2::sparse::<2>(bt, l, floor, out),
                    3 => avx2::sparse::<3>(bt, l, floor, out),
                    _ => avx2::sparse::<4>(bt, l, floor, out),
                }
            };
        }
    }
    match groups {
        1 => portable::sparse::<1>(bt, l, floor, out),
        2 => portable::sparse::<2>(bt, l, floor, out),
        3 => portable::sparse::<3>(bt, l, floor, out),
        _ => portable::sparse::<4>(bt, l, floor, out),
    }
}
