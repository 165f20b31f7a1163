//! PCA of the likelihood distributions (paper section IV-C: 845 candidates → k = 24 components),
//! fitted on training frames only (DESIGN §6).
//!
//! Fit: covariance `C = Xcᵀ Xc / (N − 1)` of the centred rows, eigen-decomposition with faer's
//! `self_adjoint_eigen` (DESIGN §11: 20000 × 845 → 24 in 0.56 s), the `k` eigenvectors of the
//! largest eigenvalues, each signed so that its largest-magnitude entry is positive (a
//! deterministic sign, so the same data gives the same model bytes).
//!
//! Projection (online, per frame): `z_j = v_j · l − v_j · μ` in `f32` with a fixed 16-lane
//! accumulation order ([`dot_f32`]), the same in the online and the offline path.

use crate::{Error, Result};
use faer::{Mat, Side};
use serde::{Deserialize, Serialize};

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
    /// `v_j · μ`, cached.
    #[serde(skip)]
    offsets: Vec<f32>,
}

impl Pca {
    /// Fits on `rows` likelihood vectors of length `dim` (row-major).
    pub fn fit(data: &[f32], dim: usize, k: usize) -> Result<Pca> {
        if dim == 0 || data.len() % dim != 0 {
            return Err(Error::Shape(format!("likelihood matrix of {} values is not a multiple of {dim} candidates", data.len())));
        }
        let rows = data.len() / dim;
        if k == 0 || k > dim || rows < 2 {
            return Err(Error::Config(format!("PCA with k = {k} of {dim} candidates on {rows} frames")));
        }
        let mut mean = vec![0f64; dim];
        for r in data.chunks_exact(dim) {
            for (m, v) in mean.iter_mut().zip(r) {
                *m += *v as f64;
            }
        }
        mean.iter_mut().for_each(|m| *m /= rows as f64);
        let xc = Mat::<f64>::from_fn(rows, dim, |i, j| data[i * dim + j] as f64 - mean[j]);
        let cov = xc.transpose() * &xc;
        let scale = 1.0 / (rows as f64 - 1.0);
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
        Ok(Pca::from_parts(dim, k, mean, basis, variances, explained))
    }

    /// Rebuilds from stored parts (the model file); shapes are checked by the caller.
    pub fn from_parts(dim: usize, k: usize, mean: Vec<f32>, basis: Vec<f32>, variances: Vec<f64>, explained: f64) -> Pca {
        assert_eq!(mean.len(), dim);
        assert_eq!(basis.len(), k * dim);
        let offsets = (0..k).map(|j| dot_f32(&basis[j * dim..(j + 1) * dim], &mean)).collect();
        Pca { dim, k, mean, basis, variances, explained, offsets }
    }

    /// Projects one likelihood vector onto the components.
    #[inline]
    pub fn project(&self, likelihoods: &[f32], out: &mut [f32]) {
        assert_eq!(likelihoods.len(), self.dim, "likelihood vector length");
        for j in 0..self.k {
            out[j] = dot_f32(&self.basis[j * self.dim..(j + 1) * self.dim], likelihoods) - self.offsets[j];
        }
    }
}

/// `a · b` in `f32` with 16 independent accumulators reduced in a fixed order: the compiler can
/// vectorise it (no reassociation needed) and the result does not depend on the caller.
#[inline]
pub fn dot_f32(a: &[f32], b: &[f32]) -> f32 {
    assert_eq!(a.len(), b.len());
    let mut acc = [0f32; 16];
    let (ca, cb) = (a.chunks_exact(16), b.chunks_exact(16));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        for l in 0..16 {
            acc[l] += x[l] * y[l];
        }
    }
    for (l, (x, y)) in ra.iter().zip(rb).enumerate() {
        acc[l] += x * y;
    }
    let mut half = [0f32; 8];
    for l in 0..8 {
        half[l] = acc[l] + acc[l + 8];
    }
    let q = [half[0] + half[4], half[1] + half[5], half[2] + half[6], half[3] + half[7]];
    (q[0] + q[2]) + (q[1] + q[3])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::SplitMix64;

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
        let pca = Pca::fit(&data, 3, 2).unwrap();
        let s = std::f32::consts::FRAC_1_SQRT_2;
        assert!((pca.basis[0] - s).abs() < 1e-3 && (pca.basis[1] - s).abs() < 1e-3 && pca.basis[2].abs() < 5e-3, "{:?}", pca.basis);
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
    fn dot_matches_f64_sum() {
        let mut r = SplitMix64::new(8);
        let a: Vec<f32> = (0..845).map(|_| r.next_f64() as f32).collect();
        let b: Vec<f32> = (0..845).map(|_| r.next_f64() as f32 - 0.5).collect();
        let exact: f64 = a.iter().zip(&b).map(|(x, y)| *x as f64 * *y as f64).sum();
        assert!((dot_f32(&a, &b) as f64 - exact).abs() < 1e-4);
    }

    #[test]
    fn refuses_bad_shapes() {
        assert!(Pca::fit(&[1.0; 10], 3, 1).is_err());
        assert!(Pca::fit(&[1.0; 9], 3, 4).is_err());
    }
}
