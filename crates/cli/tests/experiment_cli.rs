//! `slamcorr experiment --scale tiny` (4 training tracks, 2 test tracks, a 120 m circuit) end to
//! end: every number of results.json is in report.md's tables, a rerun is served from the cache
//! with the same numbers, and `slamcorr report` regenerates the same report.

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;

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

/// The report row `| LABEL | ...` under the heading of `track` in block `unit`.
fn row<'a>(md: &'a str, track: &str, unit: &str, label: &str) -> Vec<&'a str> {
    let start = md.find(&format!("analogue: {track} ")).unwrap_or_else(|| panic!("no section for {track}"));
    let section = &md[start..];
    let block =
        &section[section.find(&format!("| {unit} |")).unwrap_or_else(|| panic!("no {unit} block for {track}"))..];
    let line = block
        .lines()
        .find(|l| l.starts_with(&format!("| {label} |")))
        .unwrap_or_else(|| panic!("no {label} row for {track}"));
    line.split('|').map(str::trim).filter(|c| !c.is_empty()).collect()
}

#[test]
fn tiny_protocol_report_matches_results_json_and_reruns_from_cache() {
    let dir: PathBuf = std::env::temp_dir().join(format!("slamcorr-experiment-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let first = slamcorr(&["experiment", "--scale", "tiny", "--jobs", "2", "--out"], &dir);
    assert!(first.contains("+dSML NRMSE"), "{first}");
    let r = read_json(&dir);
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
    // Per track: paths, error histograms, likelihoods (Figures 5/6, 7 and 3 analogues).
    assert_eq!(r["figures"].as_array().unwrap().len(), 9);

    // A rerun comes from the cache (stages 1-3 take 0 s) with the same numbers.
    slamcorr(&["experiment", "--scale", "tiny", "--jobs", "1", "--out"], &dir);
    let again = read_json(&dir);
    for stage in ["1 simulate", "2 slam", "3 train"] {
        assert_eq!(num(&again, &["stage_seconds", stage]), 0.0, "{stage} was redone");
    }
    assert_eq!(again["tracks"], r["tracks"]);

    // `slamcorr report` regenerates the same report from results.json.
    std::fs::remove_file(dir.join("report.md")).unwrap();
    std::fs::remove_dir_all(dir.join("figures")).unwrap();
    let before = render_of(&again);
    slamcorr(&["report"], &dir);
    assert_eq!(std::fs::read_to_string(dir.join("report.md")).unwrap(), before);
    assert!(dir.join(r["figures"][0].as_str().unwrap()).is_file());
    let _ = std::fs::remove_dir_all(&dir);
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
