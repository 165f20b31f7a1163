//! The SLAM run directory: what the writer writes the reader reads back bit for bit; the
//! layout survives `slam.toml`; bad directories are errors naming the file.

use serde::Serialize;
use slamcorr_geom::{CandidateLayout, CandidateOrder, Pose2};
use slamcorr_io::{read_slam_run, SlamRunWriter};
use std::path::{Path, PathBuf};

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("slamcorr-run-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

#[derive(Serialize)]
struct Config {
    cell_m: f64,
    threads: usize,
}

/// Three frames over a 3-position × 3-heading layout, distributions 1/9 ... with a peak.
fn write_run(dir: &Path, stamps: [f64; 3]) -> (CandidateLayout, Vec<Vec<f32>>) {
    let layout = CandidateLayout {
        positions: vec![[0, -1], [0, 0], [0, 1]],
        headings: vec![-1, 0, 1],
        position_step_m: 0.05,
        heading_step_rad: 0.1f64.to_radians(),
        order: CandidateOrder::HeadingMajor,
    };
    let rows: Vec<Vec<f32>> = (0..3).map(|t| (0..9).map(|k| if k == 4 + t { 0.5 } else { 0.0625 }).collect()).collect();
    let mut w = SlamRunWriter::create(dir, 3, &layout).unwrap();
    for (t, row) in rows.iter().enumerate() {
        let pose = Pose2::new(t as f64 * 0.5, 0.1 * t as f64, 0.01 * t as f64);
        w.push(stamps[t], pose, Some(Pose2::new(t as f64, 0.0, 0.0)), row).unwrap();
        w.push_reference(Pose2::new(t as f64 * 0.5, 0.0, 0.0));
        w.memory_sample(t, 1000 + t as u64, 64);
    }
    let done = w.finish("a test log", &Config { cell_m: 0.05, threads: 1 }, b"PNG bytes").unwrap();
    assert_eq!(done.resorted, stamps.windows(2).any(|w| w[1] <= w[0]));
    (layout, rows)
}

#[test]
fn written_run_reads_back() {
    let dir = scratch("roundtrip");
    let (layout, rows) = write_run(&dir, [10.0, 10.1, 10.2]);
    let run = read_slam_run(&dir, true).unwrap();
    assert_eq!(run.layout.as_ref(), Some(&layout));
    assert_eq!(run.input.as_deref(), Some("a test log"));
    assert_eq!(run.trajectory.stamps(), &[10.0, 10.1, 10.2]);
    let reference = run.reference.as_ref().expect("reference.tum");
    assert_eq!(reference.stamps(), run.trajectory.stamps());
    assert!((reference.poses()[2].x - 1.0).abs() < 1e-9 && reference.poses()[2].y == 0.0);
    assert!((run.trajectory.poses()[2].x - 1.0).abs() < 1e-9 && (run.trajectory.poses()[2].theta - 0.02).abs() < 1e-9);
    let l = run.likelihoods.unwrap();
    assert_eq!(l.candidates, 9);
    assert_eq!(l.values, rows.concat());
    // Without likelihoods asked for, they are not read.
    assert!(read_slam_run(&dir, false).unwrap().likelihoods.is_none());
    let meta = std::fs::read_to_string(dir.join("slam.toml")).unwrap();
    assert!(meta.contains("order = \"heading_major\""), "{meta}");
    assert!(meta.contains("heading_offsets_deg = [-0.1, 0.0, 0.1]"), "{meta}");
    assert!(meta.contains("[config]\ncell_m = 0.05\nthreads = 1"), "{meta}");
    assert_eq!(
        std::fs::read_to_string(dir.join("memory.csv")).unwrap(),
        "frame,rss_kb,map_bytes\n0,1000,64\n1,1001,64\n2,1002,64\n"
    );
    assert!(dir.join("odometry.tum").is_file() && dir.join("map.png").is_file());
    assert!(!dir.join("frame_stamps.txt").exists());
    // No temporary file is left behind.
    let names: Vec<String> =
        std::fs::read_dir(&dir).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into_owned()).collect();
    assert!(names.iter().all(|n| !n.ends_with(".tmp")), "{names:?}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn unsorted_stamps_sort_the_trajectory_and_refuse_the_likelihood_pairing() {
    let dir = scratch("unsorted");
    write_run(&dir, [10.0, 9.5, 10.2]);
    assert_eq!(std::fs::read_to_string(dir.join("frame_stamps.txt")).unwrap(), "10.000000\n9.500000\n10.200000\n");
    let run = read_slam_run(&dir, false).unwrap();
    assert_eq!(run.trajectory.stamps(), &[9.5, 10.0, 10.2]);
    let err = read_slam_run(&dir, true).unwrap_err().to_string();
    assert!(err.contains("frame_stamps.txt") && err.contains("cannot be paired"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_directories_name_the_file() {
    let dir = scratch("bad");
    write_run(&dir, [1.0, 2.0, 3.0]);
    // A truncated file: the manifest names it and says the directory is incomplete.
    let l = std::fs::read(dir.join("likelihoods.npy")).unwrap();
    std::fs::write(dir.join("likelihoods.npy"), &l[..l.len() - 4]).unwrap();
    let err = read_slam_run(&dir, false).unwrap_err().to_string();
    assert!(
        err.contains("likelihoods.npy") && err.contains("manifest.toml lists") && err.contains("incomplete"),
        "{err}"
    );
    std::fs::remove_file(dir.join("map.png")).unwrap();
    std::fs::write(dir.join("likelihoods.npy"), &l).unwrap();
    let err = read_slam_run(&dir, false).unwrap_err().to_string();
    assert!(err.contains("map.png: missing") && err.contains("incomplete"), "{err}");
    // Without a manifest (made by hand), each file is checked against the others.
    std::fs::remove_file(dir.join("manifest.toml")).unwrap();
    let meta = std::fs::read_to_string(dir.join("slam.toml")).unwrap();
    let cases = [
        ("order = \"heading_major\"", "order = \"diagonal\"", "candidates.order \"diagonal\""),
        ("count = 9", "count = 10", "count 10"),
        ("heading_offsets_deg = [-0.1, 0.0, 0.1]", "heading_offsets_deg = [-0.1, 0.05, 0.1]", "not a whole number"),
        ("position_step_m = 0.05", "position_step_m = -0.05", "position_step_m -0.05"),
        ("frames = 3", "frames = \"three\"", "slam.toml:"),
    ];
    for (from, to, expect) in cases {
        assert!(meta.contains(from), "{from}");
        std::fs::write(dir.join("slam.toml"), meta.replace(from, to)).unwrap();
        let err = read_slam_run(&dir, false).map(|_| ()).unwrap_err().to_string();
        assert!(err.contains("slam.toml") && err.contains(expect), "{to}: {err}");
    }
    std::fs::write(dir.join("slam.toml"), &meta).unwrap();
    // Likelihoods of another shape than the trajectory's.
    let l = slamcorr_io::npy::encode(&[2, 9], &[0.1f32; 18]);
    std::fs::write(dir.join("likelihoods.npy"), l).unwrap();
    let err = read_slam_run(&dir, true).unwrap_err().to_string();
    assert!(err.contains("likelihoods.npy") && err.contains("2 likelihood rows for the 3 poses"), "{err}");
    std::fs::remove_file(dir.join("likelihoods.npy")).unwrap();
    let err = read_slam_run(&dir, true).unwrap_err().to_string();
    assert!(err.contains("likelihoods.npy") && err.contains("missing"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}
