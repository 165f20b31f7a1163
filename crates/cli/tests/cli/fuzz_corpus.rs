//! Every committed cargo-fuzz corpus file (`fuzz/corpus/<target>/`), replayed on stable Rust by
//! `cargo test`: what the fuzzers kept (the inputs that reached new code, the crashes they found
//! once) stays a regression test. Each input gives a value or an error that names the input,
//! never a panic; a corpus model that is accepted writes and reads back; a configuration that
//! validates runs the SLAM on two small scans. The properties the targets check beyond that live
//! in `fuzz/fuzz_targets/`.

use slamcorr_geom::{Pose2, Scan};
use slamcorr_io::log::bag::{BagLog, BagTopics};
use slamcorr_io::log::carmen::{parse_line, CarmenOptions};
use slamcorr_io::log::kitti_raw::{cut_velodyne, decode_velodyne, parse_kitti_stamp, parse_oxts, CutConfig};
use slamcorr_io::log::mcap::McapLog;
use slamcorr_io::relations::parse_relations;
use slamcorr_io::slam_run::parse_slam_toml;
use slamcorr_io::track::parse_track_toml;
use slamcorr_io::{npy, parse_trajectory, TrajectoryFormat};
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

/// `result` is Ok, or an error whose message starts with the name the input was given.
/// Reads each corpus input of a log reader's target to its end or its first error, which must
/// name the input.
fn replay_log<L: Iterator<Item = slamcorr_io::Result<slamcorr_io::LogRecord>>>(
    target: &str,
    name: &str,
    open: impl Fn(std::io::Cursor<Vec<u8>>, u64) -> slamcorr_io::Result<L>,
) {
    for (file, bytes) in corpus(target) {
        let len = bytes.len() as u64;
        match open(std::io::Cursor::new(bytes), len) {
            Ok(log) => {
                if let Some(err) = log.take(100_000).find(|r| r.is_err()) {
                    named(err, name, &file);
                }
            }
            Err(e) => named(Err::<(), _>(e), name, &file),
        }
    }
}

fn named<T, E: std::fmt::Display>(result: Result<T, E>, name: &str, file: &Path) {
    if let Err(e) = result {
        assert!(e.to_string().starts_with(name), "{}: error without the input's name: {e}", file.display());
    }
}

#[test]
fn trajectory_corpus() {
    for (file, bytes) in corpus("trajectory") {
        let Some((&pick, rest)) = bytes.split_first() else { continue };
        let Ok(text) = std::str::from_utf8(rest) else { continue };
        let format = TrajectoryFormat::ALL[usize::from(pick) % TrajectoryFormat::ALL.len()];
        named(parse_trajectory(text, Path::new("fuzz.traj"), format), "fuzz.traj", &file);
    }
}

#[test]
fn text_parsers_corpus() {
    for (file, bytes) in corpus("relations") {
        let Ok(text) = std::str::from_utf8(&bytes) else { continue };
        named(parse_relations(text, Path::new("fuzz.relations")), "fuzz.relations", &file);
    }
    for (file, bytes) in corpus("track_toml") {
        let Ok(text) = std::str::from_utf8(&bytes) else { continue };
        named(parse_track_toml(text, Path::new("track.toml")), "track.toml", &file);
    }
    for (file, bytes) in corpus("slam_toml") {
        let Ok(text) = std::str::from_utf8(&bytes) else { continue };
        named(parse_slam_toml(text, Path::new("slam.toml")), "slam.toml", &file);
    }
    for (file, bytes) in corpus("oxts") {
        let Ok(text) = std::str::from_utf8(&bytes) else { continue };
        named(parse_oxts(text, Path::new("fuzz.oxts")), "fuzz.oxts", &file);
        text.lines().for_each(|l| drop(parse_kitti_stamp(l)));
    }
    let options = CarmenOptions::default();
    for (_, bytes) in corpus("carmen_line") {
        let Ok(text) = std::str::from_utf8(&bytes) else { continue };
        text.lines().for_each(|l| drop(parse_line(l, &options)));
    }
}

#[test]
fn binary_parsers_corpus() {
    for (file, bytes) in corpus("npy") {
        named(npy::decode::<f32>(&bytes, Path::new("fuzz.npy")), "fuzz.npy", &file);
        named(npy::decode::<f64>(&bytes, Path::new("fuzz.npy")), "fuzz.npy", &file);
    }
    for (file, bytes) in corpus("velodyne_bin") {
        let points = decode_velodyne(&bytes, Path::new("fuzz.bin"));
        if let Ok(p) = &points {
            drop(cut_velodyne(p, 0.0, &CutConfig::default()));
        }
        named(points, "fuzz.bin", &file);
    }
    let topics = BagTopics::default();
    replay_log("bag_records", "fuzz.bag", |r, len| BagLog::from_reader(r, Path::new("fuzz.bag"), len, &topics));
    replay_log("mcap_records", "fuzz.mcap", |r, len| McapLog::from_reader(r, Path::new("fuzz.mcap"), len, &topics));
}
