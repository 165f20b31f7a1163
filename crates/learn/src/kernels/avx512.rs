//! The AVX-512 copy of the kernels, in intrinsics: the perceptron's gradient and the ensemble's
//! forward passes for hidden layers of 16, 32, 48 or 64 lanes (`V` = 1–4 registers of 16 `f32`),
//! and the floored PCA projection (paper section IV-C: a frame's 845 likelihoods onto k = 24
//! components, the candidates below the floor skipped). The compiler's own AVX-512
//! vectorisation of the portable lane loops gathers and scatters and is 3.5× slower than the
//! AVX2 copy (measured with the `micro` example), hence the intrinsics.
//!
//! **Same bits as the portable kernels** (`portable.rs`). Perceptron: every lane runs the same
//! sequence of fused multiply-adds, adds, multiplies and divisions, in the same order; the output
//! dot products keep `dot_lanes`' eight partial sums over blocks of 8 lanes (the halves of the
//! 16-lane registers, on 8-lane registers) and its reduction tree. The gradient works on blocks
//! of `R` rows: their forward passes run side by side (each weight register loaded once for
//! `R` rows) and each gradient register is loaded once, gets the `R` rows' multiply-adds in
//! row order and is stored once: the same chain of operations on every sum as one row at a
//! time, with a quarter of the loads and stores. Projection: the scan compares 16 likelihoods
//! at a time on their bits into a mask and compresses the indices above the floor into the list
//! (`vpcompressd`), with no branch per candidate; the listed candidates' basis rows are
//! accumulated in 16-lane registers (an 8-lane one for an odd group of 8): the same candidates
//! as `portable::sparse` (the test `|v| ≥ floor` on the IEEE bits, NaN included), visited in
//! candidate order, one fused multiply-add per lane each.
use std::arch::x86_64::*;

use super::shared::{Batch, MAX_OUTPUTS, SPARSE_MAX, TANH_CLAMP, TANH_P, TANH_Q};

/// Rows per block of the gradient (register budget: `R · V` pre-activations twice, `V ≤ 2`).
const ROWS: usize = 4;

/// `portable::tanh_fast` on 16 lanes, the same operations.
#[inline]
#[target_feature(enable = "avx512f")]
fn tanh16(x: __m512) -> __m512 {
    let c = _mm512_set1_ps;
    // `x.clamp(−C, C)`: `max`/`min` return their second operand when one is NaN, so a NaN
    // passes through as in `f32::clamp`.
    let x = _mm512_min_ps(c(TANH_CLAMP), _mm512_max_ps(c(-TANH_CLAMP), x));
    let x2 = _mm512_mul_ps(x, x);
    let mut p = _mm512_fmadd_ps(x2, c(TANH_P[0]), c(TANH_P[1]));
    for k in &TANH_P[2..] {
        p = _mm512_fmadd_ps(x2, p, c(*k));
    }
    p = _mm512_mul_ps(p, x);
    let mut q = _mm512_fmadd_ps(x2, c(TANH_Q[0]), c(TANH_Q[1]));
    for k in &TANH_Q[2..] {
        q = _mm512_fmadd_ps(x2, q, c(*k));
    }
    _mm512_div_ps(p, q)
}

/// Hidden activations of `R` rows (`xs`, `ni` values each): `tanh(b1 + Σ_even + Σ_odd)` as
/// `portable::preact` computes them.
///
/// # Safety
/// AVX-512F; `p` holds at least `(ni + 1) · 16V` values.
#[inline]
#[target_feature(enable = "avx512f")]
unsafe fn hidden<const V: usize, const R: usize>(p: *const f32, ni: usize, xs: [&[f32]; R]) -> [[__m512; V]; R] {
    let l = 16 * V;
    let mut h = [[_mm512_setzero_ps(); V]; R];
    let mut odd = [[_mm512_setzero_ps(); V]; R];
    for v in 0..V {
        let b = _mm512_loadu_ps(p.add(ni * l + 16 * v));
        for hr in h.iter_mut() {
            hr[v] = b;
        }
    }
    let pairs = ni / 2;
    for q in 0..pairs {
        let (w0, w1) = (p.add(2 * q * l), p.add((2 * q + 1) * l));
        for v in 0..V {
            let (we, wo) = (_mm512_loadu_ps(w0.add(16 * v)), _mm512_loadu_ps(w1.add(16 * v)));
            for r in 0..R {
                h[r][v] = _mm512_fmadd_ps(we, _mm512_set1_ps(*xs[r].get_unchecked(2 * q)), h[r][v]);
                odd[r][v] = _mm512_fmadd_ps(wo, _mm512_set1_ps(*xs[r].get_unchecked(2 * q + 1)), odd[r][v]);
            }
        }
    }
    if ni % 2 == 1 {
        let w = p.add((ni - 1) * l);
        for v in 0..V {
            let wl = _mm512_loadu_ps(w.add(16 * v));
            for r in 0..R {
                h[r][v] = _mm512_fmadd_ps(wl, _mm512_set1_ps(*xs[r].get_unchecked(ni - 1)), h[r][v]);
            }
        }
    }
    for r in 0..R {
        for v in 0..V {
            h[r][v] = tanh16(_mm512_add_ps(h[r][v], odd[r][v]));
        }
    }
    h
}

/// `dot_lanes(w, a)`: eight sums over the blocks of 8 lanes in order, then
/// `((s0 + s4) + (s2 + s6)) + ((s1 + s5) + (s3 + s7))`.
///
/// # Safety
/// AVX-512F; `w` holds `16V` values.
#[inline]
#[target_feature(enable = "avx512f")]
unsafe fn dot<const V: usize>(w: *const f32, a: &[__m512; V]) -> f32 {
    let mut s = _mm256_setzero_ps();
    for (v, av) in a.iter().enumerate() {
        s = _mm256_fmadd_ps(_mm256_loadu_ps(w.add(16 * v)), _mm512_castps512_ps256(*av), s);
        // the upper 8 lanes through the f64 view (AVX-512F; `extractf32x8` is AVX-512DQ)
        let hi = _mm256_castpd_ps(_mm512_extractf64x4_pd::<1>(_mm512_castps_pd(*av)));
        s = _mm256_fmadd_ps(_mm256_loadu_ps(w.add(16 * v + 8)), hi, s);
    }
    // [s0 + s4, s1 + s5, s2 + s6, s3 + s7]
    let t = _mm_add_ps(_mm256_castps256_ps128(s), _mm256_extractf128_ps::<1>(s));
    // [(s0 + s4) + (s2 + s6), (s1 + s5) + (s3 + s7)]
    let u = _mm_add_ps(t, _mm_movehl_ps(t, t));
    _mm_cvtss_f32(_mm_add_ss(u, _mm_shuffle_ps::<0b01>(u, u)))
}

/// `out_o = b2_o + W2[o] · a` (`portable::output`).
///
/// # Safety
/// AVX-512F; `p` holds a packing of `ni` inputs, `16V` lanes and `out.len()` outputs.
#[inline]
#[target_feature(enable = "avx512f")]
unsafe fn outputs<const V: usize>(p: *const f32, ni: usize, a: &[__m512; V], out: &mut [f32]) {
    let l = 16 * V;
    let (w2, b2) = (ni * l + l, ni * l + l + out.len() * l);
    for (o, v) in out.iter_mut().enumerate() {
        *v = *p.add(b2 + o) + dot::<V>(p.add(w2 + o * l), a);
    }
}

/// `portable::grad` on `16V` lanes: the same sums, blocks of [`ROWS`] rows.
///
/// # Safety
/// AVX-512F and FMA; `p` and `g` hold a packing of `b.ni` inputs, `16V` lanes and `b.no ≤
/// MAX_OUTPUTS` outputs; every row of `b.rows` indexes `b.x` (`b.ni` values a row) and `b.y`
/// (`b.no`).
#[target_feature(enable = "avx512f,fma")]
pub(crate) unsafe fn grad<const V: usize>(p: &[f32], b: Batch, g: &mut [f32]) -> f64 {
    let mut total = 0f64;
    let blocks = b.rows.chunks_exact(ROWS);
    let tail = blocks.remainder();
    for rows in blocks {
        grad_block::<V, ROWS>(p, Batch { rows, ..b }, g, &mut total);
    }
    for r in tail {
        grad_block::<V, 1>(p, Batch { rows: std::slice::from_ref(r), ..b }, g, &mut total);
    }
    total
}

/// One block of `R` rows (`b.rows`, exactly `R`); each row's squared error is added to `total`
/// in row order.
///
/// # Safety
/// As [`grad`].
#[inline]
#[target_feature(enable = "avx512f,fma")]
unsafe fn grad_block<const V: usize, const R: usize>(p: &[f32], b: Batch, g: &mut [f32], total: &mut f64) {
    let Batch { x, y, rows, ni, no } = b;
    let rows: &[u32; R] = rows.try_into().expect("R rows");
    let l = 16 * V;
    let (ob1, ow2) = (ni * l, ni * l + l);
    let ob2 = ow2 + no * l;
    let (mut xs, mut ys): ([&[f32]; R], [&[f32]; R]) = ([&[]; R], [&[]; R]);
    for k in 0..R {
        let r = rows[k] as usize;
        xs[k] = &x[r * ni..(r + 1) * ni];
        ys[k] = &y[r * no..(r + 1) * no];
    }
    let (pp, gp) = (p.as_ptr(), g.as_mut_ptr());
    let a = hidden::<V, R>(pp, ni, xs);
    let mut back = [[_mm512_setzero_ps(); V]; R];
    let mut rowsq = [0f32; R];
    let mut e = [[0f32; MAX_OUTPUTS]; R];
    for r in 0..R {
        let mut out = [0f32; MAX_OUTPUTS];
        outputs::<V>(pp, ni, &a[r], &mut out[..no]);
        for o in 0..no {
            e[r][o] = out[o] - ys[r][o];
            rowsq[r] = e[r][o].mul_add(e[r][o], rowsq[r]);
        }
    }
    for o in 0..no {
        let w2 = pp.add(ow2 + o * l);
        let gw2 = gp.add(ow2 + o * l);
        for v in 0..V {
            let w = _mm512_loadu_ps(w2.add(16 * v));
            let mut gw = _mm512_loadu_ps(gw2.add(16 * v));
            for r in 0..R {
                let er = _mm512_set1_ps(e[r][o]);
                gw = _mm512_fmadd_ps(er, a[r][v], gw);
                back[r][v] = _mm512_fmadd_ps(w, er, back[r][v]);
            }
            _mm512_storeu_ps(gw2.add(16 * v), gw);
        }
        for er in &e {
            *gp.add(ob2 + o) += er[o];
        }
    }
    let one = _mm512_set1_ps(1.0);
    let mut delta = [[_mm512_setzero_ps(); V]; R];
    for r in 0..R {
        for v in 0..V {
            delta[r][v] = _mm512_mul_ps(back[r][v], _mm512_fnmadd_ps(a[r][v], a[r][v], one));
        }
    }
    for v in 0..V {
        let mut gb = _mm512_loadu_ps(gp.add(ob1 + 16 * v));
        for d in &delta {
            gb = _mm512_add_ps(gb, d[v]);
        }
        _mm512_storeu_ps(gp.add(ob1 + 16 * v), gb);
    }
    for i in 0..ni {
        let gw = gp.add(i * l);
        for v in 0..V {
            let mut s = _mm512_loadu_ps(gw.add(16 * v));
            for r in 0..R {
                s = _mm512_fmadd_ps(delta[r][v], _mm512_set1_ps(*xs[r].get_unchecked(i)), s);
            }
            _mm512_storeu_ps(gw.add(16 * v), s);
        }
    }
    for s in rowsq {
        *total += s as f64;
    }
}

/// `portable::forward_many` on `16V` lanes: `members` perceptrons (`stride` values
/// each) on one row, outputs member-major.
///
/// # Safety
/// AVX-512F and FMA; `p` holds whole packings of `x.len()` inputs, `16V` lanes and
/// `out.len() / members` outputs, `stride` values apart.
#[target_feature(enable = "avx512f,fma")]
pub(crate) unsafe fn forward_many<const V: usize>(p: &[f32], stride: usize, x: &[f32], out: &mut [f32]) {
    let ni = x.len();
    let members = p.len() / stride;
    let no = out.len() / members;
    for m in 0..members {
        let pm = p.as_ptr().add(m * stride);
        let [a] = hidden::<V, 1>(pm, ni, [x]);
        outputs::<V>(pm, ni, &a, &mut out[m * no..(m + 1) * no]);
    }
}

/// `out[..8G] = Σ_{d : |l_d| ≥ floor} bt[d][..8G] · l_d`, `G` groups of 8 lanes (1–4).
///
/// # Safety
/// AVX-512F and FMA; `l.len() ≤ SPARSE_MAX`, `bt` holds `l.len()` rows of `8G` values, `out` `8G`.
#[target_feature(enable = "avx512f,fma")]
pub(crate) unsafe fn sparse<const G: usize>(bt: &[f32], l: &[f32], floor: f32, out: &mut [f32]) {
    let lanes = 8 * G;
    let n_all = l.len();
    debug_assert!(n_all <= SPARSE_MAX && bt.len() >= n_all * lanes && out.len() >= lanes);
    // 16 spare entries: each chunk stores a whole register of indices, `n` advances by its count.
    let mut idx = [std::mem::MaybeUninit::<u32>::uninit(); SPARSE_MAX + 16];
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
