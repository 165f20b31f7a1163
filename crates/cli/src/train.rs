//! `slamcorr train`: fits a correction model (docs/design.md §6, paper section IV) on pairs of ground
//! truth and raw SLAM output, and writes the model file (safetensors + JSON header).
//!
//! Pairs are taken in order: the i-th `--gt` goes with the i-th `--est` (a trajectory; dS only)
//! or the i-th `--run` (a `slamcorr slam` run directory); how they pair frame by frame is
//! [`slamcorr_pipeline::training`]'s.

use crate::bail_input;
use crate::input::{resolve_format, BadInput};
use anyhow::Result;
use clap::{Args, ValueEnum};
use indicatif::{ProgressBar, ProgressStyle};
use slamcorr_io::TrajectoryFormat;
use slamcorr_learn as learn;
use slamcorr_learn::{DriftGuard, Features, Filter, ModelKind, Optimizer, Outputs, TrainConfig};
use slamcorr_pipeline::model_files::save_model;
use slamcorr_pipeline::training::{load_tracks, Estimate, Pair};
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

impl OptArg {
    fn of(o: Optimizer) -> OptArg {
        match o {
            Optimizer::Adam => OptArg::Adam,
            Optimizer::Lbfgs => OptArg::Lbfgs,
            Optimizer::AdamLbfgs => OptArg::AdamLbfgs,
        }
    }
    fn optimizer(self) -> Optimizer {
        match self {
            OptArg::Adam => Optimizer::Adam,
            OptArg::Lbfgs => Optimizer::Lbfgs,
            OptArg::AdamLbfgs => Optimizer::AdamLbfgs,
        }
    }
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum ScheduleArg {
    Constant,
    Cosine,
}

impl ScheduleArg {
    fn of(s: learn::LrSchedule) -> ScheduleArg {
        match s {
            learn::LrSchedule::Constant => ScheduleArg::Constant,
            learn::LrSchedule::Cosine => ScheduleArg::Cosine,
        }
    }
    fn schedule(self) -> learn::LrSchedule {
        match self {
            ScheduleArg::Constant => learn::LrSchedule::Constant,
            ScheduleArg::Cosine => learn::LrSchedule::Cosine,
        }
    }
}

/// The optimiser of each ensemble member (`slamcorr train`, `slamcorr bench correct`); every
/// default is `OptimConfig::default()`'s: 80 epochs of Adam at a cosine step size from 2e-2,
/// then 250 L-BFGS iterations (BENCHMARKS.md, "Training"). scikit-learn's Adam is `--optimizer
/// adam --lr 1e-3 --schedule constant --epochs 200`.
#[derive(Args)]
pub struct OptimArgs {
    /// Optimiser of each member.
    #[arg(long, value_enum, default_value_t = OptArg::of(defaults().optimizer))]
    optimizer: OptArg,
    /// Adam step size.
    #[arg(long, default_value_t = defaults().learning_rate)]
    lr: f32,
    /// Adam step-size schedule: constant (scikit-learn's) or cosine decay to lr/100 over
    /// `--epochs`.
    #[arg(long, value_enum, default_value_t = ScheduleArg::of(defaults().schedule))]
    schedule: ScheduleArg,
    /// Adam minibatch size, 1 to 1048576.
    #[arg(long, default_value_t = defaults().batch_size, value_parser = crate::input::count(1, 1 << 20))]
    batch: usize,
    /// Epochs (Adam) or iterations (L-BFGS) at most, 1 to 100000.
    #[arg(long, default_value_t = defaults().max_epochs, value_parser = crate::input::count(1, 100_000))]
    epochs: usize,
    /// Early-stopping tolerance on the validation loss (standardised units).
    #[arg(long, default_value_t = defaults().tol)]
    tol: f64,
    /// L-BFGS history length, 1 to 1000.
    #[arg(long, default_value_t = defaults().lbfgs_memory, value_parser = crate::input::count(1, 1000))]
    lbfgs_memory: usize,
    /// L-BFGS iterations after Adam's epochs (adam-lbfgs), 0 to 100000.
    #[arg(long, value_name = "N", default_value_t = defaults().polish_iterations, value_parser = crate::input::count(0, 100_000))]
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
        if !(self.tol.is_finite() && self.tol >= 0.0) {
            bail_input!("--tol {}: expected a finite tolerance ≥ 0", self.tol);
        }
        if self.batch == 0 || self.epochs == 0 || self.lbfgs_memory == 0 {
            bail_input!("--batch, --epochs and --lbfgs-memory must be at least 1");
        }
        o.optimizer = self.optimizer.optimizer();
        o.learning_rate = self.lr;
        o.schedule = self.schedule.schedule();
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
    /// Do not add the mirror image of every training track (turn balance, docs/design.md §6; on by
    /// default for ds, off for ml and dsml, whose default is the paper's recipe).
    #[arg(long)]
    no_mirror: bool,
    /// Apply the predictions in full instead of scaling them by their out-of-fold least-squares
    /// gain (the default; 4 folds of whole training tracks, see `slamcorr_learn::Shrink`).
    #[arg(long)]
    no_shrink: bool,
    /// Seed of every random choice (initialisation, bootstrap, validation tracks).
    #[arg(long, value_name = "N", default_value_t = 0)]
    seed: u64,
    /// Displacements in the dS inputs (default: 7 for ds, the paper's 3 for ml and dsml).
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
    /// Hidden units λ (default: 8 for ds, the paper's 9 / 25 for ml / dsml).
    #[arg(long, value_name = "L")]
    hidden: Option<usize>,
    /// Ensemble size ξ, 1 to 64.
    #[arg(long, value_name = "X", default_value_t = 5, value_parser = crate::input::count(1, 64))]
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

fn filter(flag: &str, frames: f64) -> Result<Filter> {
    if frames == 0.0 {
        Ok(Filter::Off)
    } else if frames >= 1.0 && frames.is_finite() {
        Ok(Filter::HighPass { frames })
    } else {
        bail_input!("{flag} {frames}: the drift guard time constant is 0 (off) or ≥ 1 frame")
    }
}

pub fn run(args: &TrainArgs) -> Result<()> {
    let run_files: Vec<PathBuf> = args.run.iter().flat_map(|r| slamcorr_io::slam_run::run_files(r)).collect();
    let inputs: Vec<Option<&Path>> =
        args.gt.iter().chain(&args.est).chain(&args.run).chain(&run_files).map(|p| Some(p.as_path())).collect();
    crate::input::refuse_overwrite(&[Some(&args.out)], &inputs)?;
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
    // The best recipe measured for the features (TrainConfig::for_features): for ds mirror
    // augmentation, n 7, λ 8; for ml and dsml the paper's sizes.
    let mut cfg = TrainConfig::for_features(args.features);
    if args.no_mirror {
        cfg.mirror = false;
    }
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
    cfg.guard = DriftGuard { lin: filter("--guard-lin", args.guard_lin)?, rot: filter("--guard-rot", args.guard_rot)? };

    let pairs = args
        .gt
        .iter()
        .zip(sources)
        .map(|(gt, src)| {
            let estimate = if args.run.is_empty() {
                Estimate::File(src.clone(), resolve_format(src, None, args.format, "--format")?)
            } else {
                Estimate::Run(src.clone())
            };
            Ok(Pair { gt: gt.clone(), gt_format: resolve_format(gt, None, args.format, "--format")?, estimate })
        })
        .collect::<Result<Vec<Pair>>>()?;
    let tracks = load_tracks(&pairs, &mut cfg)?;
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
    save_model(&args.out, &model)?;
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
