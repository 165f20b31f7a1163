//! `slamcorr slam --reference`: the SLAM on the scans of mit-csail that its corrected CARMEN log
//! keeps (406 of 1 988), with `reference.tum` in the run, which `train` takes as ground truth;
//! and a reference of another log exits 2 naming it.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn freiburg(rel: &str) -> PathBuf {
    crate::pinned_figures::shared_data().join("freiburg").join(rel)
}

fn slamcorr(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_slamcorr")).args(args).output().expect("the slamcorr binary runs")
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn the_slam_runs_on_the_reference_scans_and_train_takes_the_reference() {
    let dir = std::env::temp_dir().join(format!("slamcorr-reference-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let (run, bag, reference) =
        (dir.join("run"), freiburg("bags/mit-csail.orig.bag"), freiburg("carmen/csail-corrected.log.gz"));
    let o = slamcorr(&["slam", "--quiet", "--log", s(&bag), "--reference", s(&reference), "--out", s(&run)]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(
        stdout.contains("406 of its 406 poses associated with the 1988 scans of the log by scan content"),
        "{stdout}"
    );
    let lines = |f: &str| std::fs::read_to_string(run.join(f)).unwrap().lines().filter(|l| !l.starts_with('#')).count();
    assert_eq!((lines("trajectory.tum"), lines("reference.tum")), (406, 406));
    let model = dir.join("m.model");
    let gt = run.join("reference.tum");
    let pair = ["--gt", s(&gt), "--run", s(&run)];
    let o = slamcorr(&[&["train", "--features", "dsml"][..], &pair, &["--out", s(&model), "--epochs", "3"]].concat());
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(model.is_file());

    let aces = freiburg("carmen/aces-corrected.log.gz");
    let other = dir.join("other");
    let o = slamcorr(&["slam", "--quiet", "--log", s(&bag), "--reference", s(&aces), "--out", s(&other)]);
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{stderr}");
    assert!(stderr.contains(s(&aces)) && stderr.contains("only 0 of its 440 poses"), "{stderr}");
    assert!(!other.exists(), "nothing written on bad input");
    std::fs::remove_dir_all(&dir).unwrap();
}
