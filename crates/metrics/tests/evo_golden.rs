//! evo golden data (`bench/evo_golden.sh`, evo 1.38.1): RPE and APE of ORB-SLAM2 on KITTI 00
//! (evo's own test data), on the 2D TUM files that slamcorr's writer makes. Every statistic and
//! every element of evo's error arrays must agree to 1e-9 (relative above 1), and RPE must pick
//! the same pose pairs.

use serde_json::Value;
use slamcorr_geom::Trajectory;
use slamcorr_io::{parse_trajectory, read_trajectory, trajectory::format_trajectory, TrajectoryFormat};
use slamcorr_metrics::{ape, associate, rpe, Alignment, ApeResult, DeltaUnit, RpeParams, RpeResult, Stats};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

const TOL: f64 = 1e-9;

fn data() -> PathBuf {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/kitti/evo");
    assert!(dir.is_dir(), "shared data missing at {} (tests need ../shared/data)", dir.display());
    dir
}

/// What evo read: the KITTI files through slamcorr's KITTI reader and TUM writer, read back as TUM.
fn as_evo_read_it(name: &str) -> Trajectory {
    let d = data();
    let traj = read_trajectory(&d.join(name), TrajectoryFormat::Kitti, Some(&d.join("KITTI_00_gt_times.txt")))
        .unwrap_or_else(|e| panic!("{e}"));
    let mut tum = Vec::new();
    format_trajectory(&mut tum, TrajectoryFormat::Tum, &traj).expect("format TUM");
    let text = String::from_utf8(tum).expect("utf-8");
    parse_trajectory(&text, Path::new(name), TrajectoryFormat::Tum).unwrap_or_else(|e| panic!("{e}"))
}

/// Ground truth and ORB estimate, associated as evo_rpe / evo_ape do (t_max_diff 0.01 s).
fn pair() -> &'static (Trajectory, Trajectory) {
    static PAIR: OnceLock<(Trajectory, Trajectory)> = OnceLock::new();
    PAIR.get_or_init(|| {
        let gt = as_evo_read_it("KITTI_00_gt.txt");
        let est = as_evo_read_it("KITTI_00_ORB.txt");
        let a = associate(&gt, &est, 0.01);
        assert_eq!(a.len(), 4541, "every pose associates");
        assert!(a.reference.iter().zip(&a.estimate).enumerate().all(|(k, (&i, &j))| i == k && j == k));
        (gt.select(&a.reference), est.select(&a.estimate))
    })
}

fn golden(name: &str) -> Value {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/golden/evo_kitti00_orb").join(format!("{name}.json"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let v: Value = serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert_eq!(v["evo_version"], "1.38.1", "{name}");
    v
}

fn num(v: &Value) -> f64 {
    v.as_f64().unwrap_or_else(|| panic!("not a number: {v}"))
}

fn near(what: &str, got: f64, want: f64) -> f64 {
    let diff = (got - want).abs();
    let scaled = diff / want.abs().max(1.0);
    assert!(scaled <= TOL, "{what}: got {got:e}, evo {want:e} (difference {diff:e})");
    scaled
}

/// Checks the error array and the statistics; returns the largest difference seen (relative for
/// values above 1).
fn check_errors(name: &str, errors: &[f64], stats: &Stats, g: &Value) -> f64 {
    let want: Vec<f64> = g["error_array"].as_array().expect("error_array").iter().map(num).collect();
    assert_eq!(errors.len(), want.len(), "{name}: number of errors");
    let mut worst = 0.0f64;
    for (k, (&e, &w)) in errors.iter().zip(&want).enumerate() {
        worst = worst.max(near(&format!("{name}[{k}]"), e, w));
    }
    let s = &g["stats"];
    for (key, got) in [
        ("rmse", stats.rmse),
        ("mean", stats.mean),
        ("median", stats.median),
        ("std", stats.std),
        ("min", stats.min),
        ("max", stats.max),
        ("sse", stats.sse),
    ] {
        worst = worst.max(near(&format!("{name}.{key}"), got, num(&s[key])));
    }
    eprintln!("{name}: {} values, largest (scaled) difference to evo {worst:e}", errors.len());
    worst
}

fn check_rpe(trans: &str, rot: &str, params: RpeParams) {
    let (gt, est) = pair();
    let r: RpeResult = rpe(gt, est, &params).unwrap_or_else(|e| panic!("{e}"));
    for (name, errors, stats) in [(trans, &r.trans_m, &r.trans), (rot, &r.rot_rad, &r.rot)] {
        let g = golden(name);
        let ids: Vec<usize> =
            g["delta_ids"].as_array().expect("delta_ids").iter().map(|v| v.as_u64().expect("id") as usize).collect();
        let ends: Vec<usize> = r.pairs.iter().map(|p| p.1).collect();
        assert_eq!(ends, ids, "{name}: evo picked other pairs");
        check_errors(name, errors, stats, &g);
    }
    if !params.all_pairs {
        assert!(r.pairs.windows(2).all(|w| w[0].1 == w[1].0), "consecutive pairs chain");
        assert_eq!(r.pairs[0].0, 0);
    }
    if params.all_pairs && params.unit == DeltaUnit::Frames {
        assert!(r.pairs.iter().all(|&(i, j)| j == i + params.delta as usize));
    }
}

#[test]
fn rpe_delta_1_frame_matches_evo() {
    check_rpe("rpe_f1_trans", "rpe_f1_rot", RpeParams::default());
}

#[test]
fn rpe_delta_10_m_matches_evo() {
    check_rpe("rpe_m10_trans", "rpe_m10_rot", RpeParams { delta: 10.0, unit: DeltaUnit::Meters, ..Default::default() });
}

#[test]
fn rpe_all_pairs_10_frames_matches_evo() {
    check_rpe("rpe_f10_all_trans", "rpe_f10_all_rot", RpeParams { delta: 10.0, all_pairs: true, ..Default::default() });
}

#[test]
fn rpe_all_pairs_10_m_matches_evo() {
    check_rpe(
        "rpe_m10_all_trans",
        "rpe_m10_all_rot",
        RpeParams { delta: 10.0, unit: DeltaUnit::Meters, all_pairs: true, ..Default::default() },
    );
}

fn check_ape(trans: &str, rot: &str, alignment: Alignment) -> ApeResult {
    let (gt, est) = pair();
    let r = ape(gt, est, alignment).unwrap_or_else(|e| panic!("{e}"));
    check_errors(trans, &r.trans_m, &r.trans, &golden(trans));
    check_errors(rot, &r.rot_rad, &r.rot, &golden(rot));
    r
}

#[test]
fn ape_unaligned_matches_evo() {
    check_ape("ape_trans", "ape_rot", Alignment::None);
}

#[test]
fn ape_se2_aligned_matches_evo() {
    let r = check_ape("ape_align_trans", "ape_align_rot", Alignment::Se2);
    // evo's SE(3) Umeyama on the planar poses is a rotation about z: compare it to ours.
    let m = &golden("ape_align_trans")["alignment_transformation_sim3"];
    let at = |i: usize, j: usize| num(&m[i][j]);
    let t = r.reference_from_estimate;
    near("R00", t.theta.cos(), at(0, 0));
    near("R10", t.theta.sin(), at(1, 0));
    near("R01", -t.theta.sin(), at(0, 1));
    near("tx", t.x, at(0, 3));
    near("ty", t.y, at(1, 3));
    near("R22", 1.0, at(2, 2));
}
