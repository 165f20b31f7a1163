//! A reference trajectory for a laser log from a SLAM-corrected CARMEN log (the Radish
//! `*-corrected.log` files of the Freiburg datasets): the scans of the log that the correction
//! kept, each with its corrected robot pose (docs/design.md §8).
//!
//! Such a log keeps a subset of the original log's scans (their ranges rounded to 2 decimals)
//! and writes the graph-optimised pose into each laser line; its stamps are not those of the
//! original log, so a reader of both associates them by scan content
//! (`slamcorr_pipeline::reference`). The robot pose of each laser line is the reference (in the
//! four Freiburg corrected logs the laser and the robot pose of every line are equal).

use std::path::Path;

use slamcorr_geom::{Pose2, Scan};

use super::carmen::{CarmenLog, CarmenOdometry, CarmenOptions};
use super::record::LogRecord;
use crate::{Error, Result};

/// The laser lines of a corrected CARMEN log: scans and their corrected robot poses, in file order.
#[derive(Clone, Debug)]
pub struct CarmenReference {
    pub scans: Vec<Scan>,
    pub poses: Vec<Pose2>,
}

/// Reads a corrected CARMEN log (plain or gzip) as a reference: every laser line must carry a
/// robot pose, and there must be at least two.
pub fn read_carmen_reference(path: &Path) -> Result<CarmenReference> {
    let options = CarmenOptions { odometry: CarmenOdometry::Embedded, ..CarmenOptions::default() };
    let (mut scans, mut poses) = (Vec::new(), Vec::new());
    for record in CarmenLog::open(path, &options)? {
        match record? {
            LogRecord::Scan(s) => {
                if poses.len() < scans.len() {
                    return Err(missing_pose(path, scans.len()));
                }
                scans.push(s);
            }
            LogRecord::Odometry(o) => poses.push(o.odom_from_robot),
            LogRecord::GroundTruth(_) => {}
        }
    }
    if poses.len() < scans.len() {
        return Err(missing_pose(path, scans.len()));
    }
    if scans.len() < 2 {
        return Err(Error::file(
            path,
            format!(
                "{} laser lines (FLASER, ROBOTLASER1) with a pose: a reference needs at least 2 (is this a corrected CARMEN log?)",
                scans.len()
            ),
        ));
    }
    Ok(CarmenReference { scans, poses })
}

fn missing_pose(path: &Path, line: usize) -> Error {
    Error::file(path, format!("laser line {line} carries no robot pose: not a reference"))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn write(name: &str, text: &str) -> std::path::PathBuf {
        let p = std::env::temp_dir().join(format!("slamcorr-ref-{name}-{}.log", std::process::id()));
        std::fs::write(&p, text).unwrap();
        p
    }

    #[test]
    fn reads_the_pose_of_each_laser_line() {
        let line = |x: f64, t: f64| format!("FLASER 3 1.00 2.00 3.00 {x} 0.5 0.1 {x} 0.5 0.1 {t} host {t}\n");
        let p = write("ok", &format!("# comment\nODOM 9 9 9 0 0 0 1 h 1\n{}{}", line(1.0, 1.0), line(2.0, 2.0)));
        let r = read_carmen_reference(&p).unwrap();
        assert_eq!(r.scans.len(), 2);
        assert_eq!(r.scans[1].ranges_m, vec![1.0, 2.0, 3.0]);
        assert_eq!((r.poses[1].x, r.poses[1].y, r.poses[1].theta), (2.0, 0.5, 0.1));
        std::fs::remove_file(p).unwrap();
    }

    #[test]
    fn a_file_without_laser_lines_is_not_a_reference() {
        let p = write("empty", "ODOM 0 0 0 0 0 0 1 h 1\n");
        let e = read_carmen_reference(&p).unwrap_err().to_string();
        assert!(e.contains(&p.display().to_string()) && e.contains("at least 2"), "{e}");
        std::fs::remove_file(p).unwrap();
    }
}
