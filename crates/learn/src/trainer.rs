//! Training a correction model (docs/design.md §6): frames of the training tracks → features → PCA
//! (training frames only) → scalers → predictor (Ensemble MLP or a baseline) → drift guard.
//! `Trainer::new(cfg)` validates the configuration once; `fit(&tracks)` is pure and
//! deterministic for `cfg.seed`.

use crate::baselines::fit_ridge;
use crate::dataset::{check_track, TrainTrack};
use crate::ensemble::{Ensemble, EnsembleConfig};
use crate::features::{frame_error, FeatureSpec, Features, MlAxes, Outputs, Scaler};
use crate::guard::DriftGuard;
use crate::kernels::MAX_HIDDEN;
use crate::layout::{CandidateLayout, QuarterTurns};
use crate::model::{Model, ModelKind, Predictor, TrainInfo};
use crate::out_of_fold_gain::{out_of_fold_gain, Shrink};
use crate::pca::Pca;
use crate::{Error, Result};
use serde::{Deserialize, Serialize};

/// Everything that defines a model before it sees data.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrainConfig {
    pub spec: FeatureSpec,
    pub outputs: Outputs,
    pub kind: ModelKind,
    pub ensemble: EnsembleConfig,
    /// Ridge penalty λ (standardised units) for [`ModelKind::Ridge`].
    pub ridge_lambda: f64,
    /// Add the mirror image of every track (docs/design.md §6 turn balance).
    pub mirror: bool,
    /// Candidate layout of the likelihoods (required for ML features).
    pub layout: Option<CandidateLayout>,
    pub guard: DriftGuard,
    /// Out-of-fold shrinkage of the predictions ([`Shrink`]; ensembles only, the baselines are
    /// fitted as they are).
    #[serde(default)]
    pub shrink: Shrink,
    /// Likelihoods below this count as 0 in the ML features ([`Pca`]).
    #[serde(default = "default_floor")]
    pub pca_floor: f32,
    pub seed: u64,
}

/// The default likelihood floor: 1e-6 (the candidates below it hold < 0.1 % of the mass).
pub(crate) const DEFAULT_PCA_FLOOR: f32 = 1e-6;

fn default_floor() -> f32 {
    DEFAULT_PCA_FLOOR
}

impl Default for TrainConfig {
    /// The measured +dS module, 5 × [14 × 8 × 2]: mirror augmentation, n = 7, λ = 8, ξ = 5,
    /// the drift guard τ 5 / 3 frames, out-of-fold shrinkage, Adam then L-BFGS
    /// ([`OptimConfig::default`](crate::OptimConfig::default)). Chosen by leave-one-sequence-out
    /// cross-validation on KITTI 00–07 (BENCHMARKS.md, "learn"), where it meets the acceptance
    /// targets on 08–10 (`tests/kitti_acceptance.rs`); on the paper-scale simulated protocol its
    /// held-out NRMSE is no worse than the paper's sizes'.
    fn default() -> Self {
        TrainConfig {
            spec: FeatureSpec { features: Features::DS, n: 7, k: 24, ml_frames: 1, ml_axes: MlAxes::Vehicle },
            outputs: Outputs::Two,
            kind: ModelKind::Ensemble,
            ensemble: EnsembleConfig { hidden: 8, ..EnsembleConfig::default() },
            ridge_lambda: 1.0,
            mirror: true,
            layout: None,
            guard: DriftGuard::default(),
            shrink: Shrink::default(),
            pca_floor: DEFAULT_PCA_FLOOR,
            seed: 0,
        }
    }
}

impl TrainConfig {
    /// The defaults of a feature set: [`TrainConfig::default`] for dS (measured on KITTI and
    /// the simulated protocol), the paper's sizes ([`TrainConfig::paper`]) for ML and dSML, for
    /// which nothing better has been measured on real data (no real likelihoods exist here).
    pub fn for_features(features: Features) -> TrainConfig {
        match features {
            Features::DS => TrainConfig::default(),
            Features::ML | Features::DSML => TrainConfig::paper(features),
        }
    }

    /// The paper's Table VI sizes for a feature set (n = 3, k = 24; λ = 4, 9, 25; ξ = 5; no
    /// mirror augmentation), with this crate's drift guard, shrinkage and optimiser.
    pub fn paper(features: Features) -> TrainConfig {
        let mut cfg = TrainConfig::default();
        cfg.spec.features = features;
        cfg.spec.n = 3;
        cfg.mirror = false;
        cfg.ensemble.hidden = match features {
            Features::DS => 4,
            Features::ML => 9,
            Features::DSML => 25,
        };
        if features.uses_likelihoods() {
            cfg.layout = Some(CandidateLayout::paper());
        }
        cfg
    }
}

/// A validated configuration.
#[derive(Clone, Debug)]
pub struct Trainer {
    cfg: TrainConfig,
}

impl Trainer {
    pub fn new(cfg: TrainConfig) -> Result<Trainer> {
        let bad = |m: String| Err(Error::Config(m));
        let s = &cfg.spec;
        if s.features.uses_displacements() && !(1..=64).contains(&s.n) {
            return bad(format!("n = {} displacements (expected 1..=64)", s.n));
        }
        if s.features.uses_likelihoods() {
            let Some(layout) = &cfg.layout else { return bad("ML features need the candidate layout".into()) };
            if s.k == 0 || s.k > layout.len() {
                return bad(format!("k = {} components of {} candidates", s.k, layout.len()));
            }
            if !(cfg.pca_floor.is_finite() && cfg.pca_floor >= 0.0) {
                return bad(format!("likelihood floor {} (expected a finite value ≥ 0)", cfg.pca_floor));
            }
            if !(1..=8).contains(&s.ml_frames) {
                return bad(format!("ml_frames = {} distributions (expected 1..=8)", s.ml_frames));
            }
            if s.ml_axes == MlAxes::Vehicle {
                QuarterTurns::new(layout)?;
            }
        }
        let e = &cfg.ensemble;
        if cfg.kind == ModelKind::Ensemble && (e.hidden == 0 || e.members == 0 || e.hidden > MAX_HIDDEN) {
            return bad(format!(
                "ensemble of {} × {} hidden units (1 to {MAX_HIDDEN} hidden units)",
                e.members, e.hidden
            ));
        }
        if !(0.0..0.9).contains(&e.val_fraction) {
            return bad(format!("validation fraction {} (expected 0 ≤ f < 0.9)", e.val_fraction));
        }
        if e.optim.max_epochs == 0 || e.optim.batch_size == 0 || !(e.optim.learning_rate > 0.0) || e.optim.l2 < 0.0 {
            return bad(format!("optimiser settings {:?}", e.optim));
        }
        if !(cfg.ridge_lambda >= 0.0) {
            return bad(format!("ridge penalty {}", cfg.ridge_lambda));
        }
        cfg.guard.validate().map_err(Error::Config)?;
        if cfg.mirror {
            if let Some(l) = &cfg.layout {
                l.mirror_permutation()?;
            }
        }
        Ok(Trainer { cfg })
    }

    pub fn config(&self) -> &TrainConfig {
        &self.cfg
    }

    /// Trains on `tracks` (each with at least `n + 1` frames).
    pub fn fit(&self, tracks: &[TrainTrack]) -> Result<Model> {
        let mut model = self.fit_unshrunk(tracks)?;
        // 6. out-of-fold shrinkage (ensembles only); the fold models are unshrunk
        if let (ModelKind::Ensemble, Some(folds)) = (self.cfg.kind, self.cfg.shrink.folds()) {
            let fit = |fold: &[TrainTrack]| self.fit_unshrunk(fold);
            if let Some(gain) = out_of_fold_gain(self.cfg.outputs, tracks, folds, &fit)? {
                for (m, g) in model.train_mean_prediction.iter_mut().zip(&gain) {
                    *m *= g;
                }
                model.gain = gain;
            }
        }
        Ok(model)
    }

    /// Steps 1–5 of [`Trainer::fit`].
    fn fit_unshrunk(&self, tracks: &[TrainTrack]) -> Result<Model> {
        self.fit_design(self.design(tracks)?)
    }

    /// Steps 1–3 of [`Trainer::fit`]: the standardised design matrix (benchmarks compare
    /// optimisers and other libraries on exactly these numbers).
    pub fn design(&self, tracks: &[TrainTrack]) -> Result<Design> {
        let cfg = &self.cfg;
        let spec = cfg.spec;
        let no = cfg.outputs.count();
        let first = spec.first_frame();
        let layout = if spec.features.uses_likelihoods() { cfg.layout.clone() } else { None };
        let perm = match (&layout, cfg.mirror) {
            (Some(l), true) => Some(l.mirror_permutation()?),
            _ => None,
        };
        // 1. check the tracks, add mirror images (the originals are borrowed, not copied)
        for tr in tracks {
            check_track(tr, &spec, layout.as_ref())?;
        }
        if tracks.is_empty() {
            return Err(Error::TooFew("no training tracks".into()));
        }
        let mirrored: Vec<TrainTrack> = if cfg.mirror {
            tracks.iter().map(|tr| tr.mirrored(perm.as_deref().unwrap_or(&[]))).collect()
        } else {
            Vec::new()
        };
        let all = || tracks.iter().chain(&mirrored);
        // 2. PCA on the training frames' likelihoods, handed to the fit one frame at a time
        let pca = if spec.features.uses_likelihoods() {
            let cands = layout.as_ref().map_or(0, |l| l.len());
            let turns = match (spec.ml_axes, &layout) {
                (MlAxes::Vehicle, Some(l)) => Some(QuarterTurns::new(l)?),
                _ => None,
            };
            let rows = |each: &mut dyn FnMut(&[f32])| {
                let mut turned = vec![0f32; cands];
                for tr in all() {
                    let l = tr.likelihoods.as_ref().expect("checked");
                    for t in first..tr.estimate.len() {
                        match &turns {
                            Some(q) => {
                                q.apply(tr.estimate[t].theta, l.row(t), &mut turned);
                                each(&turned);
                            }
                            None => each(l.row(t)),
                        }
                    }
                }
            };
            Some(Pca::fit_rows(cands, spec.k, cfg.pca_floor, rows)?)
        } else {
            None
        };
        // 3. raw inputs and targets; groups = tracks (a track and its mirror image share one),
        //    or ten contiguous blocks per track when there are fewer than three tracks.
        let mut model = Model {
            spec,
            outputs: cfg.outputs,
            layout,
            pca,
            x_scaler: Scaler { mean: vec![], std: vec![] },
            y_scaler: Scaler { mean: vec![], std: vec![] },
            predictor: Predictor::Bias,
            guard: cfg.guard,
            train_mean_prediction: vec![0.0; no],
            gain: vec![1.0; no],
            info: TrainInfo {
                seed: cfg.seed,
                tracks: tracks.iter().map(|t| t.name.clone()).collect(),
                frames: 0,
                mirror: cfg.mirror,
                members: vec![],
            },
        };
        let ni = spec.inputs();
        let mut ws = model.workspace();
        let (mut raw_x, mut raw_y, mut groups) = (Vec::new(), Vec::new(), Vec::new());
        let blocks = tracks.len() < 3;
        let mut target = vec![0f64; no];
        for (i, tr) in all().enumerate() {
            let base = i % tracks.len();
            let frames = tr.estimate.len() - first;
            for t in first..tr.estimate.len() {
                model.raw_inputs(&tr.estimate, t, tr.likelihoods.as_ref(), &mut ws);
                raw_x.extend_from_slice(ws.raw());
                cfg.outputs.target(&frame_error(&tr.reference, &tr.estimate, t), &mut target);
                raw_y.extend_from_slice(&target);
                let g = if blocks { base * 10 + ((t - first) * 10 / frames.max(1)).min(9) } else { base };
                groups.push(g as u32);
            }
        }
        if let Some(bad) = raw_x.iter().chain(&raw_y).position(|v| !v.is_finite()) {
            return Err(Error::Numeric(format!("non-finite training value at row {}", bad / ni.max(1))));
        }
        let rows = groups.len();
        model.info.frames = rows;
        model.x_scaler = Scaler::fit(&raw_x, ni, 1.0);
        model.y_scaler = Scaler::fit(&raw_y, no, 1e-12);
        let mut x = vec![0f32; rows * ni];
        let mut y = vec![0f32; rows * no];
        for r in 0..rows {
            model.x_scaler.apply(&raw_x[r * ni..(r + 1) * ni], &mut x[r * ni..(r + 1) * ni]);
            model.y_scaler.apply(&raw_y[r * no..(r + 1) * no], &mut y[r * no..(r + 1) * no]);
        }
        Ok(Design { model, raw_x, x, y, groups })
    }

    /// Steps 4–5 of [`Trainer::fit`] on a prepared design.
    pub fn fit_design(&self, d: Design) -> Result<Model> {
        let cfg = &self.cfg;
        let Design { mut model, raw_x, x, y, groups } = d;
        let (ni, no, rows) = (model.spec.inputs(), model.outputs.count(), groups.len());
        // 4. predictor
        model.predictor = match cfg.kind {
            ModelKind::Bias => Predictor::Bias,
            ModelKind::Ridge => Predictor::Ridge { weights: fit_ridge(&x, &y, ni, no, cfg.ridge_lambda)? },
            ModelKind::Ensemble => {
                let e = Ensemble::fit(&cfg.ensemble, ni, no, &x, &y, &groups, cfg.seed);
                model.info.members = e.reports.clone();
                Predictor::Ensemble(e)
            }
        };
        // 5. the guard's starting point: the mean prediction over the training frames
        let mut ws = model.workspace();
        let mut sum = vec![0f64; no];
        let (mut mean, mut spread) = (vec![0f64; no], vec![0f64; no]);
        for r in 0..rows {
            ws.raw_mut().copy_from_slice(&raw_x[r * ni..(r + 1) * ni]);
            model.predict(&mut ws, &mut mean, &mut spread);
            for o in 0..no {
                sum[o] += mean[o];
            }
        }
        model.train_mean_prediction = sum.iter().map(|s| s / rows as f64).collect();
        Ok(model)
    }
}

/// Standardised inputs `x` (rows × I) and targets `y` (rows × O) with each row's group, and the
/// model they belong to (scalers and PCA fitted, no predictor yet).
#[derive(Clone, Debug)]
pub struct Design {
    pub model: Model,
    pub raw_x: Vec<f64>,
    pub x: Vec<f32>,
    pub y: Vec<f32>,
    pub groups: Vec<u32>,
}
