//! KITTI raw: the Velodyne horizontal cut and OXTS poses, on the real files of
//! `../shared/data/kitti` and on hand-built inputs.

use slamcorr_io::log::kitti_raw::{
    cut_velodyne, oxts_poses, read_kitti_stamps, read_oxts, read_velodyne, CutConfig, Cutter, OxtsFrame, OxtsPacket,
};
use std::f64::consts::PI;
use std::path::{Path, PathBuf};

fn kitti() -> PathBuf {
    let d = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/kitti");
    assert!(d.is_dir(), "shared data missing: {}", d.display());
    d
}

/// Expected numbers from an independent numpy implementation of the same cut:
/// ```python
/// p = np.fromfile('000000.bin', dtype='<f4').reshape(-1, 4).astype(np.float64)
/// r = np.hypot(p[:,0], p[:,1]); keep = (abs(p[:,2]) <= 0.3) & (r >= 2) & (r < 120)
/// b = np.floor((np.arctan2(p[keep,1], p[keep,0]) + np.pi) / (2*np.pi/4000)).astype(int) % 4000
/// best = np.full(4000, np.inf); np.minimum.at(best, b, r[keep])
/// # 10943 points in the band, 3359 bins with a return, min 5.41628360748291, max 74.9206771850586 (as f32)
/// ```
#[test]
fn velodyne_000000_cuts_to_4000_bins() {
    let points = read_velodyne(&kitti().join("velodyne/000000.bin")).unwrap();
    assert_eq!(points.len(), 1994688 / 16);
    let scan = cut_velodyne(&points, 0.0, &CutConfig::default()).unwrap();
    assert_eq!(scan.beam_count(), 4000);
    let valid: Vec<f32> = scan.ranges_m.iter().copied().filter(|r| r.is_finite()).collect();
    assert_eq!(valid.len(), 3359);
    assert_eq!((0..4000).filter(|&i| scan.is_hit(i)).count(), 3359);
    let min = valid.iter().copied().fold(f32::INFINITY, f32::min);
    let max = valid.iter().copied().fold(0.0, f32::max);
    assert_eq!(min, 5.416_283_6_f32);
    assert_eq!(max, 74.920_68_f32);
    assert!(min >= scan.range_min_m && max < scan.range_max_m);
}

#[test]
fn hand_built_points_land_in_their_bins() {
    let cutter = Cutter::new(CutConfig::default()).unwrap();
    let inc = 2.0 * PI / 4000.0;
    // A point at the centre of bin `i`, `r` metres away, at height `z`.
    let at = |i: usize, r: f64, z: f32| {
        let a = -PI + (i as f64 + 0.5) * inc;
        [(r * a.cos()) as f32, (r * a.sin()) as f32, z, 0.5]
    };
    let points = [
        at(0, 10.0, 0.0),
        at(1000, 7.5, 0.2),   // right (−90°)
        at(2000, 12.0, -0.1), // straight ahead
        at(2000, 9.0, 0.0),   // same bin, nearer: kept
        at(2000, 3.0, 1.0),   // same bin, nearest but above the band: dropped
        at(3000, 1.5, 0.0),   // left, closer than range_min: dropped
        at(3999, 50.0, -0.29),
        at(3500, 130.0, 0.0), // beyond range_max: dropped
        at(3998, 20.0, 0.0),
    ];
    let scan = cutter.cut(&points, 5.0);
    let hits: Vec<(usize, f32)> =
        (0..4000).filter(|&i| scan.ranges_m[i].is_finite()).map(|i| (i, scan.ranges_m[i])).collect();
    let expected = [(0, 10.0f32), (1000, 7.5), (2000, 9.0), (3998, 20.0), (3999, 50.0)];
    assert_eq!(hits.len(), expected.len(), "{hits:?}");
    for ((i, r), (ei, er)) in hits.iter().zip(expected) {
        assert_eq!(*i, ei);
        assert!((r - er).abs() < 1e-5, "bin {i}: {r} vs {er}");
    }
    // Beam angles are the bin centres: bin 2000 looks straight ahead.
    assert!((scan.angle_rad(2000) - 0.5 * inc).abs() < 1e-12);
    // Clockwise spin from behind: the last bin first, straight ahead at half the period.
    let t = scan.time_offsets_s.as_ref().unwrap();
    assert!(t[3999] < 1e-4 && (t[2000] - 0.05).abs() < 1e-4 && (t[0] - 0.1).abs() < 1e-4);
    assert_eq!(scan.stamp_s, 5.0);
    // Straight behind is the seam between the last bin and the first.
    assert_eq!(cutter.bin_of(-PI), 0);
    assert!([0, 3999].contains(&cutter.bin_of(PI)));
}

#[test]
fn oxts_frame_0_heading_is_its_yaw() {
    let dir = kitti().join("raw_2011_09_26_drive_0001/oxts");
    let packet = read_oxts(&dir.join("data/0000000000.txt")).unwrap();
    assert_eq!(packet.yaw_rad, -2.6087069803847);
    assert_eq!(packet.lat_deg, 49.015003823272);
    let pose = oxts_poses(&[packet], OxtsFrame::EastNorth)[0];
    assert!((pose.theta - -2.6087069803847).abs() < 1e-12, "{pose:?}");
    assert_eq!((pose.x, pose.y), (0.0, 0.0));
    let relative = oxts_poses(&[packet], OxtsFrame::FirstPose)[0];
    assert!(relative.x.abs() < 1e-12 && relative.theta.abs() < 1e-12);
    let stamps = read_kitti_stamps(&dir.join("timestamps.txt")).unwrap();
    assert_eq!(stamps.len(), 108);
    // 2011-09-26 13:02:25.964389445 UTC = 1317042145 s (`date -u -d ... +%s`) + 0.964389445
    assert!((stamps[0] - 1_317_042_145.0 - 0.964_389_445).abs() < 1e-6);
}

#[test]
fn oxts_hand_built_motion_east_while_facing_north() {
    let base = read_oxts(&kitti().join("raw_2011_09_26_drive_0001/oxts/data/0000000000.txt")).unwrap();
    let level =
        |lon_deg: f64| OxtsPacket { lon_deg, roll_rad: 0.0, pitch_rad: 0.0, yaw_rad: PI / 2.0, alt_m: 100.0, ..base };
    let packets = [level(8.0), level(8.001)];
    // Mercator at the first latitude: x = cos(lat0) · 6378137 · Δlon · π/180.
    let dx = (base.lat_deg * PI / 180.0).cos() * 6378137.0 * 0.001 * PI / 180.0;
    let east = oxts_poses(&packets, OxtsFrame::EastNorth);
    assert!((east[1].x - dx).abs() < 1e-9 && east[1].y.abs() < 1e-6 && (east[1].theta - PI / 2.0).abs() < 1e-12);
    // Facing north, a move east is to the robot's right.
    let rel = oxts_poses(&packets, OxtsFrame::FirstPose);
    assert!(rel[1].x.abs() < 1e-9 && (rel[1].y + dx).abs() < 1e-9 && rel[1].theta.abs() < 1e-12, "{:?}", rel[1]);
}

#[test]
fn truncated_velodyne_file_names_the_byte() {
    let path = std::env::temp_dir().join(format!("slamcorr-velo-{}.bin", std::process::id()));
    std::fs::write(&path, [0u8; 40]).unwrap();
    let e = read_velodyne(&path).unwrap_err().to_string();
    assert!(
        e.ends_with(
            ": byte 32: 40 bytes is not a whole number of 16-byte points (x y z reflectance as f32): truncated"
        ),
        "{e}"
    );
    std::fs::remove_file(&path).unwrap();
}

#[test]
fn a_kitti_drive_directory_streams_scans_and_oxts_in_time_order() {
    use slamcorr_io::{read_log, LogFormat, LogOptions, LogRecord};
    // A drive laid out like KITTI's *_sync, in a temporary directory, from the real files.
    let src = kitti().join("raw_2011_09_26_drive_0001");
    let drive = std::env::temp_dir().join(format!("slamcorr-kitti-drive-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&drive);
    for d in ["oxts/data", "velodyne_points/data"] {
        std::fs::create_dir_all(drive.join(d)).unwrap();
    }
    for f in [
        "oxts/timestamps.txt",
        "oxts/data/0000000000.txt",
        "velodyne_points/timestamps_start.txt",
        "velodyne_points/timestamps.txt",
    ] {
        std::fs::copy(src.join(f), drive.join(f)).unwrap();
    }
    for i in 0..2 {
        std::fs::copy(
            kitti().join(format!("velodyne/00000{i}.bin")),
            drive.join(format!("velodyne_points/data/000000000{i}.bin")),
        )
        .unwrap();
    }
    assert_eq!(LogFormat::detect(&drive).unwrap(), LogFormat::KittiRaw);
    let records: Vec<LogRecord> =
        slamcorr_io::LaserLog::open(&drive, &LogOptions::default()).unwrap().map(Result::unwrap).collect();
    // Sweep 0 starts 13:02:25.899635528, OXTS 0 at 25.964389445, sweep 1 at 26.002763147.
    let kinds: Vec<&str> = records
        .iter()
        .map(|r| match r {
            LogRecord::Scan(_) => "scan",
            LogRecord::GroundTruth(_) => "gt",
            LogRecord::Odometry(_) => "odom",
        })
        .collect();
    assert_eq!(kinds, ["scan", "gt", "scan"]);
    let t0 = 1_317_042_145.0 + 0.899_635_528; // 13:02:25.899635528
    assert!((records[0].stamp_s() - t0).abs() < 1e-6, "{}", records[0].stamp_s());
    let LogRecord::Scan(s) = &records[0] else { unreachable!() };
    assert_eq!(s.ranges_m.iter().filter(|r| r.is_finite()).count(), 3359);
    let data = read_log(&drive, &LogOptions::default()).unwrap();
    assert!((data.ground_truth[0].world_from_robot.theta + 2.6087069803847).abs() < 1e-12);
    std::fs::remove_dir_all(&drive).unwrap();
}

#[test]
fn a_missing_velodyne_file_is_no_such_file() {
    let missing = std::env::temp_dir().join(format!("slamcorr-missing-{}.bin", std::process::id()));
    let e = slamcorr_io::LaserLog::open(&missing, &Default::default()).err().expect("a missing .bin");
    let msg = e.to_string();
    assert!(msg.contains(&missing.display().to_string()) && !msg.contains("not a KITTI raw drive"), "{msg}");
    assert!(e.is_bad_input(), "{msg}");
    // The real scan still opens as a KITTI raw log.
    assert!(slamcorr_io::LaserLog::open(&kitti().join("velodyne/000000.bin"), &Default::default()).is_ok());
}
