//! Scoring the candidates against the likelihood field (docs/design.md §4.3): the hot loop.
//!
//! `s_k = Σ_b F(T_k · r_b)`, the sum over the beam endpoints `r_b` (robot frame) of the bilinearly
//! interpolated field at the endpoint moved by candidate `k`. A point outside the window scores
//! the floor `ln z_rand`, so every candidate sums the same number of beams.
//!
//! Fixed point, exact: the field is stored quantised (`q`, 13 bits above the floor, `field.rs`) as
//! pairs `q[c] | q[c+1] << 16`, and the bilinear weights are products of 7-bit fractions
//! (`a = ⌊128·frac(u)⌋`, `w₀₀ = (128 − a)(128 − b)`, …, summing to 2¹⁴). A lookup is then
//! `(q₀₀, q₁₀)·(w₀₀, w₁₀) + (q₀₁, q₁₁)·(w₀₁, w₁₁)` — one `pmaddwd` per field row for 8 positions
//! at once — and sums are integers: every build (scalar, SSE2, AVX2) and every thread count gives
//! the same bits, whatever the order of the additions. The 1/128-cell (0.4 mm) position and
//! 0.00037 log-likelihood steps are far below the lattice (5 cm) and the temperature (0.02).
//!
//! Fine set ([`score`]): the scan is rotated once per heading; the position offsets are whole
//! cells along the map axes, so all positions of a heading share each beam's weights. Per chunk of
//! 32 beams a first pass turns the rotated endpoints into a window index and the two weight pairs
//! (vectorised by the compiler), a second pass reads the `2Q + 2` rows of 8 pairs around each
//! endpoint (`Q` = layout radius in cells) and accumulates a `(2Q + 1) × 8` block of `u32` sums,
//! flushed to `u64` every chunk (32 beams cannot overflow 2³²). For the default diamond of
//! radius 2 the AVX2 build packs the four outer block rows (≤ 4 lanes each) two to a register,
//! and on CPUs with AVX-512 VNNI multiplies and accumulates in one `vpdpwssd` (`matcher_x86.rs`).
//! Headings go in blocks of 8, each chunk of beams scored for the whole block before the next
//! chunk (the chunk's field rows stay in L1 across the block's headings); one block per task.
//! Hand-written because this is the measured hot loop (`slamcorr bench slam`); no allocation,
//! flat arrays.
//!
//! The coarse stage (radius 3, 2-cell step) uses the same kernel; other sets (wider layouts,
//! steps that are not 1–3 whole cells, `cells_per_step` `None`) take the same integer lookup once
//! per beam and candidate.

use rayon::prelude::*;

use crate::field::FIELD_QMAX;
use slamcorr_geom::CandidateLayout;

/// Read-only view of the field window the scorer needs ([`crate::grid::Grid::field_view`]).
#[derive(Clone, Copy)]
pub struct FieldView<'a> {
    /// `pairs[c] = q[c] | q[c + 1] << 16`, `q` the quantised field, row-major, `width` a row.
    pub pairs: &'a [u32],
    pub width: usize,
    pub origin_x_m: f64,
    pub origin_y_m: f64,
    pub cell_m: f64,
    /// `ln z_rand`, the value `q = 0` stands for.
    pub floor: f32,
}

const LANES: usize = 8;
/// Sub-cell resolution of the bilinear weights: 2^7 steps per cell.
const FRAC_BITS: u32 = 7;
const ONE: i32 = 1 << FRAC_BITS;
/// Beams per chunk: `CHUNK · FIELD_QMAX · 2^14 < 2^32`, so a chunk's `u32` sums cannot overflow.
const CHUNK: usize = 32;
const _: () = assert!(CHUNK as u64 * FIELD_QMAX as u64 * (1 << (2 * FRAC_BITS)) < 1 << 32);

/// Centre of the candidates in window coordinates: the scorer works in cells relative to the
/// window origin, in `f32`, whatever the distance from the map origin.
#[derive(Clone, Copy, Debug)]
pub struct Centre {
    pub x_m: f64,
    pub y_m: f64,
    pub theta_rad: f64,
}

/// One heading's map from robot-frame points to window coordinates in 1/128 cells.
#[derive(Clone, Copy)]
struct Rotation {
    c: f32,
    s: f32,
    /// 128 / cell size.
    scale: f32,
    cu: f32,
    cv: f32,
}

impl Rotation {
    fn new(view: &FieldView, centre: Centre, theta: f64) -> Rotation {
        let inv = 1.0 / view.cell_m;
        let (s, c) = theta.sin_cos();
        let one = f64::from(ONE);
        // Cell centres at integers (hence −0.5), then 1/128-cell units, + 0.5 so that the
        // truncation below rounds to the nearest 1/128.
        let cu = (((centre.x_m - view.origin_x_m) * inv - 0.5) * one + 0.5) as f32;
        let cv = (((centre.y_m - view.origin_y_m) * inv - 0.5) * one + 0.5) as f32;
        Rotation { c: c as f32, s: s as f32, scale: (inv * one) as f32, cu, cv }
    }

    #[inline(always)]
    fn apply(&self, p: [f32; 2]) -> (f32, f32) {
        (self.cu + (self.c * p[0] - self.s * p[1]) * self.scale, self.cv + (self.s * p[0] + self.c * p[1]) * self.scale)
    }
}

impl FieldView<'_> {
    /// Bilinear interpolation at `(u, v)` in 1/128 cells, as `Σ q·w` (units of `q` × 2^14); 0
    /// (the floor) outside the window.
    #[inline]
    fn bilinear_q(&self, u: f32, v: f32) -> u64 {
        if !(u >= 0.0 && v >= 0.0) {
            return 0;
        }
        let (iu, iv) = (u as usize, v as usize); // saturating; the range check follows
        let (x, y) = (iu >> FRAC_BITS, iv >> FRAC_BITS);
        if x + 1 >= self.width || y + 1 >= self.width {
            return 0;
        }
        let (a, b) = ((iu & (ONE as usize - 1)) as i32, (iv & (ONE as usize - 1)) as i32);
        let (w0, w1) = weights(a, b);
        let c = y * self.width + x;
        (madd(self.pairs[c], w0) + madd(self.pairs[c + self.width], w1)) as u64
    }

    /// Turns a sum of `beams` lookups into the summed log-likelihood.
    fn score(&self, beams: usize, sum_q: u64) -> f32 {
        let unit = -f64::from(self.floor) / (f64::from(FIELD_QMAX) * f64::from(ONE * ONE));
        (beams as f64 * f64::from(self.floor) + sum_q as f64 * unit) as f32
    }
}

/// The two weight pairs `(w₀₀ | w₁₀ << 16, w₀₁ | w₁₁ << 16)` of fractions `a`, `b` in 1/128.
#[inline(always)]
fn weights(a: i32, b: i32) -> (u32, u32) {
    // (1 − a)·c = c·ONE − a·c: two multiplications instead of four, the same integers.
    let (ib, w10, w11) = (ONE - b, a * (ONE - b), a * b);
    ((((ib << FRAC_BITS) - w10) | w10 << 16) as u32, (((b << FRAC_BITS) - w11) | w11 << 16) as u32)
}

/// `pmaddwd` on one lane: `lo(p)·lo(w) + hi(p)·hi(w)`, all four non-negative `i16`.
#[inline(always)]
fn madd(p: u32, w: u32) -> u32 {
    (p & 0xFFFF) * (w & 0xFFFF) + (p >> 16) * (w >> 16)
}

/// The builds of the fast kernel (all give the same bits); [`Backend::best`] is the one to use,
/// the others are there for the tests and the benches.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Backend {
    Scalar,
    #[cfg(target_arch = "x86_64")]
    Sse2,
    #[cfg(target_arch = "x86_64")]
    Avx2,
    /// AVX2 with the outer rows of a radius-2 diamond packed two to a register (chosen by
    /// [`score`] for such sets when [`Backend::Avx2`] is asked for).
    #[cfg(target_arch = "x86_64")]
    Avx2Diamond,
    /// The packed diamond kernel with AVX-512 VNNI (`vpdpwssd`: multiply-add of word pairs into
    /// the accumulator, one instruction instead of `vpmaddwd` + `vpaddd`) on 256-bit registers;
    /// chosen instead of [`Backend::Avx2Diamond`] when the CPU has it.
    #[cfg(target_arch = "x86_64")]
    VnniDiamond,
}

impl Backend {
    /// The fastest build this CPU runs (AVX2 picked at run time).
    pub fn best() -> Backend {
        #[cfg(target_arch = "x86_64")]
        {
            if std::is_x86_feature_detected!("avx2") {
                return Backend::Avx2;
            }
            Backend::Sse2
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            Backend::Scalar
        }
    }

    /// Every build this CPU runs.
    pub fn available() -> Vec<Backend> {
        let mut v = vec![Backend::Scalar];
        #[cfg(target_arch = "x86_64")]
        {
            v.push(Backend::Sse2);
            if std::is_x86_feature_detected!("avx2") {
                v.push(Backend::Avx2);
                v.push(Backend::Avx2Diamond);
            }
            if vnni() {
                v.push(Backend::VnniDiamond);
            }
        }
        v
    }
}

/// Whether the CPU runs [`Backend::VnniDiamond`] (AVX2, AVX-512 VL and VNNI).
#[cfg(target_arch = "x86_64")]
fn vnni() -> bool {
    std::is_x86_feature_detected!("avx2")
        && std::is_x86_feature_detected!("avx512vl")
        && std::is_x86_feature_detected!("avx512vnni")
}

/// Scores a candidate set into `out` (candidate order of [`CandidateLayout`], heading-major).
/// When its position step is a whole number of cells, `cells_per_step`, the fast kernel runs for
/// radii up to 3 steps of 1–3 cells (the fine set, and the default coarse square of 3 steps of 2
/// cells); otherwise (`None`, or other radii and steps) one bilinear lookup per beam and
/// candidate. `backend` chooses the build of the fast kernel ([`Backend::best`]; one the CPU
/// lacks falls back to scalar); `pool` = `None` runs on the calling thread.
#[allow(clippy::too_many_arguments)]
pub fn score(
    backend: Backend,
    view: &FieldView,
    set: &CandidateLayout,
    cells_per_step: Option<i32>,
    points: &[[f32; 2]],
    centre: Centre,
    out: &mut [f32],
    pool: Option<&rayon::ThreadPool>,
) {
    let p = set.position_count();
    assert_eq!(out.len(), set.len());
    assert!(view.pairs.len() == view.width * view.width && view.width >= 16, "field window");
    let rs = set.positions.iter().map(|&[i, j]| i.abs().max(j.abs())).max().unwrap_or(0);
    let backend = if Backend::available().contains(&backend) { backend } else { Backend::Scalar };
    // The diamond of radius 2 (the default fine set) fits the packed AVX2 kernel: off the centre
    // row every position is at most one cell right of the centre (≤ 4 lanes).
    #[cfg(target_arch = "x86_64")]
    let backend = match backend {
        Backend::Avx2 | Backend::Avx2Diamond | Backend::VnniDiamond
            if rs == 2 && cells_per_step == Some(1) && set.positions.iter().all(|&[i, j]| j == 0 || i <= 1) =>
        {
            if backend != Backend::Avx2Diamond && vnni() {
                Backend::VnniDiamond
            } else {
                Backend::Avx2Diamond
            }
        }
        Backend::Avx2Diamond | Backend::VnniDiamond => Backend::Avx2,
        b => b,
    };
    let block = |(blk, rows): (usize, &mut [f32])| {
        let mut rots = [Rotation::new(view, centre, centre.theta_rad); HEADING_BLOCK];
        let rots = &mut rots[..rows.len() / p];
        for (k, rot) in rots.iter_mut().enumerate() {
            *rot = Rotation::new(view, centre, centre.theta_rad + set.heading_offset_rad(blk * HEADING_BLOCK + k));
        }
        let k = (backend, view, set, points, &*rots, rows);
        match (rs, cells_per_step) {
            (0, Some(_)) => fast_dispatch::<0, 1, 1>(k.0, k.1, k.2, k.3, k.4, k.5),
            (1, Some(1)) => fast_dispatch::<1, 1, 1>(k.0, k.1, k.2, k.3, k.4, k.5),
            (2, Some(1)) => fast_dispatch::<2, 1, 1>(k.0, k.1, k.2, k.3, k.4, k.5),
            (3, Some(1)) => fast_dispatch::<3, 1, 1>(k.0, k.1, k.2, k.3, k.4, k.5),
            (1, Some(2)) => fast_dispatch::<1, 2, 1>(k.0, k.1, k.2, k.3, k.4, k.5),
            (2, Some(2)) => fast_dispatch::<2, 2, 2>(k.0, k.1, k.2, k.3, k.4, k.5),
            (3, Some(2)) => fast_dispatch::<3, 2, 2>(k.0, k.1, k.2, k.3, k.4, k.5),
            (1, Some(3)) => fast_dispatch::<1, 3, 1>(k.0, k.1, k.2, k.3, k.4, k.5),
            (2, Some(3)) => fast_dispatch::<2, 3, 2>(k.0, k.1, k.2, k.3, k.4, k.5),
            _ => {
                for (rot, row) in rots.iter().zip(k.5.chunks_mut(p)) {
                    generic_heading(view, set, points, *rot, row);
                }
            }
        }
    };
    match pool {
        Some(pool) => pool.install(|| out.par_chunks_mut(p * HEADING_BLOCK).enumerate().for_each(block)),
        None => out.chunks_mut(p * HEADING_BLOCK).enumerate().for_each(block),
    }
}

fn generic_heading(view: &FieldView, set: &CandidateLayout, points: &[[f32; 2]], rot: Rotation, row: &mut [f32]) {
    let step = (set.position_step_m / view.cell_m * f64::from(ONE)) as f32;
    // Sums per candidate, reusing `row`'s length: at most 8 positions per pass on the stack.
    for (pass, out) in row.chunks_mut(LANES).enumerate() {
        let offsets = &set.positions[pass * LANES..pass * LANES + out.len()];
        let mut sums = [0u64; LANES];
        for &pt in points {
            let (u, v) = rot.apply(pt);
            for (s, &[i, j]) in sums.iter_mut().zip(offsets) {
                *s += view.bilinear_q(u + i as f32 * step, v + j as f32 * step);
            }
        }
        for (o, &s) in out.iter_mut().zip(&sums) {
            *o = view.score(points.len(), s);
        }
    }
}

/// Window index and weight pairs of a chunk of beams (first pass of the fast kernel).
struct Chunk {
    base: [u32; CHUNK],
    w0: [u32; CHUNK],
    w1: [u32; CHUNK],
}

impl Chunk {
    fn new() -> Chunk {
        Chunk { base: [0; CHUNK], w0: [0; CHUNK], w1: [0; CHUNK] }
    }
}

/// Headings scored together, chunk of beams by chunk of beams: a chunk's field rows, read for
/// the first heading of the block, are still in the L1 cache for the next ones (a beam's endpoint
/// moves by `range × 0.1°` per heading step), instead of being fetched again from L2 per heading.
const HEADING_BLOCK: usize = 8;
/// Lanes of a block row: `V` vectors of 8 pairs.
const MAX_LANES: usize = 16;
/// Block rows: `2·RS + 1 ≤ 7`.
const MAX_ROWS: usize = 7;
type Sums = [[u64; MAX_LANES]; MAX_ROWS];

/// First pass: for each point, the index of the lower-left pair of its block (`8·v` pairs wide,
/// `2q + 2` rows high, `q` cells left of and below the endpoint) and its weights; a block that
/// would leave the window gets weight 0 (scores the floor) at index 0.
#[inline(always)]
fn prepare(w: usize, q: usize, v: usize, rot: &Rotation, points: &[[f32; 2]], chunk: &mut Chunk) {
    // A whole chunk at a time (the last one padded with points that score the floor), so that
    // the loop below has a fixed trip count and vectorises without a scalar tail.
    let mut padded = [[f32::NAN; 2]; CHUNK];
    let points: &[[f32; 2]; CHUNK] = match points.try_into() {
        Ok(full) => full,
        Err(_) => {
            padded[..points.len()].copy_from_slice(points);
            &padded
        }
    };
    let one = ONE as f32;
    let lo = (q as i32 * ONE) as f32;
    // x0 = ⌊u⌋ − q ∈ [0, w − 8v] and y0 = ⌊v⌋ − q ∈ [0, w − 2q − 2] (exact in f32: w < 2^17).
    let u_hi = (w as f32 - (LANES * v) as f32 + 1.0 + q as f32) * one;
    let v_hi = (w as f32 - q as f32 - 1.0) * one;
    for (k, &pt) in points.iter().enumerate() {
        let (u, v) = rot.apply(pt);
        let inside = u >= lo && u < u_hi && v >= lo && v < v_hi;
        let (u, v) = if inside { (u, v) } else { (lo, lo) };
        // SAFETY: u, v are finite and in [lo, 2^24) here, so within i32.
        let (iu, iv) = unsafe { (u.to_int_unchecked::<i32>(), v.to_int_unchecked::<i32>()) };
        let (a, b) = (iu & (ONE - 1), iv & (ONE - 1));
        let base = ((iv >> FRAC_BITS) - q as i32) * w as i32 + (iu >> FRAC_BITS) - q as i32;
        let (w0, w1) = weights(a, b);
        let keep = if inside { u32::MAX } else { 0 };
        chunk.base[k] = base as u32;
        chunk.w0[k] = w0 & keep;
        chunk.w1[k] = w1 & keep;
    }
}

/// The fast kernel for a layout of radius `RS` steps of `CPS` cells (`Q = RS·CPS` cells) read
/// through `V` vectors of 8 lanes per block row (`2Q + 1 ≤ 8V`); block row `j` is the positions
/// `j − RS` steps up, lane `l` those `l − Q` cells right. Scores the consecutive headings of
/// `rots` (at most [`HEADING_BLOCK`]) into `rows`, one row of `position_count` per heading.
fn fast_dispatch<const RS: usize, const CPS: usize, const V: usize>(
    backend: Backend,
    view: &FieldView,
    set: &CandidateLayout,
    points: &[[f32; 2]],
    rots: &[Rotation],
    rows: &mut [f32],
) {
    const { assert!(2 * RS < MAX_ROWS && 2 * RS * CPS < LANES * V && V * LANES <= MAX_LANES) };
    let mut sums = [[[0u64; MAX_LANES]; MAX_ROWS]; HEADING_BLOCK];
    let sums = &mut sums[..rots.len()];
    match backend {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: `Avx2` is only used when the CPU reports AVX2 (`Backend::available`), and
        // `score` asserted the window size.
        Backend::Avx2 => unsafe { x86::headings_avx2::<RS, CPS, V>(view, rots, points, sums) },
        #[cfg(target_arch = "x86_64")]
        // SAFETY: as for `Avx2`; `score` picks it only for RS = 2, CPS = 1 (V = 1).
        Backend::Avx2Diamond if RS == 2 && CPS == 1 && V == 1 => unsafe {
            x86::headings_avx2_diamond(view, rots, points, sums)
        },
        #[cfg(target_arch = "x86_64")]
        // SAFETY: as for `Avx2`.
        Backend::Avx2Diamond => unsafe { x86::headings_avx2::<RS, CPS, V>(view, rots, points, sums) },
        #[cfg(target_arch = "x86_64")]
        // SAFETY: `score` picks it only when `vnni()` holds and for RS = 2, CPS = 1.
        Backend::VnniDiamond if RS == 2 && CPS == 1 && V == 1 => unsafe {
            x86::headings_vnni_diamond(view, rots, points, sums)
        },
        #[cfg(target_arch = "x86_64")]
        // SAFETY: as for `Avx2` (VNNI implies AVX2 here, `vnni`).
        Backend::VnniDiamond => unsafe { x86::headings_avx2::<RS, CPS, V>(view, rots, points, sums) },
        #[cfg(target_arch = "x86_64")]
        // SAFETY: SSE2 is part of x86-64; `score` asserted the window size.
        Backend::Sse2 => unsafe { x86::headings_sse2::<RS, CPS, V>(view, rots, points, sums) },
        Backend::Scalar => headings_scalar::<RS, CPS, V>(view, rots, points, sums),
    }
    for (row, sums) in rows.chunks_mut(set.position_count()).zip(sums.iter()) {
        for (out, &[i, j]) in row.iter_mut().zip(&set.positions) {
            let (l, r) = ((i * CPS as i32) as isize + (RS * CPS) as isize, j as isize + RS as isize);
            *out = view.score(points.len(), sums[r as usize][l as usize]);
        }
    }
}

/// The portable build: the same integer arithmetic, lane by lane.
fn headings_scalar<const RS: usize, const CPS: usize, const V: usize>(
    view: &FieldView,
    rots: &[Rotation],
    points: &[[f32; 2]],
    sums: &mut [Sums],
) {
    let (w, f) = (view.width, view.pairs);
    let lanes = LANES * V;
    let mut chunk = Chunk::new();
    for pts in points.chunks(CHUNK) {
        for (rot, sums) in rots.iter().zip(sums.iter_mut()) {
            prepare(w, RS * CPS, V, rot, pts, &mut chunk);
            let mut acc = [[0u32; MAX_LANES]; MAX_ROWS];
            for k in 0..pts.len() {
                let b = chunk.base[k] as usize;
                for (j, acc_j) in acc.iter_mut().enumerate().take(2 * RS + 1) {
                    let r0 = b + j * CPS * w;
                    let (lo, hi) = (&f[r0..r0 + lanes], &f[r0 + w..r0 + w + lanes]);
                    for l in 0..lanes {
                        acc_j[l] = acc_j[l].wrapping_add(madd(lo[l], chunk.w0[k]) + madd(hi[l], chunk.w1[k]));
                    }
                }
            }
            flush::<RS, V>(&acc, sums);
        }
    }
}

/// Adds a chunk's `u32` block sums (the `2·RS + 1` rows and `8V` lanes in use) to the totals.
#[inline(always)]
fn flush<const RS: usize, const V: usize>(acc: &[[u32; MAX_LANES]; MAX_ROWS], sums: &mut Sums) {
    for (s, a) in sums.iter_mut().zip(acc).take(2 * RS + 1) {
        for l in 0..LANES * V {
            s[l] += u64::from(a[l]);
        }
    }
}

#[cfg(target_arch = "x86_64")]
#[path = "matcher_x86.rs"]
mod x86;

/// Turns scores into the distribution `p_k = exp((s_k − s_max) / (τ n)) / Z` (f64 inside, f32
/// out) and returns the arg-max (the lowest index among equal maxima).
pub fn distribution(scores: &[f32], temperature: f64, beams: usize, out: &mut [f32]) -> usize {
    assert_eq!(scores.len(), out.len());
    let mut best = 0;
    for (k, &s) in scores.iter().enumerate() {
        if s > scores[best] {
            best = k;
        }
    }
    let s_max = f64::from(scores[best]);
    let scale = 1.0 / (temperature * beams.max(1) as f64);
    let term = |s: f32| ((f64::from(s) - s_max) * scale).exp();
    // Each exponential once when the set fits the stack buffer (845 by default): the same terms,
    // sum (same order) and quotients as evaluating them twice, which larger sets do.
    let mut terms = [0.0f64; 1024];
    if let Some(terms) = terms.get_mut(..scores.len()) {
        for (t, &s) in terms.iter_mut().zip(scores) {
            *t = term(s);
        }
        let z: f64 = terms.iter().sum();
        for (o, &t) in out.iter_mut().zip(terms.iter()) {
            *o = (t / z) as f32;
        }
    } else {
        let z: f64 = scores.iter().map(|&s| term(s)).sum();
        for (o, &s) in out.iter_mut().zip(scores) {
            *o = (term(s) / z) as f32;
        }
    }
    best
}
