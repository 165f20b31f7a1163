//! `slamcorr slam` end to end on the first scans of the real mit-csail bag: the outputs, the
//! candidate order written to `slam.toml`, identical bytes for 1 and 2 threads, and a bad
//! configuration refused with exit code 2 naming the field.

use std::path::{Path, PathBuf};
use std::process::Command;

fn bag() -> PathBuf {
    let p = crate::pinned_figures::shared_data().join("freiburg/bags/mit-csail.orig.bag");
    assert!(p.is_file(), "shared data missing: {}", p.display());
    p
}

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("slamcorr-slam-cli-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn slam(out: &Path, extra: &[&str]) -> (i32, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_slamcorr"))
        .args(["slam", "--quiet", "--max-scans", "250", "--map-max-px", "300", "--log"])
        .arg(bag())
        .arg("--out")
        .arg(out)
        .args(extra)
        .output()
        .unwrap();
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stderr).into_owned() + &String::from_utf8_lossy(&o.stdout),
    )
}

#[test]
fn one_and_two_threads_write_identical_bytes_and_the_documented_order() {
    let (a, b) = (tmp("t1"), tmp("t2"));
    let (code, msg) = slam(&a, &["--threads", "1"]);
    assert_eq!(code, 0, "{msg}");
    let (code, msg) = slam(&b, &["--threads", "2"]);
    assert_eq!(code, 0, "{msg}");
    // Spilling the evicted tiles to files changes where they live, not the result.
    let c = tmp("spill");
    let (code, msg) = slam(&c, &["--spill-tiles"]);
    assert_eq!(code, 0, "{msg}");
    assert!(!c.join(".tiles").exists(), "the spill directory is removed at the end");
    for f in ["trajectory.tum", "likelihoods.npy", "slam.toml", "map.png"] {
        let (x, y, z) =
            (std::fs::read(a.join(f)).unwrap(), std::fs::read(b.join(f)).unwrap(), std::fs::read(c.join(f)).unwrap());
        assert!(x == y, "{f} differs between 1 and 2 threads");
        assert!(x == z, "{f} differs with --spill-tiles");
    }
    // likelihoods.npy: frames × 845, each row a distribution.
    let (shape, data) = slamcorr_io::npy::read::<f32>(&a.join("likelihoods.npy")).unwrap();
    assert_eq!(shape, vec![250, 845]);
    for row in data.chunks(845) {
        let s: f64 = row.iter().map(|&p| f64::from(p)).sum();
        assert!((s - 1.0).abs() < 1e-4, "row sums to {s}");
    }
    let traj =
        slamcorr_io::read_trajectory(&a.join("trajectory.tum"), slamcorr_io::TrajectoryFormat::Tum, None).unwrap();
    assert_eq!(traj.len(), 250);
    // slam.toml says heading-major with the diamond in (j, i) order and ±3.2° headings.
    let text = std::fs::read_to_string(a.join("slam.toml")).unwrap();
    let doc: toml::Value = toml::from_str(&text).unwrap();
    let c = &doc["candidates"];
    assert_eq!(c["order"].as_str(), Some("heading_major"));
    assert_eq!(c["count"].as_integer(), Some(845));
    assert_eq!(c["positions"].as_integer(), Some(13));
    assert_eq!(c["headings"].as_integer(), Some(65));
    let offsets: Vec<Vec<i64>> = c["position_offsets_steps"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_array().unwrap().iter().map(|x| x.as_integer().unwrap()).collect())
        .collect();
    assert_eq!(offsets[0], vec![0, -2]);
    assert_eq!(offsets[1], vec![-1, -1]);
    assert_eq!(offsets[6], vec![0, 0]);
    assert_eq!(offsets[12], vec![0, 2]);
    let headings = c["heading_offsets_deg"].as_array().unwrap();
    assert_eq!(headings.len(), 65);
    assert!((headings[0].as_float().unwrap() + 3.2).abs() < 1e-9 && headings[32].as_float().unwrap().abs() < 1e-12);
    assert_eq!(doc["config"]["candidates"]["heading_count"].as_integer(), Some(65));
    // The map image is a PNG.
    assert_eq!(&std::fs::read(a.join("map.png")).unwrap()[..8], b"\x89PNG\r\n\x1a\n");
}

#[test]
fn a_bad_configuration_is_refused_with_the_field_named() {
    let dir = tmp("bad");
    std::fs::create_dir_all(&dir).unwrap();
    let cfg = dir.join("even.toml");
    std::fs::write(&cfg, "[candidates]\nheading_count = 64\n").unwrap();
    let (code, msg) = slam(&dir.join("out"), &["--config", cfg.to_str().unwrap()]);
    assert_eq!(code, 2, "{msg}");
    assert!(msg.contains("candidates.heading_count") && msg.contains("odd"), "{msg}");
    std::fs::write(&cfg, "[candidates]\nposition_step_m = 0.0\n").unwrap();
    let (code, msg) = slam(&dir.join("out"), &["--config", cfg.to_str().unwrap()]);
    assert_eq!(code, 2, "{msg}");
    assert!(msg.contains("candidates.position_step_m"), "{msg}");
    std::fs::write(&cfg, "[candidates]\nheading_count = \"many\"\n").unwrap();
    let (code, msg) = slam(&dir.join("out"), &["--config", cfg.to_str().unwrap()]);
    assert_eq!(code, 2, "{msg}");
    assert!(msg.contains("even.toml:2"), "{msg}");
}
