//! The correction figures of docs/design.md §9 (`slamcorr bench correct`) on synthetic
//! likelihood-like data, built in so that the figure does not depend on a simulation: µs per
//! frame of the online `Corrector` for dS and dSML (PCA of 845 likelihoods included), and the
//! training time of 5 × [30 × 25 × 2] on 17k frames with its held-out RMSE.
//!
//! The synthetic distributions have the SLAM's form (the exponential of a score, normalised: a
//! peak near the frame's error and tails that fall off fast); the figures give the share of
//! candidates above the model's likelihood floor, to set beside the simulated SLAM runs' (about
//! 11 %). The online figure is measured twice: each frame's likelihoods read from the 10 MB test
//! track (memory-bound), and copied into a buffer before each push, as a SLAM that has just
//! written them (the online case). `dump` writes the standardised design matrices as `.npy` so
//! that `bench/sklearn_mlp.py` trains scikit-learn's `MLPRegressor` on exactly the same numbers.

use std::path::PathBuf;
use std::time::Instant;

use slamcorr_geom::{Pose2, SplitMix64};
use slamcorr_io::npy;
use slamcorr_learn::{
    frame_error, CandidateLayout, Corrector, Features, Frame, Likelihoods, OptimConfig, Predictor, TrainConfig,
    TrainTrack, Trainer,
};

use super::clock::{median, process_cpu_s};
use crate::Result;

/// What to measure.
#[derive(Clone, Debug)]
pub struct CorrectBench {
    /// Training frames, split into four tracks.
    pub frames: usize,
    /// Timing repetitions of the online figures (the median is reported).
    pub reps: usize,
    /// The ensemble members' optimiser.
    pub optim: OptimConfig,
    /// Fraction of the training frames (whole tracks) held out for early stopping.
    pub val_fraction: f64,
    /// Only the training figure of dSML.
    pub train_only: bool,
    /// Where to write `x_train`, `y_train`, `x_test`, `y_test` (f32 `.npy`) of the dSML design.
    pub dump: Option<PathBuf>,
}

/// The figures of one feature set.
#[derive(Clone, Debug)]
pub struct CorrectFigures {
    pub features: Features,
    /// Network shape: inputs × hidden × outputs.
    pub shape: [usize; 3],
    /// Training rows (frames).
    pub rows: usize,
    pub train_wall_s: f64,
    /// CPU seconds of the whole process (every thread) during training; NaN where unreadable.
    pub train_cpu_s: f64,
    pub epochs_per_member: Vec<usize>,
    /// Held-out RMSE in standardised target units (what scikit-learn reports on the dump).
    pub held_out_rmse: f64,
    pub online: Option<OnlineFigures>,
    /// Percentage of the test likelihoods at or above the PCA floor, and the floor.
    pub above_floor: Option<(f64, f32)>,
}

/// µs per frame of `Corrector::push`.
#[derive(Clone, Debug)]
pub struct OnlineFigures {
    /// Rows read from the whole test track: median and fastest repetition.
    pub median_us: f64,
    pub fastest_us: f64,
    /// Each row freshly written into a buffer, only the push timed (two clock reads per frame,
    /// ~0.05 µs, included).
    pub fresh_median_us: f64,
    pub reps: usize,
    pub frames: usize,
}

/// A synthetic SLAM track: displacement errors that oscillate and depend on the motion, and
/// likelihoods `∝ exp(−d²/2 + noise)`, `d` the distance of a candidate to the frame's error (its
/// position part turned into the map axes by the heading, as the SLAM's offsets are) in units of
/// σ = 0.6 position steps and 1 heading step (peak mass ≈ 0.18, as on the simulated tracks' SLAM
/// runs).
pub fn synthetic_track(seed: u64, frames: usize) -> TrainTrack {
    let layout = CandidateLayout::paper();
    let mut r = SplitMix64::new(seed);
    let (mut gt, mut est) = (vec![Pose2::identity()], vec![Pose2::identity()]);
    let mut values = vec![0f32; frames * layout.len()];
    for t in 1..frames {
        let v = 1.0 + 0.4 * (t as f64 / 50.0 + seed as f64).sin();
        let w = 0.03 * (t as f64 / 90.0 + 2.0 * seed as f64).cos();
        let osc = if t % 2 == 0 { 1.0 } else { -1.0 };
        let e_x = 0.02 * v * osc + 0.01 * (r.next_f64() - 0.5);
        let e_th = 8.0 * w * w * osc + 1e-3 * (r.next_f64() - 0.5);
        let delta = Pose2::new(v, 0.0, w);
        gt.push(gt[t - 1].compose(&delta));
        est.push(est[t - 1].compose(&delta.compose(&Pose2::new(e_x, 0.0, e_th).inverse())));
        // The SLAM's candidate offsets are along the map axes (docs/design.md §4.2): the
        // along-track error `e_x` shows at its map-axes offset for the pose's heading.
        let th = est[t].theta;
        let (cx, cy, ch) = (
            e_x * th.cos() / layout.position_step_m,
            e_x * th.sin() / layout.position_step_m,
            e_th / layout.heading_step_rad,
        );
        let row = &mut values[t * layout.len()..(t + 1) * layout.len()];
        let mut sum = 0f32;
        for (h, dh) in layout.headings.iter().enumerate() {
            for (p, dp) in layout.positions.iter().enumerate() {
                let d2 = ((dp[0] as f64 - cx).powi(2) + (dp[1] as f64 - cy).powi(2)) / 0.36 + (*dh as f64 - ch).powi(2);
                let v = (-0.5 * d2 + 0.5 * (r.next_f64() - 0.5)).exp() as f32;
                row[h * layout.positions.len() + p] = v;
                sum += v;
            }
        }
        row.iter_mut().for_each(|v| *v /= sum);
    }
    TrainTrack {
        name: format!("synthetic-{seed}"),
        reference: gt,
        estimate: est,
        likelihoods: Some(Likelihoods { candidates: layout.len(), values }),
    }
}

/// Trains dSML (and dS unless `train_only`) on four synthetic tracks and times the online
/// correction of a fifth.
pub fn run(bench: &CorrectBench) -> Result<Vec<CorrectFigures>> {
    let per = bench.frames.div_ceil(4);
    let train: Vec<TrainTrack> = (0..4).map(|s| synthetic_track(s, per)).collect();
    let test = synthetic_track(99, 3000);
    let l = test.likelihoods.as_ref().expect("synthetic tracks have likelihoods");
    let runs: &[(Features, usize)] =
        if bench.train_only { &[(Features::DSML, 25)] } else { &[(Features::DSML, 25), (Features::DS, 4)] };
    let mut figures = Vec::new();
    for &(features, hidden) in runs {
        let mut cfg = TrainConfig::paper(features);
        cfg.ensemble.hidden = hidden;
        cfg.ensemble.optim = bench.optim.clone();
        cfg.ensemble.val_fraction = bench.val_fraction;
        let trainer = Trainer::new(cfg)?;
        let design = trainer.design(&train)?;
        let (ni, no) = (design.model.spec.inputs(), design.model.outputs.count());
        if let (Some(dir), Features::DSML) = (&bench.dump, features) {
            dump(dir, &design, &test)?;
        }
        let rows = design.groups.len();
        let (start, cpu) = (Instant::now(), process_cpu_s());
        let model = trainer.fit_design(design)?;
        let train_wall_s = start.elapsed().as_secs_f64();
        let train_cpu_s = process_cpu_s() - cpu;
        let epochs_per_member = match &model.predictor {
            Predictor::Ensemble(e) => e.reports.iter().map(|r| r.epochs).collect(),
            _ => Vec::new(),
        };
        let mut sq = 0f64;
        let mut count = 0usize;
        let mut ws = model.workspace();
        let (mut mean, mut spread, mut target) = (vec![0f64; no], vec![0f64; no], vec![0f64; no]);
        for t in model.spec.first_frame()..test.estimate.len() {
            model.raw_inputs(&test.estimate, t, Some(l), &mut ws);
            model.predict(&mut ws, &mut mean, &mut spread);
            model.outputs.target(&frame_error(&test.reference, &test.estimate, t), &mut target);
            for o in 0..no {
                sq += ((mean[o] - target[o]) / model.y_scaler.std[o]).powi(2);
                count += 1;
            }
        }
        let online = if bench.train_only { None } else { Some(time_online(&model, &test, bench.reps)?) };
        let above_floor = model.pca.as_ref().map(|p| {
            let above = l.values.iter().filter(|v| v.abs() >= p.floor).count();
            (100.0 * above as f64 / l.values.len() as f64, p.floor)
        });
        figures.push(CorrectFigures {
            features,
            shape: [ni, hidden, no],
            rows,
            train_wall_s,
            train_cpu_s,
            epochs_per_member,
            held_out_rmse: (sq / count as f64).sqrt(),
            online,
            above_floor,
        });
    }
    Ok(figures)
}

fn time_online(model: &slamcorr_learn::Model, test: &TrainTrack, reps: usize) -> Result<OnlineFigures> {
    let l = test.likelihoods.as_ref().expect("synthetic tracks have likelihoods");
    let frames = test.estimate.len();
    let (mut times, mut fresh) = (Vec::new(), Vec::new());
    let mut row = vec![0f32; l.candidates];
    for _ in 0..reps.max(1) {
        let mut c = Corrector::new(model.clone());
        let start = Instant::now();
        let mut guard = 0f64;
        for (t, p) in test.estimate.iter().enumerate() {
            guard += c.push(Frame { pose: *p, likelihoods: Some(l.row(t)) })?.pose.x;
        }
        std::hint::black_box(guard);
        times.push(start.elapsed().as_secs_f64() * 1e6 / frames as f64);

        let mut c = Corrector::new(model.clone());
        let (mut el, mut guard) = (0f64, 0f64);
        for (t, p) in test.estimate.iter().enumerate() {
            row.copy_from_slice(l.row(t));
            let start = Instant::now();
            let out = c.push(Frame { pose: *p, likelihoods: Some(&row) })?;
            el += start.elapsed().as_secs_f64();
            guard += out.pose.x;
        }
        std::hint::black_box(guard);
        fresh.push(el * 1e6 / frames as f64);
    }
    let fastest_us = times.iter().copied().fold(f64::INFINITY, f64::min);
    Ok(OnlineFigures { median_us: median(times), fastest_us, fresh_median_us: median(fresh), reps, frames })
}

/// The dSML design matrices for scikit-learn: training rows as the trainer built them, test
/// inputs and targets standardised with the training scalers.
fn dump(dir: &std::path::Path, design: &slamcorr_learn::Design, test: &TrainTrack) -> Result<()> {
    let m = &design.model;
    let l = test.likelihoods.as_ref().expect("synthetic tracks have likelihoods");
    let (ni, no) = (m.spec.inputs(), m.outputs.count());
    std::fs::create_dir_all(dir).map_err(|e| crate::Error::Failed(format!("{}: {e}", dir.display())))?;
    let mut ws = m.workspace();
    let (mut xt, mut yt) = (Vec::new(), Vec::new());
    let (mut row, mut target, mut yrow) = (vec![0f32; ni], vec![0f64; no], vec![0f32; no]);
    for t in m.spec.first_frame()..test.estimate.len() {
        m.raw_inputs(&test.estimate, t, Some(l), &mut ws);
        m.x_scaler.apply(ws.raw(), &mut row);
        xt.extend_from_slice(&row);
        m.outputs.target(&frame_error(&test.reference, &test.estimate, t), &mut target);
        m.y_scaler.apply(&target, &mut yrow);
        yt.extend_from_slice(&yrow);
    }
    let rows = design.groups.len();
    npy::write(&dir.join("x_train.npy"), &[rows, ni], &design.x)?;
    npy::write(&dir.join("y_train.npy"), &[rows, no], &design.y)?;
    npy::write(&dir.join("x_test.npy"), &[xt.len() / ni, ni], &xt)?;
    npy::write(&dir.join("y_test.npy"), &[yt.len() / no, no], &yt)?;
    Ok(())
}
