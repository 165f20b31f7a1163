//! The Freiburg table (README at b176b05, `pinned_figures`) through the command line: `slamcorr
//! slam` on each of the four bags (default configuration), then `slamcorr eval --relations` on its
//! trajectory; the relation count exactly and the mean ± std of the absolute errors to the table's
//! printed precision.

use crate::pinned_figures::{assert_relations_match, freiburg_row, shared_data};
use serde_json::Value;
use std::ffi::OsStr;
use std::path::{Path, PathBuf};
use std::process::Command;

fn run(args: &[&OsStr]) {
    let out = Command::new(env!("CARGO_BIN_EXE_slamcorr")).args(args).output().unwrap();
    assert!(out.status.success(), "slamcorr {args:?} failed: {}", String::from_utf8_lossy(&out.stderr));
}

fn num(v: &Value, path: &[&str]) -> f64 {
    path.iter().fold(v, |x, p| &x[*p]).as_f64().unwrap_or_else(|| panic!("{path:?} missing or not a number in {v}"))
}

/// The bag and the relations file of a Freiburg log (failing loudly when they are missing).
fn freiburg_files(log: &str) -> (PathBuf, PathBuf) {
    let data = shared_data().join("freiburg");
    let bag = data.join("bags").join(format!("{log}.orig.bag"));
    let relations = data.join("relations").join(format!("{log}.relations"));
    assert!(bag.is_file() && relations.is_file(), "real data missing: {} or {}", bag.display(), relations.display());
    (bag, relations)
}

/// `slamcorr eval --est TRAJECTORY --relations RELATIONS EXTRA… --json JSON`: the `relations`
/// object of the JSON.
fn eval_relations(trajectory: &Path, relations: &Path, extra: &[&str], json: &Path) -> Value {
    let arg = OsStr::new;
    let mut args = vec![arg("eval"), arg("--est"), trajectory.as_os_str(), arg("--relations"), relations.as_os_str()];
    args.extend(extra.iter().map(OsStr::new));
    args.extend([arg("--json"), json.as_os_str()]);
    run(&args);
    let e: Value = serde_json::from_str(&std::fs::read_to_string(json).unwrap()).unwrap();
    e["relations"].clone()
}

fn slam_then_relations(log: &str) {
    let (bag, relations) = freiburg_files(log);
    let dir = std::env::temp_dir().join(format!("slamcorr-freiburg-{}-{log}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let arg = OsStr::new;
    run(&[arg("slam"), arg("--log"), bag.as_os_str(), arg("--out"), dir.as_os_str(), arg("--quiet")]);
    let r = &eval_relations(&dir.join("trajectory.tum"), &relations, &[], &dir.join("e.json"));
    assert_eq!(r["unmatched"].as_u64(), Some(0), "{log}: every relation pairs with two SLAM poses: {r}");
    assert_relations_match(
        freiburg_row(log),
        r["count"].as_u64().unwrap_or_else(|| panic!("{log}: no relations.count in {r}")),
        (num(r, &["trans_abs_m", "mean"]), num(r, &["trans_abs_m", "std"])),
        (num(r, &["rot_abs_deg", "mean"]), num(r, &["rot_abs_deg", "std"])),
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn intel_relation_errors_are_pinned() {
    slam_then_relations("intel");
}

#[test]
fn aces_relation_errors_are_pinned() {
    slam_then_relations("aces");
}

#[test]
fn mit_csail_relation_errors_are_pinned() {
    slam_then_relations("mit-csail");
}

#[test]
fn fr079_relation_errors_are_pinned() {
    slam_then_relations("fr079");
}

/// A run on every third scan of mit-csail pairs with few relations by nearest stamp (both
/// endpoints must be processed scans); with `--relations-max-gap` every relation is scored,
/// nearly all through an interpolated endpoint.
#[test]
fn a_decimated_run_is_scored_through_interpolated_endpoints() {
    let (bag, relations) = freiburg_files("mit-csail");
    let dir = std::env::temp_dir().join(format!("slamcorr-freiburg-every3-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let arg = OsStr::new;
    let out = dir.join("run");
    run(&[arg("slam"), arg("--log"), bag.as_os_str(), arg("--out"), out.as_os_str(), arg("--every"), arg("3")]);
    let trajectory = out.join("trajectory.tum");
    let score = |gap: &str| {
        eval_relations(&trajectory, &relations, &["--relations-max-gap", gap], &dir.join(format!("gap-{gap}.json")))
    };
    let nearest = score("0");
    assert_eq!(nearest["interpolated"].as_u64(), Some(0), "{nearest}");
    assert!(nearest["count"].as_u64().unwrap() < 100, "nearest stamp only: few relations pair: {nearest}");
    let interpolated = score("2");
    assert_eq!(interpolated["count"].as_u64(), Some(1172), "{interpolated}");
    assert!(interpolated["interpolated"].as_u64().unwrap() > 1000, "{interpolated}");
    // 0.043 m measured with the default configuration (0.174 m before the motion model's second
    // hypothesis); the published scan-matching figure is 0.106.
    let trans = num(&interpolated, &["trans_abs_m", "mean"]);
    assert!(trans > 0.0 && trans < 0.25, "every-3rd-scan relation error {trans} m");
    let _ = std::fs::remove_dir_all(&dir);
}
