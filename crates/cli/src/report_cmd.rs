//! `slamcorr report DIR`: regenerates `DIR/report.md` and `DIR/figures/*.png` of a `slamcorr
//! experiment` run from its cached results (`DIR/results.json`, the ground truth under
//! `DIR/tracks`, the SLAM runs under `DIR/slam`, the corrected paths under `DIR/corrected`).
//! The writers here are shared with `slamcorr experiment`.

use std::path::{Path, PathBuf};

use anyhow::{Context, Result};
use slamcorr_geom::units::DEG_PER_RAD;
use slamcorr_geom::Trajectory;
use slamcorr_io::{read_trajectory, write_bytes_atomic, TrajectoryFormat};
use slamcorr_metrics::{self as metrics, Alignment};
use slamcorr_report::{
    frame_error_figure, likelihood_figure, path_figure, render_report, LikelihoodPanel, Module, PathSeries, Results,
};

use crate::bail_input;
use crate::common::BadInput;
use crate::experiment::{reference_of, Layout};

#[derive(clap::Args, Debug)]
pub struct ReportArgs {
    /// The output directory of `slamcorr experiment`.
    pub dir: PathBuf,
}

pub(crate) fn write_results(lay: &Layout, r: &Results) -> Result<()> {
    let text = serde_json::to_string_pretty(r)? + "\n";
    write_bytes_atomic(&lay.root.join("results.json"), text.as_bytes())?;
    Ok(())
}

pub(crate) fn write_markdown(lay: &Layout, r: &Results) -> Result<()> {
    write_bytes_atomic(&lay.root.join("report.md"), render_report(r).as_bytes())?;
    Ok(())
}

fn points(t: &Trajectory) -> Vec<(f64, f64)> {
    t.poses().iter().map(|p| (p.x, p.y)).collect()
}

/// Figures 5/6 and 7 analogues of every evaluated track: ground truth, raw and +dSML paths; the
/// per-frame error histograms raw vs +dSML. Records their names in `r.figures`.
pub(crate) fn write_all(lay: &Layout, r: &mut Results) -> Result<()> {
    let dir = lay.root.join("figures");
    std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
    // Figures of the real-data sections are written by their stage; keep them.
    r.figures.retain(|f| f.starts_with("figures/kitti-"));
    for (name, info) in &r.track_info {
        let gt_path = lay.track_by(&info.split, name).join(slamcorr_io::track::GROUNDTRUTH_TUM);
        let gt = read_trajectory(&gt_path, TrajectoryFormat::Tum, None)?;
        let raw_path = lay.slam(name).join("trajectory.tum");
        let raw = read_trajectory(&raw_path, TrajectoryFormat::Tum, None)?;
        let fixed = read_trajectory(&lay.corrected(name, Module::Dsml), TrajectoryFormat::Tum, None)?;
        let reference = reference_of(&gt_path, &gt, &raw_path, &raw)?;
        let bad = |e: metrics::Error| BadInput(e.to_string());
        let series = vec![
            PathSeries { name: "ground truth".into(), points: points(&reference) },
            PathSeries {
                name: "SLAM".into(),
                points: points(&metrics::aligned(&reference, &raw, Alignment::FirstPose).map_err(bad)?),
            },
            PathSeries {
                name: "SLAM+dSML".into(),
                points: points(&metrics::aligned(&reference, &fixed, Alignment::FirstPose).map_err(bad)?),
            },
        ];
        let png = path_figure(&format!("{name}: paths (x, y in m)"), &series)?;
        let f = format!("figures/{name}-paths.png");
        write_bytes_atomic(&lay.root.join(&f), &png)?;
        r.figures.push(f);
        let e_raw = metrics::frame_errors(&reference, &raw).map_err(bad)?;
        let e_fix = metrics::frame_errors(&reference, &fixed).map_err(bad)?;
        let png = frame_error_figure(
            &format!("{name}: per-frame errors, SLAM vs SLAM+dSML"),
            &[("SLAM", &e_raw), ("SLAM+dSML", &e_fix)],
        )?;
        let f = format!("figures/{name}-errors.png");
        write_bytes_atomic(&lay.root.join(&f), &png)?;
        r.figures.push(f);
        if let Some(png) = likelihood_png(name, &lay.slam(name))? {
            let f = format!("figures/{name}-likelihood.png");
            write_bytes_atomic(&lay.root.join(&f), &png)?;
            r.figures.push(f);
        }
    }
    Ok(())
}

/// Figure 3 analogue: the likelihood over the 13 positions at the best heading, for the most
/// distinctive frame (highest peak probability) and the most ambiguous one (lowest), frame 0
/// (empty map, uniform) excluded. None when the run has no likelihoods or fewer than 2 frames.
fn likelihood_png(name: &str, slam_dir: &Path) -> Result<Option<Vec<u8>>> {
    if !slam_dir.join("likelihoods.npy").is_file() {
        return Ok(None);
    }
    let run = crate::train::load_run(slam_dir, true)?;
    let (Some(l), Some(layout)) = (run.likelihoods, run.layout) else { return Ok(None) };
    let (cols, values) = (l.candidates, l.values);
    let rows = values.len().checked_div(cols).unwrap_or(0);
    let positions = layout.positions.len();
    let headings = layout.headings.len();
    if rows < 2 || positions == 0 || headings == 0 {
        return Ok(None);
    }
    let index = |h: usize, p: usize| match layout.order {
        slamcorr_learn::CandidateOrder::HeadingMajor => h * positions + p,
        slamcorr_learn::CandidateOrder::PositionMajor => p * headings + h,
    };
    let peak = |t: usize| {
        let row = &values[t * cols..(t + 1) * cols];
        let (k, p) = row.iter().enumerate().fold((0, f32::MIN), |a, (k, &p)| if p > a.1 { (k, p) } else { a });
        (k, p)
    };
    let by_peak = |better: fn(f32, f32) -> bool| {
        (1..rows).fold(1, |best, t| if better(peak(t).1, peak(best).1) { t } else { best })
    };
    let distinctive = by_peak(|a, b| a > b);
    let ambiguous = by_peak(|a, b| a < b);
    let panel = |t: usize, what: &str| {
        let (k, p) = peak(t);
        let h = match layout.order {
            slamcorr_learn::CandidateOrder::HeadingMajor => k / positions,
            slamcorr_learn::CandidateOrder::PositionMajor => k % headings,
        };
        let row = &values[t * cols..(t + 1) * cols];
        let cells = layout
            .positions
            .iter()
            .enumerate()
            .map(|(i, d)| {
                (d[0] as f64 * layout.position_step_m, d[1] as f64 * layout.position_step_m, row[index(h, i)] as f64)
            })
            .collect();
        let heading_deg = layout.headings[h] as f64 * layout.heading_step_rad * DEG_PER_RAD;
        LikelihoodPanel {
            title: format!("frame {t} ({what}): peak {p:.3}, heading {heading_deg:+.1}°"),
            cells,
            step_m: layout.position_step_m,
        }
    };
    let panels = [panel(distinctive, "distinctive"), panel(ambiguous, "ambiguous")];
    Ok(Some(likelihood_figure(&format!("{name}: likelihood over the positions at the best heading"), &panels)?))
}

fn read_results(dir: &Path) -> Result<Results> {
    let path = dir.join("results.json");
    if !path.is_file() {
        bail_input!("{}: missing; run slamcorr experiment --out {} first", path.display(), dir.display());
    }
    let text = slamcorr_io::read_text(&path)?;
    serde_json::from_str(&text).map_err(|e| BadInput(format!("{}:{}: {e}", path.display(), e.line())).into())
}

pub fn run(args: &ReportArgs) -> Result<()> {
    let lay = Layout { root: args.dir.clone() };
    let mut results = read_results(&args.dir)?;
    write_all(&lay, &mut results)?;
    write_markdown(&lay, &results)?;
    println!("report regenerated: {} ({} figures)", args.dir.join("report.md").display(), results.figures.len());
    Ok(())
}
