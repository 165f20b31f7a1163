//! What every copy of the kernels shares (the portable code, the AVX2 build of it and the
//! AVX-512 intrinsics): the size limits, the coefficients of the rational tanh and the [`Batch`]
//! of rows the loss and gradient kernels read. The copies import this file, never each other's,
//! and only the dispatcher (`mod.rs`) calls them.

/// Largest hidden layer the kernels support (lanes are dispatched at compile time).
pub(crate) const MAX_HIDDEN: usize = 64;

/// Largest number of outputs (the kernels keep a row's outputs in a stack array).
pub(crate) const MAX_OUTPUTS: usize = 8;

/// Candidates the stack index list of the floored projection holds (larger layouts take the
/// slice version, the same arithmetic).
pub(crate) const SPARSE_MAX: usize = 1024;

/// The rational tanh's clamp (tanh is ±1 in f32 beyond it) and its numerator (odd, `x ·` a
/// polynomial in `x²`) and denominator coefficients, highest degree first (Horner): Eigen's
/// `generic_fast_tanh_float`, a [13/6] rational approximation on [−7.9, 7.9].
pub(crate) const TANH_CLAMP: f32 = 7.905_311;
pub(crate) const TANH_P: [f32; 7] =
    [-2.760_768_5e-16, 2.000_188e-13, -8.604_672e-11, 5.122_297e-8, 1.485_722_4e-5, 6.372_619_3e-4, 4.893_524_6e-3];
pub(crate) const TANH_Q: [f32; 4] = [1.198_258_4e-6, 1.185_347_1e-4, 2.268_434_7e-3, 4.893_525e-3];

/// The rows the loss and gradient kernels read: the rows `rows` of the row-major matrices `x`
/// (`ni` values a row) and `y` (`no` values a row). Built by `Packing::batch` with the packing's
/// `ni` inputs and `no ≤ MAX_OUTPUTS` outputs, passed by value; each kernel unpacks it into locals
/// before its loops. Inside a struct the slices lose the no-overlap guarantee that separate slice
/// arguments give the compiler, so a kernel reads what it needs of `x` before it stores into the
/// gradient (`portable::grad`).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Batch<'a> {
    pub(crate) x: &'a [f32],
    pub(crate) y: &'a [f32],
    pub(crate) rows: &'a [u32],
    pub(crate) ni: usize,
    pub(crate) no: usize,
}
