//! Scoring the candidates against the likelihood field (DESIGN §4.3): the hot loop.
//!
//! `s_k = Σ_b F(T_k · r_b)`, the sum over the beam endpoints `r_b` (robot frame) of the bilinearly
//! interpolated field at the endpoint moved by candidate `k`. A point outside the window scores
//! the floor `ln z_rand`, so every candidate sums the same number of beams.
//!
//! Fine set ([`score_fine`]): the scan is rotated once per heading; since the position offsets
//! are whole cells along the map axes, all positions of a heading share each beam's bilinear
//! weights. Per beam and heading the kernel reads the `(2Q+2)` field rows around the endpoint
//! (`Q` = layout radius in cells), interpolates each along x for 8 consecutive x offsets (one
//! unaligned 9-float window: the compiler vectorises this fixed-size loop), then along y, and adds
//! the result to a `(2Q+1) × 8` accumulator of every offset of the square: ~`2Q+2` row loads per
//! beam instead of 4 loads per beam and candidate. Hand-written because this is the measured hot
//! loop (`slamcorr bench slam`); no allocation, flat arrays, one heading per task so the result
//! does not depend on the number of threads.
//!
//! Other sets (coarse stage, layouts wider than 3 cells) use [`score_generic`], one bilinear
//! lookup per beam and candidate.

use rayon::prelude::*;

use crate::candidates::CandidateSet;

/// Read-only view of the field window the scorer needs.
#[derive(Clone, Copy)]
pub struct FieldView<'a> {
    pub field: &'a [f32],
    pub width: usize,
    pub origin_x_m: f64,
    pub origin_y_m: f64,
    pub cell_m: f64,
    pub floor: f32,
}

/// Largest layout radius, in cells, of the fast kernel (`2Q + 1 ≤ 7 < 8` lanes).
pub const FAST_MAX_CELLS: i32 = 3;
const LANES: usize = 8;

impl FieldView<'_> {
    /// Bilinear interpolation at continuous cell coordinates (cell centres at integers).
    #[inline]
    fn bilinear(&self, u: f32, v: f32) -> f32 {
        // Truncation is the floor for u, v ≥ 0 (and avoids a libm `floorf` call on baseline
        // x86-64); negative coordinates are outside the window anyway.
        if !(u >= 0.0 && v >= 0.0) {
            return self.floor;
        }
        let (x, y) = (u as usize, v as usize);
        let (fu, fv) = (u - x as f32, v - y as f32);
        if x + 1 >= self.width || y + 1 >= self.width {
            return self.floor;
        }
        let b = y * self.width + x;
        let f = self.field;
        let (a0, a1, b0, b1) = (f[b], f[b + 1], f[b + self.width], f[b + self.width + 1]);
        let lo = a0 + fu * (a1 - a0);
        let hi = b0 + fu * (b1 - b0);
        lo + fv * (hi - lo)
    }
}

/// Centre of the candidates in window coordinates: the scorer works in cells relative to the
/// window origin, in `f32`, whatever the distance from the map origin.
#[derive(Clone, Copy, Debug)]
pub struct Centre {
    pub x_m: f64,
    pub y_m: f64,
    pub theta_rad: f64,
}

/// Scores the fine set into `out` (candidate order of [`CandidateSet`]); `cells_per_step` is the
/// position step in cells. `pool` = `None` runs on the calling thread.
pub fn score_fine(view: &FieldView, set: &CandidateSet, cells_per_step: i32, points: &[[f32; 2]], centre: Centre, out: &mut [f32], pool: Option<&rayon::ThreadPool>) {
    let p = set.position_count();
    assert_eq!(out.len(), set.len());
    let q = set.offsets.iter().map(|&(i, j)| i.abs().max(j.abs())).max().unwrap_or(0) * cells_per_step;
    let avx = use_avx();
    let heading = |(h, row): (usize, &mut [f32])| {
        let theta = centre.theta_rad + set.heading_offset_rad(h);
        match q {
            0..=3 => fast_dispatch(avx, q, view, set, cells_per_step, points, centre, theta, row),
            _ => generic_heading(view, set, points, centre, theta, row),
        }
    };
    match pool {
        Some(pool) => pool.install(|| out.par_chunks_mut(p).enumerate().for_each(heading)),
        None => out.chunks_mut(p).enumerate().for_each(heading),
    }
}

/// Scores any candidate set with one bilinear lookup per beam and candidate.
pub fn score_generic(view: &FieldView, set: &CandidateSet, points: &[[f32; 2]], centre: Centre, out: &mut [f32], pool: Option<&rayon::ThreadPool>) {
    let p = set.position_count();
    assert_eq!(out.len(), set.len());
    let heading = |(h, row): (usize, &mut [f32])| {
        generic_heading(view, set, points, centre, centre.theta_rad + set.heading_offset_rad(h), row)
    };
    match pool {
        Some(pool) => pool.install(|| out.par_chunks_mut(p).enumerate().for_each(heading)),
        None => out.chunks_mut(p).enumerate().for_each(heading),
    }
}

fn generic_heading(view: &FieldView, set: &CandidateSet, points: &[[f32; 2]], centre: Centre, theta: f64, row: &mut [f32]) {
    let inv = 1.0 / view.cell_m;
    let (s, c) = theta.sin_cos();
    let (s, c) = (s as f32, c as f32);
    let cu = ((centre.x_m - view.origin_x_m) * inv - 0.5) as f32;
    let cv = ((centre.y_m - view.origin_y_m) * inv - 0.5) as f32;
    let step = (set.position_step_m * inv) as f32;
    let inv = inv as f32;
    row.fill(0.0);
    for pt in points {
        let u = cu + (c * pt[0] - s * pt[1]) * inv;
        let v = cv + (s * pt[0] + c * pt[1]) * inv;
        for (acc, &(i, j)) in row.iter_mut().zip(&set.offsets) {
            *acc += view.bilinear(u + i as f32 * step, v + j as f32 * step);
        }
    }
}

#[inline(always)]
fn lerp_row(win: &[f32; LANES + 1], f: f32) -> [f32; LANES] {
    let mut out = [0.0f32; LANES];
    for l in 0..LANES {
        out[l] = win[l] + f * (win[l + 1] - win[l]);
    }
    out
}

/// Whether the AVX build of the fast kernel runs. AVX only, without FMA: the same IEEE
/// multiplies and adds in the same order as the SSE2 build, so results are bit-identical on any
/// x86-64 machine (checked by a test).
fn use_avx() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::is_x86_feature_detected!("avx")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

#[allow(clippy::too_many_arguments)]
fn fast_dispatch(avx: bool, q: i32, view: &FieldView, set: &CandidateSet, cps: i32, points: &[[f32; 2]], centre: Centre, theta: f64, row: &mut [f32]) {
    #[cfg(target_arch = "x86_64")]
    if avx {
        // SAFETY: `avx` is true only when the CPU reports AVX (`use_avx`).
        unsafe {
            match q {
                0 => fast_heading_avx::<0>(view, set, cps, points, centre, theta, row),
                1 => fast_heading_avx::<1>(view, set, cps, points, centre, theta, row),
                2 => fast_heading_avx::<2>(view, set, cps, points, centre, theta, row),
                _ => fast_heading_avx::<3>(view, set, cps, points, centre, theta, row),
            }
        }
        return;
    }
    let _ = avx;
    match q {
        0 => fast_heading::<0>(view, set, cps, points, centre, theta, row),
        1 => fast_heading::<1>(view, set, cps, points, centre, theta, row),
        2 => fast_heading::<2>(view, set, cps, points, centre, theta, row),
        _ => fast_heading::<3>(view, set, cps, points, centre, theta, row),
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
#[allow(clippy::too_many_arguments)]
unsafe fn fast_heading_avx<const Q: usize>(view: &FieldView, set: &CandidateSet, cps: i32, points: &[[f32; 2]], centre: Centre, theta: f64, row: &mut [f32]) {
    fast_heading::<Q>(view, set, cps, points, centre, theta, row)
}

/// Test hook: the fine scores with the portable (SSE2) build, whatever the CPU.
#[doc(hidden)]
pub fn score_fine_portable(view: &FieldView, set: &CandidateSet, cells_per_step: i32, points: &[[f32; 2]], centre: Centre, out: &mut [f32]) {
    let q = set.offsets.iter().map(|&(i, j)| i.abs().max(j.abs())).max().unwrap_or(0) * cells_per_step;
    assert!(q <= FAST_MAX_CELLS);
    for (h, row) in out.chunks_mut(set.position_count()).enumerate() {
        fast_dispatch(false, q, view, set, cells_per_step, points, centre, centre.theta_rad + set.heading_offset_rad(h), row);
    }
}

/// One heading of the fast kernel for a layout within `±Q` cells.
#[inline(always)]
fn fast_heading<const Q: usize>(view: &FieldView, set: &CandidateSet, cells_per_step: i32, points: &[[f32; 2]], centre: Centre, theta: f64, row: &mut [f32]) {
    let w = view.width;
    let inv = 1.0 / view.cell_m;
    let (s, c) = theta.sin_cos();
    let (s, c) = (s as f32, c as f32);
    let cu = ((centre.x_m - view.origin_x_m) * inv - 0.5) as f32;
    let cv = ((centre.y_m - view.origin_y_m) * inv - 0.5) as f32;
    let inv = inv as f32;
    let f = view.field;
    // acc[r][l]: offset (l − Q, r − Q) cells; rows 2Q+1 ≤ 7.
    let mut acc = [[0.0f32; LANES]; 7];
    let mut outside = 0u32;
    let rows = 2 * Q + 1;
    let limit = w as isize - (LANES as isize + 1);
    for pt in points {
        let u = cu + (c * pt[0] - s * pt[1]) * inv;
        let v = cv + (s * pt[0] + c * pt[1]) * inv;
        // Truncation = floor for the non-negative coordinates that can be inside (no `floorf`).
        let (iu, iv) = (u as isize, v as isize);
        let (fu, fv) = (u - iu as f32, v - iv as f32);
        let (x0, y0) = (iu - Q as isize, iv - Q as isize);
        if !(u >= 0.0 && v >= 0.0) || x0 < 0 || y0 < 0 || x0 > limit || y0 + rows as isize >= w as isize {
            outside += 1;
            continue;
        }
        let base = y0 as usize * w + x0 as usize;
        let window = |r: usize| -> &[f32; LANES + 1] {
            let b = base + r * w;
            // In bounds by the check above: x0 + 9 ≤ w and y0 + 2Q + 1 < w.
            f[b..b + LANES + 1].try_into().unwrap_or(&[0.0; LANES + 1])
        };
        let mut lo = lerp_row(window(0), fu);
        for (r, acc_r) in acc.iter_mut().enumerate().take(rows) {
            let hi = lerp_row(window(r + 1), fu);
            for l in 0..LANES {
                acc_r[l] += lo[l] + fv * (hi[l] - lo[l]);
            }
            lo = hi;
        }
    }
    let floor_sum = outside as f32 * view.floor;
    for (out, &(i, j)) in row.iter_mut().zip(&set.offsets) {
        let (l, r) = ((i * cells_per_step + Q as i32) as usize, (j * cells_per_step + Q as i32) as usize);
        *out = acc[r][l] + floor_sum;
    }
}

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
    let z: f64 = scores.iter().map(|&s| ((f64::from(s) - s_max) * scale).exp()).sum();
    for (o, &s) in out.iter_mut().zip(scores) {
        *o = (((f64::from(s) - s_max) * scale).exp() / z) as f32;
    }
    best
}
