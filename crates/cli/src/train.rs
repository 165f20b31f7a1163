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
use slamcorr_learn::{CandidateLayout, DriftGuard, Features, Filter, Likelihoods, ModelKind, Optimizer, Outputs, TrainConfig, TrainTrack};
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
    Adam,
    Lbfgs,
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
    /// Seed of every random choice (initialisation, bootstrap, validation tracks).
    #[arg(long, value_name = "N", default_value_t = 0)]
    seed: u64,
    /// Displacements in the dS inputs (default: the paper's 3).
    #[arg(long, value_name = "N")]
    n: Option<usize>,
    /// Principal components of the likelihoods (default: the paper's 24).
    #[arg(long, value_name = "K")]
    k: Option<usize>,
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
    /// Optimiser of each member.
    #[arg(long, value_enum, default_value_t = OptArg::Adam)]
    optimizer: OptArg,
    /// Drift guard time constant of the along-track correction, frames (0: off).
    #[arg(long, value_name = "FRAMES", default_value_t = 5.0)]
    guard_lin: f64,
    /// Drift guard time constant of the heading correction, frames (0: off).
    #[arg(long, value_name = "FRAMES", default_value_t = 3.0)]
    guard_rot: f64,
}

/// Likelihood runs of the SLAM use the paper's candidate layout until `slam.toml` describes its
/// own (the SLAM crate's layout lands with it).
pub(crate) fn run_layout(dir: &Path, candidates: usize) -> Result<CandidateLayout> {
    let layout = CandidateLayout::paper();
    if candidates != layout.len() {
        bail_input!(
            "{}: likelihoods of {candidates} candidates; this slamcorr knows the 845-candidate layout (13 positions × 65 headings) only",
            dir.join("likelihoods.npy").display()
        );
    }
    Ok(layout)
}

/// Reads a 2-D little-endian f32 `.npy` array (C order): `(rows, cols, values)`.
pub(crate) fn read_npy_f32(path: &Path) -> Result<(usize, usize, Vec<f32>)> {
    let bytes = std::fs::read(path).map_err(|e| BadInput(format!("{}: {e}", path.display())))?;
    let bad = |m: String| -> anyhow::Error { BadInput(format!("{}: {m}", path.display())).into() };
    if bytes.len() < 10 || &bytes[..6] != b"\x93NUMPY" {
        return Err(bad("byte 0: not a .npy file".into()));
    }
    let (hlen, start) = match bytes[6] {
        1 => (u16::from_le_bytes([bytes[8], bytes[9]]) as usize, 10),
        2 | 3 if bytes.len() >= 12 => (u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]) as usize, 12),
        v => return Err(bad(format!("byte 6: unsupported .npy version {v}"))),
    };
    let header = bytes.get(start..start + hlen).ok_or_else(|| bad(format!("byte {start}: truncated header")))?;
    let header = String::from_utf8_lossy(header);
    if !header.contains("'descr': '<f4'") {
        return Err(bad(format!("byte {start}: dtype must be little-endian float32 ('<f4'), header {}", header.trim())));
    }
    if header.contains("'fortran_order': True") {
        return Err(bad(format!("byte {start}: Fortran order is not supported")));
    }
    let shape = header.split("'shape':").nth(1).and_then(|s| s.split(')').next()).ok_or_else(|| bad("no shape in the header".into()))?;
    let dims: Vec<usize> = shape
        .trim_start_matches([' ', '('])
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| s.parse::<usize>())
        .collect::<std::result::Result<_, _>>()
        .map_err(|_| bad(format!("bad shape {shape:?}")))?;
    let [rows, cols] = dims[..] else { return Err(bad(format!("shape {dims:?}: expected 2 dimensions (frames × candidates)"))) };
    let data = &bytes[start + hlen..];
    if data.len() != rows * cols * 4 {
        return Err(bad(format!("byte {}: {} data bytes for a {rows} × {cols} f32 array (truncated?)", start + hlen, data.len())));
    }
    let values = data.chunks_exact(4).map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect();
    Ok((rows, cols, values))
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
            bail_input!("{}: missing; ml and dsml models need the SLAM's likelihoods (run slamcorr slam)", l_path.display());
        }
        return Ok(Run { trajectory, likelihoods: None, layout: None });
    }
    let (rows, cols, values) = read_npy_f32(&l_path)?;
    if rows != trajectory.len() {
        bail_input!("{}: {rows} likelihood rows for the {} poses of {}", l_path.display(), trajectory.len(), traj_path.display());
    }
    let layout = run_layout(dir, cols)?;
    Ok(Run { trajectory, likelihoods: Some(Likelihoods { candidates: cols, values }), layout: Some(layout) })
}

/// Pairs ground truth and estimate frame by frame (see the module doc).
fn pair(gt_path: &Path, gt: &Trajectory, gt_format: TrajectoryFormat, est_name: &Path, est: &Trajectory, est_stamped: bool) -> Result<Vec<slamcorr_geom::Pose2>> {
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
        bail_input!("--features {} needs the SLAM's likelihoods: give --run DIR (a slamcorr slam output), not --est", args.features);
    }
    let mut cfg = TrainConfig::paper(args.features);
    cfg.mirror = args.mirror;
    cfg.seed = args.seed;
    cfg.ensemble.members = args.members;
    if let Some(n) = args.n {
        cfg.spec.n = n;
    }
    if let Some(k) = args.k {
        cfg.spec.k = k;
    }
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
    cfg.ensemble.optim.optimizer = match args.optimizer {
        OptArg::Adam => Optimizer::Adam,
        OptArg::Lbfgs => Optimizer::Lbfgs,
    };
    cfg.guard = DriftGuard { lin: filter(args.guard_lin)?, rot: filter(args.guard_rot)? };

    let mut tracks = Vec::new();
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
        if let (Some(l), Some(mine)) = (&layout, &cfg.layout) {
            if l != mine {
                bail_input!("{}: candidate layout differs from the other runs", src.display());
            }
        }
        let reference = pair(gt_path, &gt.trajectory, gt_format, src, &est, stamped)?;
        let track = TrainTrack { name: src.display().to_string(), reference, estimate: est.poses().to_vec(), likelihoods };
        learn::check_track(&track, &cfg.spec, cfg.layout.as_ref().filter(|_| args.features.uses_likelihoods())).map_err(|e| BadInput(e.to_string()))?;
        tracks.push(track);
    }
    let frames: usize = tracks.iter().map(|t| t.estimate.len()).sum();
    let start = Instant::now();
    if args.select {
        let grid = learn::SelectConfig::default();
        let bar = ProgressBar::new(0).with_style(ProgressStyle::with_template("selecting {bar:30} {pos}/{len} folds {elapsed}").expect("template"));
        let (best, scores) = learn::select(&cfg, &grid, &tracks, &mut |done, total| {
            bar.set_length(total as u64);
            bar.set_position(done as u64);
        })
        .map_err(|e| BadInput(e.to_string()))?;
        bar.finish_and_clear();
        for s in &scores {
            eprintln!(
                "  n {:2} k {:2} λ {:2} ξ {}: CV NRMSE lin {:5.1} % rot {:5.1} %",
                s.n, s.k, s.hidden, s.members, 100.0 * s.nrmse_lin, 100.0 * s.nrmse_rot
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
        "trained {} {} model (n {}, k {}, {} members × {} hidden) on {} tracks, {} frames in {:.1} s -> {}",
        model.spec.features,
        match model.predictor.kind() {
            ModelKind::Ensemble => "ensemble",
            ModelKind::Bias => "bias",
            ModelKind::Ridge => "ridge",
        },
        model.spec.n,
        model.spec.k,
        trainer.config().ensemble.members,
        trainer.config().ensemble.hidden,
        tracks.len(),
        model.info.frames,
        start.elapsed().as_secs_f64(),
        args.out.display()
    );
    Ok(())
}
