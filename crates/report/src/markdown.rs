//! `report.md`: the paper's error tables (Tables II–V, VII) with the paper's own numbers beside
//! ours, the Table VI analogue, the trajectory-level metrics and the figures (docs/design.md §7).
//!
//! Number formats are fixed (the test suite reads them back): lin 3 decimals (cm), rot 4
//! decimals (deg), percentages 1 decimal, trajectory metrics 4 decimals. The results are SI
//! ([`Evaluation`]); the centimetres and degrees are made here, with `slamcorr_geom::units`.

use crate::paper::{self, PaperTable};
use crate::results::{Module, Results, Section, TrackInfo};
use slamcorr_geom::units::{CM_PER_M, DEG_PER_RAD};
use slamcorr_metrics::Evaluation;
use std::collections::BTreeMap;
use std::fmt::Write as _;

/// A number as the report prints it; `-` for a missing one.
pub fn cell(v: Option<f64>, decimals: usize) -> String {
    match v {
        Some(v) if v.is_finite() => format!("{v:.decimals$}"),
        Some(v) => format!("{v}"),
        None => "-".into(),
    }
}

/// The numbers of one block of the paper's table for one module, in the report's units: MAE,
/// RMSE, MSD and NMAE %, NRMSE %, dMSD, of `lin` in cm, else of `rot` in degrees.
pub fn block_values(e: &Evaluation, lin: bool) -> ([f64; 3], [Option<f64>; 3]) {
    if lin {
        let (l, cm) = (&e.lin, CM_PER_M);
        ([l.mae_m * cm, l.rmse_m * cm, l.msd_m * cm], [l.nmae_pct, l.nrmse_pct, l.dmsd_m.map(|v| v * cm)])
    } else {
        let (r, deg) = (&e.rot, DEG_PER_RAD);
        ([r.mae_rad * deg, r.rmse_rad * deg, r.msd_rad * deg], [r.nmae_pct, r.nrmse_pct, r.dmsd_rad.map(|v| v * deg)])
    }
}

/// Our six columns of one block for one module ([`block_values`]), lin with 3 decimals, rot
/// with 4, percentages with 1.
pub fn block_cells(e: &Evaluation, lin: bool) -> [String; 6] {
    let d = if lin { 3 } else { 4 };
    let (abs, rel) = block_values(e, lin);
    [
        cell(Some(abs[0]), d),
        cell(Some(abs[1]), d),
        cell(Some(abs[2]), d),
        cell(rel[0], 1),
        cell(rel[1], 1),
        cell(rel[2], d),
    ]
}

fn error_table(out: &mut String, modules: &BTreeMap<Module, Evaluation>, paper: Option<&PaperTable>) {
    for lin in [true, false] {
        let unit = if lin { "lin (cm)" } else { "rot (°)" };
        if paper.is_some() {
            let _ = writeln!(out, "| {unit} | MAE | RMSE | MSD | NMAE | NRMSE | dMSD | paper MAE | paper RMSE | paper MSD | paper NMAE | paper NRMSE | paper dMSD |");
            let _ = writeln!(out, "|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|");
        } else {
            let _ = writeln!(out, "| {unit} | MAE | RMSE | MSD | NMAE | NRMSE | dMSD |");
            let _ = writeln!(out, "|---|---:|---:|---:|---:|---:|---:|");
        }
        for (m, s) in modules {
            let ours = block_cells(s, lin);
            let theirs: Vec<String> = match paper.and_then(|p| p.rows.iter().find(|r| r.module == *m)) {
                Some(r) => {
                    let (abs, rel) = if lin { (r.lin, r.lin_rel) } else { (r.rot, r.rot_rel) };
                    let mut v: Vec<String> = abs.iter().map(|x| format!("{x}")).collect();
                    match rel {
                        Some(rel) => {
                            v.extend([format!("{}%", rel[0]), format!("{}%", rel[1]), format!("{:+}", rel[2])])
                        }
                        None => v.extend(["".to_string(), String::new(), String::new()]),
                    }
                    v
                }
                None => vec![String::new(); 6],
            };
            if paper.is_some() {
                let _ = writeln!(out, "| {} | {} | {} |", m.label(), ours.join(" | "), theirs.join(" | "));
            } else {
                let _ = writeln!(out, "| {} | {} |", m.label(), ours.join(" | "));
            }
        }
        out.push('\n');
    }
}

/// The heading a trajectory accumulates from its frame errors, `Σ ε_θ` (degrees): its mean
/// signed heading error times its frames.
fn accumulated_heading_deg(e: &Evaluation) -> f64 {
    e.frames as f64 * e.rot.msd_rad * DEG_PER_RAD
}

/// The heading a correction applied over the track (degrees): the SLAM's accumulated heading
/// error minus the corrected estimate's (docs/design.md §7.2).
fn applied_heading_deg(raw: &Evaluation, e: &Evaluation) -> f64 {
    accumulated_heading_deg(raw) - accumulated_heading_deg(e)
}

fn trajectory_table(out: &mut String, modules: &BTreeMap<Module, Evaluation>) {
    let _ = writeln!(out, "| trajectory | APE trans RMSE (m, same start pose) | RPE trans RMSE (m) | RPE rot RMSE (°) | KITTI t_err (%) | KITTI r_err (°/100 m) | accumulated heading error (°) | heading applied by the correction (°) |");
    let _ = writeln!(out, "|---|---:|---:|---:|---:|---:|---:|---:|");
    let raw = modules.get(&Module::Slam);
    for (m, e) in modules {
        let applied = raw.filter(|_| m.is_learned()).map(|r| applied_heading_deg(r, e));
        let _ = writeln!(
            out,
            "| {} | {} | {} | {} | {} | {} | {} | {} |",
            m.label(),
            cell(Some(e.ape.trans_m.rmse), 4),
            cell(Some(e.rpe.trans_m.rmse), 4),
            cell(Some(e.rpe.rot_rad.rmse * DEG_PER_RAD), 4),
            cell(e.kitti.as_ref().map(|k| k.t_err_pct), 4),
            cell(e.kitti.as_ref().map(|k| k.r_err_deg_per_100m), 4),
            cell(Some(accumulated_heading_deg(e)), 2),
            cell(applied, 2)
        );
    }
    out.push('\n');
}

/// Every corrected track, sequence and log of the report with its trajectory before and after
/// each learned correction: KITTI `t_err` and APE, the heading the correction applied against
/// the SLAM's accumulated heading error, the rot dMSD, and whether the trajectory got worse.
fn trajectory_summary(out: &mut String, r: &Results) {
    let all = r.tracks.iter().chain(r.sections.iter().flat_map(|s| s.tracks.iter()));
    let mut rows = Vec::new();
    let mut worse = Vec::new();
    for (name, modules) in all {
        let Some(raw) = modules.get(&Module::Slam) else { continue };
        for m in [Module::Deskew, Module::Ds, Module::Ml, Module::Dsml] {
            let Some(e) = modules.get(&m) else { continue };
            let t = |e: &Evaluation| e.kitti.as_ref().map(|k| k.t_err_pct);
            let (t0, t1) = (t(raw), t(e));
            let (a0, a1) = (raw.ape.trans_m.rmse, e.ape.trans_m.rmse);
            let t_worse = matches!((t0, t1), (Some(x), Some(y)) if y > x);
            let verdict = if t_worse || a1 > a0 {
                worse.push(format!("{name} {}", m.label()));
                "worse"
            } else {
                "no worse"
            };
            rows.push(format!(
                "| {name} | {} | {} → {} | {} → {} | {} | {} | {} | {verdict} |",
                m.label(),
                cell(t0, 3),
                cell(t1, 3),
                cell(Some(a0), 3),
                cell(Some(a1), 3),
                cell(Some(accumulated_heading_deg(raw)), 2),
                cell(m.is_learned().then(|| applied_heading_deg(raw, e)), 2),
                cell(e.rot.dmsd_rad.map(|v| v * DEG_PER_RAD), 4),
            ));
        }
    }
    if rows.is_empty() {
        return;
    }
    let _ = writeln!(
        out,
        "## Summary: the trajectory before and after correction
"
    );
    let _ = writeln!(
        out,
        "KITTI t_err (%, segments of 100–800 m; `-` on a track shorter than 100 m) and APE (m, trans RMSE from the same start pose), SLAM → corrected. \
The SLAM's accumulated heading error `Σ ε_θ` is what a perfect correction applies; a correction that applies a different amount turns the path by the difference, which the trajectory keeps. \
rot dMSD > 0: the correction adds heading bias. \
`SLAM de-skewed` (simulated test tracks): the same SLAM with `[motion] deskew = true` and no correction, the alternative to learning the sweep's motion distortion.\n"
    );
    let _ = writeln!(out, "| track | module | KITTI t_err (%) | APE (m) | SLAM's accumulated heading error (°) | heading applied (°) | rot dMSD (°) | trajectory |");
    let _ = writeln!(out, "|---|---|---:|---:|---:|---:|---:|---|");
    for row in rows {
        let _ = writeln!(out, "{row}");
    }
    if worse.is_empty() {
        let _ = writeln!(out, "\nNo correction made a trajectory worse (t_err and APE).\n");
    } else {
        let _ = writeln!(out, "\nWorse trajectory (t_err or APE above the SLAM's): {}.\n", worse.join(", "));
    }
}

fn track_heading(name: &str, info: Option<&TrackInfo>) -> String {
    let paper = info.and_then(|i| i.paper_table.as_deref());
    let what = info.map(|i| format!(" — {} frames, {:.0} m", i.frames, i.length_m)).unwrap_or_default();
    match paper {
        Some(t) => format!("### Table {t} analogue: {name}{what}"),
        None => format!("### {name}{what}"),
    }
}

fn paper_table(name: &str) -> Option<&'static PaperTable> {
    [&paper::TABLE_II, &paper::TABLE_III, &paper::TABLE_IV, &paper::TABLE_V, &paper::TABLE_VII]
        .into_iter()
        .find(|t| t.table == name)
}

fn tracks_block(
    out: &mut String,
    tracks: &BTreeMap<String, BTreeMap<Module, Evaluation>>,
    info: &BTreeMap<String, TrackInfo>,
    figures: &[String],
) {
    for (name, modules) in tracks {
        let i = info.get(name);
        let _ = writeln!(out, "{}\n", track_heading(name, i));
        let p = i.and_then(|i| i.paper_table.as_deref()).and_then(paper_table);
        if let Some(p) = p {
            let _ = writeln!(out, "Paper columns: Table {} ({}).\n", p.table, p.track);
        }
        error_table(out, modules, p);
        trajectory_table(out, modules);
        for f in figures.iter().filter(|f| f.contains(&format!("/{name}-")) || f.starts_with(&format!("{name}-"))) {
            let _ = writeln!(out, "![{f}]({f})\n");
        }
    }
}

fn section(out: &mut String, s: &Section, figures: &[String]) {
    let _ = writeln!(out, "## {}\n", s.title);
    if let Some(why) = &s.skipped {
        let _ = writeln!(out, "Skipped: {why}\n");
        return;
    }
    let _ = writeln!(out, "{}\n", s.description);
    if !s.relations.is_empty() {
        let _ = writeln!(out, "| log | relations (unmatched) | trans abs error (m) | rot abs error (°) | published: scan matching | GMapping | graph mapping |");
        let _ = writeln!(out, "|---|---:|---:|---:|---:|---:|---:|");
        for (name, r) in &s.relations {
            let _ = writeln!(
                out,
                "| {name} | {} ({}) | {:.3} ± {:.3} | {:.3} ± {:.3} | {} | {} | {} |",
                r.relations,
                r.unmatched,
                r.trans_abs_mean_m,
                r.trans_abs_std_m,
                r.rot_abs_mean_deg,
                r.rot_abs_std_deg,
                r.published[0],
                r.published[1],
                r.published[2]
            );
        }
        out.push('\n');
    }
    tracks_block(out, &s.tracks, &s.track_info, figures);
}

/// Whether the ensembles' spread predicts the error left in the corrected frames (docs/design.md
/// §3, "Uncertainty"): Spearman per track and module, the verdict, and the calibration figures.
fn uncertainty_section(out: &mut String, r: &Results) {
    let tracks: Vec<_> = r.spread.iter().chain(r.sections.iter().flat_map(|s| s.spread.iter())).collect();
    if tracks.is_empty() {
        return;
    }
    let _ = writeln!(out, "## Uncertainty of the correction\n");
    let _ = writeln!(
        out,
        "Each ensemble's spread (the members' standard deviation of the correction, `slamcorr correct --spread`) against the error left in each corrected frame: \
Spearman's rank correlation per component (lin: the along-track spread against |ε_d|, rot: the heading spread against |ε_θ|). \
At or below 0.1 the spread does not predict the error. The figures plot the mean |error| of ten quantile bins of the spread against their mean spread.\n"
    );
    let _ = writeln!(out, "| track | module | frames | Spearman lin | Spearman rot |\n|---|---|---:|---:|---:|");
    let mut blind = Vec::new();
    for (name, modules) in &tracks {
        for (m, c) in modules.iter() {
            let rho = |v: Option<f64>| v.map_or_else(|| "-".to_string(), |v| format!("{v:+.3}"));
            let _ = writeln!(
                out,
                "| {name} | {} | {} | {} | {} |",
                m.label(),
                c.frames,
                rho(c.lin_m.spearman),
                rho(c.rot_rad.spearman)
            );
            for (part, v) in [("lin", c.lin_m.spearman), ("rot", c.rot_rad.spearman)] {
                if v.is_none_or(|v| v <= 0.1) {
                    blind.push(format!("{name} {} {part}", m.label()));
                }
            }
        }
    }
    out.push('\n');
    if blind.is_empty() {
        let _ = writeln!(out, "The spread ranks the errors (Spearman above 0.1) on every track and component.\n");
    } else {
        let _ = writeln!(out, "The spread does not predict the error (Spearman ≤ 0.1) for: {}.\n", blind.join(", "));
    }
    for f in r.figures.iter().filter(|f| f.ends_with("spread.png")) {
        let _ = writeln!(out, "![{f}]({f})\n");
    }
}

/// The whole `report.md`.
pub fn render_report(r: &Results) -> String {
    let mut out = String::new();
    let _ = writeln!(out, "# slamcorr experiment ({} scale, seed {})\n", r.scale, r.seed);
    let _ = writeln!(
        out,
        "The paper's protocol on simulated tracks: the SLAM on every track, correction modules trained on the {} training tracks ({} frames) only, applied to the test tracks and the validation circuit. \
lin: along-track error of each frame's displacement (cm); rot: heading error (°). NMAE / NRMSE: 100 · corrected / raw; dMSD = |MSD′| − |MSD| (negative: less bias). \
The paper's columns are its KITTI / Bordeaux numbers, for scale only: the tracks differ.\n",
        r.train_tracks, r.train_frames
    );
    let _ = writeln!(out, "## Summary: +dSML NRMSE\n");
    let _ = writeln!(out, "| track | lin NRMSE (%) | rot NRMSE (%) | lin dMSD (cm) | rot dMSD (°) |");
    let _ = writeln!(out, "|---|---:|---:|---:|---:|");
    for (name, modules) in &r.tracks {
        if let Some(s) = modules.get(&Module::Dsml) {
            // [NMAE, NRMSE, dMSD] of each block, dMSD in cm / degrees.
            let (lin, rot) = (block_values(s, true).1, block_values(s, false).1);
            let _ = writeln!(
                out,
                "| {name} | {} | {} | {} | {} |",
                cell(lin[1], 1),
                cell(rot[1], 1),
                cell(lin[2], 3),
                cell(rot[2], 4)
            );
        }
    }
    out.push('\n');
    trajectory_summary(&mut out, r);
    let _ = writeln!(out, "## Table VI analogue: parameters\n");
    let _ = writeln!(out, "| module | kind | inputs | n | k | m | hidden units (λ) | ensemble size (ξ) | out-of-fold gain (lin, rot) | paper (inputs, λ, ξ) | selection |");
    let _ = writeln!(out, "|---|---|---:|---:|---:|---:|---:|---:|---|---|---|");
    for p in &r.parameters {
        let theirs = paper::TABLE_VI
            .iter()
            .find(|t| t.0 == p.module)
            .map(|t| format!("{}, {}, {}", t.1, t.2, t.3))
            .unwrap_or_default();
        let gain = p.gain.iter().map(|g| format!("{g:.3}")).collect::<Vec<_>>().join(", ");
        let _ = writeln!(
            out,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {gain} | {theirs} | {} |",
            p.module.label(),
            p.kind,
            p.inputs,
            p.n,
            p.k,
            p.ml_frames,
            p.hidden,
            p.members,
            p.selection
        );
    }
    out.push('\n');
    let _ = writeln!(out, "## Simulated test tracks and validation circuit\n");
    tracks_block(&mut out, &r.tracks, &r.track_info, &r.figures);
    for s in &r.sections {
        section(&mut out, s, &r.figures);
    }
    uncertainty_section(&mut out, r);
    if !r.stage_seconds.is_empty() {
        let _ = writeln!(out, "## Stages\n");
        let _ = writeln!(out, "| stage | seconds (0: cached) |\n|---|---:|");
        for (k, v) in &r.stage_seconds {
            let _ = writeln!(out, "| {k} | {v:.1} |");
        }
        out.push('\n');
    }
    if !r.notes.is_empty() {
        let _ = writeln!(out, "## Notes\n");
        for n in &r.notes {
            let _ = writeln!(out, "- {n}");
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use slamcorr_metrics::{
        Alignment, AngularErrors, ApeSummary, KittiResult, LinearErrors, RpeParams, RpeSummary, Stats,
    };

    /// Stats whose only meaningful field is the RMSE (the report prints no other).
    fn rmse(rmse: f64) -> Stats {
        Stats { n: 10, rmse, mean: 0.0, median: 0.0, std: 0.0, min: 0.0, max: 0.0, sse: 0.0 }
    }

    /// An evaluation in SI units; `rel` = (NMAE %, NRMSE %, dMSD m) of lin and (NRMSE %, dMSD rad)
    /// of rot.
    fn evaluation(lin_m: [f64; 3], rot_rad: [f64; 3], rel: Option<([f64; 3], [f64; 2])>) -> Evaluation {
        Evaluation {
            frames: 10,
            lin: LinearErrors {
                mae_m: lin_m[0],
                rmse_m: lin_m[1],
                msd_m: lin_m[2],
                nmae_pct: rel.map(|r| r.0[0]),
                nrmse_pct: rel.map(|r| r.0[1]),
                dmsd_m: rel.map(|r| r.0[2]),
            },
            rot: AngularErrors {
                mae_rad: rot_rad[0],
                rmse_rad: rot_rad[1],
                msd_rad: rot_rad[2],
                nmae_pct: rel.map(|_| 95.0),
                nrmse_pct: rel.map(|r| r.1[0]),
                dmsd_rad: rel.map(|r| r.1[1]),
            },
            lateral: LinearErrors {
                mae_m: 0.0,
                rmse_m: 0.0,
                msd_m: 0.0,
                nmae_pct: None,
                nrmse_pct: None,
                dmsd_m: None,
            },
            rpe: RpeSummary { params: RpeParams::default(), trans_m: rmse(0.05), rot_rad: rmse(0.002) },
            ape: ApeSummary { alignment: Alignment::FirstPose, trans_m: rmse(1.23456), rot_rad: rmse(0.0) },
            kitti: Some(KittiResult { segments: 3, t_err_pct: 0.6039, r_err_deg_per_100m: 0.137, per_length: vec![] }),
        }
    }

    fn rows() -> BTreeMap<Module, Evaluation> {
        BTreeMap::from([
            (Module::Slam, evaluation([0.0178, 0.0238, -0.0013], [0.00075, 0.001, -0.00007], None)),
            (
                Module::Dsml,
                evaluation(
                    [0.0139, 0.0194, -0.00085],
                    [0.0007, 0.0009, 0.00006],
                    Some(([78.09, 81.51, -0.00045], [90.36, -0.0001])),
                ),
            ),
        ])
    }

    #[test]
    fn tables_print_cm_and_degrees_with_the_papers_numbers() {
        let mut r = Results { scale: "quick".into(), ..Results::default() };
        r.tracks.insert("test-01-city".into(), rows());
        r.track_info.insert(
            "test-01-city".into(),
            TrackInfo { split: "test".into(), frames: 11, length_m: 9.0, paper_table: Some("II".into()) },
        );
        let md = render_report(&r);
        assert!(md.contains("### Table II analogue: test-01-city"), "{md}");
        // By hand: 0.0178 m = 1.780 cm, 0.0238 m = 2.380 cm, −0.0013 m = −0.130 cm; beside the
        // paper's Table II SLAM row (1.78, 2.38, −0.13).
        assert!(md.contains("| SLAM | 1.780 | 2.380 | -0.130 | - | - | - | 1.78 | 2.38 | -0.13 |  |  |  |"), "{md}");
        // dMSD −0.00045 m = −0.045 cm; NMAE 78.09 → 78.1, NRMSE 81.51 → 81.5.
        assert!(md.contains("| +dSML | 1.390 | 1.940 | -0.085 | 78.1 | 81.5 | -0.045 | 1.39 | 1.94 | -0.085 | 77.84% | 81.8% | -0.045 |"), "{md}");
        // Heading: 0.00075 rad = 0.042972°, 0.001 rad = 0.057296°, −0.00007 rad = −0.004011°.
        assert!(md.contains("| SLAM | 0.0430 | 0.0573 | -0.0040 | - | - | - |"), "{md}");
        // +dSML: 0.0007 rad = 0.040107°, 0.0009 rad = 0.051566°, 0.00006 rad = 0.003438°;
        // dMSD −0.0001 rad = −0.005730°.
        assert!(md.contains("| +dSML | 0.0401 | 0.0516 | 0.0034 | 95.0 | 90.4 | -0.0057 |"), "{md}");
        // Trajectory metrics: APE and RPE trans in m, RPE rot 0.002 rad = 0.114592°, KITTI as is.
        assert!(md.contains("| SLAM | 1.2346 | 0.0500 | 0.1146 | 0.6039 | 0.1370 |"), "{md}");
        assert!(md.contains("| test-01-city | 81.5 | 90.4 | -0.045 | -0.0057 |"), "summary row: {md}");
        // A section track without a paper table has no paper columns; a skipped section says why.
        r.sections.push(Section {
            title: "KITTI".into(),
            tracks: BTreeMap::from([("kitti-08".into(), rows())]),
            ..Section::default()
        });
        r.sections.push(Section {
            title: "Freiburg".into(),
            skipped: Some("data missing: X".into()),
            ..Section::default()
        });
        let md = render_report(&r);
        assert!(md.contains("### kitti-08\n"), "{md}");
        assert!(md.contains("| SLAM | 1.780 | 2.380 | -0.130 | - | - | - |\n"), "{md}");
        assert!(md.contains("## Freiburg\n\nSkipped: data missing: X"), "{md}");
    }

    #[test]
    fn a_track_below_100_m_prints_no_kitti_numbers() {
        let mut e = rows().remove(&Module::Slam).unwrap();
        e.kitti = None;
        let md = render_report(&Results {
            tracks: BTreeMap::from([("t".into(), BTreeMap::from([(Module::Slam, e)]))]),
            ..Results::default()
        });
        assert!(md.contains("| SLAM | 1.2346 | 0.0500 | 0.1146 | - | - |"), "{md}");
    }

    #[test]
    fn results_round_trip_through_json_with_the_documented_keys() {
        let mut r = Results::default();
        r.tracks.insert("t".into(), rows());
        let v: serde_json::Value = serde_json::to_value(&r).unwrap();
        assert_eq!(v["tracks"]["t"]["dsml"]["lin"]["nrmse_pct"], 81.51);
        assert_eq!(v["tracks"]["t"]["dsml"]["lin"]["dmsd_m"], -0.00045);
        assert_eq!(v["tracks"]["t"]["dsml"]["rot"]["rmse_rad"], 0.0009);
        assert_eq!(v["tracks"]["t"]["slam"]["ape"]["trans_m"]["rmse"], 1.23456);
        assert!(v["tracks"]["t"]["slam"]["lin"].get("nrmse_pct").is_none(), "the SLAM row has no relative fields");
        let back: Results = serde_json::from_value(v).unwrap();
        assert_eq!(back, r);
    }

    #[test]
    fn the_uncertainty_section_says_where_the_spread_predicts_nothing() {
        use slamcorr_metrics::{Calibration, SpreadCalibration};
        let cal = |lin: f64, rot: Option<f64>| SpreadCalibration {
            frames: 400,
            lin_m: Calibration { spearman: Some(lin), bins: vec![] },
            rot_rad: Calibration { spearman: rot, bins: vec![] },
        };
        let mut r = Results::default();
        assert!(!render_report(&r).contains("Uncertainty"), "no spread, no section");
        r.spread.insert("test-01-city".into(), BTreeMap::from([(Module::Dsml, cal(0.3, Some(0.45)))]));
        let md = render_report(&r);
        assert!(md.contains("| test-01-city | +dSML | 400 | +0.300 | +0.450 |"), "{md}");
        assert!(md.contains("The spread ranks the errors (Spearman above 0.1) on every track and component."), "{md}");
        r.sections.push(Section {
            title: "KITTI".into(),
            spread: BTreeMap::from([("kitti-08".into(), BTreeMap::from([(Module::Ds, cal(0.066, None))]))]),
            ..Section::default()
        });
        r.figures.push("figures/kitti-spread.png".into());
        let md = render_report(&r);
        assert!(md.contains("| kitti-08 | +dS | 400 | +0.066 | - |"), "{md}");
        assert!(
            md.contains(
                "The spread does not predict the error (Spearman ≤ 0.1) for: kitti-08 +dS lin, kitti-08 +dS rot."
            ),
            "{md}"
        );
        assert!(md.contains("![figures/kitti-spread.png](figures/kitti-spread.png)"), "{md}");
    }
}
