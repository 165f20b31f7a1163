//! PCA of the likelihood distributions (paper section IV-C: 845 candidates → k = 24 components),
//! fitted on training frames only (docs/design.md §6).
//!
//! Fit: covariance `C = Xcᵀ Xc / (N − 1)` of the centred rows (the mean in `f64` first, then
//! `Xcᵀ Xc` summed over blocks of 2048 rows, so the rows need never be in memory at once:
//! [`Pca::fit_rows`]), eigen-decomposition with faer's
//! `self_adjoint_eigen` (docs/design.md §11: 20000 × 845 → 24 in 0.56 s), the `k` eigenvectors of the
//! largest eigenvalues, each signed so that its largest-magnitude entry is positive (a
//! deterministic sign, so the same data gives the same model bytes).
//!
//! Floor: likelihoods below `floor` (a model parameter, 1e-6 by default: together they carry
//! under 0.1 % of a frame's probability) count as 0, in the fit and in every projection. The
//! SLAM's distributions are exponentials of summed beam scores, so most of the 845 candidates
//! sit far below it (about 89 % of them on the simulated tracks): the projection then visits
//! only the candidates above the floor, in candidate order, in about a tenth of the dense time
//! (a measured hot loop: BENCHMARKS.md, learn). Floor 0 is the dense projection.
//!
//! Projection (online, per frame): `z_j = v_j · l − v_j · μ` in `f32`. The hot loop (845 × 24
//! multiply-adds a frame, the bulk of a dSML prediction) runs across the components with the
//! basis stored candidate-major, four interleaved partial sums over the candidates, and fused
//! multiply-adds: `mul_add` is exactly rounded by IEEE 754, so every copy of the kernels
//! (`kernels/`, selected at run time) gives the same bits on every machine.

use crate::kernels;
use crate::{Error, Result};
use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, Side};
use serde::{Deserialize, Serialize};

/// Rows per block of the covariance sum in [`Pca::fit_rows`] (2048 × 845 f64: 14 MB).
const COV_BLOCK: usize = 2048;

/// A fitted projection `D → k`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Pca {
    /// Input dimension (candidates).
    pub dim: usize,
    /// Kept components.
    pub k: usize,
    /// Training mean, `dim` values.
    pub mean: Vec<f32>,
    /// Components, `k × dim` row-major, strongest first.
    pub basis: Vec<f32>,
    /// Eigenvalues of the kept components (variance along each).
    pub variances: Vec<f64>,
    /// Fraction of the total variance the `k` components explain (over all `dim`, not only the
    /// kept ones).
    pub explained: f64,
    /// Likelihoods below this count as 0 (0: dense).
    #[serde(default)]
    pub floor: f32,
    /// `v_j · μ`, cached.
    #[serde(skip)]
    offsets: Vec<f32>,
    /// The basis candidate-major, `dim × lanes` with `lanes` = k rounded up to 8, zero-padded.
    #[serde(skip)]
    by_candidate: Vec<f32>,
}

impl Pca {
    /// Fits on `rows` likelihood vectors of length `dim` (row-major), values below `floor` taken
    /// as 0.
    pub fn fit(data: &[f32], dim: usize, k: usize, floor: f32) -> Result<Pca> {
        if dim == 0 || !data.len().is_multiple_of(dim) {
            return Err(Error::Shape(format!(
                "likelihood matrix of {} values is not a multiple of {dim} candidates",
                data.len()
            )));
        }
        Pca::fit_rows(dim, k, floor, |each| data.chunks_exact(dim).for_each(each))
    }

    /// [`Pca::fit`] on rows that `rows` hands, one at a time, to the function it is given, so
    /// that the caller need not gather them into one matrix. It is called twice (the mean, then
    /// the covariance) and must give the same rows, in the same order, both times. Memory:
    /// `dim²` f64 for the covariance plus a block of 2048 rows, whatever the row count.
    pub fn fit_rows(dim: usize, k: usize, floor: f32, rows: impl Fn(&mut dyn FnMut(&[f32]))) -> Result<Pca> {
        if dim == 0 {
            return Err(Error::Shape("likelihood rows of 0 candidates".into()));
        }
        if !(floor.is_finite() && floor >= 0.0) {
            return Err(Error::Config(format!("likelihood floor {floor} (expected a finite value ≥ 0)")));
        }
        let cut = |v: f32| if floor == 0.0 || v.abs() >= floor { v } else { 0.0 };
        let mut mean = vec![0f64; dim];
        let (mut count, mut bad_len) = (0usize, None);
        rows(&mut |r| {
            if r.len() != dim {
                bad_len.get_or_insert(r.len());
                return;
            }
            count += 1;
            for (m, v) in mean.iter_mut().zip(r) {
                *m += cut(*v) as f64;
            }
        });
        if let Some(len) = bad_len {
            return Err(Error::Shape(format!("a likelihood row of {len} values for {dim} candidates")));
        }
        if k == 0 || k > dim || count < 2 {
            return Err(Error::Config(format!("PCA with k = {k} of {dim} candidates on {count} frames")));
        }
        mean.iter_mut().for_each(|m| *m /= count as f64);
        // C = Σ_blocks Bᵀ B over the centred rows, each block stored transposed (one row a column)
        let mut cov = Mat::<f64>::zeros(dim, dim);
        let mut block = Mat::<f64>::zeros(dim, COV_BLOCK.min(count));
        let (mut filled, mut seen) = (0usize, 0usize);
        let add = |cov: &mut Mat<f64>, block: &Mat<f64>, n: usize| {
            let b = block.subcols(0, n);
            matmul(cov.as_mut(), Accum::Add, b, b.transpose(), 1.0, faer::get_global_parallelism());
        };
        rows(&mut |r| {
            let mut col = block.col_mut(filled);
            for d in 0..dim {
                col[d] = cut(r[d]) as f64 - mean[d];
            }
            (filled, seen) = (filled + 1, seen + 1);
            if filled == block.ncols() {
                add(&mut cov, &block, filled);
                filled = 0;
            }
        });
        assert_eq!(seen, count, "the rows function gave a different number of rows on its second call");
        add(&mut cov, &block, filled);
        let scale = 1.0 / (count as f64 - 1.0);
        let evd = cov
            .self_adjoint_eigen(Side::Lower)
            .map_err(|e| Error::Numeric(format!("PCA eigen-decomposition failed: {e:?}")))?;
        let (s, u) = (evd.S().column_vector(), evd.U());
        let total: f64 = (0..dim).map(|i| s[i].max(0.0)).sum::<f64>() * scale;
        let mut basis = vec![0f32; k * dim];
        let mut variances = Vec::with_capacity(k);
        for j in 0..k {
            let col = dim - 1 - j; // eigenvalues are ascending
            variances.push(s[col].max(0.0) * scale);
            let (mut big, mut sign) = (0f64, 1f64);
            for d in 0..dim {
                if u[(d, col)].abs() > big {
                    big = u[(d, col)].abs();
                    sign = u[(d, col)].signum();
                }
            }
            for d in 0..dim {
                basis[j * dim + d] = (sign * u[(d, col)]) as f32;
            }
        }
        let explained = if total > 0.0 { variances.iter().sum::<f64>() / total } else { 0.0 };
        let mean: Vec<f32> = mean.iter().map(|m| *m as f32).collect();
        Ok(Pca::from_parts(dim, k, mean, basis, variances, explained, floor))
    }

    /// Rebuilds from stored parts (the model file); shapes and the floor are checked by the
    /// caller.
    pub fn from_parts(
        dim: usize,
        k: usize,
        mean: Vec<f32>,
        basis: Vec<f32>,
        variances: Vec<f64>,
        explained: f64,
        floor: f32,
    ) -> Pca {
        assert_eq!(mean.len(), dim);
        assert_eq!(basis.len(), k * dim);
        let lanes = k.div_ceil(8) * 8;
        let mut by_candidate = vec![0f32; dim * lanes];
        for j in 0..k {
            for d in 0..dim {
                by_candidate[d * lanes + j] = basis[j * dim + d];
            }
        }
        let mut pca = Pca { dim, k, mean, basis, variances, explained, floor, offsets: vec![0.0; lanes], by_candidate };
        let mut offsets = vec![0f32; lanes];
        pca.project_lanes(&pca.by_candidate, &pca.mean, &mut offsets, false);
        pca.offsets = offsets;
        pca
    }

    /// `out[j] = Σ_d B[d][j] l[d]` as the sum of two halves of the candidates (`A + B`, each a
    /// fixed-order sum), computed in the order `flip` says. The result does not depend on
    /// `flip`; the memory traffic does: the half read last stays in L1 for the next frame when
    /// consecutive frames alternate (the 81 KB basis of 845 × 24 does not fit in L1).
    fn project_lanes(&self, bt: &[f32], l: &[f32], out: &mut [f32], flip: bool) {
        let lanes = bt.len() / self.dim.max(1);
        let split = self.dim / 2;
        let (bt_a, bt_b) = bt.split_at(split * lanes);
        let (l_a, l_b) = l.split_at(split);
        let mut a = [0f32; 32];
        let mut b = [0f32; 32];
        if lanes <= 32 {
            let (a, b) = (&mut a[..lanes], &mut b[..lanes]);
            if flip {
                kernels::project(bt_b, lanes, l_b, b);
                kernels::project(bt_a, lanes, l_a, a);
            } else {
                kernels::project(bt_a, lanes, l_a, a);
                kernels::project(bt_b, lanes, l_b, b);
            }
            for j in 0..lanes {
                out[j] = a[j] + b[j];
            }
        } else {
            let mut a = vec![0f32; lanes];
            let mut b = vec![0f32; lanes];
            kernels::project(bt_a, lanes, l_a, &mut a);
            kernels::project(bt_b, lanes, l_b, &mut b);
            for j in 0..lanes {
                out[j] = a[j] + b[j];
            }
        }
    }

    /// Projects one likelihood vector onto the components.
    #[inline]
    pub fn project(&self, likelihoods: &[f32], out: &mut [f32]) {
        self.project_flip(likelihoods, out, false)
    }

    /// [`Pca::project`] with the memory order of the two halves given (same result bits):
    /// alternate `flip` from frame to frame for speed.
    #[inline]
    pub(crate) fn project_flip(&self, likelihoods: &[f32], out: &mut [f32], flip: bool) {
        self.project_with(&self.by_candidate, likelihoods, out, flip)
    }

    /// The candidate-major basis with the rows permuted for [`Pca::project_rows`]: row `d` is
    /// candidate `perm[d]`'s.
    pub(crate) fn permuted_rows(&self, perm: &[u32]) -> Vec<f32> {
        assert_eq!(perm.len(), self.dim, "permutation length");
        let lanes = self.by_candidate.len() / self.dim.max(1);
        let mut rows = Vec::with_capacity(self.by_candidate.len());
        for &to in perm {
            rows.extend_from_slice(&self.by_candidate[to as usize * lanes..(to as usize + 1) * lanes]);
        }
        rows
    }

    /// The projection of the permuted vector `l'` with `l'[perm[d]] = l[d]` (a frame's
    /// distribution turned into other axes, [`crate::QuarterTurns`]) without building
    /// it: the projection of `l` itself on `rows = permuted_rows(perm)`. (The sum runs in the
    /// order of `l`, so the bits may differ from `project(l')`'s in the last place; the fit's
    /// features and every correction take this path.)
    pub(crate) fn project_rows(&self, likelihoods: &[f32], rows: &[f32], out: &mut [f32], flip: bool) {
        assert_eq!(rows.len(), self.by_candidate.len(), "permuted basis size");
        self.project_with(rows, likelihoods, out, flip)
    }

    fn project_with(&self, bt: &[f32], likelihoods: &[f32], out: &mut [f32], flip: bool) {
        assert_eq!(likelihoods.len(), self.dim, "likelihood vector length");
        let n = self.offsets.len();
        let (mut small, mut large) = ([0f32; 32], Vec::new());
        let lanes: &mut [f32] = if n <= 32 {
            &mut small[..n]
        } else {
            large.resize(n, 0f32);
            &mut large
        };
        if self.floor > 0.0 {
            kernels::project_floored(bt, n, likelihoods, self.floor, lanes);
        } else {
            self.project_lanes(bt, likelihoods, lanes, flip);
        }
        for j in 0..self.k {
            out[j] = lanes[j] - self.offsets[j];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use slamcorr_geom::SplitMix64;

    #[test]
    fn recovers_the_dominant_direction_of_planted_data() {
        // 3-D data: large variance along (1, 1, 0)/√2, small along z, tiny noise.
        let mut r = SplitMix64::new(4);
        let mut data = Vec::new();
        for _ in 0..2000 {
            let a = (r.next_f64() - 0.5) * 10.0;
            let b = (r.next_f64() - 0.5) * 1.0;
            let n = (r.next_f64() - 0.5) * 0.01;
            data.extend([(a + n) as f32 + 3.0, (a - n) as f32 - 1.0, b as f32]);
        }
        let pca = Pca::fit(&data, 3, 2, 0.0).unwrap();
        let s = std::f32::consts::FRAC_1_SQRT_2;
        assert!(
            (pca.basis[0] - s).abs() < 1e-3 && (pca.basis[1] - s).abs() < 1e-3 && pca.basis[2].abs() < 5e-3,
            "{:?}",
            pca.basis
        );
        assert!(pca.basis[5].abs() > 0.999, "{:?}", pca.basis);
        // var of a uniform of width 10 is 100/12 per the 2-D direction: 2 · 100/12 / 2 … along the
        // unit vector (a, a)/√2 the variance is 2 · var(a) = 16.67.
        assert!((pca.variances[0] - 16.67).abs() < 1.0, "{:?}", pca.variances);
        assert!(pca.explained > 0.99);
        let mut z = [0f32; 2];
        pca.project(&[3.0 + 1.0, -1.0 + 1.0, 0.5], &mut z);
        assert!((z[0] - 2.0 * s).abs() < 0.05 && (z[1] - 0.5).abs() < 1e-2, "{z:?}");
    }

    #[test]
    fn projection_paths_agree_bit_for_bit_and_match_f64() {
        let mut r = SplitMix64::new(5);
        for k in [3usize, 24, 40] {
            let dim = 845;
            let basis: Vec<f32> = (0..k * dim).map(|_| r.next_f64() as f32 - 0.5).collect();
            let mean: Vec<f32> = (0..dim).map(|_| r.next_f64() as f32 * 1e-3).collect();
            let pca = Pca::from_parts(dim, k, mean.clone(), basis.clone(), vec![1.0; k], 1.0, 0.0);
            let l: Vec<f32> = (0..dim).map(|_| r.next_f64() as f32 * 2e-3).collect();
            let mut z = vec![0f32; k];
            pca.project(&l, &mut z);
            for j in 0..k {
                let exact: f64 = (0..dim).map(|d| basis[j * dim + d] as f64 * (l[d] as f64 - mean[d] as f64)).sum();
                assert!((z[j] as f64 - exact).abs() < 1e-5, "k {k} j {j}: {} vs {exact}", z[j]);
            }
            // (every copy of the kernels gives the same bits: `kernels/tests.rs`)
            let lanes = k.div_ceil(8) * 8;
            let mut a = vec![0f32; lanes];
            pca.project_lanes(&pca.by_candidate, &l, &mut a, false);
            let mut c = vec![0f32; lanes];
            pca.project_lanes(&pca.by_candidate, &l, &mut c, true);
            assert_eq!(a, c, "k {k}: the memory order does not change the bits");
        }
    }

    #[test]
    fn the_floored_projection_is_the_dense_one_of_the_floored_vector() {
        let mut r = SplitMix64::new(6);
        // 8, 16, 24 and 32 lanes and the generic path
        for k in [3usize, 16, 24, 32, 40] {
            let dim = 845;
            let basis: Vec<f32> = (0..k * dim).map(|_| r.next_f64() as f32 - 0.5).collect();
            let mean: Vec<f32> = (0..dim).map(|_| r.next_f64() as f32 * 1e-3).collect();
            let floored = Pca::from_parts(dim, k, mean.clone(), basis.clone(), vec![1.0; k], 1.0, 1e-6);
            let dense = Pca::from_parts(dim, k, mean.clone(), basis.clone(), vec![1.0; k], 1.0, 0.0);
            // a peak of ~90 candidates above the floor, the rest far below it (and some exact 0)
            let l: Vec<f32> = crate::test_data::peaked_likelihoods(&mut r, dim);
            let cut: Vec<f32> = l.iter().map(|&v| if v >= 1e-6 { v } else { 0.0 }).collect();
            let (mut a, mut b) = (vec![0f32; k], vec![0f32; k]);
            floored.project(&l, &mut a);
            dense.project(&cut, &mut b);
            for j in 0..k {
                assert!((a[j] - b[j]).abs() < 1e-6, "k {k} j {j}: {} vs {}", a[j], b[j]);
                let exact: f64 = (0..dim).map(|d| basis[j * dim + d] as f64 * (cut[d] as f64 - mean[d] as f64)).sum();
                assert!((a[j] as f64 - exact).abs() < 1e-5, "k {k} j {j}: {} vs {exact}", a[j]);
            }
            // a NaN counts as above the floor (it propagates)
            let mut bad = l.clone();
            bad[5] = f32::NAN;
            floored.project(&bad, &mut a);
            assert!(a.iter().all(|v| v.is_nan()), "k {k}: {a:?}");
        }
    }

    #[test]
    fn the_permuted_projection_is_the_projection_of_the_permuted_vector() {
        let mut r = SplitMix64::new(9);
        let dim = 845;
        for (k, floor) in [(24usize, 1e-6f32), (24, 0.0), (40, 1e-6)] {
            let basis: Vec<f32> = (0..k * dim).map(|_| r.next_f64() as f32 - 0.5).collect();
            let pca = Pca::from_parts(dim, k, vec![1e-3; dim], basis, vec![1.0; k], 1.0, floor);
            // a permutation (reversal, then a rotation by 100) and a peaked vector
            let perm: Vec<u32> = (0..dim).map(|d| ((dim - 1 - d + 100) % dim) as u32).collect();
            let l: Vec<f32> = (0..dim)
                .map(|d| if (200..300).contains(&d) { r.next_f64() as f32 * 0.02 } else { r.next_f64() as f32 * 1e-7 })
                .collect();
            let mut turned = vec![0f32; dim];
            for d in 0..dim {
                turned[perm[d] as usize] = l[d];
            }
            let (mut a, mut b) = (vec![0f32; k], vec![0f32; k]);
            pca.project_rows(&l, &pca.permuted_rows(&perm), &mut a, false);
            pca.project(&turned, &mut b);
            for j in 0..k {
                assert!((a[j] - b[j]).abs() < 1e-6, "k {k} floor {floor} j {j}: {} vs {}", a[j], b[j]);
            }
            assert_ne!(a, vec![0f32; k]);
        }
    }

    /// The fit of the full centred matrix, `C = Xcᵀ Xc` in one product (what `fit` computed
    /// before it summed over blocks): eigenvalues (descending, scaled) and the sign-normalised
    /// eigenvectors of the `k` largest, `k × dim` row-major.
    fn full_matrix_reference(data: &[f32], dim: usize, k: usize, floor: f32) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
        let data: Vec<f32> = data.iter().map(|&v| if floor == 0.0 || v.abs() >= floor { v } else { 0.0 }).collect();
        let rows = data.len() / dim;
        let mean: Vec<f64> =
            (0..dim).map(|j| (0..rows).map(|i| data[i * dim + j] as f64).sum::<f64>() / rows as f64).collect();
        let xc = Mat::<f64>::from_fn(rows, dim, |i, j| data[i * dim + j] as f64 - mean[j]);
        let cov = xc.transpose() * &xc;
        let evd = cov.self_adjoint_eigen(Side::Lower).unwrap();
        let (s, u) = (evd.S().column_vector(), evd.U());
        let scale = 1.0 / (rows as f64 - 1.0);
        let values: Vec<f64> = (0..dim).rev().map(|c| s[c].max(0.0) * scale).collect();
        let mut basis = Vec::new();
        for c in (dim - k..dim).rev() {
            let big = (0..dim).max_by(|&a, &b| u[(a, c)].abs().total_cmp(&u[(b, c)].abs())).unwrap();
            basis.extend((0..dim).map(|d| u[(d, c)] * u[(big, c)].signum()));
        }
        (values, basis, mean)
    }

    #[test]
    fn the_blocked_covariance_matches_the_full_matrix_fit() {
        let mut r = SplitMix64::new(11);
        let (dim, k) = (60usize, 5usize);
        // six planted directions of distinct spread, plus noise; values near 0 meet the floor
        let dirs: Vec<f64> = (0..6 * dim).map(|_| r.next_f64() - 0.5).collect();
        // 300 rows: one short block; 5000: two full blocks of 2048 and a partial one
        for (rows, floor) in [(300usize, 0.0f32), (5000, 0.0), (5000, 0.05)] {
            let mut data = Vec::with_capacity(rows * dim);
            for _ in 0..rows {
                let a: Vec<f64> = (0..6).map(|j| (r.next_f64() - 0.5) * [12.0, 8.0, 5.0, 3.0, 2.0, 1.2][j]).collect();
                for d in 0..dim {
                    let v: f64 = (0..6).map(|j| a[j] * dirs[j * dim + d]).sum::<f64>() + 0.3 + 0.01 * r.next_f64();
                    data.push(v as f32);
                }
            }
            let pca = Pca::fit(&data, dim, k, floor).unwrap();
            let (values, basis, mean) = full_matrix_reference(&data, dim, k, floor);
            for j in 0..k {
                let rel = (pca.variances[j] - values[j]).abs() / values[j];
                assert!(rel < 1e-10, "rows {rows} floor {floor} j {j}: {} vs {}", pca.variances[j], values[j]);
            }
            let explained = values[..k].iter().sum::<f64>() / values.iter().sum::<f64>();
            assert!((pca.explained - explained).abs() < 1e-12, "{} vs {explained}", pca.explained);
            for (i, (b, e)) in pca.basis.iter().zip(&basis).enumerate() {
                assert!((*b as f64 - e).abs() < 1e-6, "rows {rows} floor {floor} basis[{i}]: {b} vs {e}");
            }
            for (m, e) in pca.mean.iter().zip(&mean) {
                assert_eq!(*m, *e as f32, "rows {rows} floor {floor}: the mean is summed in the same order");
            }
        }
    }

    #[test]
    fn fit_rows_refuses_a_row_of_the_wrong_length() {
        let rows = |each: &mut dyn FnMut(&[f32])| {
            each(&[1.0, 2.0, 3.0]);
            each(&[1.0, 2.0]);
            each(&[0.0, 2.0, 5.0]);
        };
        let err = Pca::fit_rows(3, 1, 0.0, rows).unwrap_err().to_string();
        assert!(err.contains("2 values for 3 candidates"), "{err}");
        assert!(Pca::fit_rows(0, 1, 0.0, |_| {}).is_err());
    }

    #[test]
    fn refuses_bad_shapes() {
        assert!(Pca::fit(&[1.0; 10], 3, 1, 0.0).is_err());
        assert!(Pca::fit(&[1.0; 9], 3, 4, 0.0).is_err());
        assert!(Pca::fit(&[1.0; 9], 3, 1, -1.0).is_err());
        assert!(Pca::fit(&[1.0; 9], 3, 1, f32::NAN).is_err());
    }
}
