//! Applying a model (paper eq. 3, docs/design.md §3): `δ'_t = δ̂_t ⊕ ε̂_t`, `x'_0 = x̂_0`,
//! `x'_t = x'_{t−1} ⊕ δ'_t`, a posteriori: the inputs are always the raw SLAM poses, never the
//! corrected ones. Frames before the model's inputs exist (t < n for dS) are not corrected.
//!
//! Two paths that must agree bit for bit (a test checks it): the offline [`correct`] over a whole
//! trajectory (feature rows first, then the sequential guard and integration) and the online
//! [`Corrector`], which keeps its own short history of raw poses.

use crate::dataset::{check_frames, check_likelihoods, Likelihoods};
use crate::guard::GuardState;
use crate::model::{Model, Workspace};
use crate::{Error, Result};
use slamcorr_geom::Pose2;

/// One corrected frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CorrectedPose {
    /// `x'_t`, the corrected pose.
    pub pose: Pose2,
    /// The correction applied to `δ̂_t` (after the drift guard); identity when not corrected.
    pub applied: Pose2,
    /// The model's mean prediction `ε̂_t` before the guard.
    pub predicted: Pose2,
    /// Spread of the ensemble members, `(x, y, θ)` (metres, metres, radians); 0 for baselines.
    pub uncertainty: Pose2,
    /// Whether a prediction was made for this frame.
    pub corrected: bool,
}

/// One input frame of the online path.
#[derive(Clone, Copy, Debug)]
pub struct Frame<'a> {
    /// The raw SLAM pose `x̂_t`.
    pub pose: Pose2,
    /// The frame's likelihood distribution (ML models).
    pub likelihoods: Option<&'a [f32]>,
}

/// Shared step: predicts from the prepared raw inputs in `ws`, guards, and composes.
struct Step {
    ws: Workspace,
    guard: GuardState,
    mean: Vec<f64>,
    spread: Vec<f64>,
}

impl Step {
    fn new(model: &Model) -> Step {
        let no = model.outputs.count();
        Step {
            ws: model.workspace(),
            guard: GuardState::new(&model.train_mean_prediction),
            mean: vec![0.0; no],
            spread: vec![0.0; no],
        }
    }

    fn corrected(&mut self, model: &Model, previous: Pose2, delta_hat: Pose2) -> CorrectedPose {
        model.predict(&mut self.ws, &mut self.mean, &mut self.spread);
        let predicted = model.outputs.correction(&self.mean);
        let uncertainty = model.outputs.correction(&self.spread);
        self.guard.apply(&model.guard, &model.train_mean_prediction, &mut self.mean);
        let applied = model.outputs.correction(&self.mean);
        // eq. 3: δ'_t = δ̂_t ⊕ ε̂_t, x'_t = x'_{t−1} ⊕ δ'_t
        let pose = previous.compose(&delta_hat.compose(&applied));
        CorrectedPose { pose, applied, predicted, uncertainty, corrected: true }
    }
}

fn uncorrected(pose: Pose2) -> CorrectedPose {
    let zero = Pose2::identity();
    CorrectedPose { pose, applied: zero, predicted: zero, uncertainty: zero, corrected: false }
}

/// Corrects a whole raw trajectory (one output per input pose). `name` labels errors.
pub fn correct(
    model: &Model,
    name: &str,
    estimate: &[Pose2],
    likelihoods: Option<&Likelihoods>,
) -> Result<Vec<CorrectedPose>> {
    check_frames(name, estimate.len(), &model.spec)?;
    check_likelihoods(name, estimate.len(), likelihoods, &model.spec, Some(model.candidates()))?;
    if let Some(i) = estimate.iter().position(|p| !p.is_finite()) {
        return Err(Error::Numeric(format!("{name}: non-finite pose at frame {i}")));
    }
    let first = model.spec.first_frame();
    let ni = model.spec.inputs();
    // Feature rows of every frame first (they depend on the raw poses only) …
    let mut step = Step::new(model);
    let mut rows = vec![0f64; estimate.len() * ni];
    for t in first..estimate.len() {
        model.raw_inputs(estimate, t, likelihoods, &mut step.ws);
        rows[t * ni..(t + 1) * ni].copy_from_slice(step.ws.raw());
    }
    // … then the sequential part: guard state and integration.
    let mut out = Vec::with_capacity(estimate.len());
    for t in 0..estimate.len() {
        if t < first {
            let pose = if t == 0 {
                estimate[0]
            } else {
                out_pose(&out, t - 1).compose(&estimate[t].relative_to(&estimate[t - 1]))
            };
            out.push(uncorrected(pose));
            continue;
        }
        step.ws.raw_mut().copy_from_slice(&rows[t * ni..(t + 1) * ni]);
        let delta_hat = estimate[t].relative_to(&estimate[t - 1]);
        out.push(step.corrected(model, out_pose(&out, t - 1), delta_hat));
    }
    Ok(out)
}

fn out_pose(out: &[CorrectedPose], t: usize) -> Pose2 {
    out[t].pose
}

/// The online corrector (docs/design.md §6): push raw SLAM frames as they come, get corrected poses.
pub struct Corrector {
    model: Model,
    step: Step,
    /// The last raw pose.
    last_raw: Pose2,
    /// dS inputs of the last `n` displacements, current first (`lin`, `rot` each, exactly as
    /// the offline path's dS inputs are computed from the raw poses).
    ds: Vec<f64>,
    frames: usize,
    last_corrected: Pose2,
}

impl Corrector {
    pub fn new(model: Model) -> Corrector {
        let step = Step::new(&model);
        let n = if model.spec.features.uses_displacements() { model.spec.n } else { 0 };
        Corrector {
            model,
            step,
            last_raw: Pose2::identity(),
            ds: vec![0.0; 2 * n],
            frames: 0,
            last_corrected: Pose2::identity(),
        }
    }

    pub fn model(&self) -> &Model {
        &self.model
    }

    /// Frames pushed so far.
    pub fn frames(&self) -> usize {
        self.frames
    }

    /// Consumes the next raw frame. Errors (bad likelihood size, non-finite pose) leave the state
    /// unchanged.
    pub fn push(&mut self, frame: Frame<'_>) -> Result<CorrectedPose> {
        if !frame.pose.is_finite() {
            return Err(Error::Numeric(format!("frame {}: non-finite pose", self.frames)));
        }
        let first = self.model.spec.first_frame();
        // The distributions of frames `first − (m − 1)` … are inputs (m = ml_frames).
        let needs_from = (first + 1).saturating_sub(self.model.spec.distributions());
        if self.model.spec.features.uses_likelihoods() && self.frames >= needs_from {
            match frame.likelihoods {
                Some(l) if l.len() == self.model.candidates() => {}
                Some(l) => {
                    return Err(Error::Shape(format!(
                        "frame {}: {} likelihoods, the model expects {}",
                        self.frames,
                        l.len(),
                        self.model.candidates()
                    )))
                }
                None => {
                    return Err(Error::Shape(format!(
                        "frame {}: {} model needs the likelihoods",
                        self.frames, self.model.spec.features
                    )))
                }
            }
        }
        let t = self.frames;
        self.frames += 1;
        let out = if t == 0 {
            uncorrected(frame.pose)
        } else {
            let delta_hat = frame.pose.relative_to(&self.last_raw);
            if !self.ds.is_empty() {
                // shift the window by one displacement, the new one first (ds_inputs' order)
                let len = self.ds.len();
                self.ds.copy_within(..len - 2, 2);
                self.ds[0] = delta_hat.lin();
                self.ds[1] = delta_hat.rot();
            }
            if t < first {
                if let (true, Some(l)) = (t >= needs_from, frame.likelihoods) {
                    self.model.remember(l, frame.pose.theta, &mut self.step.ws);
                }
                uncorrected(self.last_corrected.compose(&delta_hat))
            } else {
                self.model.raw_inputs_online(&self.ds, frame.likelihoods, frame.pose.theta, &mut self.step.ws);
                self.step.corrected(&self.model, self.last_corrected, delta_hat)
            }
        };
        self.last_raw = frame.pose;
        self.last_corrected = out.pose;
        Ok(out)
    }
}
