//! `slamcorr eval`: the paper's frame-level error table (DESIGN §3, paper eq. 1–2, Tables II–V)
//! beside the standard trajectory metrics (evo RPE / APE, KITTI segments, Freiburg relations).
//!
//! Association: KITTI inputs (no timestamps of their own) pair by index and must have the same
//! length, unless `--times` stamps them; everything else pairs by nearest timestamp within
//! `--t-max-diff` (evo's rule). A corrected estimate must cover every associated frame of the
//! estimate.

use crate::bail_input;
use crate::common::{load, resolve_format, Loaded};
use anyhow::{Context, Result};
use clap::{Args, ValueEnum};
use serde_json::{json, Value};
use slamcorr_geom::Trajectory;
use slamcorr_io::{read_relations, write_bytes_atomic, TrajectoryFormat};
use slamcorr_metrics as metrics;
use slamcorr_report::{histogram_figure, path_figure, HistogramPanel, HistogramSeries, PathSeries};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

const CM: f64 = 100.0;
const DEG: f64 = 180.0 / std::f64::consts::PI;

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
    /// Write every number as JSON.
    #[arg(long, value_name = "OUT")]
    json: Option<PathBuf>,
    /// Write figures (trajectory overlay, error histograms) as PNG into this directory.
    #[arg(long, value_name = "DIR")]
    plot: Option<PathBuf>,
}

/// Ground truth, estimate and corrected estimate restricted to their associated frames.
struct Associated {
    gt: Trajectory,
    est: Trajectory,
    corrected: Option<Trajectory>,
    method: &'static str,
}

fn associate(args: &EvalArgs, gt: &Loaded, est: &Loaded, corrected: Option<&Loaded>) -> Result<Associated> {
    let by_index = !gt.format.has_stamps() && !est.format.has_stamps() && args.times.is_none();
    let (gt_t, est_t) = (&gt.trajectory, &est.trajectory);
    let (gt_sel, est_sel) = if by_index {
        if gt_t.len() != est_t.len() {
            bail_input!(
                "{}: {} poses, but the ground truth {} has {}; KITTI files pair by index, so they must have the same length (or give --times)",
                est.path.display(),
                est_t.len(),
                gt.path.display(),
                gt_t.len()
            );
        }
        (gt_t.clone(), est_t.clone())
    } else {
        let a = metrics::associate(gt_t, est_t, args.t_max_diff);
        (gt_t.select(&a.reference), est_t.select(&a.estimate))
    };
    if gt_sel.len() < 2 {
        bail_input!(
            "{}: only {} poses pair with the ground truth {} within {} s; nothing to evaluate",
            est.path.display(),
            gt_sel.len(),
            gt.path.display(),
            args.t_max_diff
        );
    }
    let corrected_sel = match corrected {
        None => None,
        Some(c) => Some(match_corrected(args, &est_sel, est, c, by_index)?),
    };
    Ok(Associated {
        gt: gt_sel,
        est: est_sel,
        corrected: corrected_sel,
        method: if by_index { "index" } else { "timestamp" },
    })
}

/// The corrected estimate at the associated frames of the raw one.
fn match_corrected(
    args: &EvalArgs,
    est_sel: &Trajectory,
    est: &Loaded,
    corrected: &Loaded,
    by_index: bool,
) -> Result<Trajectory> {
    let c = &corrected.trajectory;
    if by_index || !corrected.format.has_stamps() {
        if c.len() != est.trajectory.len() {
            bail_input!(
                "{}: {} poses, but the estimate {} has {}; a corrected estimate has one pose per estimated pose",
                corrected.path.display(),
                c.len(),
                est.path.display(),
                est.trajectory.len()
            );
        }
        if by_index {
            return Ok(c.clone());
        }
    }
    let a = metrics::associate(est_sel, c, args.t_max_diff);
    if a.reference.len() != est_sel.len() {
        bail_input!(
            "{}: only {} of the {} associated estimate frames have a corrected pose within {} s",
            corrected.path.display(),
            a.reference.len(),
            est_sel.len(),
            args.t_max_diff
        );
    }
    Ok(c.select(&a.estimate))
}

/// Every number for one estimate (raw or corrected) against the ground truth.
struct Scores {
    table: metrics::ErrorTable,
    errors: metrics::FrameErrors,
    rpe: metrics::RpeResult,
    ape: metrics::ApeResult,
    kitti: Option<metrics::KittiResult>,
}

fn score(args: &EvalArgs, gt: &Trajectory, est: &Trajectory) -> Result<Scores> {
    let errors = metrics::frame_errors(gt, est).context("frame errors")?;
    let table = metrics::error_table(&errors);
    let params = metrics::RpeParams {
        delta: args.delta,
        unit: match args.delta_unit {
            DeltaUnit::F => metrics::DeltaUnit::Frames,
            DeltaUnit::M => metrics::DeltaUnit::Meters,
        },
        all_pairs: args.all_pairs,
        rel_delta_tol: args.delta_tol,
        pairs_from_reference: args.pairs_from_reference,
    };
    let rpe = metrics::rpe(gt, est, &params).map_err(|e| crate::common::BadInput(format!("RPE: {e}")))?;
    let alignment = match args.align {
        Align::None => metrics::Alignment::None,
        Align::Se2 => metrics::Alignment::Se2,
    };
    let ape = metrics::ape(gt, est, alignment).context("APE")?;
    let kitti = metrics::kitti_segments(gt, est).context("KITTI segments")?;
    Ok(Scores { table, errors, rpe, ape, kitti })
}

fn stats_json(s: &metrics::Stats, scale: f64) -> Value {
    json!({
        "n": s.n, "rmse": s.rmse * scale, "mean": s.mean * scale, "median": s.median * scale,
        "std": s.std * scale, "min": s.min * scale, "max": s.max * scale, "sse": s.sse * scale * scale,
    })
}

fn scores_json(s: &Scores, args: &EvalArgs) -> Value {
    let t = &s.table;
    json!({
        "frames": t.frames,
        "lin": { "mae_cm": t.lin_m.mae * CM, "rmse_cm": t.lin_m.rmse * CM, "msd_cm": t.lin_m.msd * CM },
        "rot": { "mae_deg": t.rot_rad.mae * DEG, "rmse_deg": t.rot_rad.rmse * DEG, "msd_deg": t.rot_rad.msd * DEG },
        "lateral": { "mae_cm": t.lateral_m.mae * CM, "rmse_cm": t.lateral_m.rmse * CM, "msd_cm": t.lateral_m.msd * CM },
        "rpe": {
            "delta": args.delta,
            "delta_unit": match args.delta_unit { DeltaUnit::F => "frames", DeltaUnit::M => "m" },
            "all_pairs": args.all_pairs,
            "pairs": s.rpe.pairs.len(),
            "trans_m": stats_json(&s.rpe.trans, 1.0),
            "rot_deg": stats_json(&s.rpe.rot, DEG),
        },
        "ape": {
            "align": match args.align { Align::None => "none", Align::Se2 => "se2" },
            "trans_m": stats_json(&s.ape.trans, 1.0),
            "rot_deg": stats_json(&s.ape.rot, DEG),
        },
        "kitti": s.kitti.as_ref().map(|k| json!({
            "segments": k.segments, "t_err_pct": k.t_err_pct, "r_err_deg_per_100m": k.r_err_deg_per_100m,
        })),
    })
}

fn relations_json(r: &metrics::RelationsResult) -> Value {
    let ms = |m: &metrics::MeanStd, scale: f64| json!({ "mean": m.mean * scale, "std": m.std * scale });
    json!({
        "count": r.count,
        "unmatched": r.unmatched,
        "trans_abs_m": ms(&r.trans_abs_m, 1.0),
        "trans_sq_m2": ms(&r.trans_sq_m2, 1.0),
        "rot_abs_deg": ms(&r.rot_abs_rad, DEG),
        "rot_sq_deg2": ms(&r.rot_sq_rad2, DEG * DEG),
    })
}

/// The paper's table layout: one block per component, rows SLAM and corrected.
fn render_table(raw: &Scores, corrected: Option<&Scores>) -> String {
    let mut out = String::new();
    let blocks: [(&str, fn(&metrics::ErrorTable) -> &metrics::ComponentStats, f64); 2] =
        [("lin (cm)", |t| &t.lin_m, CM), ("rot (deg)", |t| &t.rot_rad, DEG)];
    for (name, pick, scale) in blocks {
        let _ = writeln!(
            out,
            "{name:<11} {:>10} {:>10} {:>10} {:>9} {:>9} {:>10}",
            "MAE", "RMSE", "MSD", "NMAE", "NRMSE", "dMSD"
        );
        let r = pick(&raw.table);
        let _ =
            writeln!(out, "{:<11} {:>10.5} {:>10.5} {:>10.5}", "SLAM", r.mae * scale, r.rmse * scale, r.msd * scale);
        if let Some(c) = corrected {
            let cs = pick(&c.table);
            let rel = metrics::compare(r, cs);
            let _ = writeln!(
                out,
                "{:<11} {:>10.5} {:>10.5} {:>10.5} {:>8.2}% {:>8.2}% {:>+10.5}",
                "corrected",
                cs.mae * scale,
                cs.rmse * scale,
                cs.msd * scale,
                rel.nmae_pct,
                rel.nrmse_pct,
                rel.dmsd * scale
            );
        }
    }
    out
}

fn render_trajectory_block(args: &EvalArgs, raw: &Scores, corrected: Option<&Scores>) -> String {
    let delta_unit = match args.delta_unit {
        DeltaUnit::F => "frames",
        DeltaUnit::M => "m",
    };
    let align = match args.align {
        Align::None => "none",
        Align::Se2 => "se2",
    };
    let rows: [(String, fn(&Scores) -> Option<f64>); 6] = [
        (format!("RPE trans RMSE (m), delta {} {delta_unit}", args.delta), |s| Some(s.rpe.trans.rmse)),
        ("RPE rot RMSE (deg)".into(), |s| Some(s.rpe.rot.rmse * DEG)),
        (format!("APE trans RMSE (m), align {align}"), |s| Some(s.ape.trans.rmse)),
        ("APE trans max (m)".into(), |s| Some(s.ape.trans.max)),
        ("KITTI t_err (%)".into(), |s| s.kitti.as_ref().map(|k| k.t_err_pct)),
        ("KITTI r_err (deg/100 m)".into(), |s| s.kitti.as_ref().map(|k| k.r_err_deg_per_100m)),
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

fn path_points(t: &Trajectory) -> Vec<(f64, f64)> {
    t.poses().iter().map(|p| (p.x, p.y)).collect()
}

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
        let panel = |name: &str, unit: &str, pick: fn(&metrics::FrameErrors) -> Vec<f64>, scale: f64| HistogramPanel {
            title: name.to_string(),
            x_label: unit.to_string(),
            series: errors
                .iter()
                .map(|(n, e)| HistogramSeries {
                    name: n.to_string(),
                    values: pick(e).iter().map(|v| v * scale).collect(),
                })
                .collect(),
        };
        let panels = [
            panel(
                "along-track error ε_d",
                "ε_d (cm); the 1 % tails are folded into the end bins",
                metrics::FrameErrors::lin_m,
                CM,
            ),
            panel(
                "heading error ε_θ",
                "ε_θ (deg); the 1 % tails are folded into the end bins",
                metrics::FrameErrors::rot_rad,
                DEG,
            ),
        ];
        let png = histogram_figure(&format!("{title}: per-frame errors"), &panels)?;
        write_bytes_atomic(&dir.join("errors.png"), &png)?;
    }
    Ok(())
}

pub fn run(args: &EvalArgs) -> Result<()> {
    if !(args.t_max_diff >= 0.0 && args.t_max_diff.is_finite()) {
        bail_input!("--t-max-diff must be a non-negative number of seconds, got {}", args.t_max_diff);
    }
    if !(args.delta > 0.0 && args.delta.is_finite()) || (args.delta_unit == DeltaUnit::F && args.delta.fract() != 0.0) {
        bail_input!("--delta must be positive (a whole number of frames with --delta-unit f), got {}", args.delta);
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
    let mut report = serde_json::Map::new();

    let mut scored = None;
    if let Some(gt) = &gt {
        let assoc = associate(args, gt, &est, corrected.as_ref())?;
        println!(
            "frames: {} ({} of {} estimated poses associated with {} ground-truth poses by {})",
            assoc.gt.len() - 1,
            assoc.est.len(),
            est.trajectory.len(),
            gt.trajectory.len(),
            assoc.method
        );
        let raw = score(args, &assoc.gt, &assoc.est)?;
        let corr = match &assoc.corrected {
            Some(c) => Some(score(args, &assoc.gt, c)?),
            None => None,
        };
        print!("{}", render_table(&raw, corr.as_ref()));
        println!();
        print!("{}", render_trajectory_block(args, &raw, corr.as_ref()));
        if let Value::Object(m) = scores_json(&raw, args) {
            report.extend(m);
        }
        report.insert(
            "association".into(),
            json!({ "method": assoc.method, "t_max_diff_s": args.t_max_diff, "poses": assoc.gt.len(),
                    "gt_poses": gt.trajectory.len(), "est_poses": est.trajectory.len() }),
        );
        if let Some(c) = &corr {
            let mut cj = scores_json(c, args);
            let lin = metrics::compare(&raw.table.lin_m, &c.table.lin_m);
            let rot = metrics::compare(&raw.table.rot_rad, &c.table.rot_rad);
            cj["lin"]["nmae_pct"] = json!(lin.nmae_pct);
            cj["lin"]["nrmse_pct"] = json!(lin.nrmse_pct);
            cj["lin"]["dmsd_cm"] = json!(lin.dmsd * CM);
            cj["rot"]["nmae_pct"] = json!(rot.nmae_pct);
            cj["rot"]["nrmse_pct"] = json!(rot.nrmse_pct);
            cj["rot"]["dmsd_deg"] = json!(rot.dmsd * DEG);
            report.insert("corrected".into(), cj);
        }
        scored = Some((assoc, raw, corr));
    }

    if let Some(rel_path) = &args.relations {
        let relations = read_relations(rel_path)?;
        let mut rel_json = serde_json::Map::new();
        let targets = [Some(("SLAM", &est)), corrected.as_ref().map(|c| ("corrected", c))];
        for (name, traj) in targets.into_iter().flatten() {
            let r = metrics::relations_error(&traj.trajectory, &relations, args.t_max_diff)
                .with_context(|| format!("relations {} on {}", rel_path.display(), traj.path.display()))?;
            println!(
                "relations ({name}): {} of {} matched ({} unmatched); trans |e| {:.4} ± {:.4} m, rot |e| {:.4} ± {:.4} deg",
                r.count,
                relations.len(),
                r.unmatched,
                r.trans_abs_m.mean,
                r.trans_abs_m.std,
                r.rot_abs_rad.mean * DEG,
                r.rot_abs_rad.std * DEG
            );
            if name == "SLAM" {
                rel_json = relations_json(&r).as_object().cloned().unwrap_or_default();
            } else {
                rel_json.insert("corrected".into(), relations_json(&r));
            }
        }
        report.insert("relations".into(), Value::Object(rel_json));
    }

    if let Some(dir) = &args.plot {
        match &scored {
            Some((assoc, raw, corr)) => {
                let mut paths = vec![("ground truth", &assoc.gt), ("SLAM", &assoc.est)];
                let mut errs = vec![("SLAM", &raw.errors)];
                if let (Some(c), Some(cs)) = (&assoc.corrected, corr) {
                    paths.push(("corrected", c));
                    errs.push(("corrected", &cs.errors));
                }
                write_plots(dir, &title, &paths, &errs)?;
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
        let text = serde_json::to_string_pretty(&Value::Object(report))? + "\n";
        write_bytes_atomic(out, text.as_bytes())?;
        println!("numbers written to {}", out.display());
    }
    Ok(())
}
