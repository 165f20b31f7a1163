//! The AVX2 + FMA copy of the kernels: the portable code (`portable.rs`, all `#[inline(always)]`)
//! compiled again with the AVX2 and FMA target features, so that `mul_add` is one instruction and
//! the compiler vectorises the lane loops. Same operations, same order: the same bits.
//!
//! # Safety (every function)
//! The CPU must have AVX2 and FMA (the dispatcher checks it); the slices are those the portable
//! function of the same name takes.

use super::portable;
use super::shared::Batch;

#[target_feature(enable = "avx2,fma")]
pub(crate) unsafe fn forward<const L: usize>(p: &[f32], x: &[f32], out: &mut [f32]) {
    portable::forward::<L>(p, x, out)
}

#[target_feature(enable = "avx2,fma")]
pub(crate) unsafe fn forward_many<const L: usize>(p: &[f32], stride: usize, x: &[f32], out: &mut [f32]) {
    portable::forward_many::<L>(p, stride, x, out)
}

#[target_feature(enable = "avx2,fma")]
pub(crate) unsafe fn sq_error<const L: usize>(p: &[f32], b: Batch) -> f64 {
    portable::sq_error::<L>(p, b)
}

#[target_feature(enable = "avx2,fma")]
pub(crate) unsafe fn grad<const L: usize>(p: &[f32], b: Batch, g: &mut [f32]) -> f64 {
    portable::grad::<L>(p, b, g)
}

#[target_feature(enable = "avx2,fma")]
pub(crate) unsafe fn scale(g: &mut [f32], s: f32, penalty: Option<(f32, &[f32])>) {
    portable::scale(g, s, penalty)
}

#[target_feature(enable = "avx2,fma")]
pub(crate) unsafe fn project<const L: usize>(bt: &[f32], l: &[f32], out: &mut [f32]) {
    portable::project::<L>(bt, l, out)
}

#[target_feature(enable = "avx2,fma")]
pub(crate) unsafe fn sparse<const G: usize>(bt: &[f32], l: &[f32], floor: f32, out: &mut [f32]) {
    portable::sparse::<G>(bt, l, floor, out)
}
