//! `report.md`: the paper's error tables (Tables II–V, VII) with the paper's own numbers beside
//! ours, the Table VI analogue, the trajectory-level metrics and the figures (DESIGN §7).
//!
//! Number formats are fixed (the test suite reads them back): lin 3 decimals (cm), rot 4
//! decimals (deg), percentages 1 decimal, trajectory metrics 4 decimals.

use crate::paper::{self, PaperTable};
use crate::results::{Module, ModuleScores, Results, Section, TrackInfo};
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

/// Our six columns of one block (lin or rot) for one module.
pub fn block_cells(s: &ModuleScores, lin: bool) -> [String; 6] {
    let d = if lin { 3 } else { 4 };
    let (abs, rel) = if lin {
        ([s.lin.mae_cm, s.lin.rmse_cm, s.lin.msd_cm], [s.lin.nmae_pct, s.lin.nrmse_pct, s.lin.dmsd_cm])
    } else {
        ([s.rot.mae_deg, s.rot.rmse_deg, s.rot.msd_deg], [s.rot.nmae_pct, s.rot.nrmse_pct, s.rot.dmsd_deg])
    };
    [
        cell(Some(abs[0]), d),
        cell(Some(abs[1]), d),
        cell(Some(abs[2]), d),
        cell(rel[0], 1),
        cell(rel[1], 1),
        cell(rel[2], d),
    ]
}

fn error_table(out: &mut String, modules: &BTreeMap<Module, ModuleScores>, paper: Option<&PaperTable>) {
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

fn trajectory_table(out: &mut String, modules: &BTreeMap<Module, ModuleScores>) {
    let _ = writeln!(out, "| trajectory | APE trans RMSE (m, same start pose) | RPE trans RMSE (m) | RPE rot RMSE (°) | KITTI t_err (%) | KITTI r_err (°/100 m) |");
    let _ = writeln!(out, "|---|---:|---:|---:|---:|---:|");
    for (m, s) in modules {
        let t = &s.trajectory;
        let _ = writeln!(
            out,
            "| {} | {} | {} | {} | {} | {} |",
            m.label(),
            cell(Some(t.ape_trans_rmse_m), 4),
            cell(Some(t.rpe_trans_rmse_m), 4),
            cell(Some(t.rpe_rot_rmse_deg), 4),
            cell(t.kitti_t_err_pct, 4),
            cell(t.kitti_r_err_deg_per_100m, 4)
        );
    }
    out.push('\n');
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
    tracks: &BTreeMap<String, BTreeMap<Module, ModuleScores>>,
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
            let _ = writeln!(
                out,
                "| {name} | {} | {} | {} | {} |",
                cell(s.lin.nrmse_pct, 1),
                cell(s.rot.nrmse_pct, 1),
                cell(s.lin.dmsd_cm, 3),
                cell(s.rot.dmsd_deg, 4)
            );
        }
    }
    out.push('\n');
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
    use crate::results::{LinScores, RotScores};

    fn scores(rmse_cm: f64, rel: bool) -> ModuleScores {
        ModuleScores {
            frames: 10,
            lin: LinScores {
                mae_cm: 1.0,
                rmse_cm,
                msd_cm: -0.5,
                nmae_pct: rel.then_some(90.0),
                nrmse_pct: rel.then_some(80.25),
                dmsd_cm: rel.then_some(-0.1),
            },
            rot: RotScores {
                mae_deg: 0.01,
                rmse_deg: 0.02,
                msd_deg: 0.0,
                nmae_pct: None,
                nrmse_pct: None,
                dmsd_deg: None,
            },
            ..ModuleScores::default()
        }
    }

    #[test]
    fn tables_carry_ours_and_the_papers_numbers() {
        let mut r = Results { scale: "quick".into(), ..Results::default() };
        let rows = BTreeMap::from([(Module::Slam, scores(2.0, false)), (Module::Dsml, scores(1.6, true))]);
        r.tracks.insert("test-01-city".into(), rows.clone());
        r.track_info.insert(
            "test-01-city".into(),
            TrackInfo { split: "test".into(), frames: 11, length_m: 9.0, paper_table: Some("II".into()) },
        );
        let md = render_report(&r);
        assert!(md.contains("### Table II analogue: test-01-city"), "{md}");
        assert!(md.contains("| SLAM | 1.000 | 2.000 | -0.500 | - | - | - | 1.78 | 2.38 | -0.13 |  |  |  |"), "{md}");
        assert!(md.contains("| +dSML | 1.000 | 1.600 | -0.500 | 90.0 | 80.2 | -0.100 | 1.39 | 1.94 | -0.085 | 77.84% | 81.8% | -0.045 |"), "{md}");
        assert!(md.contains("| test-01-city | 80.2 |"), "summary row: {md}");
        // A section track without a paper table has no paper columns; a skipped section says why.
        r.sections.push(Section {
            title: "KITTI".into(),
            tracks: BTreeMap::from([("kitti-08".into(), rows)]),
            ..Section::default()
        });
        r.sections.push(Section {
            title: "Freiburg".into(),
            skipped: Some("data missing: X".into()),
            ..Section::default()
        });
        let md = render_report(&r);
        assert!(md.contains("### kitti-08\n"), "{md}");
        assert!(md.contains("| SLAM | 1.000 | 2.000 | -0.500 | - | - | - |\n"), "{md}");
        assert!(md.contains("## Freiburg\n\nSkipped: data missing: X"), "{md}");
    }

    #[test]
    fn results_round_trip_through_json_with_the_documented_keys() {
        let mut r = Results::default();
        r.tracks.insert("t".into(), BTreeMap::from([(Module::Dsml, scores(1.6, true))]));
        let v: serde_json::Value = serde_json::to_value(&r).unwrap();
        assert_eq!(v["tracks"]["t"]["dsml"]["lin"]["nrmse_pct"], 80.25);
        assert_eq!(v["tracks"]["t"]["dsml"]["lin"]["dmsd_cm"], -0.1);
        let back: Results = serde_json::from_value(v).unwrap();
        assert_eq!(back, r);
    }
}
