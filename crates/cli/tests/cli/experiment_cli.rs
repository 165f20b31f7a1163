//! `slamcorr experiment --scale tiny` (4 training tracks, 2 test tracks, a 120 m circuit, and the
//! KITTI and Freiburg sections on `../shared/data`) end to end: every number of results.json is in
//! report.md's tables, the protocol's NRMSEs are pinned, the real-data sections give the figures
//! the README printed up to b176b05 (`pinned_figures`), a rerun is served from the cache with the
//! same numbers, and `slamcorr report` regenerates the same report. The experiment runs once for
//! all the tests of this file.

use crate::pinned_figures::{
    assert_prints_as, assert_relations_match, freiburg_row, shared_data, FREIBURG, KITTI_DS_NRMSE_PCT,
    KITTI_SEGMENT_RATIO_MAX,
};
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;
use std::time::SystemTime;

const MODULES: [(&str, &str); 6] =
    [("slam", "SLAM"), ("ds", "+dS"), ("ml", "+ML"), ("dsml", "+dSML"), ("bias", "bias"), ("ridge", "ridge")];

fn slamcorr(args: &[&str], dir: &Path) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_slamcorr")).args(args).arg(dir).output().unwrap();
    assert!(out.status.success(), "slamcorr {args:?} failed: {}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn read_json(dir: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("results.json")).unwrap()).unwrap()
}

fn num(v: &Value, path: &[&str]) -> f64 {
    let mut x = v;
    for p in path {
        x = &x[*p];
    }
    x.as_f64().unwrap_or_else(|| panic!("{path:?} missing or not a number: {x}"))
}

/// The first run of the tiny experiment: its directory, its stdout and its results.json as read
/// right after it (the cache test later reruns and rewrites the directory).
struct FirstRun {
    dir: PathBuf,
    stdout: String,
    results: Value,
}

fn first_run() -> &'static FirstRun {
    static RUN: OnceLock<FirstRun> = OnceLock::new();
    RUN.get_or_init(|| {
        let dir = std::env::temp_dir().join(format!("slamcorr-experiment-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let data = shared_data();
        let data = data.to_str().expect("the data path is UTF-8");
        let stdout = slamcorr(&["experiment", "--scale", "tiny", "--jobs", "2", "--data", data, "--out"], &dir);
        let results = read_json(&dir);
        FirstRun { dir, stdout, results }
    })
}

/// The section of results.json whose title starts with `title`, checked not skipped.
fn section<'a>(r: &'a Value, title: &str) -> &'a Value {
    let s = r["sections"]
        .as_array()
        .and_then(|v| v.iter().find(|s| s["title"].as_str().is_some_and(|t| t.starts_with(title))))
        .unwrap_or_else(|| panic!("no section {title:?} in results.json: {}", r["sections"]));
    assert!(s["skipped"].is_null(), "section {title:?} skipped: {}", s["skipped"]);
    s
}

/// The report row `| LABEL | ...` under the heading of `track` in block `unit`.
fn row<'a>(md: &'a str, track: &str, unit: &str, label: &str) -> Vec<&'a str> {
    row_under(md, &format!("analogue: {track} "), unit, label)
}

/// The report row `| LABEL | ...` in block `unit` after the first `heading`.
fn row_under<'a>(md: &'a str, heading: &str, unit: &str, label: &str) -> Vec<&'a str> {
    let track = heading;
    let start = md.find(heading).unwrap_or_else(|| panic!("no section for {track}"));
    let section = &md[start..];
    let block =
        &section[section.find(&format!("| {unit} |")).unwrap_or_else(|| panic!("no {unit} block for {track}"))..];
    let line = block
        .lines()
        .find(|l| l.starts_with(&format!("| {label} |")))
        .unwrap_or_else(|| panic!("no {label} row for {track}"));
    line.split('|').map(str::trim).filter(|c| !c.is_empty()).collect()
}

/// Every `stage.json` under `dir` (the cache marks) with its modification time and contents.
fn stage_marks(dir: &Path) -> BTreeMap<PathBuf, (SystemTime, String)> {
    let mut out = BTreeMap::new();
    let mut todo = vec![dir.to_path_buf()];
    while let Some(d) = todo.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                todo.push(p);
            } else if p.file_name().is_some_and(|n| n == "stage.json") {
                let modified = std::fs::metadata(&p).unwrap().modified().unwrap();
                out.insert(p.clone(), (modified, std::fs::read_to_string(&p).unwrap()));
            }
        }
    }
    out
}

#[test]
fn tiny_protocol_report_matches_results_json_and_reruns_from_cache() {
    let FirstRun { dir, stdout: first, results: r } = first_run();
    let (dir, r) = (dir.as_path(), r.clone());
    assert!(first.contains("+dSML NRMSE"), "{first}");
    let md = std::fs::read_to_string(dir.join("report.md")).unwrap();
    let tracks = r["tracks"].as_object().unwrap();
    assert_eq!(tracks.len(), 3, "2 test tracks and the circuit: {:?}", tracks.keys().collect::<Vec<_>>());
    assert!(tracks.contains_key("validation-01-circuit"));
    for (name, t) in tracks {
        for (key, label) in MODULES {
            let m = &t[key];
            // Our six columns of each block, as the report prints them.
            let lin = row(&md, name, "lin (cm)", label);
            let rot = row(&md, name, "rot (°)", label);
            assert_eq!(lin[0], label);
            assert_eq!(lin[1], format!("{:.3}", 100.0 * num(m, &["lin", "mae_m"])), "{name} {key} lin MAE");
            assert_eq!(lin[2], format!("{:.3}", 100.0 * num(m, &["lin", "rmse_m"])), "{name} {key} lin RMSE");
            assert_eq!(lin[3], format!("{:.3}", 100.0 * num(m, &["lin", "msd_m"])), "{name} {key} lin MSD");
            assert_eq!(rot[1], format!("{:.4}", num(m, &["rot", "mae_rad"]).to_degrees()), "{name} {key} rot MAE");
            assert_eq!(rot[3], format!("{:.4}", num(m, &["rot", "msd_rad"]).to_degrees()), "{name} {key} rot MSD");
            assert!(
                num(m, &["lin", "rmse_m"]) > 0.0 && num(m, &["rot", "rmse_rad"]) > 0.0,
                "{name} {key}: zero error?"
            );
            if key == "slam" {
                assert_eq!(&lin[4..7], &["-", "-", "-"], "{name}: the SLAM row has no relative columns");
                continue;
            }
            assert_eq!(lin[5], format!("{:.1}", num(m, &["lin", "nrmse_pct"])), "{name} {key} lin NRMSE");
            assert_eq!(rot[5], format!("{:.1}", num(m, &["rot", "nrmse_pct"])), "{name} {key} rot NRMSE");
            assert_eq!(lin[6], format!("{:.3}", 100.0 * num(m, &["lin", "dmsd_m"])), "{name} {key} lin dMSD");
            assert_eq!(rot[6], format!("{:.4}", num(m, &["rot", "dmsd_rad"]).to_degrees()), "{name} {key} rot dMSD");
            // NRMSE is corrected / raw RMSE: check the JSON against its own raw row.
            let expect = 100.0 * num(m, &["lin", "rmse_m"]) / num(&t["slam"], &["lin", "rmse_m"]);
            assert!((num(m, &["lin", "nrmse_pct"]) - expect).abs() < 1e-9 * expect.abs().max(1.0), "{name} {key}");
        }
    }
    // Paper columns beside ours: Table II's SLAM row (1.78 cm MAE) on the first test track.
    let first_test = tracks.keys().find(|k| k.starts_with("test-")).unwrap();
    let slam = row(&md, first_test, "lin (cm)", "SLAM");
    assert_eq!(slam[slam.len() - 3..], ["1.78", "2.38", "-0.13"], "{slam:?}");
    assert!(md.contains("Table VII analogue: validation-01-circuit"));
    // Model selection (+dS at this scale): both candidates scored under each of the 4 drift
    // guards, the chosen n and guard are the best admissible CV score's (drift ratios ≤ 1.01; with
    // none admissible, the smallest worse ratio), and Table VI says so.
    let sel: Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("models/ds/selection.json")).unwrap()).unwrap();
    let scores = sel["scores"].as_array().unwrap();
    assert_eq!(scores.len(), 2 * 4, "{sel}");
    let ok = |s: &&Value| num(s, &["t_ratio"]) <= 1.01 && num(s, &["r_ratio"]) <= 1.01;
    let worse = |s: &Value| num(s, &["t_ratio"]).max(num(s, &["r_ratio"]));
    let best = if scores.iter().any(|s| ok(&s)) {
        scores.iter().filter(ok).min_by(|a, b| num(a, &["score"]).total_cmp(&num(b, &["score"]))).unwrap()
    } else {
        scores.iter().min_by(|a, b| worse(a).total_cmp(&worse(b))).unwrap()
    };
    assert_eq!(sel["chosen"]["spec"]["n"], best["n"]);
    assert_eq!(sel["chosen"]["guard"], best["guard"]);
    let params = r["parameters"].as_array().unwrap();
    let ds = params.iter().find(|p| p["module"] == "ds").unwrap_or_else(|| panic!("{params:?}"));
    assert_eq!(ds["n"], best["n"]);
    assert!(ds["selection"].as_str().unwrap().starts_with("CV over 4 training-track folds, 2 candidates"), "{ds}");
    assert!(md.contains("CV over 4 training-track folds"));
    for f in r["figures"].as_array().unwrap() {
        let f = f.as_str().unwrap();
        assert!(md.contains(&format!("]({f})")), "figure {f} not in the report");
        let bytes = std::fs::read(dir.join(f)).unwrap();
        assert_eq!(&bytes[1..4], b"PNG", "{f}");
    }
    // Per track: paths, error histograms, likelihoods (Figures 5/6, 7 and 3 analogues) and the
    // accumulated heading; KITTI 08-10: paths and heading; the 4 laser logs: per-frame errors and
    // heading; the spread's calibration of the simulated tracks, KITTI and the laser logs.
    assert_eq!(r["figures"].as_array().unwrap().len(), 3 * 4 + 3 * 2 + 4 * 2 + 3, "{}", r["figures"]);
    // The trajectory summary: every simulated track's +dSML row with its APE before → after and
    // the heading it applied (frames × the difference of the heading MSDs, in degrees).
    assert!(md.contains("## Summary: the trajectory before and after correction"), "{md}");
    for (name, rows) in r["tracks"].as_object().unwrap() {
        let (raw, dsml) = (&rows["slam"], &rows["dsml"]);
        let frames = raw["frames"].as_f64().unwrap();
        let acc = |e: &Value| frames * e["rot"]["msd_rad"].as_f64().unwrap() * slamcorr_geom::units::DEG_PER_RAD;
        let ape = |e: &Value| e["ape"]["trans_m"]["rmse"].as_f64().unwrap();
        let row = format!("| {:.3} → {:.3} | {:.2} | {:.2} |", ape(raw), ape(dsml), acc(raw), acc(raw) - acc(dsml));
        let line = md
            .lines()
            .find(|l| l.starts_with(&format!("| {name} | +dSML | ")))
            .unwrap_or_else(|| panic!("{name}: no row"));
        assert!(line.contains(&row), "{name}: {line} lacks {row}");
    }
    // The de-skewed SLAM beside the corrections on every test track: its own run, its summary
    // row from its results.json numbers; the validation circuit has none.
    for (name, modules) in r["tracks"].as_object().unwrap() {
        if r["track_info"][name]["split"] != "test" {
            assert!(modules.get("deskew").is_none(), "{name}");
            assert!(!dir.join(format!("slam-deskew/{name}")).exists(), "{name}");
            continue;
        }
        let (raw, skew) = (&modules["slam"], &modules["deskew"]);
        let ape = |e: &Value| e["ape"]["trans_m"]["rmse"].as_f64().unwrap();
        assert!(dir.join(format!("slam-deskew/{name}/trajectory.tum")).is_file(), "{name}");
        let row = format!("| {name} | SLAM de-skewed | ");
        let line = md.lines().find(|l| l.starts_with(&row)).unwrap_or_else(|| panic!("{name}: no de-skew row"));
        assert!(line.contains(&format!("| {:.3} → {:.3} |", ape(raw), ape(skew))), "{name}: {line}");
    }
    // The calibration of every ensemble's spread on every simulated track (the baselines have
    // none), each of its corrected frames scored, and the report's table has it.
    assert!(md.contains("## Uncertainty of the correction"), "{md}");
    let spread = r["spread"].as_object().unwrap();
    assert_eq!(spread.keys().collect::<Vec<_>>(), r["tracks"].as_object().unwrap().keys().collect::<Vec<_>>());
    for (name, modules) in spread {
        assert_eq!(modules.as_object().unwrap().keys().collect::<Vec<_>>(), ["ds", "dsml", "ml"], "{name}");
        let frames = r["track_info"][name]["frames"].as_u64().unwrap();
        let c = &modules["dsml"];
        let scored = c["frames"].as_u64().unwrap();
        assert!(scored < frames && scored + 10 > frames, "{name}: {scored} of {frames} frames");
        let rho = c["lin_m"]["spearman"].as_f64().unwrap();
        assert!(md.contains(&format!("| {name} | +dSML | {scored} | {rho:+.3} |")), "{name}: {md}");
    }

    // A rerun comes from the cache (stages 1-3 take 0 s, and no cached stage, the real-data ones
    // included, is recomputed: no stage.json is rewritten) with the same numbers.
    let marks = stage_marks(dir);
    // 7 tracks, their 7 SLAM runs and the 2 de-skewed runs of the test tracks, 5
    // models; KITTI: 3 models; Freiburg: 4 SLAM runs; laser logs: 4 SLAM runs, 5 models per
    // held-out log.
    assert_eq!(marks.len(), 7 + 7 + 2 + 5 + 3 + 4 + 4 + 4 * 5, "{:?}", marks.keys().collect::<Vec<_>>());
    let data = shared_data();
    let data = data.to_str().expect("the data path is UTF-8");
    slamcorr(&["experiment", "--scale", "tiny", "--jobs", "1", "--data", data, "--out"], dir);
    let again = read_json(dir);
    for stage in ["1 simulate", "2 slam", "3 train"] {
        assert_eq!(num(&again, &["stage_seconds", stage]), 0.0, "{stage} was redone");
    }
    let marks_again = stage_marks(dir);
    assert_eq!(marks.keys().collect::<Vec<_>>(), marks_again.keys().collect::<Vec<_>>());
    for (p, m) in &marks {
        assert!(marks_again[p] == *m, "{} was rewritten by the rerun: its stage was recomputed", p.display());
    }
    assert_eq!(again["tracks"], r["tracks"]);
    assert_eq!(again["sections"], r["sections"]);

    // `slamcorr report` regenerates the same report from results.json.
    std::fs::remove_file(dir.join("report.md")).unwrap();
    std::fs::remove_dir_all(dir.join("figures")).unwrap();
    let before = render_of(&again);
    slamcorr(&["report"], dir);
    assert_eq!(std::fs::read_to_string(dir.join("report.md")).unwrap(), before);
    // It redraws the protocol's figures; the KITTI paths and the laser logs' errors are drawn by the
    // experiment's stage 5 only (results.json holds no path), so `report` keeps their names without
    // redrawing them.
    for f in r["figures"].as_array().unwrap().iter().filter_map(Value::as_str) {
        assert!(
            f.starts_with("figures/kitti-") || f.starts_with("figures/real-") || dir.join(f).is_file(),
            "{f} not redrawn by slamcorr report"
        );
    }
    let _ = std::fs::remove_dir_all(dir);
}

fn render_of(results: &Value) -> String {
    let r: slamcorr_report::Results = serde_json::from_value(results.clone()).unwrap();
    slamcorr_report::render_report(&r)
}

#[test]
fn report_without_results_is_bad_input() {
    let dir = std::env::temp_dir().join(format!("slamcorr-report-empty-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_slamcorr")).arg("report").arg(&dir).output().unwrap();
    assert_eq!(out.status.code(), Some(2), "{}", String::from_utf8_lossy(&out.stderr));
    assert!(String::from_utf8_lossy(&out.stderr).contains("results.json"));
}

/// A module's NRMSE lin and rot (%).
type Pinned = (&'static str, f64, f64);

/// NRMSE lin / rot (%) of every corrected module on the tiny protocol's test tracks and circuit,
/// measured at e116dd7 (`slamcorr experiment --scale tiny --jobs 2`, release binary; runs from
/// empty directories give identical results.json tracks), printed to one decimal. Pinned to ±1
/// point: a change of the simulator, the SLAM or the training that moves one of them is to be
/// looked at, not absorbed.
const TINY_NRMSE_PCT: [(&str, [Pinned; 5]); 3] = [
    (
        "test-01-city",
        [("ds", 55.5, 65.6), ("ml", 104.0, 100.4), ("dsml", 88.9, 96.1), ("bias", 100.0, 100.0), ("ridge", 55.3, 69.0)],
    ),
    (
        "test-02-residential",
        [("ds", 64.8, 78.5), ("ml", 101.4, 99.5), ("dsml", 93.0, 98.0), ("bias", 100.0, 100.0), ("ridge", 70.8, 72.1)],
    ),
    (
        "validation-01-circuit",
        [("ds", 75.7, 84.5), ("ml", 100.1, 100.0), ("dsml", 98.8, 98.9), ("bias", 100.0, 100.0), ("ridge", 73.5, 64.5)],
    ),
];

#[test]
fn tiny_protocol_nrmse_is_pinned() {
    let r = &first_run().results;
    for (track, rows) in TINY_NRMSE_PCT {
        for (module, lin, rot) in rows {
            let got_lin = num(r, &["tracks", track, module, "lin", "nrmse_pct"]);
            let got_rot = num(r, &["tracks", track, module, "rot", "nrmse_pct"]);
            assert!((got_lin - lin).abs() <= 1.0, "{track} {module} NRMSE lin {got_lin:.2} %, pinned {lin} ± 1");
            assert!((got_rot - rot).abs() <= 1.0, "{track} {module} NRMSE rot {got_rot:.2} %, pinned {rot} ± 1");
        }
        // What holds at this scale beyond the pins: +dSML and ridge improve on the raw SLAM in
        // both components, +dS in heading, on every track.
        for (module, part) in [("dsml", "lin"), ("dsml", "rot"), ("ridge", "lin"), ("ridge", "rot"), ("ds", "rot")] {
            let got = num(r, &["tracks", track, module, part, "nrmse_pct"]);
            assert!(got < 100.0, "{track} {module} NRMSE {part} {got:.2} %: worse than the raw SLAM");
        }
    }
}

#[test]
fn kitti_section_ds_figures_are_pinned() {
    let s = section(&first_run().results, "KITTI odometry");
    for (seq, lin, rot) in KITTI_DS_NRMSE_PCT {
        let t = &s["tracks"][format!("kitti-{seq}")];
        assert_prints_as(num(t, &["ds", "lin", "nrmse_pct"]), lin, &format!("KITTI {seq} +dS NRMSE lin (%)"));
        assert_prints_as(num(t, &["ds", "rot", "nrmse_pct"]), rot, &format!("KITTI {seq} +dS NRMSE rot (%)"));
        for metric in ["t_err_pct", "r_err_deg_per_100m"] {
            let ratio = num(t, &["ds", "kitti", metric]) / num(t, &["slam", "kitti", metric]);
            assert!(ratio <= KITTI_SEGMENT_RATIO_MAX, "KITTI {seq}: +dS {metric} is {ratio:.4} × the raw one");
        }
    }
}

/// The laser-log section: every log's reference associates with the counts the corrected logs
/// give (intel: 4 of its 910 scans step back in time), every module has a finite NRMSE on every
/// held-out log and relation errors on the same relations as the raw run, and the report shows it.
#[test]
fn laser_log_section_has_every_log_and_module() {
    let run = first_run();
    let r = &run.results;
    let s = section(r, "Laser logs");
    let md = std::fs::read_to_string(run.dir.join("report.md")).unwrap();
    for (log, associated, backward) in [("aces", 440, 0), ("fr079", 4791, 0), ("intel", 910, 4), ("mit-csail", 406, 0)]
    {
        let l = &r["real"][log];
        assert_eq!(l["associated"].as_u64(), Some(associated), "{log}: {l}");
        assert_eq!(l["backward_stamps"].as_u64(), Some(backward), "{log}");
        assert_eq!(l["frames"].as_u64(), Some(associated - backward), "{log}");
        assert!(l["log_scans"].as_u64().unwrap() > associated, "{log}: the reference keeps a subset of the scans");
        assert_eq!(s["track_info"][format!("real-{log}")]["frames"].as_u64(), Some(associated - backward), "{log}");
        let raw_relations = num(l, &["slam", "relations", "relations"]);
        assert!(raw_relations > 0.0, "{log}: no relation between two frames of the run");
        for key in ["ds", "ml", "dsml", "bias", "ridge", "dsml_sim"] {
            for c in ["lin", "rot"] {
                let v = num(l, &[key, c, "nrmse_pct"]);
                assert!(v.is_finite() && v > 0.0, "{log} {key} {c} NRMSE {v}");
            }
            assert_eq!(num(l, &[key, "relations", "relations"]), raw_relations, "{log} {key}");
            assert!(num(l, &[key, "relations", "trans_abs_mean_m"]).is_finite(), "{log} {key}");
        }
        // The table's +dSML row is the results' number.
        let dsml = row_under(&md, &format!("### real-{log} — "), "lin (cm)", "+dSML");
        assert_eq!(dsml[5], format!("{:.1}", num(l, &["dsml", "lin", "nrmse_pct"])), "{log}");
        assert!(md.contains(&format!("](figures/real-{log}-errors.png)")), "{log}: no error figure in the report");
    }
}

#[test]
fn freiburg_section_relation_errors_are_pinned() {
    let s = section(&first_run().results, "Freiburg");
    for row in &FREIBURG {
        let r = &s["relations"][row.log];
        assert_eq!(r["unmatched"].as_u64(), Some(0), "{}: {r}", row.log);
        assert_relations_match(
            freiburg_row(row.log),
            r["relations"].as_u64().unwrap_or_else(|| panic!("{}: no relation count in {r}", row.log)),
            (num(r, &["trans_abs_mean_m"]), num(r, &["trans_abs_std_m"])),
            (num(r, &["rot_abs_mean_deg"]), num(r, &["rot_abs_std_deg"])),
        );
    }
}
