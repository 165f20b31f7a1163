//! Arguments and SLAM configurations that would panic, abort on allocation, start thousands of
//! threads or run for minutes are refused up front: exit 2, no panic, and a message naming the
//! flag or the configuration field (and the file it came from). Every case runs in well under a
//! second, because nothing is allocated or started before the check.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

use slamcorr_geom::{Pose2, Scan};
use slamcorr_io::log::bag::Compression;
use slamcorr_io::log::bag_write::write_bag;
use slamcorr_io::LogRecord;

fn dir() -> PathBuf {
    let d = std::env::temp_dir().join(format!("slamcorr-hardening-limits-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// A two-scan bag: a robot in a 4 m square room.
fn tiny_bag() -> PathBuf {
    let path = dir().join("room.bag");
    if !path.is_file() {
        let n = 360;
        let ranges: Vec<f32> = (0..n)
            .map(|i| {
                let a = -std::f64::consts::PI + i as f64 * std::f64::consts::TAU / n as f64;
                (2.0 / a.cos().abs().max(a.sin().abs())) as f32
            })
            .collect();
        let scan = |t: f64| Scan {
            stamp_s: t,
            angle_min_rad: -std::f64::consts::PI,
            angle_increment_rad: std::f64::consts::TAU / n as f64,
            range_min_m: 0.1,
            range_max_m: 30.0,
            ranges_m: ranges.clone(),
            time_offsets_s: None,
            robot_from_sensor: Pose2::identity(),
        };
        write_bag(&path, &[LogRecord::Scan(scan(1.0)), LogRecord::Scan(scan(1.1))], Compression::None).unwrap();
    }
    path
}

/// Runs `slamcorr args`; asserts exit 2 within 10 s, no panic, and every one of `names` in the
/// message.
fn refused(args: &[&str], names: &[&str]) {
    let started = Instant::now();
    let out = Command::new(env!("CARGO_BIN_EXE_slamcorr")).args(args).current_dir(dir()).output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{args:?}: {stderr}");
    assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
    for name in names {
        assert!(stderr.contains(name), "{args:?}: {name:?} not in {stderr}");
    }
    assert!(started.elapsed() < Duration::from_secs(10), "{args:?} took {:?}", started.elapsed());
}

fn slam(extra: &[&str], names: &[&str]) {
    let bag = tiny_bag();
    let out = dir().join("run");
    let args =
        [&["slam", "--quiet", "--log", bag.to_str().unwrap(), "--out", out.to_str().unwrap()][..], extra].concat();
    refused(&args, names);
    assert!(!out.join("trajectory.tum").exists(), "{extra:?}: a run was written");
}

#[test]
fn slam_repeat_that_overflows_or_exceeds_the_frame_bound() {
    slam(&["--max-scans", "2", "--repeat", "18446744073709551615"], &["--repeat"]);
    slam(&["--repeat", "1000000000"], &["--repeat"]);
    slam(&["--repeat", "0"], &["--repeat"]);
    // Within the flag's range, but 2 scans × 600000 replays is 1.2 million frames.
    slam(&["--repeat", "600000"], &["--repeat 600000", "2 scans", "1000000 frames"]);
}

#[test]
fn slam_threads_every_and_map_size_out_of_range() {
    slam(&["--threads", "18446744073709551615"], &["--threads"]);
    slam(&["--threads", "257"], &["--threads", "1..=256"]);
    slam(&["--threads", "0"], &["--threads"]);
    slam(&["--every", "0"], &["--every"]);
    slam(&["--map-max-px", "100000000"], &["--map-max-px"]);
}

/// Writes a SLAM configuration file and expects it refused naming the file and `field`.
fn config_refused(name: &str, toml: &str, field: &str, why: &str) {
    let path = dir().join(name);
    std::fs::write(&path, toml).unwrap();
    slam(&["--config", path.to_str().unwrap()], &[path.to_str().unwrap(), field, why]);
}

#[test]
fn slam_configurations_that_would_take_gigabytes_or_minutes() {
    // A 1 mm cell: a 64192-cell window, 66 GB.
    config_refused(
        "mm.toml",
        "[grid]\ncell_size_m = 0.001\n[candidates]\nposition_step_m = 0.001\n[field]\nsigma_m = 0.002\n",
        "grid.cell_size_m",
        "GB",
    );
    config_refused("margin.toml", "[grid]\nwindow_margin_m = 1e12\n", "grid.window_margin_m", "GB");
    config_refused("range.toml", "[grid]\nmax_range_m = 5000.0\n", "grid.max_range_m", "GB");
    // 101 × 101 positions × 719 headings = 7334519 candidates on every beam of every scan.
    config_refused(
        "coarse.toml",
        "[coarse]\nradius = 50\nheading_count = 719\nheading_step_deg = 0.5\n",
        "coarse.heading_count",
        "7334519 candidates",
    );
    // 289 positions × 3001 headings.
    config_refused(
        "fine.toml",
        "[candidates]\nlayout = \"square\"\nradius = 8\nheading_count = 3001\nheading_step_deg = 0.01\n",
        "candidates.heading_count",
        "867289 candidates",
    );
    config_refused(
        "step.toml",
        "[candidates]\nposition_step_m = 1000.0\n",
        "candidates.position_step_m",
        "at most one tile",
    );
}

#[test]
fn bench_sizes_out_of_range() {
    refused(&["bench", "sim", "--frames", "0"], &["--frames"]);
    refused(&["bench", "sim", "--frames", "100000000000"], &["--frames"]);
    refused(&["bench", "sim", "--repeats", "0"], &["--repeats"]);
    refused(&["bench", "slam", "--runs", "0"], &["--runs"]);
    refused(&["bench", "slam", "--runs", "18446744073709551615"], &["--runs"]);
    refused(&["bench", "correct", "--frames", "0"], &["--frames"]);
    refused(&["bench", "correct", "--frames", "1000000000"], &["--frames"]);
    refused(&["bench", "correct", "--reps", "0"], &["--reps"]);
    refused(&["bench", "correct", "--epochs", "1000000000"], &["--epochs"]);
}

#[test]
fn training_sizes_and_job_counts_out_of_range() {
    let train = |extra: &[&str], name: &str| {
        let args =
            [&["train", "--features", "ds", "--gt", "gt.tum", "--est", "est.tum", "--out", "m.safetensors"][..], extra]
                .concat();
        refused(&args, &[name]);
        assert!(!Path::new(&dir().join("m.safetensors")).exists());
    };
    train(&["--members", "0"], "--members");
    train(&["--members", "100000"], "--members");
    train(&["--epochs", "0"], "--epochs");
    train(&["--epochs", "18446744073709551615"], "--epochs");
    train(&["--polish", "1000000000"], "--polish");
    train(&["--batch", "0"], "--batch");
    train(&["--batch", "18446744073709551615"], "--batch");
    train(&["--lbfgs-memory", "1000000000"], "--lbfgs-memory");
    refused(&["simulate", "--protocol", "paper", "--out", "p", "--jobs", "100000"], &["--jobs"]);
    refused(&["simulate", "--protocol", "paper", "--out", "p", "--jobs", "0"], &["--jobs"]);
    refused(&["experiment", "--out", "e", "--jobs", "18446744073709551615"], &["--jobs"]);
    refused(&["simulate", "--world", "city", "--length-m", "1e9", "--out", "t"], &["length_m"]);
}
