//! A trained correction model and its per-frame prediction (docs/design.md §6): feature extraction from
//! the raw SLAM output, standardisation, the predictor (Ensemble MLP or a baseline), and the
//! de-standardised mean and spread. Shared, call for call, by the offline [`crate::correct()`] and
//! the online [`crate::Corrector`], which is what makes them agree bit for bit.

use crate::dataset::Likelihoods;
use crate::ensemble::Ensemble;
use crate::features::{ds_inputs, FeatureSpec, MlAxes, Outputs, Scaler};
use crate::guard::DriftGuard;
use crate::layout::{CandidateLayout, QuarterTurns};
use crate::optim::MemberReport;
use crate::pca::Pca;
use serde::{Deserialize, Serialize};
use slamcorr_geom::Pose2;

/// What maps standardised inputs to standardised outputs.
#[derive(Clone, Debug, PartialEq)]
pub enum Predictor {
    /// The paper's Ensemble MLP.
    Ensemble(Ensemble),
    /// Baseline: the training mean error (0 in standardised units).
    Bias,
    /// Baseline: ridge regression on the same inputs; `weights` is `O × (I + 1)` row-major, the
    /// intercept last.
    Ridge { weights: Vec<f64> },
}

/// Which predictor to train.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum ModelKind {
    Ensemble,
    Bias,
    Ridge,
}

impl Predictor {
    pub fn kind(&self) -> ModelKind {
        match self {
            Predictor::Ensemble(_) => ModelKind::Ensemble,
            Predictor::Bias => ModelKind::Bias,
            Predictor::Ridge { .. } => ModelKind::Ridge,
        }
    }
}

/// Provenance kept in the model file.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TrainInfo {
    pub seed: u64,
    pub tracks: Vec<String>,
    pub frames: usize,
    pub mirror: bool,
    /// Per member: epochs run, best epoch, best validation loss.
    pub members: Vec<MemberReport>,
}

/// A trained model.
#[derive(Clone, Debug, PartialEq)]
pub struct Model {
    pub spec: FeatureSpec,
    pub outputs: Outputs,
    /// Candidate layout of the likelihoods (models with ML features only).
    pub layout: Option<CandidateLayout>,
    pub pca: Option<Pca>,
    pub x_scaler: Scaler,
    pub y_scaler: Scaler,
    pub predictor: Predictor,
    pub guard: DriftGuard,
    /// Mean prediction over the training frames (the drift guard's starting point), gain
    /// included.
    pub train_mean_prediction: Vec<f64>,
    /// Per output, the out-of-fold shrinkage gain in `[0, 1]` that multiplies every prediction
    /// (mean and spread; [`crate::Shrink`]); 1 when not shrunk.
    pub gain: Vec<f64>,
    pub info: TrainInfo,
}

/// Scratch buffers for one prediction (allocated once per corrector).
#[derive(Clone, Debug)]
pub struct Workspace {
    raw: Vec<f64>,
    projected: Vec<f32>,
    x: Vec<f32>,
    out: Vec<f32>,
    members: Vec<f64>,
    /// Online path, `ml_frames > 1`: the projections of the previous `ml_frames − 1` frames,
    /// most recent first (`k` values each).
    history: Vec<f32>,
    /// Alternates the PCA's memory order from frame to frame ([`Pca::project_flip`]; the result
    /// bits do not depend on it).
    flip: bool,
    /// Vehicle-axes ML features: the PCA's candidate-major basis for each quarter turn of the
    /// layout ([`Pca::permuted_rows`], 4 × 81 KB for the paper's model), indexed by
    /// [`QuarterTurns::quarter`] of the frame's heading.
    turned_rows: Option<Box<[Vec<f32>; 4]>>,
}

impl Model {
    pub fn workspace(&self) -> Workspace {
        let vehicle = self.pca.is_some() && self.spec.ml_axes == MlAxes::Vehicle;
        // Checked where models are made (`Trainer::new`) and loaded (`Model::from_bytes`).
        let turned_rows = match (&self.pca, vehicle) {
            (Some(pca), true) => {
                let turns = QuarterTurns::new(self.layout.as_ref().expect("an ML model has a layout"))
                    .expect("a vehicle-axes model's layout is closed under quarter turns");
                Some(Box::new(std::array::from_fn(|q| pca.permuted_rows(&turns.perms()[q]))))
            }
            _ => None,
        };
        let no = self.outputs.count();
        let nm = match &self.predictor {
            Predictor::Ensemble(e) => e.members().len(),
            _ => 1,
        };
        Workspace {
            raw: vec![0.0; self.spec.inputs()],
            projected: vec![0.0; self.spec.k],
            x: vec![0.0; self.spec.inputs()],
            out: vec![0.0; nm * no],
            members: vec![0.0; nm * no],
            history: vec![0.0; self.spec.k * self.spec.distributions().saturating_sub(1)],
            flip: false,
            turned_rows,
        }
    }

    /// Number of likelihood values a frame must carry (0 for dS models).
    pub fn candidates(&self) -> usize {
        self.pca.as_ref().map_or(0, |p| p.dim)
    }

    /// Raw (unstandardised) inputs of pose index `t` of `estimate` (`t ≥ first_frame`), with
    /// the likelihoods of the track's frames for ML models (rows `t`, `t − 1`, … as
    /// `ml_frames` says, current first).
    pub fn raw_inputs(&self, estimate: &[Pose2], t: usize, likelihoods: Option<&Likelihoods>, ws: &mut Workspace) {
        if self.spec.features.uses_displacements() {
            ds_inputs(estimate, t, self.spec.n, &mut ws.raw[..2 * self.spec.n]);
        }
        if let Some(pca) = &self.pca {
            let l = likelihoods.expect("an ML model needs the frame's likelihoods (checked by the caller)");
            let at = self.ml_offset();
            for i in 0..self.spec.ml_frames {
                self.project(pca, l.row(t - i), estimate[t - i].theta, ws);
                for j in 0..pca.k {
                    ws.raw[at + i * pca.k + j] = ws.projected[j] as f64;
                }
            }
        }
    }

    /// [`Model::raw_inputs`] on the online path: from the dS inputs already computed (`2n`
    /// values, current displacement first, as [`ds_inputs`] writes them) and the current
    /// frame's likelihoods only; the previous frames' projections come from the workspace's
    /// history ([`Model::remember`]), so each distribution is projected once.
    /// `theta` is the current raw pose's heading.
    pub(crate) fn raw_inputs_online(&self, ds: &[f64], likelihoods: Option<&[f32]>, theta: f64, ws: &mut Workspace) {
        if self.spec.features.uses_displacements() {
            ws.raw[..2 * self.spec.n].copy_from_slice(ds);
        }
        if let Some(pca) = &self.pca {
            let l = likelihoods.expect("an ML model needs the frame's likelihoods (checked by the caller)");
            let at = self.ml_offset();
            self.project(pca, l, theta, ws);
            for j in 0..pca.k {
                ws.raw[at + j] = ws.projected[j] as f64;
            }
            for (r, h) in ws.raw[at + pca.k..].iter_mut().zip(&ws.history) {
                *r = *h as f64;
            }
            ws.shift_history();
        }
    }

    /// Online path: a frame whose distribution is needed later as a previous frame's
    /// (`ml_frames > 1`) but which is not corrected itself: projects it into the history.
    pub(crate) fn remember(&self, likelihoods: &[f32], theta: f64, ws: &mut Workspace) {
        if let Some(pca) = &self.pca {
            self.project(pca, likelihoods, theta, ws);
            ws.shift_history();
        }
    }

    fn ml_offset(&self) -> usize {
        if self.spec.features.uses_displacements() {
            2 * self.spec.n
        } else {
            0
        }
    }

    /// Projects a frame's distribution (in the model's axes: turned for the heading `theta` of
    /// the frame's raw pose when they are the vehicle's).
    fn project(&self, pca: &Pca, l: &[f32], theta: f64, ws: &mut Workspace) {
        match &ws.turned_rows {
            // The turned distribution is not built (a scattered copy of every candidate): the
            // projection reads each candidate's row of the turned basis instead.
            Some(rows) => pca.project_rows(l, &rows[QuarterTurns::quarter(theta)], &mut ws.projected, ws.flip),
            None => pca.project_flip(l, &mut ws.projected, ws.flip),
        }
        ws.flip = !ws.flip;
    }

    /// Predicts from the raw inputs in `ws`: the mean error `mean` and the members' spread
    /// `spread` (population standard deviation; 0 for the baselines), both de-standardised.
    pub fn predict(&self, ws: &mut Workspace, mean: &mut [f64], spread: &mut [f64]) {
        let no = self.outputs.count();
        self.x_scaler.apply(&ws.raw, &mut ws.x);
        match &self.predictor {
            Predictor::Ensemble(e) => {
                let nm = e.members().len();
                e.predict_members(&ws.x, &mut ws.out);
                for m in 0..nm {
                    for o in 0..no {
                        ws.members[m * no + o] = self.y_scaler.invert(o, ws.out[m * no + o] as f64);
                    }
                }
                for o in 0..no {
                    let mut s = 0.0;
                    for m in 0..nm {
                        s += ws.members[m * no + o];
                    }
                    let mu = s / nm as f64;
                    let mut v = 0.0;
                    for m in 0..nm {
                        v += (ws.members[m * no + o] - mu).powi(2);
                    }
                    mean[o] = mu;
                    spread[o] = (v / nm as f64).sqrt();
                }
            }
            Predictor::Bias => {
                for o in 0..no {
                    mean[o] = self.y_scaler.mean[o];
                    spread[o] = 0.0;
                }
            }
            Predictor::Ridge { weights } => {
                let ni = ws.x.len();
                for o in 0..no {
                    let w = &weights[o * (ni + 1)..(o + 1) * (ni + 1)];
                    let mut z = w[ni];
                    for i in 0..ni {
                        z += w[i] * ws.x[i] as f64;
                    }
                    mean[o] = self.y_scaler.invert(o, z);
                    spread[o] = 0.0;
                }
            }
        }
        // The out-of-fold shrinkage (exact no-op for gain 1).
        for o in 0..no {
            mean[o] *= self.gain[o];
            spread[o] *= self.gain[o];
        }
    }
}

impl Workspace {
    /// Pushes the last projection to the front of the history (drops the oldest).
    fn shift_history(&mut self) {
        let (len, k) = (self.history.len(), self.projected.len());
        if len >= k {
            self.history.copy_within(..len - k, k);
            self.history[..k].copy_from_slice(&self.projected);
        }
    }

    /// The raw (unstandardised) inputs last written by [`Model::raw_inputs`].
    pub fn raw(&self) -> &[f64] {
        &self.raw
    }
    /// The raw inputs, to be set before [`Model::predict`] (stored rows of the offline path).
    pub(crate) fn raw_mut(&mut self) -> &mut [f64] {
        &mut self.raw
    }
}
