//! The track directory: round trip, the checks on read, and numpy reading what we write.

use slamcorr_geom::{Pose2, Scan, Trajectory};
use slamcorr_io::{read_track, write_track, Track, TrackMeta};
use std::path::PathBuf;
use std::process::Command;

fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("slamcorr-track-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

fn track(frames: usize, beams: usize, offsets: bool) -> Track {
    let scans = (0..frames)
        .map(|f| Scan {
            stamp_s: 100.0 + 0.1 * f as f64,
            angle_min_rad: -std::f64::consts::PI,
            angle_increment_rad: 2.0 * std::f64::consts::PI / beams as f64,
            range_min_m: 0.5,
            range_max_m: 120.0,
            ranges_m: (0..beams).map(|b| if b == 1 { f32::NAN } else { (f * 1000 + b) as f32 * 0.01 }).collect(),
            time_offsets_s: offsets.then(|| (0..beams).map(|b| b as f32 * 2.5e-5).collect()),
            robot_from_sensor: Pose2::new(0.81, 0.0, 0.0),
        })
        .collect::<Vec<_>>();
    let stamps: Vec<f64> = scans.iter().map(|s| s.stamp_s).collect();
    let gt = Trajectory::new(
        stamps.clone(),
        (0..frames).map(|f| Pose2::new(f as f64, 0.5 * f as f64, 0.01 * f as f64)).collect(),
    );
    Track {
        meta: TrackMeta {
            sensor: "hdl64-cut".into(),
            rate_hz: 10.0,
            source: "test".into(),
            seed: Some(42),
            extra: [("world".to_string(), "city".to_string())].into_iter().collect(),
        },
        scans,
        ground_truth: Some(gt.clone()),
        odometry: Some(gt),
    }
}

/// The ranges compare with NaN = NaN.
fn same_bits(a: &Track, b: &Track) -> bool {
    a.scans.len() == b.scans.len()
        && a.scans.iter().zip(&b.scans).all(|(x, y)| {
            x.ranges_m.iter().map(|r| r.to_bits()).eq(y.ranges_m.iter().map(|r| r.to_bits()))
                && x.time_offsets_s == y.time_offsets_s
                && x.stamp_s == y.stamp_s
                && x.angle_increment_rad == y.angle_increment_rad
                && x.robot_from_sensor == y.robot_from_sensor
        })
}

#[test]
fn track_round_trips_with_and_without_time_offsets() {
    for offsets in [true, false] {
        let dir = tmp(&format!("rt-{offsets}"));
        let t = track(5, 7, offsets);
        write_track(&dir, &t).unwrap();
        assert_eq!(dir.join("time_offsets.npy").exists(), offsets);
        let back = read_track(&dir).unwrap();
        assert!(same_bits(&t, &back));
        assert_eq!(back.meta, t.meta);
        assert_eq!(back.ground_truth.as_ref().unwrap().stamps(), t.ground_truth.as_ref().unwrap().stamps());
        let (p, q) = (back.odometry.unwrap().poses()[4], t.odometry.unwrap().poses()[4]);
        assert!((p.x - q.x).abs() < 1e-12 && (p.theta - q.theta).abs() < 1e-12);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

#[test]
fn read_checks_shapes_and_counts() {
    let dir = tmp("bad");
    write_track(&dir, &track(4, 3, false)).unwrap();
    std::fs::write(dir.join("times.txt"), "1\n2\n3\n").unwrap();
    // The manifest says first that the directory is not what was written.
    let e = read_track(&dir).unwrap_err().to_string();
    assert!(e.contains("times.txt: 6 bytes, manifest.toml lists") && e.contains("incomplete"), "{e}");
    // Without one (a directory made by hand), the files are checked against each other.
    std::fs::remove_file(dir.join("manifest.toml")).unwrap();
    let e = read_track(&dir).unwrap_err().to_string();
    assert!(e.ends_with("times.txt: 3 stamps for the 4 frames of track.toml"), "{e}");
    slamcorr_io::npy::write(&dir.join("scans.npy"), &[4, 2], &[0f32; 8]).unwrap();
    let e = read_track(&dir).unwrap_err().to_string();
    assert!(e.ends_with("scans.npy: shape [4, 2], track.toml says (4, 3)"), "{e}");
    std::fs::write(dir.join("track.toml"), "[track]\nformat_version = 1\nsensor = 3\n").unwrap();
    let e = read_track(&dir).unwrap_err().to_string();
    assert!(e.contains("track.toml:3: "), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_rewrite_replaces_the_whole_directory() {
    let dir = tmp("rewrite");
    write_track(&dir, &track(5, 7, true)).unwrap();
    assert!(dir.join("odometry.tum").exists() && dir.join("time_offsets.npy").exists());
    let mut t = track(4, 3, false);
    t.odometry = None;
    write_track(&dir, &t).unwrap();
    assert!(!dir.join("odometry.tum").exists() && !dir.join("time_offsets.npy").exists());
    assert_eq!(read_track(&dir).unwrap().scans.len(), 4);
    let parent: Vec<_> = std::fs::read_dir(dir.parent().unwrap())
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .filter(|n| n.contains(&*dir.file_name().unwrap().to_string_lossy()) && n.starts_with('.'))
        .collect();
    assert!(parent.is_empty(), "temporaries left: {parent:?}");
    // A directory holding something else is not replaced.
    std::fs::write(dir.join("notes.txt"), "mine").unwrap();
    let e = write_track(&dir, &t).unwrap_err().to_string();
    assert!(e.contains("notes.txt") && e.contains("nothing written"), "{e}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn write_refuses_mixed_geometry() {
    let mut t = track(3, 4, false);
    t.scans[2].ranges_m.push(1.0);
    let e = write_track(&tmp("mixed"), &t).unwrap_err().to_string();
    assert!(e.contains("scan 2 differs from scan 0"), "{e}");
}

/// A python3 with numpy: `SLAMCORR_PYTHON`, else `python3`; panics (never skips) when neither has it.
fn python_with_numpy() -> PathBuf {
    let candidates = [std::env::var_os("SLAMCORR_PYTHON").map(PathBuf::from), Some("python3".into())];
    let tried: Vec<PathBuf> = candidates.into_iter().flatten().collect();
    tried
        .iter()
        .find(|p| Command::new(p).args(["-c", "import numpy"]).output().is_ok_and(|o| o.status.success()))
        .cloned()
        .unwrap_or_else(|| {
            panic!(
                "no python with numpy (tried {tried:?}): this test checks that numpy reads the track \
                 directory. Make one and point SLAMCORR_PYTHON at it, as .ci/run does: \
                 `python3 -m venv /tmp/slamcorr-ci-venv && /tmp/slamcorr-ci-venv/bin/python -m pip install numpy`, \
                 then SLAMCORR_PYTHON=/tmp/slamcorr-ci-venv/bin/python cargo test"
            )
        })
}

#[test]
fn numpy_loads_the_scans_and_time_offsets() {
    let python = python_with_numpy();
    let dir = tmp("numpy");
    let t = track(6, 5, true);
    write_track(&dir, &t).unwrap();
    let script = "import numpy as np, sys\n\
        d = sys.argv[1]\n\
        s = np.load(d + '/scans.npy'); o = np.load(d + '/time_offsets.npy')\n\
        print(s.dtype, s.shape, o.dtype, o.shape, int(np.isnan(s).sum()), repr(float(s[3, 4])), repr(float(o[0, 4])))\n";
    let out = Command::new(&python).args(["-c", script]).arg(&dir).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let got = String::from_utf8_lossy(&out.stdout).to_string();
    let tokens: Vec<&str> = got.split_whitespace().collect();
    assert_eq!(tokens[..7], ["float32", "(6,", "5)", "float32", "(6,", "5)", "6"], "{got}");
    // numpy widens the f32 to a Python float: the exact f64 of the f32 we wrote.
    let value: f64 = tokens[7].parse().unwrap();
    assert_eq!(value, t.scans[3].ranges_m[4] as f64, "{got}");
    let offset: f64 = tokens[8].parse().unwrap();
    assert_eq!(offset, t.scans[0].time_offsets_s.as_ref().unwrap()[4] as f64, "{got}");
    std::fs::remove_dir_all(&dir).unwrap();
}
