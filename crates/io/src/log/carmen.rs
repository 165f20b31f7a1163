//! CARMEN text logs (the CARMEN `logger` format, as in the Radish and Freiburg data sets): one
//! message a line, fields separated by whitespace, plain or gzip-compressed (detected from the
//! gzip magic bytes, not the name).
//!
//! Messages read (every one ends with `ipc_timestamp ipc_hostname logger_timestamp`; the stamp
//! used is `ipc_timestamp`, the one the Freiburg relations refer to):
//! - `FLASER n r_1 … r_n x y θ odom_x odom_y odom_θ` — front laser; the line carries no angles:
//!   by the Freiburg convention (`../shared/data/README.md`) the beams span 180° from −90°,
//!   1° apart for 180 beams (−90…+89°), 0.5° for 360 (−90…+89.5°); an odd count n spans
//!   −90…+90° in 180°/(n−1) steps (181: 1°, 361: 0.5°). See [`flaser_angles`].
//! - `RAWLASER1..4 type start_angle fov resolution max_range accuracy remission_mode n r… m e…`
//! - `ROBOTLASER1` as RAWLASER, then `laser_x laser_y laser_θ robot_x robot_y robot_θ tv rv
//!   forward_safety side_safety turn_axis`.
//! - `ODOM x y θ tv rv accel`, `TRUEPOS true_x true_y true_θ odom_x odom_y odom_θ`.
//!
//! Other messages (`PARAM`, `NEFF`, `RLASER`, `SYNC`, …) and `#` comments are skipped; a file in
//! which no line has the shape of a CARMEN message (an upper-case name, then fields ending in
//! `ipc_timestamp ipc_hostname logger_timestamp`) is "not a CARMEN log", and an empty file is an
//! error too. Every number must be plausible ([`crate::bounds`]: no negative range, a positive
//! angle step, `range_min < range_max`, poses within 10 000 km); a leading byte-order mark is
//! skipped. A laser
//! line's `x y θ` is the laser pose and `odom_*` (FLASER) or `robot_*` (ROBOTLASER1) the robot
//! pose, so the mounting is `robot_from_sensor = laser ⊖ robot`. Which odometry is emitted is
//! [`CarmenOdometry`]: by default the `ODOM` lines when the log has any, otherwise the robot pose
//! embedded in each laser line. FLASER carries no range limits: `range_max` is
//! [`CarmenOptions::flaser_range_max_m`] and a range of 0 (no return) is below `range_min`.

use super::reading::{next_record, open_buffered, read_err, Ahead, DecodeAhead};
use super::record::{GroundTruth, LogRecord};
use crate::text::strip_bom;
use crate::{bounds, Error, Result};
use slamcorr_geom::{Odometry, Pose2, Scan};
use std::io::{BufRead, Read, Write};
use std::path::{Path, PathBuf};

/// Which odometry a CARMEN log yields.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum CarmenOdometry {
    /// `ODOM` lines if the log has any (a first pass looks), else the laser lines' robot pose.
    #[default]
    Auto,
    /// The `ODOM` lines only.
    OdomLines,
    /// The robot pose embedded in each laser line only.
    Embedded,
}

#[derive(Clone, Debug, PartialEq)]
pub struct CarmenOptions {
    pub odometry: CarmenOdometry,
    /// `range_max` of FLASER scans, m. Default 80 m, the SICK LMS limit the Freiburg bags declare
    /// for the same logs; their no-return code 81.91 m is at or beyond it, a max-range reading.
    pub flaser_range_max_m: f32,
    /// `range_min` of every CARMEN scan (no message carries one), m. Default 0.1 m as in the
    /// Freiburg bags; a 0 reading (no return in the corrected Radish logs) is below it.
    pub flaser_range_min_m: f32,
}

impl Default for CarmenOptions {
    fn default() -> Self {
        CarmenOptions { odometry: CarmenOdometry::Auto, flaser_range_max_m: 80.0, flaser_range_min_m: 0.1 }
    }
}

/// One parsed CARMEN line.
#[derive(Clone, Debug, PartialEq)]
pub enum CarmenMessage {
    /// A laser scan and the robot pose the line carries (FLASER odometry, ROBOTLASER1 robot pose).
    Laser {
        scan: Scan,
        odom_from_robot: Option<Pose2>,
    },
    Odom(Odometry),
    /// TRUEPOS: the true pose (and the odometry pose, dropped).
    TruePos(GroundTruth),
    /// A message slamcorr does not read (PARAM, NEFF, RLASER, …), or a comment or empty line.
    Skipped,
}

/// The beam angles of a FLASER line of `n` beams: `(angle_min_rad, angle_increment_rad)`.
pub fn flaser_angles(n: usize) -> (f64, f64) {
    use std::f64::consts::{FRAC_PI_2, PI};
    let steps = if n % 2 == 1 { n.saturating_sub(1) } else { n };
    (-FRAC_PI_2, PI / steps.max(1) as f64)
}

struct Fields<'a> {
    f: Vec<&'a str>,
}

impl<'a> Fields<'a> {
    fn num(&self, i: usize, name: &dyn Fn() -> String) -> Result<f64, String> {
        let raw = self.f.get(i).ok_or_else(|| format!("field {} ({}): missing", i + 1, name()))?;
        let v: f64 = raw.parse().map_err(|_| format!("field {} ({}): not a number: {raw:?}", i + 1, name()))?;
        if !v.is_finite() {
            return Err(format!("field {} ({}): not a finite number: {raw:?}", i + 1, name()));
        }
        Ok(v)
    }
    fn count(&self, i: usize, name: &str) -> Result<usize, String> {
        let raw = self.f.get(i).ok_or_else(|| format!("field {} ({name}): missing", i + 1))?;
        raw.parse::<usize>().map_err(|_| format!("field {} ({name}): not a count: {raw:?}", i + 1))
    }
    /// A pose of plausible size ([`crate::bounds`]), checked before [`Pose2::new`] wraps θ.
    fn pose(&self, i: usize, what: &str) -> Result<Pose2, String> {
        let n = |k: &'static str| move || format!("{what}_{k}");
        let (x, y, theta) = (self.num(i, &n("x"))?, self.num(i + 1, &n("y"))?, self.num(i + 2, &n("theta"))?);
        bounds::check_xy_theta(what, x, y, theta).map_err(|m| format!("fields {}..{}: {m}", i + 1, i + 3))?;
        Ok(Pose2::new(x, y, theta))
    }
    fn stamp(&self, i: usize) -> Result<f64, String> {
        let t = self.num(i, &|| "timestamp".into())?;
        bounds::check_stamp(t).map_err(|m| format!("field {}: {m}", i + 1))?;
        Ok(t)
    }
    /// A velocity field, finite and below [`bounds::MAX_ABS_M`] per second.
    fn speed(&self, i: usize, name: &str) -> Result<f64, String> {
        let v = self.num(i, &|| name.into())?;
        bounds::check_bounded(name, v, bounds::MAX_ABS_M).map_err(|m| format!("field {}: {m}", i + 1))?;
        Ok(v)
    }
    fn ranges(&self, start: usize, n: usize) -> Result<Vec<f32>, String> {
        (0..n)
            .map(|k| {
                let r = self.num(start + k, &|| format!("range {}", k + 1))? as f32;
                // Found by the fuzzer: "1e39" is a finite f64 but an infinite f32.
                if !r.is_finite() {
                    return Err(format!(
                        "field {} (range {}): {:?} is beyond the f32 range",
                        start + k + 1,
                        k + 1,
                        self.f[start + k]
                    ));
                }
                if r < 0.0 {
                    return Err(format!(
                        "field {} (range {}): {r} is negative; a range is never negative",
                        start + k + 1,
                        k + 1
                    ));
                }
                Ok(r)
            })
            .collect()
    }
    /// Checks that the line has exactly `expected` fields, explaining with `layout`.
    fn expect_len(&self, expected: usize, layout: &dyn Fn() -> String) -> Result<(), String> {
        if self.f.len() != expected {
            return Err(format!("{} has {} fields, expected {expected}: {}", self.f[0], self.f.len(), layout()));
        }
        Ok(())
    }
}

/// Parses one CARMEN line (without its newline). The error is the reason, without file and line.
pub fn parse_line(line: &str, options: &CarmenOptions) -> Result<CarmenMessage, String> {
    let f = Fields { f: line.split_whitespace().collect() };
    let Some(&kind) = f.f.first() else { return Ok(CarmenMessage::Skipped) };
    const TAIL: usize = 3; // ipc_timestamp ipc_hostname logger_timestamp
    match kind {
        "FLASER" => {
            let n = f.count(1, "num_readings")?;
            if n < 2 {
                return Err(format!("FLASER with {n} beams: a scan needs at least 2"));
            }
            let expected = n.checked_add(2 + 6 + TAIL).ok_or("num_readings overflows")?;
            f.expect_len(expected, &|| {
                format!("FLASER {n} announces {n} ranges, then x y theta odom_x odom_y odom_theta timestamp host logger_timestamp")
            })?;
            let ranges = f.ranges(2, n)?;
            let laser = f.pose(2 + n, "laser")?;
            let robot = f.pose(5 + n, "odom")?;
            let stamp_s = f.stamp(8 + n)?;
            let (angle_min_rad, angle_increment_rad) = flaser_angles(n);
            bounds::check_scan_geometry(
                angle_min_rad,
                angle_increment_rad,
                n,
                options.flaser_range_min_m,
                options.flaser_range_max_m,
            )
            .map_err(|m| format!("FLASER: {m}"))?;
            let scan = Scan {
                stamp_s,
                angle_min_rad,
                angle_increment_rad,
                range_min_m: options.flaser_range_min_m,
                range_max_m: options.flaser_range_max_m,
                ranges_m: ranges,
                time_offsets_s: None,
                robot_from_sensor: laser.relative_to(&robot),
            };
            Ok(CarmenMessage::Laser { scan, odom_from_robot: Some(robot) })
        }
        "RAWLASER1" | "RAWLASER2" | "RAWLASER3" | "RAWLASER4" | "ROBOTLASER1" => {
            let robot_laser = kind == "ROBOTLASER1";
            let start = f.num(2, &|| "start_angle".into())?;
            let fov = f.num(3, &|| "field_of_view".into())?;
            let res = f.num(4, &|| "angular_resolution".into())?;
            let max_range = f.num(5, &|| "maximum_range".into())?;
            let n = f.count(8, "num_readings")?;
            if n == 0 {
                return Err(format!("{kind} with no beams"));
            }
            let rem_at = n.checked_add(9).ok_or("num_readings overflows")?;
            let m = f.count(rem_at, "num_remissions")?;
            let after = rem_at.checked_add(1 + m).ok_or("num_remissions overflows")?;
            let trailing = if robot_laser { 11 } else { 0 };
            f.expect_len(after + trailing + TAIL, &|| {
                format!(
                    "{kind} announces {n} ranges and {m} remissions{}, then timestamp host logger_timestamp",
                    if robot_laser {
                        ", then laser and robot poses, tv rv forward_safety side_safety turn_axis"
                    } else {
                        ""
                    }
                )
            })?;
            if res <= 0.0 || fov < 0.0 {
                return Err(format!(
                    "{kind}: angular_resolution {res} must be positive, field_of_view {fov} not negative"
                ));
            }
            bounds::check_scan_geometry(start, res, n, options.flaser_range_min_m, max_range as f32)
                .map_err(|m| format!("{kind}: {m}"))?;
            let ranges = f.ranges(9, n)?;
            let (mounting, robot) = if robot_laser {
                let laser = f.pose(after, "laser")?;
                let robot = f.pose(after + 3, "robot")?;
                (laser.relative_to(&robot), Some(robot))
            } else {
                (Pose2::identity(), None)
            };
            let stamp_s = f.stamp(after + trailing)?;
            let scan = Scan {
                stamp_s,
                angle_min_rad: start,
                angle_increment_rad: res,
                range_min_m: options.flaser_range_min_m,
                range_max_m: max_range as f32,
                ranges_m: ranges,
                time_offsets_s: None,
                robot_from_sensor: mounting,
            };
            Ok(CarmenMessage::Laser { scan, odom_from_robot: robot })
        }
        "ODOM" => {
            f.expect_len(7 + TAIL, &|| "ODOM x y theta tv rv accel timestamp host logger_timestamp".into())?;
            Ok(CarmenMessage::Odom(Odometry {
                odom_from_robot: f.pose(1, "odom")?,
                linear_mps: Some(f.speed(4, "tv")?),
                angular_radps: Some(f.speed(5, "rv")?),
                stamp_s: f.stamp(7)?,
            }))
        }
        "TRUEPOS" => {
            f.expect_len(7 + TAIL, &|| {
                "TRUEPOS true_x true_y true_theta odom_x odom_y odom_theta timestamp host logger_timestamp".into()
            })?;
            f.pose(4, "odom")?;
            Ok(CarmenMessage::TruePos(GroundTruth { world_from_robot: f.pose(1, "true")?, stamp_s: f.stamp(7)? }))
        }
        _ => Ok(CarmenMessage::Skipped),
    }
}

/// A streaming CARMEN log reader.
pub struct CarmenLog {
    path: PathBuf,
    reader: Box<dyn BufRead + Send>,
    options: CarmenOptions,
    use_odom_lines: bool,
    line_no: usize,
    /// Lines that have the shape of a CARMEN message ([`is_message`]), read or skipped.
    messages: u64,
    buf: Vec<u8>,
    ahead: Ahead,
}

/// Longest line accepted, bytes: 16 MiB. A `ROBOTLASER1` line of 4000 beams with remissions is
/// under 100 kB; the bound keeps a gzip file that inflates to one endless line (a decompression
/// bomb) from filling memory: reading stops one byte past it.
pub const MAX_LINE_BYTES: u64 = 16 << 20;

/// Reads one line (at most [`MAX_LINE_BYTES`] + 1 bytes) into `buf`; `line` is its 1-based number.
fn read_line(reader: &mut dyn BufRead, buf: &mut Vec<u8>, path: &Path, line: usize) -> Result<usize> {
    let n = reader
        .take(MAX_LINE_BYTES + 1)
        .read_until(b'\n', buf)
        .map_err(|e| Error::line(path, line, format!("cannot read (corrupt gzip?): {e}")))?;
    if n as u64 > MAX_LINE_BYTES {
        return Err(Error::line(
            path,
            line,
            format!("line longer than {MAX_LINE_BYTES} bytes (16 MiB): not a CARMEN log"),
        ));
    }
    Ok(n)
}

/// Whether a line has the shape every CARMEN message has: an upper-case message name, then
/// fields ending in `ipc_timestamp ipc_hostname logger_timestamp`. Text without a single such
/// line (a README, a CSV) is not a CARMEN log, however many `#` comments it has.
fn is_message(line: &str) -> bool {
    let f: Vec<&str> = line.split_whitespace().collect();
    let name_ok = f.first().is_some_and(|n| {
        n.len() >= 3
            && n.starts_with(|c: char| c.is_ascii_uppercase())
            && n.chars().all(|c| c.is_ascii_uppercase() || c.is_ascii_digit() || c == '_')
    });
    name_ok && f.len() >= 4 && f[f.len() - 1].parse::<f64>().is_ok() && f[f.len() - 3].parse::<f64>().is_ok()
}

/// Opens a CARMEN file as lines, through gzip when it starts with the gzip magic.
fn open_lines(path: &Path) -> Result<Box<dyn BufRead + Send>> {
    let mut reader = open_buffered(path)?;
    let gz = reader.fill_buf().map_err(|e| read_err(path, e))?.starts_with(&[0x1f, 0x8b]);
    Ok(if gz {
        Box::new(std::io::BufReader::with_capacity(1 << 16, flate2::bufread::MultiGzDecoder::new(reader)))
    } else {
        Box::new(reader)
    })
}

impl CarmenLog {
    pub fn open(path: &Path, options: &CarmenOptions) -> Result<CarmenLog> {
        let use_odom_lines = match options.odometry {
            CarmenOdometry::OdomLines => true,
            CarmenOdometry::Embedded => false,
            CarmenOdometry::Auto => has_odom_lines(path)?,
        };
        Ok(CarmenLog {
            path: path.to_path_buf(),
            reader: open_lines(path)?,
            options: options.clone(),
            use_odom_lines,
            line_no: 0,
            messages: 0,
            buf: Vec::new(),
            ahead: Ahead::default(),
        })
    }

    fn next_line(&mut self) -> Result<bool> {
        self.buf.clear();
        let n = read_line(&mut self.reader, &mut self.buf, &self.path, self.line_no + 1)?;
        if n == 0 {
            return match (self.line_no, self.messages) {
                (0, _) => Err(Error::file(&self.path, "the file is empty: not a laser log")),
                (_, 0) => Err(Error::file(
                    &self.path,
                    format!(
                        "not a CARMEN log: none of its {} lines is a CARMEN message \
                         (NAME fields… ipc_timestamp ipc_hostname logger_timestamp)",
                        self.line_no
                    ),
                )),
                _ => Ok(false),
            };
        }
        self.line_no += 1;
        let line = std::str::from_utf8(&self.buf)
            .map_err(|_| Error::line(&self.path, self.line_no, "not valid UTF-8 text"))?;
        if let Some(b) = line.bytes().find(|&b| b < 0x20 && !matches!(b, b'\t' | b'\r' | b'\n')) {
            return Err(Error::line(&self.path, self.line_no, format!("control byte {b:#04x}: not a text line")));
        }
        let line = if self.line_no == 1 { strip_bom(line) } else { line };
        if is_message(line) {
            self.messages += 1;
        }
        let msg = parse_line(line, &self.options).map_err(|m| Error::line(&self.path, self.line_no, m))?;
        match msg {
            CarmenMessage::Laser { scan, odom_from_robot } => {
                let stamp_s = scan.stamp_s;
                self.ahead.records.push_back(LogRecord::Scan(scan));
                if let (false, Some(pose)) = (self.use_odom_lines, odom_from_robot) {
                    self.ahead.records.push_back(LogRecord::Odometry(Odometry {
                        stamp_s,
                        odom_from_robot: pose,
                        linear_mps: None,
                        angular_radps: None,
                    }));
                }
            }
            CarmenMessage::Odom(o) if self.use_odom_lines => self.ahead.records.push_back(LogRecord::Odometry(o)),
            CarmenMessage::TruePos(g) => self.ahead.records.push_back(LogRecord::GroundTruth(g)),
            CarmenMessage::Odom(_) | CarmenMessage::Skipped => {}
        }
        Ok(true)
    }
}

/// First pass of [`CarmenOdometry::Auto`]: does any line start with `ODOM`?
fn has_odom_lines(path: &Path) -> Result<bool> {
    let mut reader = open_lines(path)?;
    let mut buf = Vec::new();
    let mut line = 0;
    loop {
        buf.clear();
        line += 1;
        let n = read_line(&mut reader, &mut buf, path, line)?;
        if n == 0 {
            return Ok(false);
        }
        let text = if line == 1 { buf.strip_prefix("\u{feff}".as_bytes()).unwrap_or(&buf) } else { &buf[..] };
        if text.starts_with(b"ODOM ") || text.starts_with(b"ODOM\t") {
            return Ok(true);
        }
    }
}

impl DecodeAhead for CarmenLog {
    fn ahead(&mut self) -> &mut Ahead {
        &mut self.ahead
    }
    fn decode_more(&mut self) -> Result<()> {
        if !self.next_line()? {
            self.ahead.ended = true;
        }
        Ok(())
    }
}

impl Iterator for CarmenLog {
    type Item = Result<LogRecord>;
    fn next(&mut self) -> Option<Self::Item> {
        next_record(self)
    }
}

/// Writes CARMEN lines: FLASER for scans on the FLASER angle convention, ROBOTLASER1 otherwise;
/// ODOM; TRUEPOS. The host field is `slamcorr`, the logger timestamp repeats the stamp.
pub struct CarmenWriter<W: Write> {
    out: W,
}

impl<W: Write> CarmenWriter<W> {
    pub fn new(mut out: W) -> std::io::Result<Self> {
        writeln!(out, "# CARMEN log written by slamcorr")?;
        writeln!(out, "# message formats defined: ODOM FLASER ROBOTLASER1 TRUEPOS")?;
        Ok(CarmenWriter { out })
    }

    /// Writes a scan with the robot pose at its time.
    pub fn write_scan(&mut self, scan: &Scan, odom_from_robot: &Pose2) -> std::io::Result<()> {
        let n = scan.beam_count();
        let (min, inc) = flaser_angles(n);
        let laser = odom_from_robot.compose(&scan.robot_from_sensor);
        let t = scan.stamp_s;
        let on_convention =
            n >= 2 && (scan.angle_min_rad - min).abs() < 1e-6 && (scan.angle_increment_rad - inc).abs() < 1e-9;
        if on_convention {
            write!(self.out, "FLASER {n}")?;
            for r in &scan.ranges_m {
                write!(self.out, " {r}")?;
            }
        } else {
            let fov = scan.angle_increment_rad * n.saturating_sub(1) as f64;
            write!(
                self.out,
                "ROBOTLASER1 0 {} {fov} {} {} 0.01 0 {n}",
                scan.angle_min_rad, scan.angle_increment_rad, scan.range_max_m
            )?;
            for r in &scan.ranges_m {
                write!(self.out, " {r}")?;
            }
            write!(self.out, " 0")?;
        }
        write!(
            self.out,
            " {} {} {} {} {} {}",
            laser.x, laser.y, laser.theta, odom_from_robot.x, odom_from_robot.y, odom_from_robot.theta
        )?;
        if !on_convention {
            write!(self.out, " 0 0 0 0 0")?;
        }
        writeln!(self.out, " {t} slamcorr {t}")
    }

    pub fn write_odometry(&mut self, o: &Odometry) -> std::io::Result<()> {
        let p = o.odom_from_robot;
        let t = o.stamp_s;
        writeln!(
            self.out,
            "ODOM {} {} {} {} {} 0 {t} slamcorr {t}",
            p.x,
            p.y,
            p.theta,
            o.linear_mps.unwrap_or(0.0),
            o.angular_radps.unwrap_or(0.0)
        )
    }

    pub fn write_ground_truth(&mut self, g: &GroundTruth, odom_from_robot: &Pose2) -> std::io::Result<()> {
        let (p, o, t) = (g.world_from_robot, odom_from_robot, g.stamp_s);
        writeln!(self.out, "TRUEPOS {} {} {} {} {} {} {t} slamcorr {t}", p.x, p.y, p.theta, o.x, o.y, o.theta)
    }

    pub fn into_inner(self) -> W {
        self.out
    }
}

/// Counts of what [`write_carmen`] wrote.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct CarmenWriteStats {
    pub scans: u64,
    pub odometry: u64,
    pub ground_truth: u64,
    /// Scans written before any odometry (their robot pose is the identity).
    pub scans_without_odometry: u64,
}

/// Writes a record stream as a CARMEN log (gzip when `path` ends in `.gz`), atomically. Each
/// scan carries the pose of the latest odometry record before it in the stream, as the CARMEN
/// logger did; odometry becomes ODOM lines, ground truth TRUEPOS lines. The stream's first error
/// aborts the write and is returned.
pub fn write_carmen(path: &Path, records: impl Iterator<Item = Result<LogRecord>>) -> Result<CarmenWriteStats> {
    let gz = path.extension().is_some_and(|e| e == "gz");
    let mut stats = CarmenWriteStats::default();
    let mut input_error = None;
    let mut records = records;
    crate::write_atomic(path, |w| {
        if gz {
            let enc = write_stream(
                flate2::write::GzEncoder::new(w, flate2::Compression::default()),
                &mut records,
                &mut stats,
                &mut input_error,
            )?;
            enc.finish()?;
            Ok(())
        } else {
            write_stream(w, &mut records, &mut stats, &mut input_error).map(|_| ())
        }
    })
    .map_err(|e| input_error.take().unwrap_or(e))?;
    Ok(stats)
}

fn write_stream<W: Write>(
    sink: W,
    records: &mut impl Iterator<Item = Result<LogRecord>>,
    stats: &mut CarmenWriteStats,
    input_error: &mut Option<Error>,
) -> std::io::Result<W> {
    let mut out = CarmenWriter::new(sink)?;
    let mut odom: Option<Pose2> = None;
    for record in records {
        match record {
            Err(e) => {
                *input_error = Some(e);
                return Err(std::io::Error::other("input error"));
            }
            Ok(LogRecord::Scan(s)) => {
                stats.scans += 1;
                if odom.is_none() {
                    stats.scans_without_odometry += 1;
                }
                out.write_scan(&s, &odom.unwrap_or_else(Pose2::identity))?;
            }
            Ok(LogRecord::Odometry(o)) => {
                stats.odometry += 1;
                odom = Some(o.odom_from_robot);
                out.write_odometry(&o)?;
            }
            Ok(LogRecord::GroundTruth(g)) => {
                stats.ground_truth += 1;
                out.write_ground_truth(&g, &odom.unwrap_or_else(Pose2::identity))?;
            }
        }
    }
    Ok(out.into_inner())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fuzz_crash_range_beyond_f32_is_an_error_not_an_infinite_range() {
        let e = parse_line("FLASER 2 1.5 1e39 0 0 0 0 0 0 5.0 h 5.0", &CarmenOptions::default()).unwrap_err();
        assert_eq!(e, "field 4 (range 2): \"1e39\" is beyond the f32 range");
    }

    #[test]
    fn odd_and_even_beam_counts_follow_the_flaser_convention() {
        let msg = parse_line("FLASER 4 1 2 3 4 0.5 0 0.1 0 0 0 7.25 host 7.3", &CarmenOptions::default()).unwrap();
        let CarmenMessage::Laser { scan, odom_from_robot } = msg else { panic!("{msg:?}") };
        assert_eq!(scan.angle_increment_rad, std::f64::consts::FRAC_PI_4);
        assert_eq!(scan.stamp_s, 7.25);
        assert_eq!(odom_from_robot, Some(Pose2::identity()));
        assert_eq!(scan.robot_from_sensor, Pose2::new(0.5, 0.0, 0.1));
    }

    #[test]
    fn rawlaser_carries_its_own_angles_and_skips_remissions() {
        let line = "RAWLASER2 0 -1.5 3.0 0.75 30 0.01 1 5 1 2 3 4 5 2 0.5 0.6 976052857.3 host 0.1";
        let msg = parse_line(line, &CarmenOptions::default()).unwrap();
        let CarmenMessage::Laser { scan, odom_from_robot } = msg else { panic!("{msg:?}") };
        assert_eq!((scan.angle_min_rad, scan.angle_increment_rad, scan.range_max_m), (-1.5, 0.75, 30.0));
        assert_eq!(scan.ranges_m, [1.0, 2.0, 3.0, 4.0, 5.0]);
        assert_eq!(scan.stamp_s, 976052857.3);
        assert_eq!(odom_from_robot, None);
        let short = "RAWLASER2 0 -1.5 3.0 0.75 30 0.01 1 5 1 2 3 4 5 2 0.5 976052857.3 host 0.1";
        let e = parse_line(short, &CarmenOptions::default()).unwrap_err();
        assert!(
            e.starts_with("RAWLASER2 has 19 fields, expected 20: RAWLASER2 announces 5 ranges and 2 remissions"),
            "{e}"
        );
    }
}
