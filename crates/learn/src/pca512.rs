//! AVX-512 copy of the floored PCA projection ([`crate::pca`], paper section IV-C: a frame's 845
//! likelihoods onto k = 24 components, the candidates below the floor skipped), in
//! intrinsics: the scan compares 16 likelihoods at a time on their bits into a mask and
//! compresses the indices above the floor into the list (`vpcompressd`), with no branch per
//! candidate; the listed candidates' basis rows are accumulated in 16-lane registers (an
//! 8-lane one for an odd group of 8).
//!
//! Same bits as `sparse_kernel` in `pca.rs`: the same candidates (the test `|v| ≥ floor` on the
//! IEEE bits, NaN included), visited in candidate order, one fused multiply-add per lane each.
use std::arch::x86_64::*;

// Candidates the stack index list holds: `pca.rs`'s (the caller sends larger layouts
// elsewhere).
use crate::pca::SPARSE_MAX as MAX;

/// `out[..8G] = Σ_{d : |l_d| ≥ floor} bt[d][..8G] · l_d`, `G` groups of 8 lanes (1–4).
///
/// # Safety
/// AVX-512F and FMA; `l.len() ≤ MAX`, `bt` holds `l.len()` rows of `8G` values, `out` `8G`.
#[target_feature(enable = "avx512f,fma")]
pub(crate) unsafe fn sparse<const G: usize>(bt: &[f32], l: &[f32], floor: f32, out: &mut [f32]) {
    let lanes = 8 * G;
    let n_all = l.len();
    debug_assert!(n_all <= MAX && bt.len() >= n_all * lanes && out.len() >= lanes);
    // 16 spare entries: each chunk stores a whole register of indices, `n` advances by its count.
    let mut idx = [std::mem::MaybeUninit::<u32>::uninit(); MAX + 16];
    let ip = idx.as_mut_ptr() as *mut u32;
    let fb = _mm512_set1_epi32(floor.to_bits() as i32);
    let abs = _mm512_set1_epi32(0x7fff_ffff);
    let mut base = _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
    let step = _mm512_set1_epi32(16);
    let mut n = 0usize;
    let lp = l.as_ptr();
    for c in 0..n_all.div_ceil(16) {
        let valid: __mmask16 = if 16 * (c + 1) <= n_all { 0xffff } else { (1u32 << (n_all - 16 * c)) as u16 - 1 };
        let v = _mm512_maskz_loadu_epi32(valid, lp.add(16 * c) as *const i32);
        let m = _mm512_mask_cmpge_epu32_mask(valid, _mm512_and_si512(v, abs), fb);
        if m != 0 {
            _mm512_storeu_si512(ip.add(n) as *mut __m512i, _mm512_maskz_compress_epi32(m, base));
            n += m.count_ones() as usize;
        }
        base = _mm512_add_epi32(base, step);
    }
    let (mut a, mut b) = ([_mm512_setzero_ps(); 2], _mm256_setzero_ps());
    let bp = bt.as_ptr();
    for t in 0..n {
        let d = *ip.add(t) as usize; // written by the scan, < n_all
        let (r, v) = (bp.add(d * lanes), *lp.add(d));
        let vv = _mm512_set1_ps(v);
        for (h, acc) in a.iter_mut().enumerate().take(G / 2) {
            *acc = _mm512_fmadd_ps(_mm512_loadu_ps(r.add(16 * h)), vv, *acc);
        }
        if G % 2 == 1 {
            b = _mm256_fmadd_ps(_mm256_loadu_ps(r.add(16 * (G / 2))), _mm512_castps512_ps256(vv), b);
        }
    }
    let op = out.as_mut_ptr();
    for (h, acc) in a.iter().enumerate().take(G / 2) {
        _mm512_storeu_ps(op.add(16 * h), *acc);
    }
    if G % 2 == 1 {
        _mm256_storeu_ps(op.add(16 * (G / 2)), b);
    }
}
