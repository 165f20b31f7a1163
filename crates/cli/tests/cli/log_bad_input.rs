//! `slamcorr info` on broken logs: exit code 2 and a message naming the file and the line or the
//! byte offset, with the reason. The broken files are made from the real mit-csail bag
//! and from hand-written CARMEN lines, in a temporary directory.

use std::path::{Path, PathBuf};
use std::process::Command;

fn data() -> PathBuf {
    crate::pinned_figures::shared_data().join("freiburg")
}

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("slamcorr-bad-input-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// Runs `slamcorr info` and returns (exit code, stderr).
fn info(path: &Path, extra: &[&str]) -> (i32, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_slamcorr")).arg("info").arg(path).args(extra).output().unwrap();
    (out.status.code().unwrap_or(-1), String::from_utf8_lossy(&out.stderr).into_owned())
}

fn mit_bag() -> Vec<u8> {
    std::fs::read(data().join("bags/mit-csail.orig.bag")).unwrap()
}

fn find(hay: &[u8], needle: &[u8]) -> usize {
    hay.windows(needle.len()).position(|w| w == needle).expect("pattern in the bag")
}

/// Byte offset of the first chunk record: the magic (13 bytes), then the bag header record.
fn first_chunk(bytes: &[u8]) -> usize {
    let hlen = u32::from_le_bytes(bytes[13..17].try_into().unwrap()) as usize;
    let dlen = u32::from_le_bytes(bytes[17 + hlen..21 + hlen].try_into().unwrap()) as usize;
    21 + hlen + dlen
}

#[test]
fn truncated_bag() {
    let bytes = mit_bag();
    let path = tmp("truncated.bag");
    std::fs::write(&path, &bytes[..bytes.len() / 2]).unwrap();
    let (code, err) = info(&path, &[]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains(&format!("{}: byte 13: ", path.display())), "{err}");
    assert!(err.contains("truncated"), "{err}");
}

#[test]
fn bag_cut_inside_its_index_section() {
    let bytes = mit_bag();
    let path = tmp("cut-index.bag");
    std::fs::write(&path, &bytes[..bytes.len() - 10]).unwrap();
    let (code, err) = info(&path, &[]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains(": byte ") && err.contains("past the end of the file"), "{err}");
}

#[test]
fn corrupt_chunk() {
    let mut bytes = mit_bag();
    let chunk = first_chunk(&bytes);
    assert_eq!(chunk, 4117, "magic (13) + bag header record (4 + 69 + 4 + 4027 padding)");
    for b in &mut bytes[chunk + 400..chunk + 420] {
        *b ^= 0x5a;
    }
    let path = tmp("corrupt-chunk.bag");
    std::fs::write(&path, &bytes).unwrap();
    let (code, err) = info(&path, &[]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains(&format!("{}: byte 4117: corrupt bz2 chunk", path.display())), "{err}");
}

#[test]
fn unknown_compression() {
    let mut bytes = mit_bag();
    let at = find(&bytes, b"compression=bz2");
    bytes[at + 12..at + 15].copy_from_slice(b"zst");
    let path = tmp("zst.bag");
    std::fs::write(&path, &bytes).unwrap();
    let (code, err) = info(&path, &[]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains(": byte 4117: unknown chunk compression \"zst\""), "{err}");
}

#[test]
fn wrong_message_type() {
    let (code, err) = info(&data().join("bags/mit-csail.orig.bag"), &["--scan-topic", "/odom"]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("wrong message type: topic \"/odom\" is nav_msgs/Odometry, expected sensor_msgs/LaserScan"),
        "{err}"
    );
    assert!(err.contains("mit-csail.orig.bag: byte "), "{err}");
}

#[test]
fn flaser_with_fewer_ranges_than_announced() {
    let path = tmp("short.clf");
    std::fs::write(&path, "# header\nFLASER 4 1 2 3 4 0 0 0 0 0 0 1.0 h 1.0\nFLASER 4 1 2 3 0 0 0 0 0 0 1.2 h 1.2\n")
        .unwrap();
    let (code, err) = info(&path, &[]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains(&format!("{}:3: FLASER has 14 fields, expected 15: FLASER 4 announces 4 ranges", path.display())),
        "{err}"
    );
}

#[test]
fn non_numeric_field() {
    let path = tmp("nan.log");
    std::fs::write(&path, "ODOM 1 2 0.5 0.1 0.2 0 10.5 host 10.5\nODOM 1 2 abc 0.1 0.2 0 10.6 host 10.6\n").unwrap();
    let (code, err) = info(&path, &[]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains(&format!("{}:2: field 4 (odom_theta): not a number: \"abc\"", path.display())), "{err}");
}

#[test]
fn info_json_on_a_real_bag() {
    let out = tmp("intel.json");
    let (code, err) = info(&data().join("bags/intel.orig.bag"), &["--json", out.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let text = std::fs::read_to_string(&out).unwrap();
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(v["format"], "rosbag");
    assert_eq!(v["scans"], 13631);
    assert_eq!(v["beams_min"], 180);
    assert_eq!(v["beams_max"], 180);
    assert_eq!(v["odometry"], 26915);
    assert_eq!(v["ground_truth"], 0);
    assert_eq!(v["backward_steps"], 631);
    for key in ["t_start", "t_end"] {
        assert!(v[key].as_f64().unwrap() > 9.7e8, "{key}");
    }
}

/// freiburg-campus-corrected's FLASER lines are all stamped 0: `slam` refuses the log (it would
/// otherwise keep one pose of 2 008 in trajectory.tum) and writes no run directory.
#[test]
fn slam_refuses_a_log_without_scan_times() {
    let log = data().join("carmen/freiburg-campus-corrected.log.gz");
    let out = tmp("campus-run");
    let run = Command::new(env!("CARGO_BIN_EXE_slamcorr"))
        .args(["slam", "--quiet", "--log"])
        .arg(&log)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(2), "{err}");
    assert!(err.contains(&format!("{}: all 2008 scans carry the same time stamp (0 s)", log.display())), "{err}");
    assert!(!out.exists(), "{}", out.display());
}
