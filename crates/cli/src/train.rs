//! `slamcorr train`: fits a correction model (DESIGN §6, paper section IV) on pairs of ground
//! truth and raw SLAM output, and writes the model file (safetensors + JSON header).
//!
//! Pairs are taken in order: the i-th `--gt` goes with the i-th `--est` (a trajectory; dS only)
//! or the i-th `--run` (a `slamcorr slam` output directory: `trajectory.tum` and
//! `likelihoods.npy`, f32 frames × candidates). KITTI inputs pair with the ground truth by index
//! (same length required); timestamped inputs by nearest timestamp, and every estimated frame
//! must find its ground truth (displacements across a gap would be wrong).

use crate::bail_input;
use crate::common::{load, resolve_format, BadInput};
use anyhow::{Context, Result};
use clap::{Args, ValueEnum};
use indicatif::{ProgressBar, ProgressStyle};
use slamcorr_geom::Trajectory;
use slamcorr_io::{write_bytes_atomic, TrajectoryFormat};
use slamcorr_learn as learn;
use slamcorr_learn::{
    CandidateLayout, DriftGuard, Features, Filter, Likelihoods, ModelKind, Optimizer, Outputs, TrainConfig, TrainTrack,
};
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum KindArg {
    /// The paper's Ensemble MLP.
    Ensemble,
    /// Baseline: constant training mean error.
    Bias,
    /// Baseline: ridge regression on the same inputs.
    Ridge,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum OptArg {
    /// Minibatch Adam.
    Adam,
    /// Full-batch L-BFGS.
    Lbfgs,
    /// Adam for --epochs, then L-BFGS for --polish iterations from its result.
    AdamLbfgs,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ScheduleArg {
    Constant,
    Cosine,
}

/// The optimiser of each ensemble member (`slamcorr train`, `slamcorr bench correct`); the
/// defaults are `OptimConfig::default()`'s (scikit-learn's Adam; the optimiser's default is
/// `OptArg::Adam`, the same). BENCHMARKS.md, "Training", has the measured fast settings
/// `--lr 2e-2 --schedule cosine --epochs 100` and `--optimizer adam-lbfgs --lr 2e-2 --schedule
/// cosine --epochs 80`.
#[derive(Args)]
pub struct OptimArgs {
    /// Optimiser of each member.
    #[arg(long, value_enum, default_value_t = OptArg::Adam)]
    optimizer: OptArg,
    /// Adam step size.
    #[arg(long, default_value_t = defaults().learning_rate)]
    lr: f32,
    /// Adam step-size schedule: constant (scikit-learn's) or cosine decay to lr/100 over
    /// `--epochs`.
    #[arg(long, value_enum, default_value_t = ScheduleArg::Constant)]
    schedule: ScheduleArg,
    /// Adam minibatch size.
    #[arg(long, default_value_t = defaults().batch_size)]
    batch: usize,
    /// Epochs (Adam) or iterations (L-BFGS) at most.
    #[arg(long, default_value_t = defaults().max_epochs)]
    epochs: usize,
    /// Early-stopping tolerance on the validation loss (standardised units).
    #[arg(long, default_value_t = defaults().tol)]
    tol: f64,
    /// L-BFGS history length.
    #[arg(long, default_value_t = defaults().lbfgs_memory)]
    lbfgs_memory: usize,
    /// L-BFGS iterations after Adam's epochs (adam-lbfgs).
    #[arg(long, value_name = "N", default_value_t = defaults().polish_iterations)]
    polish: usize,
}

/// The library's defaults, which the options' defaults are.
fn defaults() -> learn::OptimConfig {
    learn::OptimConfig::default()
}

impl OptimArgs {
    /// Writes the settings into `o`.
    pub fn apply(&self, o: &mut learn::OptimConfig) -> Result<()> {
        if !(self.lr.is_finite() && self.lr > 0.0) {
            bail_input!("--lr {}: expected a positive step size", self.lr);
        }
        if self.batch == 0 || self.epochs == 0 || self.lbfgs_memory == 0 {
            bail_input!("--batch, --epochs and --lbfgs-memory must be at least 1");
        }
        o.optimizer = match self.optimizer {
            OptArg::Adam => Optimizer::Adam,
            OptArg::Lbfgs => Optimizer::Lbfgs,
            OptArg::AdamLbfgs => Optimizer::AdamLbfgs,
        };
        o.learning_rate = self.lr;
        o.schedule = match self.schedule {
            ScheduleArg::Constant => learn::LrSchedule::Constant,
            ScheduleArg::Cosine => learn::LrSchedule::Cosine,
        };
        o.batch_size = self.batch;
        o.max_epochs = self.epochs;
        o.tol = self.tol;
        o.lbfgs_memory = self.lbfgs_memory;
        o.polish_iterations = self.polish;
        Ok(())
    }
}

#[derive(Args)]
pub struct TrainArgs {
    /// Model inputs: ds (last n displacements), ml (likelihoods on k principal components), dsml.
    #[arg(long, value_name = "F")]
    features: Features,
    /// Format of every trajectory (default: from each file's extension).
    #[arg(long, value_name = "F")]
    format: Option<TrajectoryFormat>,
    /// Ground-truth trajectory of a training pair (repeat, in order).
    #[arg(long, value_name = "FILE", required = true)]
    gt: Vec<PathBuf>,
    /// Raw SLAM estimate of a training pair (repeat, in order).
    #[arg(long, value_name = "FILE")]
    est: Vec<PathBuf>,
    /// `slamcorr slam` output directory of a training pair (repeat, in order).
    #[arg(long, value_name = "DIR")]
    run: Vec<PathBuf>,
    /// Model file to write.
    #[arg(long, value_name = "MODEL")]
    out: PathBuf,
    /// Choose n, k, λ, ξ by cross-validation grouped by track (training pairs only).
    #[arg(long)]
    select: bool,
    /// Add the mirror image of every training track (turn balance, DESIGN §6).
    #[arg(long)]
    mirror: bool,
    /// Apply the predictions in full instead of scaling them by their out-of-fold least-squares
    /// gain (the default; 4 folds of whole training tracks, see `slamcorr_learn::shrink`).
    #[arg(long)]
    no_shrink: bool,
    /// Seed of every random choice (initialisation, bootstrap, validation tracks).
    #[arg(long, value_name = "N", default_value_t = 0)]
    seed: u64,
    /// Displacements in the dS inputs (default: the paper's 3).
    #[arg(long, value_name = "N")]
    n: Option<usize>,
    /// Principal components of the likelihoods (default: the paper's 24).
    #[arg(long, value_name = "K")]
    k: Option<usize>,
    /// Likelihood distributions in the ML inputs: 1 (the paper's: the current frame's) or 2 (the
    /// current and the previous frame's, the two ends of the displacement).
    #[arg(long, value_name = "M")]
    ml_frames: Option<usize>,
    /// Axes of the likelihoods' candidate offsets in the ML inputs: vehicle (each distribution
    /// turned by the quarter turn nearest to the frame's heading, so that +dx is the direction of
    /// travel within ±45°) or map (as the SLAM writes them, the paper's).
    #[arg(long, value_name = "AXES", default_value = "vehicle")]
    ml_axes: learn::MlAxes,
    /// Hidden units λ (default: the paper's 4 / 9 / 25 for ds / ml / dsml).
    #[arg(long, value_name = "L")]
    hidden: Option<usize>,
    /// Ensemble size ξ.
    #[arg(long, value_name = "X", default_value_t = 5)]
    members: usize,
    /// Predict (ε.x, ε.y, ε.θ) instead of the paper's (ε.x, ε.θ).
    #[arg(long)]
    three_outputs: bool,
    /// Predictor.
    #[arg(long, value_enum, default_value_t = KindArg::Ensemble)]
    kind: KindArg,
    #[command(flatten)]
    optim: OptimArgs,
    /// Drift guard time constant of the along-track correction, frames (0: off).
    #[arg(long, value_name = "FRAMES", default_value_t = 5.0)]
    guard_lin: f64,
    /// Drift guard time constant of the heading correction, frames (0: off).
    #[arg(long, value_name = "FRAMES", default_value_t = 3.0)]
    guard_rot: f64,
}

/// The candidate layout of a `slamcorr slam` run, from its `slam.toml` (`[candidates]`: the
/// position offsets in steps, the heading offsets in degrees, the steps and the index order), so
/// that a model is checked against, and mirrored with, the layout the SLAM really used.
pub(crate) fn run_layout(dir: &Path, candidates: usize) -> Result<CandidateLayout> {
    #[derive(serde::Deserialize)]
    struct SlamToml {
        candidates: Candidates,
    }
    #[derive(serde::Deserialize)]
    struct Candidates {
        count: usize,
        order: String,
        position_step_m: f64,
        heading_step_deg: f64,
        position_offsets_steps: Vec<[i32; 2]>,
        heading_offsets_deg: Vec<f64>,
    }
    let path = dir.join("slam.toml");
    let text = slamcorr_io::read_text(&path)?;
    let c = toml::from_str::<SlamToml>(&text).map_err(|e| BadInput(format!("{}: {e}", path.display())))?.candidates;
    let order = match c.order.as_str() {
        "heading_major" => learn::CandidateOrder::HeadingMajor,
        "position_major" => learn::CandidateOrder::PositionMajor,
        other => {
            bail_input!("{}: candidates.order {other:?}: expected heading_major or position_major", path.display())
        }
    };
    if !(c.heading_step_deg > 0.0 && c.position_step_m > 0.0) {
        bail_input!("{}: candidates.position_step_m and heading_step_deg must be positive", path.display());
    }
    let mut headings = Vec::with_capacity(c.heading_offsets_deg.len());
    for &deg in &c.heading_offsets_deg {
        let steps = deg / c.heading_step_deg;
        if (steps - steps.round()).abs() > 1e-6 {
            bail_input!(
                "{}: heading offset {deg}° is not a whole number of {}° steps",
                path.display(),
                c.heading_step_deg
            );
        }
        headings.push(steps.round() as i32);
    }
    let layout = CandidateLayout {
        positions: c.position_offsets_steps,
        headings,
        position_step_m: c.position_step_m,
        heading_step_rad: c.heading_step_deg.to_radians(),
        order,
    };
    if layout.len() != c.count || layout.len() != candidates {
        bail_input!(
            "{}: {} positions × {} headings = {} candidates, count {}, but likelihoods.npy has {candidates} columns",
            path.display(),
            layout.positions.len(),
            layout.headings.len(),
            layout.len(),
            c.count
        );
    }
    Ok(layout)
}

/// A `slamcorr slam` output directory: the raw trajectory and its likelihoods.
pub(crate) struct Run {
    pub trajectory: Trajectory,
    pub likelihoods: Option<Likelihoods>,
    pub layout: Option<CandidateLayout>,
}

pub(crate) fn load_run(dir: &Path, need_likelihoods: bool) -> Result<Run> {
    let traj_path = dir.join("trajectory.tum");
    let trajectory = load(&traj_path, TrajectoryFormat::Tum, None)?.trajectory;
    let l_path = dir.join("likelihoods.npy");
    if !l_path.is_file() {
        if need_likelihoods {
            bail_input!(
                "{}: missing; ml and dsml models need the SLAM's likelihoods (run slamcorr slam)",
                l_path.display()
            );
        }
        return Ok(Run { trajectory, likelihoods: None, layout: None });
    }
    if dir.join("frame_stamps.txt").is_file() {
        bail_input!(
            "{}: the rows of likelihoods.npy are in log order, not in the (sorted) order of trajectory.tum (frame_stamps.txt); such runs cannot be paired frame by frame",
            dir.display()
        );
    }
    let (shape, values) = slamcorr_io::npy::read::<f32>(&l_path)?;
    let [rows, cols] = shape[..] else {
        bail_input!("{}: shape {shape:?}: expected 2 dimensions (frames × candidates)", l_path.display());
    };
    if rows != trajectory.len() {
        bail_input!(
            "{}: {rows} likelihood rows for the {} poses of {}",
            l_path.display(),
            trajectory.len(),
            traj_path.display()
        );
    }
    let layout = run_layout(dir, cols)?;
    Ok(Run { trajectory, likelihoods: Some(Likelihoods { candidates: cols, values }), layout: Some(layout) })
}

/// Pairs ground truth and estimate frame by frame (see the module doc).
pub(crate) fn pair(
    gt_path: &Path,
    gt: &Trajectory,
    gt_format: TrajectoryFormat,
    est_name: &Path,
    est: &Trajectory,
    est_stamped: bool,
) -> Result<Vec<slamcorr_geom::Pose2>> {
    if !gt_format.has_stamps() || !est_stamped {
        if gt.len() != est.len() {
            bail_input!(
                "{}: {} poses, but the ground truth {} has {}; files without timestamps pair by index",
                est_name.display(),
                est.len(),
                gt_path.display(),
                gt.len()
            );
        }
        return Ok(gt.poses().to_vec());
    }
    let a = slamcorr_metrics::associate(gt, est, 0.01);
    let mut by_est = vec![usize::MAX; est.len()];
    for (r, e) in a.reference.iter().zip(&a.estimate) {
        by_est[*e] = *r;
    }
    if let Some(missing) = by_est.iter().position(|r| *r == usize::MAX) {
        bail_input!(
            "{}: frame {missing} (t = {}) has no ground-truth pose in {} within 0.01 s",
            est_name.display(),
            est.stamps()[missing],
            gt_path.display()
        );
    }
    Ok(by_est.iter().map(|r| gt.poses()[*r]).collect())
}

fn filter(frames: f64) -> Result<Filter> {
    if frames == 0.0 {
        Ok(Filter::Off)
    } else if frames >= 1.0 && frames.is_finite() {
        Ok(Filter::HighPass { frames })
    } else {
        bail_input!("drift guard time constant {frames}: 0 (off) or ≥ 1 frame")
    }
}

pub fn run(args: &TrainArgs) -> Result<()> {
    if !args.est.is_empty() && !args.run.is_empty() {
        bail_input!("give either --est or --run for every pair, not both");
    }
    let sources = if args.run.is_empty() { &args.est } else { &args.run };
    if sources.len() != args.gt.len() {
        bail_input!("{} --gt for {} --est/--run: pairs are taken in order, one each", args.gt.len(), sources.len());
    }
    if args.features.uses_likelihoods() && args.run.is_empty() {
        bail_input!(
            "--features {} needs the SLAM's likelihoods: give --run DIR (a slamcorr slam output), not --est",
            args.features
        );
    }
    let mut cfg = TrainConfig::paper(args.features);
    cfg.mirror = args.mirror;
    if args.no_shrink {
        cfg.shrink = learn::Shrink::Off;
    }
    cfg.seed = args.seed;
    cfg.ensemble.members = args.members;
    if let Some(n) = args.n {
        cfg.spec.n = n;
    }
    if let Some(k) = args.k {
        cfg.spec.k = k;
    }
    if let Some(m) = args.ml_frames {
        cfg.spec.ml_frames = m;
    }
    cfg.spec.ml_axes = args.ml_axes;
    if let Some(h) = args.hidden {
        cfg.ensemble.hidden = h;
    }
    if args.three_outputs {
        cfg.outputs = Outputs::Three;
    }
    cfg.kind = match args.kind {
        KindArg::Ensemble => ModelKind::Ensemble,
        KindArg::Bias => ModelKind::Bias,
        KindArg::Ridge => ModelKind::Ridge,
    };
    args.optim.apply(&mut cfg.ensemble.optim)?;
    cfg.guard = DriftGuard { lin: filter(args.guard_lin)?, rot: filter(args.guard_rot)? };

    let mut tracks = Vec::new();
    let mut first_layout: Option<CandidateLayout> = None;
    for (gt_path, src) in args.gt.iter().zip(sources) {
        let gt_format = resolve_format(gt_path, None, args.format, "--format")?;
        let gt = load(gt_path, gt_format, None)?;
        let (est, likelihoods, layout, stamped) = if args.run.is_empty() {
            let f = resolve_format(src, None, args.format, "--format")?;
            (load(src, f, None)?.trajectory, None, None, f.has_stamps())
        } else {
            let r = load_run(src, args.features.uses_likelihoods())?;
            (r.trajectory, r.likelihoods, r.layout, true)
        };
        // The runs' own layout (slam.toml) replaces the default one; all runs must share it.
        if let Some(l) = layout {
            match &first_layout {
                None => {
                    cfg.layout = Some(l.clone());
                    first_layout = Some(l);
                }
                Some(first) if *first != l => {
                    bail_input!("{}: candidate layout (slam.toml) differs from the first run's", src.display())
                }
                Some(_) => {}
            }
        }
        let reference = pair(gt_path, &gt.trajectory, gt_format, src, &est, stamped)?;
        let track =
            TrainTrack { name: src.display().to_string(), reference, estimate: est.poses().to_vec(), likelihoods };
        learn::check_track(&track, &cfg.spec, cfg.layout.as_ref().filter(|_| args.features.uses_likelihoods()))
            .map_err(|e| BadInput(e.to_string()))?;
        tracks.push(track);
    }
    let frames: usize = tracks.iter().map(|t| t.estimate.len()).sum();
    let start = Instant::now();
    if args.select {
        let grid = learn::SelectConfig::default();
        let bar = ProgressBar::new(0).with_style(
            ProgressStyle::with_template("selecting {bar:30} {pos}/{len} folds {elapsed}").expect("template"),
        );
        let (best, scores) = learn::select(&cfg, &grid, &tracks, &mut |done, total| {
            bar.set_length(total as u64);
            bar.set_position(done as u64);
        })
        .map_err(|e| BadInput(e.to_string()))?;
        bar.finish_and_clear();
        for s in &scores {
            eprintln!(
                "  n {:2} k {:2} m {} λ {:2} ξ {} guard {:?}/{:?}: CV NRMSE lin {:5.1} % rot {:5.1} %, drift t ×{:.3} r ×{:.3}{}",
                s.n, s.k, s.ml_frames, s.hidden, s.members, s.guard.lin, s.guard.rot, 100.0 * s.nrmse_lin, 100.0 * s.nrmse_rot,
                s.t_ratio, s.r_ratio, if s.admissible() { "" } else { " (drifts)" }
            );
        }
        cfg = best;
    }
    let spinner = ProgressBar::new_spinner().with_message(format!(
        "training {} × [{} × {} × {}] on {frames} frames",
        cfg.ensemble.members,
        cfg.spec.inputs(),
        cfg.ensemble.hidden,
        cfg.outputs.count()
    ));
    spinner.enable_steady_tick(std::time::Duration::from_millis(200));
    let trainer = learn::Trainer::new(cfg).map_err(|e| BadInput(e.to_string()))?;
    let model = trainer.fit(&tracks).map_err(|e| BadInput(e.to_string()))?;
    spinner.finish_and_clear();
    let bytes = model.to_bytes().context("serialising the model")?;
    write_bytes_atomic(&args.out, &bytes)?;
    println!(
        "trained {} {} model (n {}, k {}, m {}, {} members × {} hidden, gain {}) on {} tracks, {} frames in {:.1} s -> {}",
        model.spec.features,
        match model.predictor.kind() {
            ModelKind::Ensemble => "ensemble",
            ModelKind::Bias => "bias",
            ModelKind::Ridge => "ridge",
        },
        model.spec.n,
        model.spec.k,
        model.spec.ml_frames,
        trainer.config().ensemble.members,
        trainer.config().ensemble.hidden,
        model.gain.iter().map(|g| format!("{g:.3}")).collect::<Vec<_>>().join("/"),
        tracks.len(),
        model.info.frames,
        start.elapsed().as_secs_f64(),
        args.out.display()
    );
    Ok(())
}
