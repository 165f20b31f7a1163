//! The committed cargo-fuzz corpora of the model file and the SLAM configuration
//! (`fuzz/corpus/{model_file,slam_config}/`), replayed on stable Rust by `cargo test` (the `io`
//! parsers' corpora are replayed in `crates/io/tests/fuzz_corpus.rs`): each input is refused with
//! an error or accepted whole, never a panic. A corpus model that is accepted writes and reads
//! back; a configuration that validates runs the SLAM on two small scans.

use slamcorr_geom::{Pose2, Scan};
use slamcorr_learn::Model;
use slamcorr_slam::{Slam, SlamConfig};
use std::path::{Path, PathBuf};

fn corpus(target: &str) -> Vec<(PathBuf, Vec<u8>)> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz/corpus").join(target);
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap_or_else(|e| panic!("{}: {e}", dir.display()))
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_file())
        .collect();
    files.sort();
    assert!(!files.is_empty(), "{}: no corpus files", dir.display());
    files.into_iter().map(|p| (p.clone(), std::fs::read(&p).unwrap())).collect()
}

#[test]
fn model_file_corpus() {
    let mut accepted = 0;
    for (file, bytes) in corpus("model_file") {
        // Outside a fuzzing build the checksum is checked: mutated files are refused by it.
        if let Ok(model) = Model::from_bytes(&bytes) {
            let again = model.to_bytes().unwrap_or_else(|e| panic!("{}: {e}", file.display()));
            Model::from_bytes(&again).unwrap_or_else(|e| panic!("{}: {e}", file.display()));
            accepted += 1;
        }
    }
    // The two seeds are models written by `slamcorr train`.
    assert!(accepted >= 2, "{accepted} corpus models accepted");
}

#[test]
fn slam_config_corpus() {
    let mut ran = 0;
    for (file, bytes) in corpus("slam_config") {
        let Ok(text) = std::str::from_utf8(&bytes) else { continue };
        let Ok(cfg) = toml::from_str::<SlamConfig>(text) else { continue };
        let Ok(mut slam) = Slam::new(cfg) else { continue };
        for (k, x) in [0.0, 0.2].into_iter().enumerate() {
            let scan = Scan {
                stamp_s: 0.1 * k as f64,
                angle_min_rad: -std::f64::consts::FRAC_PI_2,
                angle_increment_rad: std::f64::consts::PI / 90.0,
                range_min_m: 0.1,
                range_max_m: 30.0,
                ranges_m: (0..90).map(|b| 5.0 + (b % 7) as f32 * 0.3).collect(),
                time_offsets_s: None,
                robot_from_sensor: Pose2::new(0.0, 0.0, 0.0),
            };
            if let Err(e) = slam.process(&scan, Some(&Pose2::new(x, 0.0, 0.0))) {
                panic!("{}: a valid configuration failed on a valid scan: {e}", file.display());
            }
        }
        ran += 1;
    }
    assert!(ran >= 1, "no corpus configuration validated");
}
