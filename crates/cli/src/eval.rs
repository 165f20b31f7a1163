//! `slamcorr eval`: the paper's frame-level error table (docs/design.md §3, paper eq. 1–2, Tables II–V)
//! beside the standard trajectory metrics (evo RPE / APE, KITTI segments, Freiburg relations),
//! all from [`slamcorr_pipeline::evaluation`] (the association and the `--json` report), and with
//! `--spread` the calibration of the correction's ensemble spread; this reads the files, prints
//! the tables and draws the figures.

use crate::bail_input;
use crate::input::{load, resolve_format, Loaded};
use anyhow::{Context as _, Result};
use clap::{Args, ValueEnum};
use slamcorr_geom::units::{CM_PER_M, DEG_PER_RAD};
use slamcorr_geom::Trajectory;
use slamcorr_io::{read_relations, read_spread, write_bytes_atomic, TrajectoryFormat};
use slamcorr_metrics::{self as metrics, Evaluation};
use slamcorr_pipeline::evaluation::{self, AssociationReport, EvalReport, Input, RelationsReport};
use slamcorr_report::{block_values, frame_error_figure, path_figure, spread_figure, PathSeries};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum Align {
    /// No alignment (evo's default).
    None,
    /// Least-squares rotation + translation of the estimate onto the ground truth (Umeyama).
    Se2,
}

#[derive(Clone, Copy, PartialEq, Eq, ValueEnum)]
enum DeltaUnit {
    /// Frames.
    F,
    /// Metres of ground-truth path.
    M,
}

#[derive(Args)]
pub struct EvalArgs {
    /// Ground-truth trajectory (may be left out when --relations is given).
    #[arg(long, value_name = "FILE", required_unless_present = "relations")]
    gt: Option<PathBuf>,
    /// Estimated trajectory (the raw SLAM output).
    #[arg(long, value_name = "FILE")]
    est: PathBuf,
    /// Corrected estimate, scored against the raw one (NMAE, NRMSE, dMSD).
    #[arg(long, value_name = "FILE")]
    corrected: Option<PathBuf>,
    /// Format of every input (default: from each file's extension: .tum, .csv, .txt = kitti).
    #[arg(long, value_name = "F")]
    format: Option<TrajectoryFormat>,
    /// Format of the ground truth, overriding --format.
    #[arg(long, value_name = "F")]
    gt_format: Option<TrajectoryFormat>,
    /// Format of the estimate and the corrected estimate, overriding --format.
    #[arg(long, value_name = "F")]
    est_format: Option<TrajectoryFormat>,
    /// Timestamps for the KITTI inputs, one a line (then KITTI inputs pair by timestamp).
    #[arg(long, value_name = "FILE")]
    times: Option<PathBuf>,
    /// Largest timestamp difference for a pair, seconds.
    #[arg(long, value_name = "S", default_value_t = 0.01)]
    t_max_diff: f64,
    /// Alignment before APE.
    #[arg(long, value_enum, default_value_t = Align::None)]
    align: Align,
    /// RPE delta.
    #[arg(long, value_name = "N", default_value_t = 1.0)]
    delta: f64,
    /// RPE delta unit: f (frames) or m (metres).
    #[arg(long, value_enum, default_value_t = DeltaUnit::F)]
    delta_unit: DeltaUnit,
    /// RPE over all pairs at distance delta instead of consecutive ones.
    #[arg(long)]
    all_pairs: bool,
    /// RPE in metres with --all-pairs: relative tolerance on the pair distance (evo --delta_tol).
    #[arg(long, value_name = "R", default_value_t = 0.1)]
    delta_tol: f64,
    /// RPE in metres: measure path lengths on the ground truth instead of the estimate (evo
    /// --pairs_from_reference).
    #[arg(long)]
    pairs_from_reference: bool,
    /// Freiburg ground-truth relations, scored on the estimate (and the corrected one).
    #[arg(long, value_name = "FILE")]
    relations: Option<PathBuf>,
    /// Relations: an endpoint with no pose within --t-max-diff takes the pose interpolated
    /// between the two around it when they are at most S seconds apart (a SLAM run on every
    /// Nth scan). 0: nearest pose only, the benchmark's rule.
    #[arg(long, value_name = "S", default_value_t = 0.0)]
    relations_max_gap: f64,
    /// Spread file of `slamcorr correct --spread` for --corrected: how well the ensemble's spread
    /// ranks the corrected frames' errors (Spearman's rank correlation, quantile bins).
    #[arg(long, value_name = "FILE", requires_all = ["corrected", "gt"])]
    spread: Option<PathBuf>,
    /// Write every number as JSON.
    #[arg(long, value_name = "OUT")]
    json: Option<PathBuf>,
    /// Write figures (trajectory overlay, error histograms, with --spread its calibration) as PNG
    /// into this directory.
    #[arg(long, value_name = "DIR")]
    plot: Option<PathBuf>,
}

/// The file as the evaluation sees it; `--times` stamps the KITTI inputs, every other format
/// has stamps of its own.
fn input<'a>(l: &'a Loaded, args: &EvalArgs) -> Input<'a> {
    Input { trajectory: &l.trajectory, path: &l.path, stamped: l.format.has_stamps() || args.times.is_some() }
}

fn eval_params(args: &EvalArgs) -> metrics::EvalParams {
    metrics::EvalParams {
        rpe: metrics::RpeParams {
            delta: args.delta,
            unit: match args.delta_unit {
                DeltaUnit::F => metrics::DeltaUnit::Frames,
                DeltaUnit::M => metrics::DeltaUnit::Meters,
            },
            all_pairs: args.all_pairs,
            rel_delta_tol: args.delta_tol,
            pairs_from_reference: args.pairs_from_reference,
        },
        alignment: match args.align {
            Align::None => metrics::Alignment::None,
            Align::Se2 => metrics::Alignment::Se2,
        },
    }
}

/// The paper's table layout: one block per component, rows SLAM and corrected.
fn render_table(raw: &Evaluation, corrected: Option<&Evaluation>) -> String {
    let mut out = String::new();
    for (name, lin) in [("lin (cm)", true), ("rot (deg)", false)] {
        let _ = writeln!(
            out,
            "{name:<11} {:>10} {:>10} {:>10} {:>9} {:>9} {:>10}",
            "MAE", "RMSE", "MSD", "NMAE", "NRMSE", "dMSD"
        );
        let (r, _) = block_values(raw, lin);
        let _ = writeln!(out, "{:<11} {:>10.5} {:>10.5} {:>10.5}", "SLAM", r[0], r[1], r[2]);
        if let Some(c) = corrected {
            let (c, rel) = block_values(c, lin);
            let [nmae, nrmse, dmsd] = rel.map(|v| v.unwrap_or(f64::NAN));
            let _ = writeln!(
                out,
                "{:<11} {:>10.5} {:>10.5} {:>10.5} {:>8.2}% {:>8.2}% {:>+10.5}",
                "corrected", c[0], c[1], c[2], nmae, nrmse, dmsd
            );
        }
    }
    out
}

/// A row of the trajectory block: its label and its number of one evaluation.
type TrajectoryRow = (String, fn(&Evaluation) -> Option<f64>);

fn render_trajectory_block(args: &EvalArgs, raw: &Evaluation, corrected: Option<&Evaluation>) -> String {
    let delta_unit = raw.rpe.params.unit.name();
    let align = match args.align {
        Align::None => "none",
        Align::Se2 => "se2",
    };
    let rows: [TrajectoryRow; 6] = [
        (format!("RPE trans RMSE (m), delta {} {delta_unit}", args.delta), |e| Some(e.rpe.trans_m.rmse)),
        ("RPE rot RMSE (deg)".into(), |e| Some(e.rpe.rot_rad.rmse * DEG_PER_RAD)),
        (format!("APE trans RMSE (m), align {align}"), |e| Some(e.ape.trans_m.rmse)),
        ("APE trans max (m)".into(), |e| Some(e.ape.trans_m.max)),
        ("KITTI t_err (%)".into(), |e| e.kitti.as_ref().map(|k| k.t_err_pct)),
        ("KITTI r_err (deg/100 m)".into(), |e| e.kitti.as_ref().map(|k| k.r_err_deg_per_100m)),
    ];
    let mut out = String::new();
    let _ =
        writeln!(out, "{:<40} {:>12} {:>12}", "trajectory", "SLAM", if corrected.is_some() { "corrected" } else { "" });
    let cell = |v: Option<f64>| v.map_or_else(|| "n/a".to_string(), |v| format!("{v:.6}"));
    for (name, get) in rows {
        let c = corrected.map(|c| cell(get(c))).unwrap_or_default();
        let _ = writeln!(out, "{name:<40} {:>12} {c:>12}", cell(get(raw)));
    }
    if raw.kitti.is_none() {
        let _ = writeln!(out, "(KITTI segments need at least 100 m of ground-truth path)");
    }
    out
}

/// Spearman's correlation per component and the quantile bins (lin in cm, rot in degrees); a
/// correlation of at most 0.1 is said to predict nothing.
fn render_spread(c: &metrics::SpreadCalibration, path: &Path) -> String {
    let rho = |r: Option<f64>| r.map_or_else(|| "n/a (constant spread)".to_string(), |r| format!("{r:+.3}"));
    let mut out = String::new();
    let _ = writeln!(
        out,
        "spread of the correction ({} frames of {}): Spearman lin {}, rot {}",
        c.frames,
        path.display(),
        rho(c.lin_m.spearman),
        rho(c.rot_rad.spearman)
    );
    for (name, cal) in [("lin", &c.lin_m), ("rot", &c.rot_rad)] {
        if cal.spearman.is_none_or(|r| r <= 0.1) {
            let _ = writeln!(out, "  the {name} spread does not predict the {name} error (Spearman ≤ 0.1)");
        }
    }
    let _ = writeln!(
        out,
        "{:<4} {:>16} {:>13} {:>17} {:>14} {:>7}",
        "bin", "lin spread (cm)", "lin |e| (cm)", "rot spread (deg)", "rot |e| (deg)", "frames"
    );
    for (i, (l, r)) in c.lin_m.bins.iter().zip(&c.rot_rad.bins).enumerate() {
        let _ = writeln!(
            out,
            "{:<4} {:>16.4} {:>13.4} {:>17.5} {:>14.5} {:>7}",
            i + 1,
            l.mean_spread * CM_PER_M,
            l.mean_abs_error * CM_PER_M,
            r.mean_spread * DEG_PER_RAD,
            r.mean_abs_error * DEG_PER_RAD,
            l.count
        );
    }
    out
}

fn path_points(t: &Trajectory) -> Vec<(f64, f64)> {
    t.poses().iter().map(|p| (p.x, p.y)).collect()
}

/// `trajectory.png` (every path) and, when there are frame errors, `errors.png` (their
/// histograms, one series per estimate).
fn write_plots(
    dir: &Path,
    title: &str,
    paths: &[(&str, &Trajectory)],
    errors: &[(&str, &metrics::FrameErrors)],
) -> Result<()> {
    let series: Vec<PathSeries> =
        paths.iter().map(|(n, t)| PathSeries { name: n.to_string(), points: path_points(t) }).collect();
    let png = path_figure(&format!("{title}: trajectories"), &series)?;
    write_bytes_atomic(&dir.join("trajectory.png"), &png)?;
    if !errors.is_empty() {
        let png = frame_error_figure(&format!("{title}: per-frame errors"), errors)?;
        write_bytes_atomic(&dir.join("errors.png"), &png)?;
    }
    Ok(())
}

pub fn run(args: &EvalArgs) -> Result<()> {
    crate::input::refuse_overwrite(
        &[args.json.as_deref(), args.plot.as_deref()],
        &[
            args.gt.as_deref(),
            Some(&args.est),
            args.corrected.as_deref(),
            args.times.as_deref(),
            args.relations.as_deref(),
            args.spread.as_deref(),
        ],
    )?;
    let params = eval_params(args);
    let flag = |field: &str| format!("--{}", field.replace('_', "-"));
    if let Err(msg) = evaluation::check_params(&params, args.t_max_diff, args.relations_max_gap, flag) {
        bail_input!("{msg}");
    }
    let est_format = resolve_format(&args.est, args.est_format, args.format, "--est-format or --format")?;
    let est = load(&args.est, est_format, args.times.as_deref())?;
    let corrected = match &args.corrected {
        Some(p) => Some(load(
            p,
            resolve_format(p, args.est_format, args.format, "--est-format or --format")?,
            args.times.as_deref(),
        )?),
        None => None,
    };
    let gt = match &args.gt {
        Some(p) => Some(load(
            p,
            resolve_format(p, args.gt_format, args.format, "--gt-format or --format")?,
            args.times.as_deref(),
        )?),
        None => None,
    };
    let title = args.est.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();

    let mut scored = None;
    let mut association = None;
    if let Some(gt) = &gt {
        let assoc = evaluation::associate(
            input(gt, args),
            input(&est, args),
            corrected.as_ref().map(|c| input(c, args)),
            args.t_max_diff,
        )?;
        println!(
            "frames: {} ({} of {} estimated poses associated with {} ground-truth poses by {})",
            assoc.gt.len() - 1,
            assoc.est.len(),
            est.trajectory.len(),
            gt.trajectory.len(),
            assoc.method
        );
        let (raw, corr) = evaluation::evaluate(&assoc, &params).with_context(|| {
            let corrected =
                args.corrected.as_ref().map(|c| format!(" (corrected {})", c.display())).unwrap_or_default();
            format!("{} against the ground truth {}{corrected}", args.est.display(), gt.path.display())
        })?;
        print!("{}", render_table(&raw, corr.as_ref()));
        println!();
        print!("{}", render_trajectory_block(args, &raw, corr.as_ref()));
        association = Some(AssociationReport {
            method: assoc.method,
            t_max_diff_s: args.t_max_diff,
            poses: assoc.gt.len(),
            gt_poses: gt.trajectory.len(),
            est_poses: est.trajectory.len(),
        });
        scored = Some((assoc, raw, corr));
    }

    let mut spread_out = None;
    if let (Some(path), Some((assoc, _, _)), Some(c)) = (&args.spread, &scored, &corrected) {
        let calibration =
            evaluation::spread_calibration(input(c, args), assoc, &read_spread(path)?, path, args.t_max_diff)?;
        println!();
        print!("{}", render_spread(&calibration, path));
        spread_out = Some(calibration);
    }

    let mut relations_out = None;
    if let Some(rel_path) = &args.relations {
        let relations = read_relations(rel_path)?;
        let mut results = Vec::new();
        let targets = [Some(("SLAM", &est)), corrected.as_ref().map(|c| ("corrected", c))];
        for (name, traj) in targets.into_iter().flatten() {
            let r = evaluation::relations(
                input(traj, args),
                &relations,
                rel_path,
                args.t_max_diff,
                args.relations_max_gap,
            )?;
            println!(
                "relations ({name}): {} of {} matched ({} unmatched, {} interpolated); trans |e| {:.4} ± {:.4} m, rot |e| {:.4} ± {:.4} deg",
                r.count,
                relations.len(),
                r.unmatched,
                r.interpolated,
                r.trans_abs_m.mean,
                r.trans_abs_m.std,
                r.rot_abs_rad.mean * DEG_PER_RAD,
                r.rot_abs_rad.std * DEG_PER_RAD
            );
            results.push(r);
        }
        relations_out = Some(RelationsReport::new(&results[0], results.get(1)));
    }

    if let Some(dir) = &args.plot {
        match &scored {
            Some((assoc, _, _)) => {
                let mut paths = vec![("ground truth", &assoc.gt), ("SLAM", &assoc.est)];
                let raw_errors = metrics::frame_errors(&assoc.gt, &assoc.est)?;
                let corrected_errors = match &assoc.corrected {
                    Some(c) => {
                        paths.push(("corrected", c));
                        Some(metrics::frame_errors(&assoc.gt, c)?)
                    }
                    None => None,
                };
                let mut errors = vec![("SLAM", &raw_errors)];
                errors.extend(corrected_errors.as_ref().map(|e| ("corrected", e)));
                write_plots(dir, &title, &paths, &errors)?;
                if let Some(c) = &spread_out {
                    let png = spread_figure(&format!("{title}: spread of the correction"), &[(title.as_str(), c)])?;
                    write_bytes_atomic(&dir.join("spread.png"), &png)?;
                }
            }
            None => {
                let mut paths = vec![("SLAM", &est.trajectory)];
                if let Some(c) = &corrected {
                    paths.push(("corrected", &c.trajectory));
                }
                write_plots(dir, &title, &paths, &[])?;
            }
        }
        println!("figures written to {}", dir.display());
    }

    if let Some(out) = &args.json {
        let report = EvalReport {
            raw: scored.as_ref().map(|s| &s.1),
            association,
            corrected: scored.as_ref().and_then(|s| s.2.as_ref()),
            relations: relations_out,
            spread: spread_out.as_ref(),
        };
        report.write(out)?;
        println!("numbers written to {}", out.display());
    }
    Ok(())
}
