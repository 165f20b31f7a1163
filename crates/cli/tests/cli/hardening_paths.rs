//! Names read from an input file never lead an output outside its directory: `slamcorr report
//! EXP` builds `figures/<name>-paths.png` (and reads `tracks/<split>/<name>`, `slam/<name>`) from
//! the keys of `EXP/results.json`; a key or split that is not one plain file name (`../../x`,
//! `/abs`, `a/b`, `..`) exits 2 naming `results.json` and the key, and nothing is written
//! anywhere. The same experiment layout with a plain name is reported (exit 0), so the refusal
//! is the name's alone.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

use slamcorr_report::{Results, TrackInfo};

/// Every path under `dir`, sorted (the listing compared before and after a run).
fn listing(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut todo = vec![dir.to_path_buf()];
    while let Some(d) = todo.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                todo.push(p.clone());
            }
            out.push(p);
        }
    }
    out.sort();
    out
}

/// A straight 20-pose TUM path along x, `dy` off the axis.
fn tum(dy: f64) -> String {
    (0..20).map(|i| format!("{} {} {dy} 0 0 0 0 1\n", i as f64 * 0.1, i as f64 * 0.5)).collect()
}

fn write(path: &Path, text: &str) {
    std::fs::create_dir_all(path.parent().unwrap()).unwrap();
    std::fs::write(path, text).unwrap();
}

/// `root/exp`, an experiment directory whose results.json has one track `name` of `split`, with
/// its ground truth, SLAM and +dSML trajectories where `tracks/<split>/<name>`, `slam/<name>` and
/// `corrected/<name>` lead (for a traversing name: outside `exp`).
fn experiment(case: &str, name: &str, split: &str) -> (PathBuf, PathBuf) {
    let root = std::env::temp_dir().join(format!("slamcorr-hardening-paths-{}-{case}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    let exp = root.join("exp");
    for d in ["figures", "slam", "corrected"] {
        std::fs::create_dir_all(exp.join(d)).unwrap();
    }
    std::fs::create_dir_all(exp.join("tracks").join("test")).unwrap();
    if !name.starts_with('/') {
        write(&exp.join("tracks").join(split).join(name).join("groundtruth.tum"), &tum(0.0));
        write(&exp.join("slam").join(name).join("trajectory.tum"), &tum(0.01));
        write(&exp.join("corrected").join(name).join("dsml.tum"), &tum(0.005));
    }
    let info = TrackInfo { split: split.into(), frames: 20, length_m: 9.5, paper_table: None };
    let results = Results {
        format_version: 2,
        scale: "tiny".into(),
        track_info: BTreeMap::from([(name.to_string(), info)]),
        ..Results::default()
    };
    write(&exp.join("results.json"), &serde_json::to_string_pretty(&results).unwrap());
    // A finished experiment: its manifest.toml (written by hand) lists results.json with its size.
    let size = std::fs::metadata(exp.join("results.json")).unwrap().len();
    write(
        &exp.join("manifest.toml"),
        &format!("format = \"slamcorr-manifest\"\nversion = 1\n\n[files]\n\"results.json\" = {size}\n"),
    );
    (root, exp)
}

fn report(exp: &Path) -> (Option<i32>, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_slamcorr")).arg("report").arg(exp).output().unwrap();
    (out.status.code(), String::from_utf8_lossy(&out.stderr).into_owned())
}

#[test]
fn a_plain_track_name_is_reported_inside_the_experiment() {
    let (root, exp) = experiment("plain", "city-01", "test");
    let (code, stderr) = report(&exp);
    assert_eq!(code, Some(0), "{stderr}");
    assert!(exp.join("figures/city-01-paths.png").is_file());
    assert!(exp.join("figures/city-01-errors.png").is_file());
    assert!(exp.join("report.md").is_file());
    let _ = std::fs::remove_dir_all(root);
}

#[test]
fn names_that_leave_the_experiment_are_refused_and_nothing_is_written() {
    for (case, name, split, key) in [
        // figures/../../evil-paths.png is root/evil-paths.png; its inputs are laid out there.
        ("up", "../../evil", "test", "track_info key \"../../evil\""),
        ("up-one", "../evil", "test", "track_info key \"../evil\""),
        ("abs", "/tmp/slamcorr-evil", "test", "track_info key \"/tmp/slamcorr-evil\""),
        ("sub", "a/b", "test", "track_info key \"a/b\""),
        ("dotdot", "..", "test", "track_info key \"..\""),
        ("empty", "", "test", "track_info key \"\""),
        ("split", "city-01", "../..", "track_info.city-01.split \"../..\""),
    ] {
        let (root, exp) = experiment(case, name, split);
        let before = listing(&root);
        let (code, stderr) = report(&exp);
        assert_eq!(code, Some(2), "{case}: {stderr}");
        assert!(!stderr.contains("panicked"), "{case}: {stderr}");
        assert!(stderr.contains(&format!("{}: {key}", exp.join("results.json").display())), "{case}: {stderr}");
        assert_eq!(listing(&root), before, "{case}: files were written");
        assert!(!Path::new("/tmp/slamcorr-evil-paths.png").exists());
        let _ = std::fs::remove_dir_all(root);
    }
}
