//! Laser-log readers on the real Freiburg and Radish data (`../shared/data/freiburg`). The
//! expected counts come from `../shared/data/README.md` (bags) and from `zcat | grep -c ^FLASER`
//! (the corrected CARMEN logs), not from this code.

use slamcorr_io::log::carmen::{CarmenLog, CarmenMessage, CarmenOptions, CarmenWriter};
use slamcorr_io::{read_log, read_relations, LaserLog, LogOptions, LogRecord, LogSummary};
use std::path::{Path, PathBuf};

fn data() -> PathBuf {
    let d = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/freiburg");
    assert!(d.is_dir(), "shared data missing: {} (see ../shared/data/README.md)", d.display());
    d
}

fn bag(name: &str) -> PathBuf {
    data().join("bags").join(format!("{name}.orig.bag"))
}

fn summary(path: &Path) -> LogSummary {
    LogSummary::of(LaserLog::open(path, &LogOptions::default()).unwrap()).unwrap()
}

#[test]
fn freiburg_bags_hold_the_documented_scans_and_odometry() {
    // name, scans, beams, odometry messages, backward scan steps
    let expected = [
        ("aces", 7374, 180, 7375, 0),
        ("intel", 13631, 180, 26915, 631),
        ("fr079", 4934, 360, 8951, 0),
        ("mit-csail", 1988, 361, 1988, 0),
    ];
    for (name, scans, beams, odometry, backward) in expected {
        let s = summary(&bag(name));
        assert_eq!(s.format, "rosbag");
        assert_eq!((s.scans, s.beams_min, s.beams_max), (scans, beams, beams), "{name}");
        assert_eq!(s.odometry, odometry, "{name}");
        assert_eq!(s.backward_steps, backward, "{name}");
        assert_eq!(s.ground_truth, 0, "{name}");
    }
}

#[test]
fn scan_mounting_comes_from_tf_static() {
    // /tf_static base_link -> laser: fr079 x = 0.04 m, the others identity (checked with a
    // hand-written struct decoder over the rosbags Python reader).
    for (name, x) in [("fr079", 0.04), ("aces", 0.0)] {
        let log = read_log(&bag(name), &LogOptions::default()).unwrap();
        assert!(log.scans.iter().all(|s| s.robot_from_sensor == slamcorr_geom::Pose2::new(x, 0.0, 0.0)), "{name}");
    }
}

#[test]
fn mit_csail_bag_and_clf_agree_on_every_range_and_stamp() {
    let from_bag = read_log(&bag("mit-csail"), &LogOptions::default()).unwrap();
    let from_clf = read_log(&data().join("carmen/mit-csail.clf"), &LogOptions::default()).unwrap();
    assert_eq!(from_bag.scans.len(), 1988);
    assert_eq!(from_clf.scans.len(), 1988);
    for (i, (b, c)) in from_bag.scans.iter().zip(&from_clf.scans).enumerate() {
        // The bag stores stamps as integer nanoseconds, the .clf as decimal microseconds.
        assert!((b.stamp_s - c.stamp_s).abs() < 1e-6, "scan {i}: bag {} clf {}", b.stamp_s, c.stamp_s);
        assert_eq!(b.ranges_m, c.ranges_m, "scan {i}");
        assert_eq!((b.range_min_m, b.range_max_m), (c.range_min_m, c.range_max_m), "scan {i}");
        assert!((b.angle_min_rad - c.angle_min_rad).abs() < 1e-6);
        assert!((b.angle_increment_rad - c.angle_increment_rad).abs() < 1e-7, "scan {i}");
    }
    // Odometry: the .clf embeds it in each FLASER line, the bag has it on /odom.
    assert_eq!(from_clf.odometry.len(), 1988);
    for (b, c) in from_bag.odometry.iter().zip(&from_clf.odometry) {
        assert!((b.stamp_s - c.stamp_s).abs() < 1e-6);
        assert!((b.odom_from_robot.x - c.odom_from_robot.x).abs() < 1e-6);
        assert!((b.odom_from_robot.theta - c.odom_from_robot.theta).abs() < 1e-6);
    }
}

#[test]
fn every_freiburg_relation_stamp_is_a_scan_stamp() {
    for (name, relations) in [("aces", 1279), ("intel", 2984), ("fr079", 1685), ("mit-csail", 1172)] {
        let log = read_log(&bag(name), &LogOptions::default()).unwrap();
        let mut stamps: Vec<f64> = log.scans.iter().map(|s| s.stamp_s).collect();
        stamps.sort_by(f64::total_cmp);
        let rel = read_relations(&data().join(format!("relations/{name}.relations"))).unwrap();
        assert_eq!(rel.len(), relations, "{name}");
        for r in &rel {
            for t in [r.t1_s, r.t2_s] {
                let i = stamps.partition_point(|&s| s < t);
                let near = [i.saturating_sub(1), i.min(stamps.len() - 1)]
                    .iter()
                    .map(|&k| (stamps[k] - t).abs())
                    .fold(f64::INFINITY, f64::min);
                // Relations print stamps with 5-6 decimals, truncated (mit-csail: 1134864647.18319
                // for the scan at .183195): equal to within one unit of the last printed digit.
                assert!(near < 1.0001e-5, "{name}: relation stamp {t} is {near} s from the nearest scan");
            }
        }
    }
}

#[test]
fn all_corrected_carmen_logs_parse_with_their_scan_counts() {
    let expected = [
        ("acapulco", 861, 181),
        ("aces", 440, 180),
        ("belgioioso", 395, 361),
        ("csail", 406, 361),
        ("edmonton", 340, 180),
        ("fhw", 488, 180),
        ("freiburg-079", 4791, 360),
        ("freiburg-101", 292, 360),
        ("freiburg-campus", 2008, 360),
        ("infinite-corridor", 1941, 180),
        ("intel", 910, 180),
        ("orebro", 237, 181),
        ("seattle", 241, 361),
    ];
    let files = std::fs::read_dir(data().join("carmen"))
        .unwrap()
        .filter(|e| e.as_ref().unwrap().file_name().to_string_lossy().ends_with("-corrected.log.gz"))
        .count();
    assert_eq!(files, expected.len());
    for (name, scans, beams) in expected {
        let s = summary(&data().join(format!("carmen/{name}-corrected.log.gz")));
        assert_eq!(s.format, "carmen");
        assert_eq!((s.scans, s.beams_min, s.beams_max), (scans, beams, beams), "{name}");
    }
}

#[test]
fn mit_csail_clf_summary() {
    let s = summary(&data().join("carmen/mit-csail.clf"));
    assert_eq!((s.scans, s.beams_min, s.beams_max, s.odometry), (1988, 361, 361, 1988));
    assert!((s.angle_min_deg + 90.0).abs() < 1e-9 && (s.angle_max_deg - 90.0).abs() < 1e-9);
    assert!((s.t_start - 1134864629.895182).abs() < 1e-6);
}

#[test]
fn flaser_angle_convention_of_the_data_readme() {
    use slamcorr_io::log::carmen::flaser_angles;
    for (n, last_deg) in [(180, 89.0), (181, 90.0), (360, 89.5), (361, 90.0)] {
        let (min, inc) = flaser_angles(n);
        assert!((min.to_degrees() + 90.0).abs() < 1e-12);
        assert!(((min + inc * (n - 1) as f64).to_degrees() - last_deg).abs() < 1e-9, "{n}");
    }
}

#[test]
fn carmen_writer_round_trips_flaser_robotlaser_odom_and_truepos() {
    let log = read_log(&data().join("carmen/mit-csail.clf"), &LogOptions::default()).unwrap();
    let mut w = CarmenWriter::new(Vec::new()).unwrap();
    let mut odd = log.scans[1].clone();
    odd.angle_min_rad = -1.0;
    odd.angle_increment_rad = 0.01;
    odd.range_max_m = 30.0;
    w.write_scan(&log.scans[0], &log.odometry[0].odom_from_robot).unwrap();
    w.write_scan(&odd, &log.odometry[1].odom_from_robot).unwrap();
    w.write_odometry(&log.odometry[2]).unwrap();
    let gt = slamcorr_io::GroundTruth { stamp_s: 7.5, world_from_robot: slamcorr_geom::Pose2::new(1.0, 2.0, -0.5) };
    w.write_ground_truth(&gt, &log.odometry[2].odom_from_robot).unwrap();
    let text = String::from_utf8(w.into_inner()).unwrap();
    let opts = CarmenOptions::default();
    let msgs: Vec<_> = text.lines().map(|l| slamcorr_io::log::carmen::parse_line(l, &opts).unwrap()).collect();
    assert_eq!(msgs.len(), 6);
    assert!(text.lines().nth(2).unwrap().starts_with("FLASER 361 "));
    assert!(text.lines().nth(3).unwrap().starts_with("ROBOTLASER1 "));
    match (&msgs[2], &msgs[3]) {
        (CarmenMessage::Laser { scan: a, .. }, CarmenMessage::Laser { scan: b, .. }) => {
            assert_eq!(a, &log.scans[0]);
            assert_eq!(b, &odd);
        }
        other => panic!("{other:?}"),
    }
    assert_eq!(
        msgs[4],
        CarmenMessage::Odom(slamcorr_geom::Odometry {
            linear_mps: Some(0.0),
            angular_radps: Some(0.0),
            ..log.odometry[2]
        })
    );
    assert_eq!(msgs[5], CarmenMessage::TruePos(gt));
}

#[test]
fn gzip_and_plain_carmen_give_the_same_records() {
    let dir = std::env::temp_dir().join(format!("slamcorr-carmen-gz-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let text = "ODOM 1 2 0.5 0.1 0.2 0 10.5 host 10.5\nPARAM x y\nFLASER 3 1 2 3 0 0 0 1 2 0.5 10.6 host 10.6\nTRUEPOS 1 2 3 4 5 6 10.7 h 10.7\n";
    let plain = dir.join("log.txt");
    std::fs::write(&plain, text).unwrap();
    let gz = dir.join("log.log.gz");
    let mut enc = flate2::write::GzEncoder::new(Vec::new(), flate2::Compression::default());
    std::io::Write::write_all(&mut enc, text.as_bytes()).unwrap();
    std::fs::write(&gz, enc.finish().unwrap()).unwrap();
    let a: Vec<LogRecord> = CarmenLog::open(&plain, &CarmenOptions::default()).unwrap().map(Result::unwrap).collect();
    let b: Vec<LogRecord> = CarmenLog::open(&gz, &CarmenOptions::default()).unwrap().map(Result::unwrap).collect();
    assert_eq!(a, b);
    // Auto: the log has ODOM lines, so the FLASER's embedded pose is not odometry.
    assert_eq!(a.len(), 3);
    assert!(matches!(&a[1], LogRecord::Scan(s) if s.ranges_m == [1.0, 2.0, 3.0] && s.stamp_s == 10.6));
    // FLASER 3: 3 beams from −90° to +90°, 90° apart; mounting = laser ⊖ robot.
    if let LogRecord::Scan(s) = &a[1] {
        assert!((s.angle_increment_rad - std::f64::consts::FRAC_PI_2).abs() < 1e-12);
        let m = s.robot_from_sensor;
        assert!((m.theta + 0.5).abs() < 1e-12 && (m.x.hypot(m.y) - 5f64.sqrt()).abs() < 1e-12);
    }
    assert!(matches!(&a[2], LogRecord::GroundTruth(g) if g.world_from_robot.x == 1.0 && g.stamp_s == 10.7));
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bag_writer_round_trips_through_none_bz2_and_lz4_chunks() {
    use slamcorr_io::log::bag::{BagLog, BagTopics, Compression};
    use slamcorr_io::log::bag_write::encode_bag;
    let mut records: Vec<LogRecord> =
        LaserLog::open(&bag("mit-csail"), &LogOptions::default()).unwrap().take(300).map(Result::unwrap).collect();
    records.push(LogRecord::GroundTruth(slamcorr_io::GroundTruth {
        stamp_s: 1134864700.25,
        world_from_robot: slamcorr_geom::Pose2::new(3.0, -1.0, 0.75),
    }));
    let topics = BagTopics { ground_truth: Some("/ground_truth".into()), ..BagTopics::default() };
    for compression in [Compression::None, Compression::Bz2, Compression::Lz4] {
        let bytes = encode_bag(&records, compression, 64).unwrap();
        let back: Vec<LogRecord> = BagLog::from_reader(&bytes[..], Path::new("mem.bag"), bytes.len() as u64, &topics)
            .unwrap()
            .map(|r| r.unwrap())
            .collect();
        assert_eq!(back.len(), records.len(), "{compression:?}");
        for (a, b) in records.iter().zip(&back) {
            match (a, b) {
                (LogRecord::Scan(x), LogRecord::Scan(y)) => {
                    assert_eq!(x.ranges_m, y.ranges_m);
                    assert!((x.stamp_s - y.stamp_s).abs() < 1e-6);
                }
                (LogRecord::Odometry(x), LogRecord::Odometry(y)) => {
                    assert!((x.odom_from_robot.theta - y.odom_from_robot.theta).abs() < 1e-12);
                }
                (LogRecord::GroundTruth(x), LogRecord::GroundTruth(y)) => assert_eq!(x, y),
                other => panic!("{compression:?}: record kinds differ: {other:?}"),
            }
        }
    }
}

/// `tests/data/rosbags_{lz4,bz2}.bag` were written by the Python `rosbags` library (and
/// python-lz4), not by this crate: `bench/make_rosbags_fixture.py`.
#[test]
fn bags_written_by_python_rosbags_decode_to_their_values() {
    for name in ["lz4", "bz2"] {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("tests/data/rosbags_{name}.bag"));
        let log = read_log(&path, &LogOptions::default()).unwrap();
        assert_eq!((log.scans.len(), log.odometry.len()), (20, 20), "{name}");
        for (i, s) in log.scans.iter().enumerate() {
            let expected: Vec<f32> = (0..11).map(|k| (0.5 + 0.25 * ((i + k) % 7) as f64) as f32).collect();
            assert_eq!(s.ranges_m, expected, "{name} scan {i}");
            assert!((s.stamp_s - (1000.25 + i as f64)).abs() < 1e-6);
            assert_eq!(s.angle_increment_rad, (std::f64::consts::PI / 10.0) as f32 as f64);
            let t = s.time_offsets_s.as_ref().expect("time_increment 0.001 gives offsets");
            assert!((t[10] - 0.010).abs() < 1e-6);
        }
        for (i, o) in log.odometry.iter().enumerate() {
            assert!((o.odom_from_robot.theta - slamcorr_geom::wrap_angle(0.1 * i as f64)).abs() < 1e-12);
            assert_eq!((o.odom_from_robot.x, o.odom_from_robot.y), (i as f64, -0.5 * i as f64));
            assert_eq!((o.linear_mps, o.angular_radps), (Some(0.5), Some(0.1)));
        }
    }
}
