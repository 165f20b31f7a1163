//! End-to-end tests of `slamcorr eval` and `slamcorr convert`: the acceptance numbers of issue 2
//! on real KITTI data, and the exit code and message for each kind of bad input.

use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn shared_data(rel: &str) -> PathBuf {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data");
    assert!(root.is_dir(), "real data missing: {} must exist (the repo's ../shared/data)", root.display());
    root.join(rel)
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

/// Issue 2 acceptance: values from an independent implementation of DESIGN §3.
#[test]
fn kitti_08_simple_matches_the_independent_implementation() {
    let dir = scratch("k08");
    let json = dir.join("out.json");
    let gt = shared_data("kitti/poses/08.txt");
    let est = shared_data("kitti/simple_online/08.txt");
    let out = slamcorr(&[
        "eval",
        "--format",
        "kitti",
        "--gt",
        gt.to_str().unwrap(),
        "--est",
        est.to_str().unwrap(),
        "--json",
        json.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert_eq!(v["frames"].as_u64(), Some(4070));
    assert_rel(get(&v, "lin.rmse_cm"), 3.05048, 1e-4, "lin RMSE");
    assert_rel(get(&v, "lin.msd_cm"), -0.104456, 1e-4, "lin MSD");
    assert_rel(get(&v, "rot.rmse_deg"), 0.0289923, 1e-4, "rot RMSE");
    assert_rel(get(&v, "kitti.t_err_pct"), 0.603911, 1e-4, "t_err");
    assert_rel(get(&v, "kitti.r_err_deg_per_100m"), 0.136958, 1e-4, "r_err");
    for key in ["lin.mae_cm", "rot.mae_deg", "rot.msd_deg", "rpe.trans_m.rmse", "rpe.rot_deg.rmse", "ape.trans_m.rmse"]
    {
        assert!(get(&v, key).is_finite(), "{key}");
    }
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("frames: 4070"), "{stdout}");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The estimate scored as its own correction: NMAE = NRMSE = 100 %, dMSD = 0; and the plots.
#[test]
fn corrected_equal_to_raw_gives_100_percent_and_figures() {
    let dir = scratch("corr");
    let json = dir.join("out.json");
    let gt = shared_data("kitti/poses/04.txt");
    let est = shared_data("kitti/simple_online/04.txt");
    let out = slamcorr(&[
        "eval",
        "--format",
        "kitti",
        "--gt",
        gt.to_str().unwrap(),
        "--est",
        est.to_str().unwrap(),
        "--corrected",
        est.to_str().unwrap(),
        "--json",
        json.to_str().unwrap(),
        "--plot",
        dir.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    for key in ["lin.nmae_pct", "lin.nrmse_pct", "rot.nmae_pct", "rot.nrmse_pct"] {
        assert_eq!(get(&v["corrected"], key), 100.0, "{key}");
    }
    assert_eq!(get(&v["corrected"], "lin.dmsd_cm"), 0.0);
    assert_eq!(get(&v["corrected"], "rot.dmsd_deg"), 0.0);
    assert_eq!(get(&v["corrected"], "kitti.t_err_pct"), get(&v, "kitti.t_err_pct"));
    for fig in ["trajectory.png", "errors.png"] {
        let bytes = std::fs::read(dir.join(fig)).unwrap();
        assert_eq!(&bytes[1..4], b"PNG", "{fig}");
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
    for key in ["lin.rmse_cm", "lin.msd_cm", "rot.rmse_deg", "kitti.t_err_pct", "rpe.trans_m.rmse", "ape.trans_m.rmse"]
    {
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
    assert_bad(
        eval_bad("len", &KITTI_ROW.repeat(3), &KITTI_ROW.repeat(2), "kitti"),
        "est.txt",
        ": 2 poses, but the ground truth",
    );
}

#[test]
fn bad_usage_is_exit_2() {
    let out = slamcorr(&["eval", "--est", "x.tum", "--format", "yaml"]);
    assert_eq!(out.status.code(), Some(2));
    let out = slamcorr(&["eval", "--gt", "/nonexistent/gt.tum", "--est", "/nonexistent/est.tum"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("/nonexistent/est.tum: "));
}
