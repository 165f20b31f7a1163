//! `slamcorr simulate`: same command, same bytes; the written track directory reads back as
//! the simulator's in-memory track; bad arguments exit with code 2 and a clear message.

use std::path::Path;
use std::process::Command;

fn slamcorr(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_slamcorr")).args(args).output().expect("run slamcorr")
}

fn files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut out: Vec<(String, Vec<u8>)> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .map(|p| (p.file_name().unwrap().to_string_lossy().to_string(), std::fs::read(&p).unwrap()))
        .collect();
    out.sort();
    out
}

#[test]
fn same_command_twice_gives_identical_bytes_and_the_track_round_trips() {
    let tmp = std::env::temp_dir().join(format!("slamcorr-sim-cli-{}", std::process::id()));
    let (a, b) = (tmp.join("a"), tmp.join("b"));
    for dir in [&a, &b] {
        let out = slamcorr(&[
            "simulate",
            "--world",
            "city",
            "--sensor",
            "hdl64-cut",
            "--length-m",
            "40",
            "--seed",
            "7",
            "--out",
            dir.to_str().unwrap(),
        ]);
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    }
    let (fa, fb) = (files(&a), files(&b));
    let names: Vec<&str> = fa.iter().map(|f| f.0.as_str()).collect();
    assert_eq!(
        names,
        [
            "groundtruth.tum",
            "manifest.toml",
            "odometry.tum",
            "scans.npy",
            "time_offsets.npy",
            "times.txt",
            "track.toml",
            "world.png"
        ]
    );
    assert_eq!(fa, fb, "two runs of the same command differ");

    // The directory holds exactly the simulator's track.
    let read = slamcorr_io::read_track(&a).unwrap();
    let spec = slamcorr_sim::TrackSpec::new(
        "x",
        slamcorr_sim::WorldKind::City,
        slamcorr_sim::SensorPreset::Hdl64Cut,
        40.0,
        7,
        None,
    )
    .unwrap();
    let mem = slamcorr_sim::simulate(&spec).unwrap();
    assert_eq!(read.scans.len(), mem.scans.len());
    for (r, m) in read.scans.iter().zip(&mem.scans) {
        assert_eq!(
            r.ranges_m.iter().map(|x| x.to_bits()).collect::<Vec<_>>(),
            m.ranges_m.iter().map(|x| x.to_bits()).collect::<Vec<_>>()
        );
        assert_eq!(r.time_offsets_s, m.time_offsets_s);
        assert_eq!(r.stamp_s, m.stamp_s);
        assert_eq!(r.angle_increment_rad, m.angle_increment_rad);
        assert_eq!(r.robot_from_sensor, m.robot_from_sensor);
    }
    let gt = read.ground_truth.unwrap();
    assert_eq!(gt.len(), mem.groundtruth.len());
    for (r, m) in gt.poses().iter().zip(mem.groundtruth.poses()) {
        assert!(
            (r.x - m.x).abs() < 1e-6 && (r.y - m.y).abs() < 1e-6 && (r.theta - m.theta).abs() < 1e-6,
            "{r:?} vs {m:?}"
        );
    }
    assert_eq!(read.meta.sensor, "hdl64-cut");
    assert_eq!(read.meta.seed, Some(7));
    assert_eq!(read.meta.extra.get("world").map(String::as_str), Some("city"));
    std::fs::remove_dir_all(&tmp).ok();
}

#[test]
fn bad_arguments_exit_2_with_a_clear_message() {
    let cases: [(&[&str], &str); 5] = [
        (
            &["simulate", "--world", "town", "--out", "/tmp/never"],
            "unknown world `town` (expected one of: city, residential, road, circuit)",
        ),
        (
            &["simulate", "--world", "city", "--length-m", "-5", "--out", "/tmp/never"],
            "length_m = -5 is invalid: must be at least 10",
        ),
        (&["simulate", "--world", "city", "--sensor", "sick", "--out", "/tmp/never"], "unknown sensor `sick`"),
        (&["simulate", "--protocol", "paper", "--scale", "huge", "--out", "/tmp/never"], "unknown scale `huge`"),
        (&["simulate", "--protocol", "kitti", "--out", "/tmp/never"], "unknown protocol `kitti`"),
    ];
    for (args, want) in cases {
        let out = slamcorr(args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(want), "{args:?}: {err}");
    }
    assert!(!Path::new("/tmp/never").exists());
}

#[test]
fn dry_run_of_the_quick_protocol_lists_51_tracks_with_the_paper_test_tracks() {
    let out = slamcorr(&["simulate", "--protocol", "paper", "--scale", "quick", "--dry-run", "--out", "/tmp/never"]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let text = String::from_utf8_lossy(&out.stdout);
    assert_eq!(text.lines().filter(|l| l.contains(" frames (target ")).count(), 51);
    let summary = |split: &str| -> (usize, f64) {
        let line = text.lines().find(|l| l.starts_with(&format!("{split}:"))).unwrap();
        let w: Vec<&str> = line.split_whitespace().collect();
        (w[3].parse().unwrap(), w[5].parse().unwrap())
    };
    // Quick: training at 0.6 of the paper's 17 372 frames / 13.8 km, the test tracks whole
    // (2 673 frames, 2.24 km), the circuit at 0.25 (23 677 frames, 9 km); planned frames within 2 %.
    let (f, km) = summary("train");
    assert!((f as f64 - 10_423.0).abs() < 208.0 && (km - 8.28).abs() < 0.1, "{f} {km}");
    let (f, km) = summary("test");
    assert!((f as f64 - 2673.0).abs() < 54.0 && (km - 2.24).abs() < 0.05, "{f} {km}");
    let (f, km) = summary("validation");
    assert!((f as f64 - 5919.0).abs() < 118.0 && (km - 2.25).abs() < 0.05, "{f} {km}");
}
