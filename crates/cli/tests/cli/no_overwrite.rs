//! No command overwrites one of its inputs: an output path equal to an input path, however
//! spelled (`P`, `./P`, a link), exits 2 naming both, and the input keeps its bytes.

use std::path::{Path, PathBuf};
use std::process::Command;

fn shared_data(rel: &str) -> PathBuf {
    crate::pinned_figures::shared_data().join(rel)
}

/// Runs `slamcorr args` in `dir`; asserts exit 2, a message naming `victim` as an output that is
/// also an input, and `victim` unchanged.
fn refused(dir: &Path, args: &[&str], victim: &str) {
    let before = std::fs::read(dir.join(victim)).ok();
    let out = Command::new(env!("CARGO_BIN_EXE_slamcorr")).args(args).current_dir(dir).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
    assert!(stderr.contains("the output is also an input"), "{args:?}: {stderr}");
    assert_eq!(std::fs::read(dir.join(victim)).ok(), before, "{args:?}: {victim} changed");
}

#[test]
fn an_output_that_is_an_input_is_refused_and_the_input_kept() {
    let dir = std::env::temp_dir().join(format!("slamcorr-no-overwrite-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(dir.join("track")).unwrap();
    for (from, to) in [
        ("kitti/poses/04.txt", "gt.txt"),
        ("kitti/simple_online/04.txt", "est.txt"),
        ("freiburg/bags/mit-csail.orig.bag", "log.bag"),
    ] {
        std::fs::copy(shared_data(from), dir.join(to)).unwrap();
    }
    let k = ["--format", "kitti"];
    refused(&dir, &[&["eval"][..], &k, &["--gt", "gt.txt", "--est", "est.txt", "--json", "gt.txt"]].concat(), "gt.txt");
    refused(
        &dir,
        &[&["eval"][..], &k, &["--gt", "gt.txt", "--est", "est.txt", "--json", "./est.txt"]].concat(),
        "est.txt",
    );
    refused(
        &dir,
        &[&["train", "--features", "ds"][..], &k, &["--gt", "gt.txt", "--est", "est.txt", "--out", "gt.txt"]].concat(),
        "gt.txt",
    );
    refused(&dir, &["info", "log.bag", "--json", "log.bag"], "log.bag");
    refused(
        &dir,
        &["convert", "--in", "est.txt", "--in-format", "kitti", "--out", "./est.txt", "--out-format", "tum"],
        "est.txt",
    );
    refused(&dir, &["slam", "--log", "log.bag", "--out", "log.bag"], "log.bag");
    refused(&dir, &["slam", "--track", "track", "--out", "./track/"], "gt.txt");
    // A run directory's manifest is read with the run (it must match its files).
    std::fs::create_dir_all(dir.join("run")).unwrap();
    std::fs::write(dir.join("run/manifest.toml"), "format = \"slamcorr-manifest\"\nversion = 1\n").unwrap();
    refused(
        &dir,
        &["correct", "--model", "m.model", "--run", "run", "--out", "run/manifest.toml"],
        "run/manifest.toml",
    );
    refused(
        &dir,
        &["train", "--features", "dsml", "--gt", "gt.txt", "--run", "./run", "--out", "run/manifest.toml"],
        "run/manifest.toml",
    );
    #[cfg(unix)]
    {
        std::os::unix::fs::symlink(dir.join("est.txt"), dir.join("link.txt")).unwrap();
        refused(
            &dir,
            &["correct", "--model", "m.model", "--format", "kitti", "--est", "est.txt", "--out", "link.txt"],
            "est.txt",
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
