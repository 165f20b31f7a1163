//! `slamcorr convert` for laser logs: a ROS1 bag or a CARMEN log to CARMEN (FLASER /
//! ROBOTLASER1, ODOM, TRUEPOS; gzip when the output ends in `.gz`), or to the track directory of
//! docs/design.md §8. `convert` dispatches here when [`is_log`] says the input is a log.

use crate::bail_input;
use crate::info::LogInputArgs;
use anyhow::{bail, Result};
use slamcorr_io::log::carmen::write_carmen;
use slamcorr_io::track::{first_geometry_change, track_from_log, TrackMeta};
use slamcorr_io::{read_log, write_track, LaserLog, LogFormat};
use std::path::Path;

/// What a log is converted to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LogTarget {
    /// CARMEN text log (gzip when the output ends in `.gz`).
    Carmen,
    /// Track directory (track.toml, scans.npy, times.txt, odometry.tum, groundtruth.tum).
    Track,
}

/// Whether a file is a laser log (a bag, or text starting like a CARMEN log) rather than a
/// trajectory: bags by their magic, CARMEN by a `.log`, `.clf` or `.gz` name, KITTI raw drives
/// (directories) and Velodyne `.bin` files.
pub fn is_log(path: &Path) -> bool {
    let carmen_name = matches!(path.extension().and_then(|e| e.to_str()), Some("log" | "clf" | "gz"));
    carmen_name
        || LogFormat::detect(path).is_ok_and(|f| {
            matches!(f, LogFormat::RosBag | LogFormat::Ros2Mcap | LogFormat::Ros2Sqlite | LogFormat::KittiRaw)
        })
}

/// The default target for an output path: CARMEN for `.log`, `.clf`, `.gz`, else a track directory.
pub fn default_target(output: &Path) -> LogTarget {
    if matches!(output.extension().and_then(|e| e.to_str()), Some("log" | "clf" | "gz")) {
        LogTarget::Carmen
    } else {
        LogTarget::Track
    }
}

/// Converts a laser log at `input` to `target` at `output`.
pub fn run(input: &Path, output: &Path, target: LogTarget, sensor: &str, input_opts: &LogInputArgs) -> Result<()> {
    let options = input_opts.options();
    if input == output {
        bail!("input and output are the same file: {}", input.display());
    }
    match target {
        LogTarget::Carmen => {
            let log = LaserLog::open(input, &options)?;
            let s = write_carmen(output, log)?;
            println!(
                "{} -> {}: {} scans, {} odometry, {} ground truth{}",
                input.display(),
                output.display(),
                s.scans,
                s.odometry,
                s.ground_truth,
                if s.scans_without_odometry > 0 {
                    format!(" ({} scans before the first odometry carry the identity pose)", s.scans_without_odometry)
                } else {
                    String::new()
                }
            );
        }
        LogTarget::Track => {
            let data = read_log(input, &options)?;
            let name = input.file_name().map(|n| n.to_string_lossy().into_owned()).unwrap_or_default();
            let meta = TrackMeta {
                sensor: sensor.to_string(),
                rate_hz: 0.0,
                source: format!("convert {name}"),
                ..TrackMeta::default()
            };
            let (track, stats) = track_from_log(data, meta);
            if let Some(i) = first_geometry_change(&track.scans) {
                let (a, b) = (&track.scans[0], &track.scans[i]);
                bail_input!(
                    "{}: the scan at {} s has {} beams from {:.4} rad by {:.6} rad, ranges {}–{} m, the first \
                     (at {} s) {} beams from {:.4} rad by {:.6} rad, ranges {}–{} m: a track has one scan \
                     geometry (convert to a CARMEN log instead, which keeps each scan's own)",
                    input.display(),
                    b.stamp_s,
                    b.beam_count(),
                    b.angle_min_rad,
                    b.angle_increment_rad,
                    b.range_min_m,
                    b.range_max_m,
                    a.stamp_s,
                    a.beam_count(),
                    a.angle_min_rad,
                    a.angle_increment_rad,
                    a.range_min_m,
                    a.range_max_m
                );
            }
            write_track(output, &track)?;
            println!(
                "{} -> {}: {} scans x {} beams, {} odometry, {} ground truth; {} scans re-sorted by stamp, dropped duplicates: {} scans, {} odometry, {} ground truth",
                input.display(),
                output.display(),
                track.scans.len(),
                track.scans.first().map_or(0, |s| s.beam_count()),
                track.odometry.as_ref().map_or(0, |t| t.len()),
                track.ground_truth.as_ref().map_or(0, |t| t.len()),
                stats.scans_reordered,
                stats.scans_duplicate,
                stats.odometry_duplicate,
                stats.ground_truth_duplicate
            );
        }
    }
    Ok(())
}
