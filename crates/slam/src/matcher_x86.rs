//! The SSE2 and AVX2 builds of the second pass of `matcher.rs` (`pmaddwd` =
//! `_mm*_madd_epi16`), one macro for both: one pass over the chunk per register of lanes, so
//! that the `2·RS + 1` accumulators stay in registers; with `CPS = 1` a field row read for block
//! row `j` (its upper row) is reused for `j + 1`. For the default diamond, the packed AVX2
//! kernel and its AVX-512 VNNI variant (`vpdpwssd`), chosen at run time.
use std::arch::x86_64::*;

use super::{flush, prepare, Chunk, FieldView, Rotation, Sums, CHUNK, MAX_LANES, MAX_ROWS};

/// 4 pairs of field row `lo` (low half) and of row `hi` (high half) above the block's
/// lower-left pair `b`; inside the window as in `headings_avx2` (rows y0..y0 + 5, pairs
/// x0..x0 + 7).
///
/// # Safety
/// AVX2; `b + hi·w + 4 ≤ pairs.len()` (`prepare`).
#[inline]
#[target_feature(enable = "avx2")]
unsafe fn two_rows(f: *const u32, b: usize, w: usize, lo: usize, hi: usize) -> __m256i {
    _mm256_inserti128_si256::<1>(
        _mm256_castsi128_si256(_mm_loadu_si128(f.add(b + lo * w) as *const __m128i)),
        _mm_loadu_si128(f.add(b + hi * w) as *const __m128i),
    )
}

/// Adds the diamond kernels' block sums (rows 0 and 4, 1 and 3 in the halves of `a04`, `a13`;
/// row 2 in `a2`) to the totals.
///
/// # Safety
/// AVX2.
#[inline]
#[target_feature(enable = "avx2")]
unsafe fn flush_diamond(a04: __m256i, a13: __m256i, a2: __m256i, sums: &mut Sums) {
    let mut out = [[0u32; MAX_LANES]; MAX_ROWS];
    for (row, half) in [
        (0, _mm256_castsi256_si128(a04)),
        (4, _mm256_extracti128_si256::<1>(a04)),
        (1, _mm256_castsi256_si128(a13)),
        (3, _mm256_extracti128_si256::<1>(a13)),
    ] {
        _mm_storeu_si128(out[row].as_mut_ptr() as *mut __m128i, half); // 4 u32
    }
    _mm256_storeu_si256(out[2].as_mut_ptr() as *mut __m256i, a2); // 8 u32
    flush::<2, 1>(&out, sums);
}

/// The skeleton of the packed diamond kernels: for each chunk of beams and each heading,
/// `prepare` the chunk, then `$body` (which sees the window width `w`, its pairs `f`, the
/// prepared `chunk`, its points `pts` and the heading's `sums`).
macro_rules! diamond {
    ($(#[$doc:meta])* $name:ident, $feature:literal, |$w:ident, $f:ident, $chunk:ident, $pts:ident, $sums:ident| $body:block) => {
        $(#[$doc])*
        #[target_feature(enable = $feature)]
        pub(super) unsafe fn $name(view: &FieldView, rots: &[Rotation], points: &[[f32; 2]], sums: &mut [Sums]) {
            let ($w, $f) = (view.width, view.pairs.as_ptr());
            let mut $chunk = Chunk::new();
            for $pts in points.chunks(CHUNK) {
                for (rot, $sums) in rots.iter().zip(sums.iter_mut()) {
                    prepare($w, 2, 1, rot, $pts, &mut $chunk);
                    $body
                }
            }
        }
    };
}

diamond!(
    /// AVX2 for the 13-position diamond of radius 2 (`RS = 2`, `CPS = 1`, `V = 1`, every
    /// position off the centre row at most one cell right of the centre): the four outer block
    /// rows need at most 4 lanes, so they go two to a register (rows 0 and 4, rows 1 and 3) and
    /// a beam and heading costs 6 `vpmaddwd` instead of 10. The lanes the diamond reads hold the
    /// same integer sums as in [`headings_avx2`]; the others stay 0.
    ///
    /// # Safety
    /// The CPU must support AVX2; `view.pairs.len() == view.width²`.
    headings_avx2_diamond,
    "avx2",
    |w, f, chunk, pts, sums| {
        let (mut a04, mut a13, mut a2) = (_mm256_setzero_si256(), _mm256_setzero_si256(), _mm256_setzero_si256());
        for k in 0..pts.len() {
            let b = chunk.base[k] as usize;
            let w0 = _mm256_set1_epi32(chunk.w0[k] as i32);
            let w1 = _mm256_set1_epi32(chunk.w1[k] as i32);
            let two = |lo: usize, hi: usize| two_rows(f, b, w, lo, hi);
            a04 = _mm256_add_epi32(
                a04,
                _mm256_add_epi32(_mm256_madd_epi16(two(0, 4), w0), _mm256_madd_epi16(two(1, 5), w1)),
            );
            a13 = _mm256_add_epi32(
                a13,
                _mm256_add_epi32(_mm256_madd_epi16(two(1, 3), w0), _mm256_madd_epi16(two(2, 4), w1)),
            );
            let (r2, r3) = (
                _mm256_loadu_si256(f.add(b + 2 * w) as *const __m256i),
                _mm256_loadu_si256(f.add(b + 3 * w) as *const __m256i),
            );
            a2 = _mm256_add_epi32(a2, _mm256_add_epi32(_mm256_madd_epi16(r2, w0), _mm256_madd_epi16(r3, w1)));
        }
        flush_diamond(a04, a13, a2, sums);
    }
);

diamond!(
    /// [`headings_avx2_diamond`] with `vpdpwssd` (AVX-512 VNNI, 256-bit): `acc + pairs·weights`
    /// in one instruction. Two beams per step and separate accumulators for the two weight
    /// pairs, so that the 5-cycle latency of the accumulation does not serialise the loop; the
    /// twelve partial sums add up (mod 2³², as every build's `u32` sums) to the same lanes.
    ///
    /// # Safety
    /// The CPU must support AVX2, AVX-512 VL and VNNI; `view.pairs.len() == view.width²`.
    headings_vnni_diamond,
    "avx2,avx512vl,avx512vnni",
    |w, f, chunk, pts, sums| {
        let z = _mm256_setzero_si256();
        // [beam parity][weight pair]: rows 0 and 4, rows 1 and 3, row 2.
        let (mut a04, mut a13, mut a2) = ([[z; 2]; 2], [[z; 2]; 2], [[z; 2]; 2]);
        // An even count: the padding of the last chunk has weight 0 (`prepare`).
        for k in (0..pts.len().next_multiple_of(2)).step_by(2) {
            for e in 0..2 {
                let b = chunk.base[k + e] as usize;
                let w0 = _mm256_set1_epi32(chunk.w0[k + e] as i32);
                let w1 = _mm256_set1_epi32(chunk.w1[k + e] as i32);
                let two = |lo: usize, hi: usize| two_rows(f, b, w, lo, hi);
                a04[e][0] = _mm256_dpwssd_epi32(a04[e][0], two(0, 4), w0);
                a04[e][1] = _mm256_dpwssd_epi32(a04[e][1], two(1, 5), w1);
                a13[e][0] = _mm256_dpwssd_epi32(a13[e][0], two(1, 3), w0);
                a13[e][1] = _mm256_dpwssd_epi32(a13[e][1], two(2, 4), w1);
                let (r2, r3) = (
                    _mm256_loadu_si256(f.add(b + 2 * w) as *const __m256i),
                    _mm256_loadu_si256(f.add(b + 3 * w) as *const __m256i),
                );
                a2[e][0] = _mm256_dpwssd_epi32(a2[e][0], r2, w0);
                a2[e][1] = _mm256_dpwssd_epi32(a2[e][1], r3, w1);
            }
        }
        let total = |a: [[__m256i; 2]; 2]| {
            _mm256_add_epi32(_mm256_add_epi32(a[0][0], a[0][1]), _mm256_add_epi32(a[1][0], a[1][1]))
        };
        let (a04, a13, a2) = (total(a04), total(a13), total(a2));
        flush_diamond(a04, a13, a2, sums);
    }
);

macro_rules! headings {
    ($(#[$doc:meta])* $name:ident, $feature:literal, $reg:ty, $width:literal, $passes:expr,
     $zero:ident, $load:ident, $store:ident, $set1:ident, $madd:ident, $add:ident) => {
        $(#[$doc])*
        /// # Safety
        /// The CPU must support the feature; `view.pairs.len() == view.width²`.
        #[target_feature(enable = $feature)]
        pub(super) unsafe fn $name<const RS: usize, const CPS: usize, const V: usize>(view: &FieldView, rots: &[Rotation], points: &[[f32; 2]], sums: &mut [Sums]) {
            let (w, f) = (view.width, view.pairs.as_ptr());
            let passes: usize = ($passes)(RS * CPS, V);
            let mut chunk = Chunk::new();
            for pts in points.chunks(CHUNK) {
                for (rot, sums) in rots.iter().zip(sums.iter_mut()) {
                    prepare(w, RS * CPS, V, rot, pts, &mut chunk);
                    let mut out = [[0u32; MAX_LANES]; MAX_ROWS];
                    for v in 0..passes {
                        let mut acc = [$zero(); MAX_ROWS];
                        for k in 0..pts.len() {
                            let b = chunk.base[k] as usize + $width * v;
                            let w0 = $set1(chunk.w0[k] as i32);
                            let w1 = $set1(chunk.w1[k] as i32);
                            // `prepare` keeps b + (2·RS·CPS + 1)·w + 8V ≤ w² = pairs.len(),
                            // so every row read is inside the window.
                            let mut lo = $load(f.add(b) as *const $reg);
                            for (j, acc_j) in acc.iter_mut().enumerate().take(2 * RS + 1) {
                                let r0 = b + j * CPS * w;
                                if CPS > 1 {
                                    lo = $load(f.add(r0) as *const $reg);
                                }
                                let hi = $load(f.add(r0 + w) as *const $reg);
                                *acc_j = $add(*acc_j, $add($madd(lo, w0), $madd(hi, w1)));
                                lo = hi;
                            }
                        }
                        for (o, a) in out.iter_mut().zip(&acc) {
                            $store(o.as_mut_ptr().add($width * v) as *mut $reg, *a);
                        }
                    }
                    flush::<RS, V>(&out, sums);
                }
            }
        }
    };
}

headings!(
    /// AVX2: one register of 8 lanes per vector.
    headings_avx2, "avx2", __m256i, 8, |_q, v| v,
    _mm256_setzero_si256, _mm256_loadu_si256, _mm256_storeu_si256, _mm256_set1_epi32, _mm256_madd_epi16, _mm256_add_epi32
);
headings!(
    /// SSE2: two registers of 4 lanes per vector of 8 (the second skipped when the block is
    /// at most 4 lanes wide).
    headings_sse2, "sse2", __m128i, 4, |q: usize, v: usize| if 2 * q < 4 { 1 } else { 2 * v },
    _mm_setzero_si128, _mm_loadu_si128, _mm_storeu_si128, _mm_set1_epi32, _mm_madd_epi16, _mm_add_epi32
);
