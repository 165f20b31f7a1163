//! The portable copy of the kernels: the perceptron's forward and fused forward + backward
//! passes on the packed layout (`L` lanes, see `mod.rs`), the PCA projections and the gradient's
//! scaling, in `f32::mul_add` (IEEE 754 fused multiply-add, exactly rounded). Every function is
//! `#[inline(always)]`, so that the AVX2 copy (`avx2.rs`) is this code compiled again with the
//! AVX2 and FMA features enabled: the same operations in the same order, the same bits.

use super::shared::{Batch, MAX_OUTPUTS, SPARSE_MAX, TANH_CLAMP, TANH_P, TANH_Q};

/// The rational tanh (Eigen's `generic_fast_tanh_float`, max error ~1e-7 on f32), clamped
/// outside [−7.9, 7.9] (where tanh is ±1 in f32). Branch-free, so loops over it vectorise; the
/// polynomials are evaluated (Horner) in fused multiply-adds, which halves the instructions and
/// gives the same bits on every machine.
#[inline(always)]
pub(crate) fn tanh_fast(x: f32) -> f32 {
    let x = x.clamp(-TANH_CLAMP, TANH_CLAMP);
    let x2 = x * x;
    let mut p = x2.mul_add(TANH_P[0], TANH_P[1]);
    for c in &TANH_P[2..] {
        p = x2.mul_add(p, *c);
    }
    p *= x;
    let mut q = x2.mul_add(TANH_Q[0], TANH_Q[1]);
    for c in &TANH_Q[2..] {
        q = x2.mul_add(q, *c);
    }
    p / q
}

#[inline(always)]
fn lanes<const L: usize>(v: &[f32]) -> &[f32; L] {
    v[..L].try_into().expect("L lanes")
}

/// Hidden pre-activations `b1 + Σ_i x_i W1[i]` (then `a = tanh(·)`, padding 0). Two partial sums
/// (even and odd inputs, `h = (b1 + Σ_even) + Σ_odd`) halve the chain of dependent
/// multiply-adds, which bounds the latency of a row.
#[inline(always)]
fn preact<const L: usize>(p: &[f32], x: &[f32]) -> [f32; L] {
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
fn hidden<const L: usize>(p: &[f32], x: &[f32]) -> [f32; L] {
    let mut h = preact::<L>(p, x);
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
fn output<const L: usize>(p: &[f32], ni: usize, a: &[f32; L], out: &mut [f32]) {
    let w2 = ni * L + L;
    let b2 = w2 + out.len() * L;
    for (o, v) in out.iter_mut().enumerate() {
        *v = p[b2 + o] + dot_lanes(lanes::<L>(&p[w2 + o * L..]), a);
    }
}

/// The outputs of one row `x` (`out.len()` of them).
#[inline(always)]
pub(crate) fn forward<const L: usize>(p: &[f32], x: &[f32], out: &mut [f32]) {
    let a = hidden::<L>(p, x);
    output::<L>(p, x.len(), &a, out);
}

/// [`forward`] of `members` perceptrons stored back to back (`stride` values each) on the
/// same row, outputs member-major. The tanh of up to eight members runs as one batch: its
/// polynomial is a long chain of dependent operations, which one member's two or four vectors
/// cannot hide. Same bits as [`forward`] member by member.
#[inline(always)]
pub(crate) fn forward_many<const L: usize>(p: &[f32], stride: usize, x: &[f32], out: &mut [f32]) {
    let ni = x.len();
    let members = p.len() / stride;
    let no = out.len() / members;
    let mut start = 0;
    while start < members {
        let count = (members - start).min(8);
        let mut h = [[0f32; L]; 8];
        for k in 0..count {
            h[k] = preact::<L>(&p[(start + k) * stride..(start + k + 1) * stride], x);
        }
        for hk in h.iter_mut().take(count) {
            for v in hk.iter_mut() {
                *v = tanh_fast(*v);
            }
        }
        for k in 0..count {
            let m = start + k;
            output::<L>(&p[m * stride..(m + 1) * stride], ni, &h[k], &mut out[m * no..(m + 1) * no]);
        }
        start += count;
    }
}

/// `Σ_r ‖f(x_r) − y_r‖²` over the batch's rows.
#[inline(always)]
pub(crate) fn sq_error<const L: usize>(p: &[f32], b: Batch) -> f64 {
    let Batch { x, y, rows, ni, no } = b;
    let mut out = [0f32; MAX_OUTPUTS];
    let mut total = 0f64;
    for &r in rows {
        let r = r as usize;
        forward::<L>(p, &x[r * ni..(r + 1) * ni], &mut out[..no]);
        let mut row = 0f32;
        for o in 0..no {
            let e = out[o] - y[r * no + o];
            row = e.mul_add(e, row);
        }
        total += row as f64;
    }
    total
}

/// Forward and backward pass of each row of the batch, gradients of `½‖e‖²` summed into `g`
/// (packed): `∂b2 = e`, `∂W2[o] = e_o a`, `δ = (W2ᵀ e) ⊙ (1 − a²)`, `∂b1 = δ`, `∂W1[i] = x_i δ`.
/// Returns the rows' sum of squared errors.
#[inline(always)]
pub(crate) fn grad<const L: usize>(p: &[f32], b: Batch, g: &mut [f32]) -> f64 {
    let Batch { x, y, rows, ni, no } = b;
    let (ob1, ow2) = (ni * L, ni * L + L);
    let ob2 = ow2 + no * L;
    let mut out = [0f32; MAX_OUTPUTS];
    let mut total = 0f64;
    for &r in rows {
        let r = r as usize;
        let xr = &x[r * ni..(r + 1) * ni];
        let a = hidden::<L>(p, xr);
        output::<L>(p, ni, &a, &mut out[..no]);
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
        // `x_i` read once, before the stores: the batch's slices reach the kernel inside a struct,
        // so the compiler cannot tell that `g` does not overlap `x`, and re-reading `x_i` after
        // each store would keep this loop scalar.
        for (gw, &xi) in g[..ni * L].chunks_exact_mut(L).zip(xr) {
            let gw: &mut [f32; L] = gw.try_into().expect("L lanes");
            for j in 0..L {
                gw[j] = delta[j].mul_add(xi, gw[j]);
            }
        }
    }
    total
}

/// `g ← g · s`, then `g ← c · p + g` (one fused multiply-add) with the penalty `(c, p)`.
#[inline(always)]
pub(crate) fn scale(g: &mut [f32], s: f32, penalty: Option<(f32, &[f32])>) {
    match penalty {
        Some((c, p)) => g.iter_mut().zip(p).for_each(|(g, p)| *g = c.mul_add(*p, *g * s)),
        None => g.iter_mut().for_each(|g| *g *= s),
    }
}

/// Dense projection `out[j] = Σ_d bt[d][j] l[d]` (`bt` candidate-major, `L` lanes a row), four
/// partial sums over `d mod 4`, combined `(s0 + s1) + (s2 + s3)`.
#[inline(always)]
pub(crate) fn project<const L: usize>(bt: &[f32], l: &[f32], out: &mut [f32]) {
    let (mut a0, mut a1, mut a2, mut a3) = ([0f32; L], [0f32; L], [0f32; L], [0f32; L]);
    let bt = &bt[..l.len() * L];
    // Whole chunks of four candidates: the indices are provably in bounds (no checks in the loop).
    let (rows, ls) = (bt.chunks_exact(4 * L), l.chunks_exact(4));
    let (rest_rows, rest_l) = (rows.remainder(), ls.remainder());
    for (r, q) in rows.zip(ls) {
        let (l0, l1, l2, l3) = (q[0], q[1], q[2], q[3]);
        for j in 0..L {
            a0[j] = r[j].mul_add(l0, a0[j]);
            a1[j] = r[L + j].mul_add(l1, a1[j]);
            a2[j] = r[2 * L + j].mul_add(l2, a2[j]);
            a3[j] = r[3 * L + j].mul_add(l3, a3[j]);
        }
    }
    for (d, ld) in rest_l.iter().enumerate() {
        let a = match d {
            0 => &mut a0,
            1 => &mut a1,
            _ => &mut a2,
        };
        for j in 0..L {
            a[j] = rest_rows[d * L + j].mul_add(*ld, a[j]);
        }
    }
    for j in 0..L {
        out[j] = (a0[j] + a1[j]) + (a2[j] + a3[j]);
    }
}

/// [`project`]'s arithmetic for any lane count (k > 32).
pub(crate) fn project_slices(bt: &[f32], lanes: usize, l: &[f32], out: &mut [f32]) {
    let mut acc = vec![0f32; 4 * lanes];
    for (d, ld) in l.iter().enumerate() {
        let a = &mut acc[(d % 4) * lanes..(d % 4 + 1) * lanes];
        for j in 0..lanes {
            a[j] = bt[d * lanes + j].mul_add(*ld, a[j]);
        }
    }
    for j in 0..lanes {
        out[j] = (acc[j] + acc[lanes + j]) + (acc[2 * lanes + j] + acc[3 * lanes + j]);
    }
}

/// The floored projection `out[j] = Σ_{d : |l_d| ≥ floor} bt[d][j] l_d`, the visited candidates
/// in order, one running sum, `G` groups of 8 lanes: blocks of 32 likelihoods are tested at once
/// by their largest magnitude (most blocks are wholly below the floor; on the bits, so that the
/// test vectorises), the indices above it listed, and the listed candidates accumulated.
#[inline(always)]
pub(crate) fn sparse<const G: usize>(bt: &[f32], l: &[f32], floor: f32, out: &mut [f32]) {
    let lanes = 8 * G;
    if l.len() > SPARSE_MAX {
        return sparse_slices(bt, lanes, l, floor, out);
    }
    // |v| ≥ floor on the IEEE bits: for non-negative floats the order of the bits is the order of
    // the values (a NaN counts as above the floor and propagates, as in the dense projection).
    let fb = floor.to_bits();
    // Not zeroed (a 2 KB memset a frame, measured at ~5 % of a dSML prediction): only the
    // first `n` entries are read, and each of them was written by the scan.
    let mut idx = [std::mem::MaybeUninit::<u16>::uninit(); SPARSE_MAX];
    let mut n = 0usize;
    for (c, block) in l.chunks(32).enumerate() {
        let mut top = 0u32;
        for v in block {
            top = top.max(v.to_bits() & 0x7fff_ffff);
        }
        if top < fb {
            continue;
        }
        for (i, v) in block.iter().enumerate() {
            if v.to_bits() & 0x7fff_ffff >= fb {
                idx[n].write((c * 32 + i) as u16); // n ≤ this index < SPARSE_MAX
                n += 1;
            }
        }
    }
    let mut a = [[0f32; 8]; G];
    for d in &idx[..n] {
        // SAFETY: entries `0..n` were written by the scan above.
        let d = unsafe { d.assume_init() } as usize;
        let (r, v) = (&bt[d * lanes..(d + 1) * lanes], l[d]);
        for g in 0..G {
            for j in 0..8 {
                a[g][j] = r[g * 8 + j].mul_add(v, a[g][j]);
            }
        }
    }
    for g in 0..G {
        out[g * 8..g * 8 + 8].copy_from_slice(&a[g]);
    }
}

/// [`sparse`]'s arithmetic for any lane count (k > 32, or more than `SPARSE_MAX` candidates).
pub(crate) fn sparse_slices(bt: &[f32], lanes: usize, l: &[f32], floor: f32, out: &mut [f32]) {
    out[..lanes].fill(0.0);
    for (d, &v) in l.iter().enumerate() {
        if v.to_bits() & 0x7fff_ffff >= floor.to_bits() {
            for j in 0..lanes {
                out[j] = bt[d * lanes + j].mul_add(v, out[j]);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tanh_fast_matches_tanh() {
        let mut worst = 0f64;
        for i in -20000..=20000 {
            let x = i as f32 * 1e-3;
            worst = worst.max((tanh_fast(x) as f64 - (x as f64).tanh()).abs());
        }
        assert!(worst < 5e-7, "max abs error {worst}");
        assert_eq!(tanh_fast(100.0), tanh_fast(7.905_311));
        assert!((tanh_fast(100.0) - 1.0).abs() < 1e-6);
    }
}
