//! Trajectory files (docs/design.md §8): TUM, KITTI (optional times file) and the plain 2D CSV, readers
//! and writers in pairs.
//!
//! Projection of 3D inputs to the plane:
//! - **TUM** `t x y z qx qy qz qw`: position `(x, y)`, heading = the yaw of the ZYX Euler
//!   decomposition of the quaternion, `atan2(2(qw qz + qx qy), 1 − 2(qy² + qz²))`; `z` and the
//!   other angles are dropped. Written with `z = 0` and a pure-yaw quaternion.
//! - **KITTI** (12 numbers a line, row-major `[R|t]` in the camera frame of frame 0: x right,
//!   y down, z forward): position `(X, Y) = (t_z, −t_x)`, heading `atan2(−R[0][2], R[2][2])`, as in
//!   `../shared/data/README.md`. Written as the rotation about the camera's y axis that reads back
//!   to the same heading, `t_y = 0`. Without a times file the timestamps are the frame indices
//!   (0, 1, 2, … seconds).
//! - **CSV** `t,x,y,theta` (θ in radians), with that header line; the header is optional on input.
//!
//! Every value must be plausible ([`crate::bounds`]): positions within 10 000 km, a KITTI
//! rotation orthonormal with determinant +1 and a TUM quaternion of unit norm (both within 1e-3),
//! timestamps finite. Empty lines and lines starting with `#` are skipped in every format, and
//! a leading UTF-8 byte-order mark is skipped (as by every text reader of slamcorr). TUM and CSV timestamps must
//! strictly increase. Numbers are written in Rust's shortest round-trip form, so a write-read
//! cycle returns the same `f64` values.

use crate::text::{check_increasing, rows};
use crate::{atomic, bounds, Error, Result};
use slamcorr_geom::{Pose2, Trajectory};
use std::io::Write;
use std::path::Path;
use std::str::FromStr;

/// The trajectory formats `slamcorr` reads and writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum TrajectoryFormat {
    Tum,
    Kitti,
    Csv,
}

impl TrajectoryFormat {
    pub const ALL: [TrajectoryFormat; 3] = [TrajectoryFormat::Tum, TrajectoryFormat::Kitti, TrajectoryFormat::Csv];

    pub fn name(self) -> &'static str {
        match self {
            TrajectoryFormat::Tum => "tum",
            TrajectoryFormat::Kitti => "kitti",
            TrajectoryFormat::Csv => "csv",
        }
    }

    /// Whether the format carries its own timestamps (KITTI pose files do not).
    pub fn has_stamps(self) -> bool {
        !matches!(self, TrajectoryFormat::Kitti)
    }

    /// Guesses the format from a file extension (`.tum`, `.csv`; `.txt` is KITTI).
    pub fn from_extension(path: &Path) -> Option<TrajectoryFormat> {
        match path.extension()?.to_str()?.to_ascii_lowercase().as_str() {
            "tum" => Some(TrajectoryFormat::Tum),
            "csv" => Some(TrajectoryFormat::Csv),
            "txt" | "kitti" => Some(TrajectoryFormat::Kitti),
            _ => None,
        }
    }
}

impl std::fmt::Display for TrajectoryFormat {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for TrajectoryFormat {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s.to_ascii_lowercase().as_str() {
            "tum" => Ok(TrajectoryFormat::Tum),
            "kitti" => Ok(TrajectoryFormat::Kitti),
            "csv" => Ok(TrajectoryFormat::Csv),
            other => Err(format!("unknown trajectory format {other:?} (expected tum, kitti or csv)")),
        }
    }
}

const TUM_FIELDS: [&str; 8] = ["t", "x", "y", "z", "qx", "qy", "qz", "qw"];
const KITTI_FIELDS: [&str; 12] = ["r00", "r01", "r02", "tx", "r10", "r11", "r12", "ty", "r20", "r21", "r22", "tz"];
const CSV_FIELDS: [&str; 4] = ["t", "x", "y", "theta"];

/// Reads a trajectory file. `times` (KITTI only) gives one timestamp per pose.
pub fn read_trajectory(path: &Path, format: TrajectoryFormat, times: Option<&Path>) -> Result<Trajectory> {
    let text = crate::read_text(path)?;
    let mut traj = parse_trajectory(&text, path, format)?;
    if let Some(times_path) = times {
        if format.has_stamps() {
            return Err(Error::file(
                times_path,
                format!("a times file applies to KITTI poses only, not to {format} file {}", path.display()),
            ));
        }
        let stamps = read_times(times_path)?;
        if stamps.len() != traj.len() {
            return Err(Error::file(
                times_path,
                format!("{} timestamps for the {} poses of {}", stamps.len(), traj.len(), path.display()),
            ));
        }
        traj.set_stamps(stamps);
    }
    Ok(traj)
}

/// Parses trajectory text; `path` only names the source in errors.
pub fn parse_trajectory(text: &str, path: &Path, format: TrajectoryFormat) -> Result<Trajectory> {
    let mut traj = Trajectory::with_capacity(text.len() / 64);
    let mut lines = Vec::new();
    match format {
        TrajectoryFormat::Tum => {
            for row in rows(text, None) {
                let v = row.numbers(path, &TUM_FIELDS)?;
                let (qx, qy, qz, qw) = (v[4], v[5], v[6], v[7]);
                check_row(path, row.line, || {
                    bounds::check_stamp(v[0])?;
                    for (name, value) in [("x", v[1]), ("y", v[2]), ("z", v[3])] {
                        bounds::check_bounded(name, value, bounds::MAX_ABS_M)?;
                    }
                    bounds::check_quaternion([qx, qy, qz, qw])
                })?;
                let yaw = (2.0 * (qw * qz + qx * qy)).atan2(1.0 - 2.0 * (qy * qy + qz * qz));
                traj.push(v[0], Pose2::new(v[1], v[2], yaw));
                lines.push(row.line);
            }
        }
        TrajectoryFormat::Kitti => {
            for row in rows(text, None) {
                let m = row.numbers(path, &KITTI_FIELDS)?;
                check_row(path, row.line, || {
                    for (name, value) in [("tx", m[3]), ("ty", m[7]), ("tz", m[11])] {
                        bounds::check_bounded(name, value, bounds::MAX_ABS_M)?;
                    }
                    bounds::check_rotation(&[[m[0], m[1], m[2]], [m[4], m[5], m[6]], [m[8], m[9], m[10]]])
                })?;
                // ../shared/data/README.md: (X, Y) = (t_z, −t_x), yaw = atan2(−R[0][2], R[2][2]).
                let yaw = (-m[2]).atan2(m[10]);
                let index = traj.len() as f64;
                traj.push(index, Pose2::new(m[11], -m[3], yaw));
                lines.push(row.line);
            }
        }
        TrajectoryFormat::Csv => {
            for row in rows(text, Some(',')) {
                if traj.is_empty() && lines.is_empty() && is_csv_header(&row.fields) {
                    continue;
                }
                let v = row.numbers(path, &CSV_FIELDS)?;
                check_row(path, row.line, || {
                    bounds::check_stamp(v[0])?;
                    bounds::check_xy_theta("pose", v[1], v[2], v[3])
                })?;
                traj.push(v[0], Pose2::new(v[1], v[2], v[3]));
                lines.push(row.line);
            }
        }
    }
    if traj.is_empty() {
        return Err(Error::file(path, format!("no poses: the {format} file is empty")));
    }
    if format.has_stamps() {
        check_increasing(path, traj.stamps(), &lines)?;
    }
    Ok(traj)
}

/// Runs the plausibility checks of one line, naming the file and the line on failure.
fn check_row(path: &Path, line: usize, check: impl FnOnce() -> Result<(), String>) -> Result<()> {
    check().map_err(|msg| Error::line(path, line, msg))
}

fn is_csv_header(fields: &[&str]) -> bool {
    fields.len() == CSV_FIELDS.len() && fields.iter().zip(CSV_FIELDS).all(|(f, n)| f.eq_ignore_ascii_case(n))
}

/// Reads a times file: one timestamp (seconds) a line, strictly increasing.
pub fn read_times(path: &Path) -> Result<Vec<f64>> {
    let text = crate::read_text(path)?;
    let mut stamps = Vec::new();
    let mut lines = Vec::new();
    for row in rows(&text, None) {
        let t = row.numbers(path, &["t"])?[0];
        check_row(path, row.line, || bounds::check_stamp(t))?;
        stamps.push(t);
        lines.push(row.line);
    }
    if stamps.is_empty() {
        return Err(Error::file(path, "no timestamps: the times file is empty"));
    }
    check_increasing(path, &stamps, &lines)?;
    Ok(stamps)
}

/// Writes a trajectory atomically.
pub fn write_trajectory(path: &Path, format: TrajectoryFormat, traj: &Trajectory) -> Result<()> {
    atomic::write_atomic(path, |w| format_trajectory(w, format, traj))
}

/// Formats a trajectory into any writer.
pub fn format_trajectory(w: &mut dyn Write, format: TrajectoryFormat, traj: &Trajectory) -> std::io::Result<()> {
    if format == TrajectoryFormat::Csv {
        writeln!(w, "t,x,y,theta")?;
    }
    for (t, p) in traj.stamps().iter().zip(traj.poses()) {
        match format {
            TrajectoryFormat::Tum => {
                let (qz, qw) = (0.5 * p.theta).sin_cos();
                writeln!(w, "{t} {} {} 0 0 0 {qz} {qw}", p.x, p.y)?;
            }
            TrajectoryFormat::Kitti => {
                let (s, c) = p.theta.sin_cos();
                // Inverse of the reader's projection: R = rotation by −θ about the camera y axis.
                writeln!(w, "{c} 0 {} {} 0 1 0 0 {s} 0 {c} {}", -s, -p.y, p.x)?;
            }
            TrajectoryFormat::Csv => writeln!(w, "{t},{},{},{}", p.x, p.y, p.theta)?,
        }
    }
    Ok(())
}

/// Writes timestamps, one a line.
pub fn write_times(path: &Path, stamps_s: &[f64]) -> Result<()> {
    atomic::write_atomic(path, |w| {
        for t in stamps_s {
            writeln!(w, "{t}")?;
        }
        Ok(())
    })
}
