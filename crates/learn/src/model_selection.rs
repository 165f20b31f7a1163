//! Model selection (docs/design.md §6): the inputs' history `n`, the principal components `k`, the
//! distributions `m` (`ml_frames`: the current frame's, or the current and the previous one's;
//! [`crate::FeatureSpec`]), the hidden units λ and the ensemble size ξ, by cross-validation
//! grouped by track: the training tracks are dealt round-robin into folds, each candidate is
//! trained on all folds but one and scored on the held-out tracks. Test tracks never enter (the
//! caller only passes training tracks).
//!
//! Score: the mean over held-out tracks of `(NRMSE_lin + NRMSE_rot) / 2` of the corrected
//! trajectory (drift guard included, as it will be applied; out-of-fold shrinkage off, see
//! [`crate::Shrink`]), lower is better; ties keep the earlier candidate of the grid.
//!
//! Drift guards ([`DriftGuard`]): the guard acts when corrections are applied, not in training,
//! so every fold model is scored under each guard of `guards` (strongest first) at no extra
//! training. A (candidate, guard) pair is admissible when the corrected held-out tracks do not
//! drift more than the raw ones: the geometric means over held-out tracks of the KITTI segment
//! errors' ratios corrected / raw, `t_err` and `r_err`, are both ≤ [`DRIFT_TOLERANCE`] (tracks
//! shorter than the shortest segment, 100 m, do not count) — the criterion that chose the KITTI
//! default. The best admissible pair wins; with none, the pair of the smallest worse ratio.

use crate::correct::correct;
use crate::dataset::TrainTrack;
use crate::features::frame_error;
use crate::guard::{DriftGuard, Filter};
use crate::out_of_fold_gain::Shrink;
use crate::trainer::{TrainConfig, Trainer};
use crate::{Error, Result};
use serde::{Deserialize, Serialize};
use slamcorr_geom::{Pose2, Trajectory};

/// Largest admissible geometric-mean drift ratio (corrected / raw KITTI `t_err` and `r_err`).
pub const DRIFT_TOLERANCE: f64 = 1.01;

/// The grid.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SelectConfig {
    pub n: Vec<usize>,
    pub k: Vec<usize>,
    /// Distributions in the ML part (1: the paper's).
    #[serde(default = "one")]
    pub ml_frames: Vec<usize>,
    pub hidden: Vec<usize>,
    pub members: Vec<usize>,
    pub folds: usize,
    /// Drift guards to choose from, strongest first (empty: the base configuration's only).
    #[serde(default)]
    pub guards: Vec<DriftGuard>,
}

/// The guards model selection tries by default, strongest first: the KITTI default (τ 5 / 3
/// frames), τ 10 / 10, τ 30 / 30, off.
pub fn guard_ladder() -> Vec<DriftGuard> {
    let hp = |lin: f64, rot: f64| DriftGuard {
        lin: Filter::HighPass { frames: lin },
        rot: Filter::HighPass { frames: rot },
    };
    vec![DriftGuard::default(), hp(10.0, 10.0), hp(30.0, 30.0), DriftGuard::OFF]
}

fn one() -> Vec<usize> {
    vec![1]
}

impl Default for SelectConfig {
    fn default() -> Self {
        SelectConfig {
            n: vec![3, 5, 7],
            k: vec![12, 24],
            ml_frames: vec![1, 2],
            hidden: vec![4, 8],
            members: vec![5],
            folds: 4,
            guards: guard_ladder(),
        }
    }
}

/// One scored candidate.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Scored {
    pub n: usize,
    pub k: usize,
    #[serde(default = "crate::features::one")]
    pub ml_frames: usize,
    pub hidden: usize,
    pub members: usize,
    /// The drift guard it was scored with.
    #[serde(default)]
    pub guard: DriftGuard,
    pub nrmse_lin: f64,
    pub nrmse_rot: f64,
    pub score: f64,
    /// Geometric means over held-out tracks of corrected / raw KITTI `t_err` and `r_err`.
    #[serde(default = "unit")]
    pub t_ratio: f64,
    #[serde(default = "unit")]
    pub r_ratio: f64,
}

fn unit() -> f64 {
    1.0
}

impl Scored {
    /// Within the drift tolerance.
    pub fn admissible(&self) -> bool {
        self.t_ratio <= DRIFT_TOLERANCE && self.r_ratio <= DRIFT_TOLERANCE
    }
}

/// A track's ground truth and its raw estimate's KITTI segment errors (computed once per track,
/// shared by every candidate and guard); `raw` is `None` when the track is too short for a
/// segment or its raw errors are zero.
struct RawDrift {
    reference: Trajectory,
    raw: Option<slamcorr_metrics::KittiResult>,
}

impl RawDrift {
    fn new(tr: &TrainTrack) -> RawDrift {
        let reference = Trajectory::from_poses(tr.reference.clone());
        let raw = slamcorr_metrics::kitti_segments(&reference, &Trajectory::from_poses(tr.estimate.clone()))
            .ok()
            .flatten()
            .filter(|a| a.t_err_pct > 0.0 && a.r_err_deg_per_100m > 0.0);
        RawDrift { reference, raw }
    }

    /// `(t_err, r_err)` ratios corrected / raw, `None` without raw segment errors.
    fn ratios(&self, corrected: Vec<Pose2>) -> Option<[f64; 2]> {
        let a = self.raw.as_ref()?;
        let b = slamcorr_metrics::kitti_segments(&self.reference, &Trajectory::from_poses(corrected)).ok()??;
        Some([b.t_err_pct / a.t_err_pct, b.r_err_deg_per_100m / a.r_err_deg_per_100m])
    }
}

/// NRMSE (corrected / raw, per component x and θ) of one held-out track.
pub(crate) fn nrmse(reference: &[Pose2], raw: &[Pose2], corrected: &[Pose2], from: usize) -> [f64; 2] {
    let (mut r, mut c) = ([0f64; 2], [0f64; 2]);
    for t in from.max(1)..reference.len() {
        let a = frame_error(reference, raw, t);
        let b = frame_error(reference, corrected, t);
        r[0] += a.x * a.x;
        r[1] += a.theta * a.theta;
        c[0] += b.x * b.x;
        c[1] += b.theta * b.theta;
    }
    [(c[0] / r[0]).sqrt(), (c[1] / r[1]).sqrt()]
}

/// Scores every candidate of the grid; returns the configuration of the best one and all scores.
/// `progress(done, total)` is called after each trained fold.
pub fn select(
    base: &TrainConfig,
    grid: &SelectConfig,
    tracks: &[TrainTrack],
    progress: &mut dyn FnMut(usize, usize),
) -> Result<(TrainConfig, Vec<Scored>)> {
    if tracks.len() < 2 {
        return Err(Error::TooFew(format!("model selection needs at least 2 training tracks (got {})", tracks.len())));
    }
    let folds = grid.folds.clamp(2, tracks.len());
    let uses_k = base.spec.features.uses_likelihoods();
    let uses_n = base.spec.features.uses_displacements();
    let ns = if uses_n { grid.n.clone() } else { vec![base.spec.n] };
    let ks = if uses_k { grid.k.clone() } else { vec![base.spec.k] };
    let ms = if uses_k { grid.ml_frames.clone() } else { vec![base.spec.ml_frames] };
    let mut candidates = Vec::new();
    for &n in &ns {
        for &k in &ks {
            for &m in &ms {
                for &hidden in &grid.hidden {
                    for &members in &grid.members {
                        candidates.push((n, k, m, hidden, members));
                    }
                }
            }
        }
    }
    if candidates.is_empty() {
        return Err(Error::Config("empty model-selection grid".into()));
    }
    let guards = if grid.guards.is_empty() { vec![base.guard] } else { grid.guards.clone() };
    let drift: Vec<RawDrift> = tracks.iter().map(RawDrift::new).collect();
    let total = candidates.len() * folds;
    let mut done = 0;
    let mut scored = Vec::new();
    for &(n, k, ml_frames, hidden, members) in &candidates {
        let mut cfg = base.clone();
        cfg.spec.n = n;
        cfg.spec.k = k;
        cfg.spec.ml_frames = ml_frames;
        cfg.ensemble.hidden = hidden;
        cfg.ensemble.members = members;
        // Candidates are scored unshrunk (nested out-of-fold shrinkage would cost folds² fits);
        // the caller's final fit shrinks the chosen one.
        cfg.shrink = Shrink::Off;
        let trainer = Trainer::new(cfg)?;
        // per guard: Σ NRMSE lin, Σ NRMSE rot, tracks; Σ ln t ratio, Σ ln r ratio, tracks with segments
        let mut sums = vec![[0f64; 6]; guards.len()];
        for f in 0..folds {
            let fit: Vec<TrainTrack> =
                tracks.iter().enumerate().filter(|(i, _)| i % folds != f).map(|(_, t)| t.clone()).collect();
            let mut model = trainer.fit(&fit)?;
            for (g, guard) in guards.iter().enumerate() {
                model.guard = *guard;
                for (tr, drift) in tracks.iter().zip(&drift).enumerate().filter(|(i, _)| i % folds == f).map(|(_, t)| t)
                {
                    let out = correct(&model, &tr.name, &tr.estimate, tr.likelihoods.as_ref())?;
                    let cor: Vec<Pose2> = out.iter().map(|c| c.pose).collect();
                    let [a, b] = nrmse(&tr.reference, &tr.estimate, &cor, model.spec.first_frame());
                    let s = &mut sums[g];
                    s[0] += a;
                    s[1] += b;
                    s[2] += 1.0;
                    if let Some([t, r]) = drift.ratios(cor) {
                        s[3] += t.ln();
                        s[4] += r.ln();
                        s[5] += 1.0;
                    }
                }
            }
            done += 1;
            progress(done, total);
        }
        for (guard, s) in guards.iter().zip(&sums) {
            let (nl, nr) = (s[0] / s[2], s[1] / s[2]);
            let (t_ratio, r_ratio) = if s[5] > 0.0 { ((s[3] / s[5]).exp(), (s[4] / s[5]).exp()) } else { (1.0, 1.0) };
            scored.push(Scored {
                n,
                k,
                ml_frames,
                hidden,
                members,
                guard: *guard,
                nrmse_lin: nl,
                nrmse_rot: nr,
                score: 0.5 * (nl + nr),
                t_ratio,
                r_ratio,
            });
        }
    }
    let worse = |s: &Scored| s.t_ratio.max(s.r_ratio);
    let best = if scored.iter().any(Scored::admissible) {
        scored.iter().enumerate().filter(|(_, s)| s.admissible()).fold(None::<usize>, |b, (i, s)| match b {
            Some(j) if scored[j].score <= s.score => Some(j),
            _ => Some(i),
        })
    } else {
        scored.iter().enumerate().fold(None::<usize>, |b, (i, s)| match b {
            Some(j) if worse(&scored[j]) <= worse(s) => Some(j),
            _ => Some(i),
        })
    }
    .expect("a non-empty grid");
    let mut cfg = base.clone();
    let s = &scored[best];
    cfg.spec.n = s.n;
    cfg.spec.k = s.k;
    cfg.spec.ml_frames = s.ml_frames;
    cfg.ensemble.hidden = s.hidden;
    cfg.ensemble.members = s.members;
    cfg.guard = s.guard;
    Ok((cfg, scored))
}
