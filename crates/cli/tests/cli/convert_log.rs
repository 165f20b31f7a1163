//! `slamcorr convert` on laser logs: bag -> CARMEN (plain, gzip) -> the same records; bag and
//! CARMEN -> track directory.

use slamcorr_io::{read_log, read_track, LaserLog, LogOptions, LogSummary};
use std::path::{Path, PathBuf};
use std::process::Command;

fn data() -> PathBuf {
    crate::pinned_figures::shared_data().join("freiburg")
}

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("slamcorr-convert-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

fn convert(input: &Path, output: &Path) {
    let out = Command::new(env!("CARGO_BIN_EXE_slamcorr"))
        .arg("convert")
        .arg("--in")
        .arg(input)
        .arg("--out")
        .arg(output)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
}

#[test]
fn mit_csail_bag_to_carmen_keeps_every_scan_and_odometry() {
    let bag = data().join("bags/mit-csail.orig.bag");
    let clf = tmp("mit.clf");
    convert(&bag, &clf);
    let a = read_log(&bag, &LogOptions::default()).unwrap();
    let b = read_log(&clf, &LogOptions::default()).unwrap();
    assert_eq!(a.scans.len(), b.scans.len());
    for (x, y) in a.scans.iter().zip(&b.scans) {
        assert_eq!(x.stamp_s, y.stamp_s);
        assert_eq!(x.ranges_m, y.ranges_m);
        assert_eq!((x.range_min_m, x.range_max_m), (y.range_min_m, y.range_max_m));
        // 361 beams over 180° is the FLASER convention: written as FLASER, read back on the
        // exact convention (the bag's f32 angles differ from it by < 1e-7 rad).
        assert!(
            (x.angle_min_rad - y.angle_min_rad).abs() < 1e-7
                && (x.angle_increment_rad - y.angle_increment_rad).abs() < 1e-9
        );
    }
    assert_eq!(a.odometry.len(), b.odometry.len());
    for (x, y) in a.odometry.iter().zip(&b.odometry) {
        assert_eq!(
            (x.stamp_s, x.odom_from_robot.x, x.odom_from_robot.y),
            (y.stamp_s, y.odom_from_robot.x, y.odom_from_robot.y)
        );
        assert!((x.odom_from_robot.theta - y.odom_from_robot.theta).abs() < 1e-12);
    }
}

#[test]
fn intel_bag_to_gzip_carmen_keeps_counts_angles_and_backward_steps() {
    let gz = tmp("intel.log.gz");
    convert(&data().join("bags/intel.orig.bag"), &gz);
    assert_eq!(&std::fs::read(&gz).unwrap()[..2], &[0x1f, 0x8b]);
    let s = LogSummary::of(LaserLog::open(&gz, &LogOptions::default()).unwrap()).unwrap();
    assert_eq!(
        (s.format.as_str(), s.scans, s.beams_min, s.odometry, s.backward_steps),
        ("carmen", 13631, 180, 26915, 631)
    );
    // The bag's 180 beams span -90..+90 degrees (not the FLASER 1-degree convention): ROBOTLASER1
    // keeps the angles.
    assert!((s.angle_max_deg - 90.0).abs() < 1e-4, "{}", s.angle_max_deg);
    let text = String::from_utf8(std::process::Command::new("zcat").arg(&gz).output().unwrap().stdout).unwrap();
    assert_eq!(text.lines().filter(|l| l.starts_with("ROBOTLASER1 ")).count(), 13631);
}

#[test]
fn bag_and_clf_to_track_directories() {
    let bag = data().join("bags/mit-csail.orig.bag");
    let from_bag = tmp("mit-bag-track");
    convert(&bag, &from_bag);
    let t = read_track(&from_bag).unwrap();
    let log = read_log(&bag, &LogOptions::default()).unwrap();
    assert_eq!(t.scans.len(), 1988);
    assert_eq!(t.scans[100].ranges_m, log.scans[100].ranges_m);
    assert_eq!(t.scans[100].stamp_s, log.scans[100].stamp_s);
    assert_eq!(t.odometry.as_ref().unwrap().len(), 1988);
    assert!(t.ground_truth.is_none());
    assert_eq!(t.meta.source, "convert mit-csail.orig.bag");
    assert!((t.meta.rate_hz - 1987.0 / (1134865053.892206 - 1134864629.895182)).abs() < 1e-9);

    let from_clf = tmp("mit-clf-track");
    convert(&data().join("carmen/mit-csail.clf"), &from_clf);
    let c = read_track(&from_clf).unwrap();
    assert_eq!(c.scans.len(), 1988);
    assert_eq!(c.scans[1987].ranges_m, t.scans[1987].ranges_m);

    // intel: 631 backward steps in the log; the track is sorted by stamp.
    let intel = tmp("intel-track");
    convert(&data().join("bags/intel.orig.bag"), &intel);
    let i = read_track(&intel).unwrap();
    assert_eq!(i.scans.len(), 13631);
    assert!(i.scans.windows(2).all(|w| w[0].stamp_s < w[1].stamp_s));
}

#[test]
fn kitti_drive_to_track_keeps_the_per_beam_time_offsets() {
    let kitti = data().join("../kitti");
    let src = kitti.join("raw_2011_09_26_drive_0001");
    let drive = tmp("kitti-drive");
    for d in ["oxts/data", "velodyne_points/data"] {
        std::fs::create_dir_all(drive.join(d)).unwrap();
    }
    for f in ["oxts/timestamps.txt", "oxts/data/0000000000.txt", "velodyne_points/timestamps_start.txt"] {
        std::fs::copy(src.join(f), drive.join(f)).unwrap();
    }
    for i in 0..2 {
        std::fs::copy(
            kitti.join(format!("velodyne/00000{i}.bin")),
            drive.join(format!("velodyne_points/data/000000000{i}.bin")),
        )
        .unwrap();
    }
    let out = tmp("kitti-track");
    convert(&drive, &out);
    let t = read_track(&out).unwrap();
    assert_eq!((t.scans.len(), t.scans[0].beam_count()), (2, 4000));
    assert!(out.join("time_offsets.npy").exists());
    let offsets = t.scans[1].time_offsets_s.as_ref().unwrap();
    assert!((offsets[0] - 0.1).abs() < 1e-4 && offsets[3999] < 1e-4);
    let gt = t.ground_truth.unwrap();
    assert_eq!(gt.len(), 1);
    assert!((gt.poses()[0].theta + 2.6087069803847).abs() < 1e-9);
    assert_eq!(t.scans[0].ranges_m.iter().filter(|r| r.is_finite()).count(), 3359);

    let info = Command::new(env!("CARGO_BIN_EXE_slamcorr"))
        .args(["info", "--json", "-"])
        .arg(kitti.join("velodyne/000000.bin"))
        .output()
        .unwrap();
    let v: serde_json::Value = serde_json::from_slice(&info.stdout).unwrap();
    assert_eq!(
        (v["format"].as_str(), v["scans"].as_u64(), v["beams_max"].as_u64()),
        (Some("kitti-raw"), Some(1), Some(4000))
    );
}
