//! Stage 6: the figures (Figures 3, 5/6 and 7 analogues of every evaluated track, the
//! calibration of the +dSML spread), `results.json`
//! and `report.md` of an experiment directory, from its results and cached outputs; also what
//! `slamcorr report DIR` redoes from `results.json` alone.
//!
//! The experiment directory is rewritten in place (it holds the stage cache), so it is made
//! recognisably incomplete instead: its `manifest.toml` is removed before anything of a run is
//! written ([`begin_products`]) and written again last ([`close_products`]), listing
//! `results.json` and the corrected paths; [`read_results`] refuses a directory without it or
//! whose files do not match it.

use std::path::Path;

use slamcorr_geom::units::DEG_PER_RAD;
use slamcorr_geom::Trajectory;
use slamcorr_io::{read_slam_run, read_trajectory, write_bytes_atomic, TrajectoryFormat};
use slamcorr_metrics as metrics;
use slamcorr_metrics::Alignment;
use slamcorr_report::{
    frame_error_figure, heading_figure, likelihood_figure, path_figure, render_report, spread_figure, LikelihoodPanel,
    Module, PathSeries, Results, SpreadByTrack,
};

use super::paths::Paths;
use crate::pairs::reference_poses;
use crate::{bad_input, Error, Result};

pub fn write_results(paths: &Paths, r: &Results) -> Result<()> {
    crate::json::write_pretty(&paths.results(), r)
}

pub fn write_markdown(paths: &Paths, r: &Results) -> Result<()> {
    write_bytes_atomic(&paths.report(), render_report(r).as_bytes())?;
    Ok(())
}

/// Marks the experiment directory as being rewritten (its manifest goes).
pub fn begin_products(paths: &Paths) -> Result<()> {
    super::cache::remove_if_present(&paths.root.join(slamcorr_io::MANIFEST))
}

/// Writes the manifest (after every product of the run: the directory is complete), listing
/// what `slamcorr report` reads: `results.json` and the corrected paths (`report.md` and the
/// figures are what it rewrites from them).
pub fn close_products(paths: &Paths, r: &Results) -> Result<()> {
    let mut files = vec!["results.json".to_string()];
    for (name, rows) in &r.tracks {
        files.extend(rows.keys().filter(|&&m| m != Module::Slam).map(|m| format!("corrected/{name}/{}.tum", m.key())));
    }
    Ok(slamcorr_io::write_manifest(&paths.root, &files)?)
}

/// `slamcorr report`: the figures and `report.md` of a complete experiment directory redone from
/// its `results.json`, the directory marked incomplete meanwhile.
pub fn rewrite_report(dir: &Path) -> Result<Results> {
    let paths = Paths::new(dir);
    let mut results = read_results(dir)?;
    begin_products(&paths)?;
    write_figures(&paths, &mut results)?;
    write_markdown(&paths, &results)?;
    close_products(&paths, &results)?;
    Ok(results)
}

/// The results of an experiment directory, which must be complete (match its manifest).
pub fn read_results(dir: &Path) -> Result<Results> {
    let path = Paths::new(dir).results();
    if !path.is_file() {
        bad_input!(
            "{}: missing: {} is absent or incomplete (no finished experiment); run slamcorr experiment --out {}",
            path.display(),
            dir.display(),
            dir.display()
        );
    }
    if !slamcorr_io::check_manifest(dir)? {
        bad_input!(
            "{}: incomplete: no {} (the experiment writing it was interrupted); rerun slamcorr experiment --out {}",
            dir.display(),
            slamcorr_io::MANIFEST,
            dir.display()
        );
    }
    let text = slamcorr_io::read_text(&path)?;
    let r: Results =
        serde_json::from_str(&text).map_err(|e| Error::BadInput(format!("{}:{}: {e}", path.display(), e.line())))?;
    // The track names and splits become paths (`tracks/<split>/<name>`, `figures/<name>-*.png`):
    // each must be one plain file name, or a crafted file would read and write outside `dir`.
    for (name, info) in &r.track_info {
        slamcorr_io::file_name(&path, "track_info key", name)?;
        slamcorr_io::file_name(&path, &format!("track_info.{name}.split"), &info.split)?;
    }
    Ok(r)
}

fn points(t: &Trajectory) -> Vec<(f64, f64)> {
    t.poses().iter().map(|p| (p.x, p.y)).collect()
}

/// Figures 5/6 and 7 analogues of every evaluated track: ground truth, raw and +dSML paths; the
/// per-frame error histograms raw vs +dSML; Figure 3 where the run has likelihoods. Records their
/// names in `r.figures`.
pub fn write_figures(paths: &Paths, r: &mut Results) -> Result<()> {
    // Figures of the real-data sections are written by their stage; keep them.
    r.figures.retain(|f| f.starts_with("figures/kitti-") || f.starts_with("figures/real-"));
    for (name, info) in &r.track_info {
        let gt_path = paths.track_by(&info.split, name).join(slamcorr_io::track::GROUNDTRUTH_TUM);
        let gt = read_trajectory(&gt_path, TrajectoryFormat::Tum, None)?;
        let raw_path = paths.slam(name).join(slamcorr_io::slam_run::TRAJECTORY);
        let raw = read_trajectory(&raw_path, TrajectoryFormat::Tum, None)?;
        let fixed = read_trajectory(&paths.corrected(name, Module::Dsml), TrajectoryFormat::Tum, None)?;
        let poses = reference_poses(&gt_path, &gt, true, &raw_path, &raw, true)?;
        let reference = Trajectory::new(raw.stamps().to_vec(), poses);
        let series = vec![
            PathSeries { name: "ground truth".into(), points: points(&reference) },
            PathSeries {
                name: "SLAM".into(),
                points: points(&metrics::aligned(&reference, &raw, Alignment::FirstPose)?),
            },
            PathSeries {
                name: "SLAM+dSML".into(),
                points: points(&metrics::aligned(&reference, &fixed, Alignment::FirstPose)?),
            },
        ];
        let png = path_figure(&format!("{name}: paths (x, y in m)"), &series)?;
        let f = format!("figures/{name}-paths.png");
        write_bytes_atomic(&paths.root.join(&f), &png)?;
        r.figures.push(f);
        let e_raw = metrics::frame_errors(&reference, &raw)?;
        let e_fix = metrics::frame_errors(&reference, &fixed)?;
        let png = frame_error_figure(
            &format!("{name}: per-frame errors, SLAM vs SLAM+dSML"),
            &[("SLAM", &e_raw), ("SLAM+dSML", &e_fix)],
        )?;
        let f = format!("figures/{name}-errors.png");
        write_bytes_atomic(&paths.root.join(&f), &png)?;
        r.figures.push(f);
        // The +dSML errors are those above; the other modules' paths are read for this figure.
        let mut errors = Vec::new();
        for m in [Module::Ds, Module::Ml] {
            if r.tracks.get(name).is_some_and(|rows| rows.contains_key(&m)) {
                let c = read_trajectory(&paths.corrected(name, m), TrajectoryFormat::Tum, None)?;
                errors.push((format!("SLAM{}", m.label()), metrics::frame_errors(&reference, &c)?));
            }
        }
        let mut corrected: Vec<(&str, &metrics::FrameErrors)> = errors.iter().map(|(n, e)| (n.as_str(), e)).collect();
        corrected.push(("SLAM+dSML", &e_fix));
        r.figures.push(write_heading_figure(&paths.root, name, &e_raw, &corrected)?);
        if let Some(png) = likelihood_png(name, &paths.slam(name))? {
            let f = format!("figures/{name}-likelihood.png");
            write_bytes_atomic(&paths.root.join(&f), &png)?;
            r.figures.push(f);
        }
    }
    let title = "simulated tracks";
    r.figures.extend(write_spread_figure(&paths.root, "figures/spread.png", title, &r.spread, Module::Dsml)?);
    Ok(())
}

/// `figures/<name>-heading.png` under `root`: the SLAM's accumulated heading error (from its
/// frame errors `raw`) against the heading each corrected estimate applied (from theirs, paired
/// with `raw` by index); its name.
pub fn write_heading_figure(
    root: &Path,
    name: &str,
    raw: &metrics::FrameErrors,
    corrected: &[(&str, &metrics::FrameErrors)],
) -> Result<String> {
    let png = heading_figure(
        &format!("{name}: accumulated heading, the SLAM's error and each correction's"),
        raw,
        corrected,
    )?;
    let f = format!("figures/{name}-heading.png");
    write_bytes_atomic(&root.join(&f), &png)?;
    Ok(f)
}

/// The calibration figure of `module`'s spread on the tracks of `spread` (one line each), written
/// to `root/file`; its name, or None when no track has that module.
pub fn write_spread_figure(
    root: &Path,
    file: &str,
    title: &str,
    spread: &SpreadByTrack,
    module: Module,
) -> Result<Option<String>> {
    let tracks: Vec<_> = spread.iter().filter_map(|(n, m)| m.get(&module).map(|c| (n.as_str(), c))).collect();
    if tracks.is_empty() {
        return Ok(None);
    }
    let png =
        spread_figure(&format!("{title}: spread of the {} correction against its error", module.label()), &tracks)?;
    write_bytes_atomic(&root.join(file), &png)?;
    Ok(Some(file.to_string()))
}

/// Figure 3 analogue: the likelihood over the positions at the best heading, for the most
/// distinctive frame (highest peak probability) and the most ambiguous one (lowest), frame 0
/// (empty map, uniform) excluded. None when the run has no likelihoods or fewer than 2 frames.
fn likelihood_png(name: &str, slam_dir: &Path) -> Result<Option<Vec<u8>>> {
    if !slam_dir.join(slamcorr_io::slam_run::LIKELIHOODS).is_file() {
        return Ok(None);
    }
    let run = read_slam_run(slam_dir, true)?;
    let (Some(l), Some(layout)) = (run.likelihoods, run.layout) else { return Ok(None) };
    let rows = l.frames();
    if rows < 2 || layout.is_empty() {
        return Ok(None);
    }
    let peak =
        |t: usize| l.row(t).iter().enumerate().fold((0, f32::MIN), |a, (k, &p)| if p > a.1 { (k, p) } else { a });
    let by_peak = |better: fn(f32, f32) -> bool| {
        (1..rows).fold(1, |best, t| if better(peak(t).1, peak(best).1) { t } else { best })
    };
    let distinctive = by_peak(|a, b| a > b);
    let ambiguous = by_peak(|a, b| a < b);
    let panel = |t: usize, what: &str| {
        let (k, p) = peak(t);
        let h = layout.split(k).1;
        let row = l.row(t);
        let cells = layout
            .positions
            .iter()
            .enumerate()
            .map(|(i, d)| {
                (
                    d[0] as f64 * layout.position_step_m,
                    d[1] as f64 * layout.position_step_m,
                    row[layout.index(i, h)] as f64,
                )
            })
            .collect();
        let heading_deg = layout.heading_offset_rad(h) * DEG_PER_RAD;
        LikelihoodPanel {
            title: format!("frame {t} ({what}): peak {p:.3}, heading {heading_deg:+.1}°"),
            cells,
            step_m: layout.position_step_m,
        }
    };
    let panels = [panel(distinctive, "distinctive"), panel(ambiguous, "ambiguous")];
    Ok(Some(likelihood_figure(&format!("{name}: likelihood over the positions at the best heading"), &panels)?))
}
