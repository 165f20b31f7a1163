//! Model inputs and targets (docs/design.md §6, paper section IV-B/C/D), always from the raw SLAM output.
//!
//! - `dS` (IV-B): the last `n` displacements `δ̂_t, δ̂_{t−1}, …, δ̂_{t−n+1}` of the estimate
//!   (current one first), each as `(lin, rot)`: `I = 2n`.
//! - `ML` (IV-C): the frame's likelihood distribution over the candidates, projected on the first
//!   `k` principal components ([`crate::Pca`]): `I = k`. With `ml_frames = 2` (an extension of
//!   the paper, chosen by model selection) the previous frame's distribution is projected too,
//!   current first: `I = 2k`. Why: the target is the error of the displacement `δ̂_t` between
//!   two matched poses, and each pose carries its own matching residual (the best candidate is
//!   on a 5 cm × 0.1° lattice, the true optimum somewhere between the lattice points, which the
//!   shape of the distribution around the peak reveals); frame `t`'s distribution speaks for the
//!   residual of `x̂_t` only, frame `t − 1`'s for the other end of `δ̂_t`.
//! - `dSML` (IV-D): both, dS first: `I = 2n + m·k`.
//!
//! Axes of the distributions ([`MlAxes`]): the SLAM's candidates are offsets along the *map*
//! axes (docs/design.md §4.2, as in PML-SLAM), the targets along the *vehicle's* (`ε.x` along track). A
//! distribution that says "the scan fits 5 cm further east" means "further ahead" for a car
//! heading east, "behind" for one heading west and "sideways" for one heading north, so in map
//! axes the same error has four different ML features and the model can only learn the
//! headings its training tracks happened to drive. The measured consequence (BENCHMARKS.md,
//! experiment): the training cities' streets are parallel to the first pose's axes (half of the
//! frames within 5° of a map axis), the validation circuit's curves at every angle, and the map-axes
//! +ML model's along-track correction was uncorrelated with the circuit's error (r = −0.02; lin
//! NRMSE 103 %), although the along-track offset of the best candidate correlates with the
//! along-track error as strongly there (r = −0.47) as on the training tracks (−0.52).
//! [`MlAxes::Vehicle`] (the default) turns each frame's distribution by the quarter turn nearest
//! to the frame's raw heading ([`crate::QuarterTurns`]; an exact permutation of the
//! diamond), so that `+dx` is within ±45° of the direction of travel whatever the heading.
//!
//! Targets (paper eq. 1–2): `ε_t = δ_t ⊖ δ̂_t`, as `(ε.x, ε.θ)` or, for the 3-output model,
//! `(ε.x, ε.y, ε.θ)`. Frame `t` (pose index) can be corrected once its inputs exist: from
//! `t = n` with dS (n displacements need n + 1 poses), from `t = m` with ML over `m` frames
//! (frame 0's distribution, before any map exists, is not used).

use serde::{Deserialize, Serialize};
use slamcorr_geom::Pose2;

/// Which information feeds the model (paper: +dS, +ML, +dSML).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Features {
    DS,
    ML,
    DSML,
}

impl Features {
    pub fn name(self) -> &'static str {
        match self {
            Features::DS => "ds",
            Features::ML => "ml",
            Features::DSML => "dsml",
        }
    }
    pub fn uses_displacements(self) -> bool {
        matches!(self, Features::DS | Features::DSML)
    }
    pub fn uses_likelihoods(self) -> bool {
        matches!(self, Features::ML | Features::DSML)
    }
}

impl std::fmt::Display for Features {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Features {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s.to_ascii_lowercase().as_str() {
            "ds" => Ok(Features::DS),
            "ml" => Ok(Features::ML),
            "dsml" => Ok(Features::DSML),
            other => Err(format!("unknown features {other:?} (expected ds, ml or dsml)")),
        }
    }
}

/// Which error components the model predicts.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Outputs {
    /// `(ε.x, ε.θ)`: the paper's two outputs; the lateral correction is zero (eq. 3).
    Two,
    /// `(ε.x, ε.y, ε.θ)`.
    Three,
}

impl Outputs {
    pub fn count(self) -> usize {
        match self {
            Outputs::Two => 2,
            Outputs::Three => 3,
        }
    }
    /// The target vector of one frame error.
    pub fn target(self, err: &Pose2, out: &mut [f64]) {
        match self {
            Outputs::Two => {
                out[0] = err.x;
                out[1] = err.theta;
            }
            Outputs::Three => {
                out[0] = err.x;
                out[1] = err.y;
                out[2] = err.theta;
            }
        }
    }
    /// The correction pose `(ε̂_d, ε̂_y or 0, ε̂_θ)` from a prediction.
    pub fn correction(self, pred: &[f64]) -> Pose2 {
        match self {
            Outputs::Two => Pose2 { x: pred[0], y: 0.0, theta: pred[1] },
            Outputs::Three => Pose2 { x: pred[0], y: pred[1], theta: pred[2] },
        }
    }
}

/// The input specification of a model.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct FeatureSpec {
    pub features: Features,
    /// Displacements in the dS part (paper n = 3); ignored for ML.
    pub n: usize,
    /// Principal components in the ML part (paper k = 24); ignored for dS.
    pub k: usize,
    /// Frames whose distributions feed the ML part, current first: 1 (the paper) or 2 (the
    /// current and the previous frame); ignored for dS.
    #[serde(default = "one")]
    pub ml_frames: usize,
    /// Axes of the candidate positions in the ML part (absent in files before version 4: map).
    #[serde(default)]
    pub ml_axes: MlAxes,
}

pub(crate) fn one() -> usize {
    1
}

/// Axes of the candidate positions in the ML features (see the module docs).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum MlAxes {
    /// As the SLAM writes them: offsets along the map axes (the paper's; model files before
    /// version 4).
    #[default]
    Map,
    /// Turned by the quarter turn nearest to each frame's raw heading: `+dx` within ±45° of the
    /// direction of travel.
    Vehicle,
}

impl std::str::FromStr for MlAxes {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s.to_ascii_lowercase().as_str() {
            "map" => Ok(MlAxes::Map),
            "vehicle" => Ok(MlAxes::Vehicle),
            other => Err(format!("unknown ML axes {other:?} (expected map or vehicle)")),
        }
    }
}

impl FeatureSpec {
    /// Number of model inputs `I`.
    pub fn inputs(&self) -> usize {
        let ds = if self.features.uses_displacements() { 2 * self.n } else { 0 };
        let ml = if self.features.uses_likelihoods() { self.k * self.ml_frames } else { 0 };
        ds + ml
    }
    /// First pose index whose inputs exist.
    pub fn first_frame(&self) -> usize {
        let ds = if self.features.uses_displacements() { self.n } else { 1 };
        let ml = if self.features.uses_likelihoods() { self.ml_frames } else { 1 };
        ds.max(ml).max(1)
    }
    /// Likelihood distributions in the inputs (0 for dS, `ml_frames` otherwise).
    pub fn distributions(&self) -> usize {
        if self.features.uses_likelihoods() {
            self.ml_frames
        } else {
            0
        }
    }
}

/// Writes the dS inputs of pose index `t` (`t ≥ n`): `lin, rot` of `δ̂_t … δ̂_{t−n+1}`.
pub(crate) fn ds_inputs(estimate: &[Pose2], t: usize, n: usize, out: &mut [f64]) {
    assert!(t >= n && t < estimate.len(), "dS inputs of frame {t} need {n} earlier poses");
    for i in 0..n {
        let d = estimate[t - i].relative_to(&estimate[t - i - 1]);
        out[2 * i] = d.lin();
        out[2 * i + 1] = d.rot();
    }
}

/// Frame error `ε_t = δ_t ⊖ δ̂_t` (paper eq. 1–2) at pose index `t ≥ 1`.
pub fn frame_error(reference: &[Pose2], estimate: &[Pose2], t: usize) -> Pose2 {
    let delta = reference[t].relative_to(&reference[t - 1]);
    let delta_hat = estimate[t].relative_to(&estimate[t - 1]);
    delta.relative_to(&delta_hat)
}

/// Per-column standardisation `z = (v − mean) / std` with training statistics.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Scaler {
    pub mean: Vec<f64>,
    pub std: Vec<f64>,
}

impl Scaler {
    /// Fits on the rows of a row-major matrix with `cols` columns. A constant column gets the
    /// standard deviation `constant_std`: 1 for inputs (a test value off the constant stays
    /// O(1)), tiny for targets (an untrained output then adds nothing to the constant).
    pub fn fit(data: &[f64], cols: usize, constant_std: f64) -> Scaler {
        assert!(cols > 0 && data.len().is_multiple_of(cols) && !data.is_empty(), "scaler on an empty matrix");
        let rows = data.len() / cols;
        let mut mean = vec![0f64; cols];
        for r in data.chunks_exact(cols) {
            for (m, v) in mean.iter_mut().zip(r) {
                *m += v;
            }
        }
        mean.iter_mut().for_each(|m| *m /= rows as f64);
        let mut var = vec![0f64; cols];
        for r in data.chunks_exact(cols) {
            for ((s, v), m) in var.iter_mut().zip(r).zip(&mean) {
                *s += (v - m).powi(2);
            }
        }
        let std = var
            .iter()
            .map(|s| {
                let sd = (s / rows as f64).sqrt();
                if sd > 1e-12 && sd.is_finite() {
                    sd
                } else {
                    constant_std
                }
            })
            .collect();
        Scaler { mean, std }
    }

    pub fn len(&self) -> usize {
        self.mean.len()
    }

    pub fn is_empty(&self) -> bool {
        self.mean.is_empty()
    }

    /// Standardises one row into `f32`.
    #[inline]
    pub fn apply(&self, raw: &[f64], out: &mut [f32]) {
        for i in 0..raw.len() {
            out[i] = ((raw[i] - self.mean[i]) / self.std[i]) as f32;
        }
    }

    /// Undoes the standardisation of one column.
    #[inline]
    pub fn invert(&self, col: usize, z: f64) -> f64 {
        z * self.std[col] + self.mean[col]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ds_inputs_are_current_first() {
        let est = [
            Pose2::new(0.0, 0.0, 0.0),
            Pose2::new(1.0, 0.0, 0.1),
            Pose2::new(1.0, 0.0, 0.3),
            Pose2::new(1.0, -2.0, 0.3),
        ];
        let mut out = [0f64; 4];
        ds_inputs(&est, 3, 2, &mut out);
        // δ̂_3: from (1,0,0.3) to (1,-2,0.3): in the frame of pose 2 it is (-2 sin 0.3, -2 cos 0.3).
        let d3 = est[3].relative_to(&est[2]);
        assert!(d3.x < 0.0);
        assert!((out[0] + 2.0).abs() < 1e-12, "backwards motion has negative lin: {}", out[0]);
        assert!(out[1].abs() < 1e-12);
        assert!(out[2].abs() < 1e-12 && (out[3] - 0.2).abs() < 1e-12, "{out:?}");
    }

    #[test]
    fn frame_error_recovers_the_true_displacement() {
        let gt = [Pose2::new(0.0, 0.0, 0.2), Pose2::new(1.0, 0.3, 0.25)];
        let est = [Pose2::new(5.0, 1.0, -0.4), Pose2::new(5.9, 1.2, -0.33)];
        let e = frame_error(&gt, &est, 1);
        // δ̂ ⊕ ε = δ (the correction of eq. 3 with an exact prediction).
        let d_hat = est[1].relative_to(&est[0]);
        let d = gt[1].relative_to(&gt[0]);
        let back = d_hat.compose(&e);
        assert!((back.x - d.x).abs() < 1e-12 && (back.y - d.y).abs() < 1e-12 && (back.theta - d.theta).abs() < 1e-12);
    }

    #[test]
    fn scaler_standardises() {
        let s = Scaler::fit(&[1.0, 5.0, 3.0, 5.0], 2, 1.0);
        assert_eq!(s.mean, vec![2.0, 5.0]);
        assert_eq!(s.std, vec![1.0, 1.0]); // the constant column falls back to 1
        let mut z = [0f32; 2];
        s.apply(&[3.0, 6.0], &mut z);
        assert_eq!(z, [1.0, 1.0]);
        assert_eq!(s.invert(0, 1.0), 3.0);
    }

    #[test]
    fn spec_sizes() {
        let s = FeatureSpec { features: Features::DSML, n: 3, k: 24, ml_frames: 1, ml_axes: MlAxes::Vehicle };
        assert_eq!(s.inputs(), 30);
        assert_eq!(FeatureSpec { ml_frames: 2, ..s }.inputs(), 54);
        assert_eq!(
            FeatureSpec { features: Features::ML, n: 3, k: 24, ml_frames: 1, ml_axes: MlAxes::Map }.first_frame(),
            1
        );
        assert_eq!(
            FeatureSpec { features: Features::ML, n: 3, k: 24, ml_frames: 2, ml_axes: MlAxes::Map }.first_frame(),
            2
        );
        assert_eq!(
            FeatureSpec { features: Features::DS, n: 3, k: 24, ml_frames: 2, ml_axes: MlAxes::Map }.first_frame(),
            3
        );
        assert_eq!(FeatureSpec { features: Features::DS, n: 3, k: 24, ml_frames: 2, ml_axes: MlAxes::Map }.inputs(), 6);
        assert_eq!("DSml".parse::<Features>(), Ok(Features::DSML));
    }
}
