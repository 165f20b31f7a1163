//! End-to-end tests of `slamcorr eval` and `slamcorr convert`: the acceptance numbers on real
//! KITTI data (the JSON is `slamcorr_metrics::Evaluation`, SI units), and the exit code and
//! message for each kind of bad input.

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn shared_data(rel: &str) -> PathBuf {
    crate::pinned_figures::shared_data().join(rel)
}

fn slamcorr(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_slamcorr")).args(args).output().expect("the slamcorr binary runs")
}

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("slamcorr-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// `slamcorr eval --format kitti` of the SiMpLE estimate of KITTI sequence `seq` against its
/// ground truth, with `extra` arguments; asserts that it succeeds.
fn eval_kitti(seq: &str, extra: &[&str]) -> Output {
    let gt = shared_data(&format!("kitti/poses/{seq}.txt"));
    let est = shared_data(&format!("kitti/simple_online/{seq}.txt"));
    let mut args = vec!["eval", "--format", "kitti", "--gt", gt.to_str().unwrap(), "--est", est.to_str().unwrap()];
    args.extend_from_slice(extra);
    let out = slamcorr(&args);
    assert!(out.status.success(), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
    out
}

fn get(v: &Value, path: &str) -> f64 {
    let mut cur = v;
    for key in path.split('.') {
        cur = &cur[key];
    }
    cur.as_f64().unwrap_or_else(|| panic!("{path} is not a number in {v}"))
}

fn assert_rel(actual: f64, expected: f64, tol: f64, what: &str) {
    let rel = ((actual - expected) / expected).abs();
    assert!(rel <= tol, "{what}: {actual} vs {expected} (relative difference {rel:e})");
}

/// Acceptance: values from an independent implementation of docs/design.md §3 (printed in cm and
/// degrees; the JSON is in metres and radians).
#[test]
fn kitti_08_simple_matches_the_independent_implementation() {
    let dir = scratch("k08");
    let json = dir.join("out.json");
    let out = eval_kitti("08", &["--json", json.to_str().unwrap()]);
    let v: Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(v["frames"].as_u64(), Some(4070));
    assert_rel(100.0 * get(&v, "lin.rmse_m"), 3.05048, 1e-4, "lin RMSE (cm)");
    assert_rel(100.0 * get(&v, "lin.msd_m"), -0.104456, 1e-4, "lin MSD (cm)");
    assert_rel(get(&v, "rot.rmse_rad").to_degrees(), 0.0289923, 1e-4, "rot RMSE (deg)");
    assert_rel(get(&v, "kitti.t_err_pct"), 0.603911, 1e-4, "t_err");
    assert_rel(get(&v, "kitti.r_err_deg_per_100m"), 0.136958, 1e-4, "r_err");
    for key in ["lin.mae_m", "rot.mae_rad", "rot.msd_rad", "rpe.trans_m.rmse", "rpe.rot_rad.rmse", "ape.trans_m.rmse"] {
        assert!(get(&v, key).is_finite(), "{key}");
    }
    // One RPE pair per consecutive frames, the parameters beside the numbers; no corrected block.
    assert_eq!(v["rpe"]["trans_m"]["n"].as_u64(), Some(4070));
    assert_eq!((&v["rpe"]["delta_unit"], &v["rpe"]["all_pairs"]), (&Value::from("frames"), &Value::from(false)));
    assert_eq!(v["ape"]["alignment"], "none");
    assert!(v.get("corrected").is_none() && v["lin"].get("nrmse_pct").is_none(), "{v}");
    assert_eq!(v["association"]["poses"].as_u64(), Some(4071));
    // The text table prints the same numbers in cm and degrees.
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("frames: 4070"), "{stdout}");
    let rmse_cm = format!("{:.5}", 100.0 * get(&v, "lin.rmse_m"));
    assert!(stdout.lines().any(|l| l.starts_with("SLAM") && l.contains(&rmse_cm)), "{rmse_cm} in {stdout}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The estimate scored as its own correction: NMAE = NRMSE = 100 %, dMSD = 0; and the plots.
#[test]
fn corrected_equal_to_raw_gives_100_percent_and_figures() {
    let dir = scratch("corr");
    let json = dir.join("out.json");
    let est = shared_data("kitti/simple_online/04.txt");
    eval_kitti(
        "04",
        &["--corrected", est.to_str().unwrap(), "--json", json.to_str().unwrap(), "--plot", dir.to_str().unwrap()],
    );
    let v: Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    for key in ["lin.nmae_pct", "lin.nrmse_pct", "rot.nmae_pct", "rot.nrmse_pct"] {
        assert_eq!(get(&v["corrected"], key), 100.0, "{key}");
    }
    assert_eq!(get(&v["corrected"], "lin.dmsd_m"), 0.0);
    assert_eq!(get(&v["corrected"], "rot.dmsd_rad"), 0.0);
    assert_eq!(get(&v["corrected"], "kitti.t_err_pct"), get(&v, "kitti.t_err_pct"));
    assert_eq!(v["corrected"]["lin"], {
        let mut lin = v["lin"].clone();
        for (k, x) in [("nmae_pct", 100.0), ("nrmse_pct", 100.0), ("dmsd_m", 0.0)] {
            lin[k] = Value::from(x);
        }
        lin
    });
    for (fig, size) in [("trajectory.png", (1000, 900)), ("errors.png", (1400, 600))] {
        let bytes = std::fs::read(dir.join(fig)).unwrap();
        let info = png::Decoder::new(std::io::Cursor::new(bytes)).read_info().unwrap().info().clone();
        assert_eq!((info.width, info.height), size, "{fig}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// KITTI → TUM (with times) → eval by timestamp gives the same table as KITTI by index.
#[test]
fn tum_by_timestamp_equals_kitti_by_index() {
    let dir = scratch("tum");
    let conv = |input: &Path, out: &Path| {
        let o = slamcorr(&[
            "convert",
            "--in",
            input.to_str().unwrap(),
            "--in-format",
            "kitti",
            "--times",
            shared_data("kitti/times/04.txt").to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--out-format",
            "tum",
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        assert!(String::from_utf8_lossy(&o.stdout).starts_with("converted 271 poses"));
    };
    let (gt_tum, est_tum) = (dir.join("gt.tum"), dir.join("est.tum"));
    conv(&shared_data("kitti/poses/04.txt"), &gt_tum);
    conv(&shared_data("kitti/simple_online/04.txt"), &est_tum);
    let run = |args: &[&str], name: &str| -> Value {
        let json = dir.join(name);
        let mut all = args.to_vec();
        all.extend(["--json", json.to_str().unwrap()]);
        let o = slamcorr(&all);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap()
    };
    let a = run(
        &["eval", "--format", "tum", "--gt", gt_tum.to_str().unwrap(), "--est", est_tum.to_str().unwrap()],
        "a.json",
    );
    let gt = shared_data("kitti/poses/04.txt");
    let est = shared_data("kitti/simple_online/04.txt");
    let b = run(&["eval", "--format", "kitti", "--gt", gt.to_str().unwrap(), "--est", est.to_str().unwrap()], "b.json");
    assert_eq!(a["association"]["method"], "timestamp");
    assert_eq!(b["association"]["method"], "index");
    assert_eq!(a["frames"], b["frames"]);
    for key in ["lin.rmse_m", "lin.msd_m", "rot.rmse_rad", "kitti.t_err_pct", "rpe.trans_m.rmse", "ape.trans_m.rmse"] {
        let (x, y) = (get(&a, key), get(&b, key));
        assert!((x - y).abs() <= 1e-9 * y.abs().max(1e-12), "{key}: {x} vs {y}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Runs eval on hand-written files and returns (exit code, stderr).
fn eval_bad(name: &str, gt: &str, est: &str, format: &str) -> (Option<i32>, String, PathBuf) {
    let dir = scratch(name);
    let ext = if format == "kitti" { "txt" } else { format };
    let (gt_path, est_path) = (dir.join(format!("gt.{ext}")), dir.join(format!("est.{ext}")));
    std::fs::write(&gt_path, gt).unwrap();
    std::fs::write(&est_path, est).unwrap();
    let out =
        slamcorr(&["eval", "--format", format, "--gt", gt_path.to_str().unwrap(), "--est", est_path.to_str().unwrap()]);
    (out.status.code(), String::from_utf8_lossy(&out.stderr).into_owned(), dir)
}

const KITTI_ROW: &str = "1 0 0 0 0 1 0 0 0 0 1 0\n";
const TUM_OK: &str = "0 0 0 0 0 0 0 1\n0.1 1 0 0 0 0 0 1\n0.2 2 0 0 0 0 0 1\n";

fn assert_bad(case: (Option<i32>, String, PathBuf), file: &str, expected: &str) {
    let (code, stderr, dir) = case;
    assert_eq!(code, Some(2), "exit code; stderr: {stderr}");
    let want = format!("{}{expected}", dir.join(file).display());
    assert!(stderr.contains(&want), "stderr {stderr:?} lacks {want:?}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_input_wrong_column_count() {
    let est = format!("{KITTI_ROW}1 0 0 0 0 1 0 0 0 0 1\n");
    assert_bad(eval_bad("cols", &KITTI_ROW.repeat(2), &est, "kitti"), "est.txt", ":2: expected 12 fields");
}

#[test]
fn bad_input_non_numeric_field() {
    let est = "0 0 0 0 0 0 0 1\n0.1 abc 0 0 0 0 0 1\n";
    assert_bad(eval_bad("nonnum", TUM_OK, est, "tum"), "est.tum", ":2: field 2 (x): not a number: \"abc\"");
}

#[test]
fn bad_input_nan_field() {
    let gt = "t,x,y,theta\n0,0,0,0\n0.1,1,nan,0\n";
    assert_bad(eval_bad("nan", gt, "0,0,0,0\n", "csv"), "gt.csv", ":3: field 3 (y): not a finite number: \"nan\"");
}

#[test]
fn bad_input_empty_file() {
    assert_bad(eval_bad("empty", TUM_OK, "", "tum"), "est.tum", ": no poses: the tum file is empty");
}

#[test]
fn bad_input_tum_timestamps_out_of_order() {
    let est = "0 0 0 0 0 0 0 1\n0.2 1 0 0 0 0 0 1\n0.1 2 0 0 0 0 0 1\n";
    assert_bad(eval_bad("order", TUM_OK, est, "tum"), "est.tum", ":3: timestamp 0.1 out of order");
}

#[test]
fn bad_input_kitti_lengths_differ_without_times() {
    let case = eval_bad("len", &KITTI_ROW.repeat(3), &KITTI_ROW.repeat(2), "kitti");
    let gt = case.2.join("gt.txt");
    assert!(case.1.contains(&format!("; the reference is the ground truth {}", gt.display())), "{}", case.1);
    assert_bad(case, "est.txt", ": 2 poses, but the reference has 3; without timestamps poses pair by index");
}

/// Writes `files` (name, text) into a scratch directory and runs `slamcorr eval ARGS` there, with
/// the file names as given; returns the exit code and stderr.
fn eval_in_scratch(name: &str, files: &[(&str, &str)], args: &[&str]) -> (Option<i32>, String) {
    let dir = scratch(name);
    for (file, text) in files {
        std::fs::write(dir.join(file), text).unwrap();
    }
    let out = Command::new(env!("CARGO_BIN_EXE_slamcorr")).arg("eval").args(args).current_dir(&dir).output().unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
    (out.status.code(), String::from_utf8_lossy(&out.stderr).into_owned())
}

#[test]
fn an_rpe_without_pairs_is_bad_input_named_once() {
    let files = [("gt.tum", TUM_OK), ("est.tum", TUM_OK)];
    let (code, stderr) =
        eval_in_scratch("rpe", &files, &["--gt", "gt.tum", "--est", "est.tum", "--delta", "50", "--delta-unit", "m"]);
    assert_eq!(code, Some(2), "{stderr}");
    assert!(
        stderr.contains(
            "error: est.tum against the ground truth gt.tum: RPE: delta = 50 m produced no pose pair among 3 poses"
        ),
        "{stderr}"
    );
    assert!(!stderr.contains("RPE: RPE:"), "{stderr}");
}

#[test]
fn a_corrected_frame_without_its_estimate_frame_is_named() {
    // The corrected pose of frame 2 is stamped 0.25 s: no estimated pose within 0.01 s.
    let corrected = "0 0 0 0 0 0 0 1\n0.1 1 0 0 0 0 0 1\n0.25 2 0 0 0 0 0 1\n";
    let files = [("gt.tum", TUM_OK), ("est.tum", TUM_OK), ("corr.tum", corrected)];
    let (code, stderr) =
        eval_in_scratch("corr-gap", &files, &["--gt", "gt.tum", "--est", "est.tum", "--corrected", "corr.tum"]);
    assert_eq!(code, Some(2), "{stderr}");
    let want =
        "corr.tum: frame 2 (t = 0.25 s) has no reference pose within 0.01 s; the reference is the estimate est.tum";
    assert!(stderr.contains(want), "{stderr:?} lacks {want:?}");
}

#[test]
fn bad_usage_is_exit_2() {
    let out = slamcorr(&["eval", "--est", "x.tum", "--format", "yaml"]);
    assert_eq!(out.status.code(), Some(2));
    let out = slamcorr(&["eval", "--gt", "/nonexistent/gt.tum", "--est", "/nonexistent/est.tum"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("/nonexistent/est.tum: "));
}
