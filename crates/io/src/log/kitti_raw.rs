//! KITTI raw (Geiger et al. 2013, "Vision meets robotics: the KITTI dataset"): the Velodyne
//! HDL-64E point clouds cut into a 2D scan, and the OXTS GPS/IMU packets turned into poses as the
//! KITTI devkit does (`convertOxtsToPose.m`).
//!
//! **Horizontal cut** ([`cut_velodyne`]): the points whose height `z` (sensor frame, z up) lies in
//! a band around the sensor plane are binned by azimuth `atan2(y, x)` into `360° / step` bins
//! (default 0.09°, 4000 bins); bin `i` covers `[−π + i·step, −π + (i+1)·step)` and its beam angle
//! is the bin centre, so `angle_min = −π + step/2`. Each bin keeps its nearest horizontal range
//! `hypot(x, y)`; an empty bin is NaN (no return). The HDL-64E spins clockwise seen from above
//! and KITTI's sweep starts and ends behind the car (`velodyne_points/timestamps_start.txt`,
//! `timestamps_end.txt`; the forward-facing time is `timestamps.txt`), so the beam at azimuth `a`
//! is taken `(π − a) / 2π · period` after the sweep start: `stamp_s` is the sweep start and
//! `time_offsets_s` holds that per-bin offset (motion distortion, docs/design.md §5).
//!
//! **OXTS** ([`oxts_poses`]): Mercator projection with the scale `cos(lat₀)` of the first
//! latitude, `x = s·r·lon·π/180`, `y = s·r·ln tan((90 + lat)·π/360)`, `r = 6378137 m`, and the
//! rotation `Rz(yaw)·Ry(pitch)·Rx(roll)`; 2D: `(x, y)` and the heading of the rotated forward axis.
//! [`OxtsFrame::EastNorth`] keeps the East-North axes (heading = the `yaw` field, 0 = east,
//! counter-clockwise) with the origin at the first position; [`OxtsFrame::FirstPose`] expresses
//! every pose in the first one, `T₀⁻¹·Tᵢ`, as the devkit does.

use super::reading::read_err;
use super::record::{GroundTruth, LogRecord};
use crate::{Error, Result};
use slamcorr_geom::{Pose2, Scan};
use std::f64::consts::PI;
use std::path::Path;

/// Parameters of the horizontal cut.
#[derive(Clone, Debug, PartialEq)]
pub struct CutConfig {
    /// Azimuth bin width, degrees (360 must be a whole number of bins).
    pub step_deg: f64,
    /// Height band in the sensor frame, metres (the KITTI Velodyne is 1.73 m above the ground).
    pub z_min_m: f64,
    pub z_max_m: f64,
    /// Horizontal range limits, metres (closer points are the car itself; the HDL-64E sees 120 m).
    pub range_min_m: f32,
    pub range_max_m: f32,
    /// Sweep period, seconds (10 Hz).
    pub period_s: f64,
    /// Mounting of the Velodyne on the robot.
    pub robot_from_sensor: Pose2,
}

impl Default for CutConfig {
    fn default() -> Self {
        CutConfig {
            step_deg: 0.09,
            z_min_m: -0.3,
            z_max_m: 0.3,
            range_min_m: 2.0,
            range_max_m: 120.0,
            period_s: 0.1,
            robot_from_sensor: Pose2::identity(),
        }
    }
}

/// A validated cut: the bin count and increment.
#[derive(Clone, Debug, PartialEq)]
pub struct Cutter {
    cfg: CutConfig,
    bins: usize,
    increment_rad: f64,
}

impl Cutter {
    pub fn new(cfg: CutConfig) -> std::result::Result<Cutter, String> {
        let bins_f = 360.0 / cfg.step_deg;
        let whole = cfg.step_deg > 0.0 && (bins_f - bins_f.round()).abs() <= 1e-6 && bins_f.round() >= 2.0;
        if !whole {
            return Err(format!("step_deg {} must divide 360° into at least 2 whole bins", cfg.step_deg));
        }
        // Written positively so that NaN fails.
        let ordered = cfg.z_min_m < cfg.z_max_m
            && cfg.range_min_m >= 0.0
            && cfg.range_min_m < cfg.range_max_m
            && cfg.period_s >= 0.0;
        if !ordered {
            return Err(format!(
                "need z_min_m < z_max_m ({} < {}), 0 <= range_min_m < range_max_m ({} < {}), period_s >= 0",
                cfg.z_min_m, cfg.z_max_m, cfg.range_min_m, cfg.range_max_m
            ));
        }
        let bins = bins_f.round() as usize;
        Ok(Cutter { cfg, bins, increment_rad: 2.0 * PI / bins as f64 })
    }

    pub fn bins(&self) -> usize {
        self.bins
    }

    /// The bin of an azimuth in [−π, π].
    #[inline]
    pub fn bin_of(&self, azimuth_rad: f64) -> usize {
        let b = ((azimuth_rad + PI) / self.increment_rad).floor() as usize;
        if b >= self.bins {
            b - self.bins
        } else {
            b
        }
    }

    /// Cuts `[x, y, z, reflectance]` points (sensor frame) into a scan stamped `sweep_start_s`.
    pub fn cut(&self, points: &[[f32; 4]], sweep_start_s: f64) -> Scan {
        let c = &self.cfg;
        let mut ranges = vec![f32::INFINITY; self.bins];
        for p in points {
            let (x, y, z) = (p[0] as f64, p[1] as f64, p[2] as f64);
            if !(z >= c.z_min_m && z <= c.z_max_m) {
                continue;
            }
            let r = x.hypot(y);
            if !(r >= c.range_min_m as f64 && r < c.range_max_m as f64) {
                continue;
            }
            let b = self.bin_of(y.atan2(x));
            ranges[b] = ranges[b].min(r as f32);
        }
        for r in &mut ranges {
            if r.is_infinite() {
                *r = f32::NAN;
            }
        }
        let angle_min_rad = -PI + 0.5 * self.increment_rad;
        let offsets = (0..self.bins)
            .map(|i| ((PI - (angle_min_rad + i as f64 * self.increment_rad)) / (2.0 * PI) * c.period_s) as f32)
            .collect();
        Scan {
            stamp_s: sweep_start_s,
            angle_min_rad,
            angle_increment_rad: self.increment_rad,
            range_min_m: c.range_min_m,
            range_max_m: c.range_max_m,
            ranges_m: ranges,
            time_offsets_s: Some(offsets),
            robot_from_sensor: c.robot_from_sensor,
        }
    }
}

/// Cuts with a configuration (validated here).
pub fn cut_velodyne(points: &[[f32; 4]], sweep_start_s: f64, cfg: &CutConfig) -> std::result::Result<Scan, String> {
    Ok(Cutter::new(cfg.clone())?.cut(points, sweep_start_s))
}

/// Decodes a KITTI Velodyne `.bin`: little-endian f32 `x y z reflectance`, 16 bytes a point.
pub fn decode_velodyne(bytes: &[u8], path: &Path) -> Result<Vec<[f32; 4]>> {
    if !bytes.len().is_multiple_of(16) {
        return Err(Error::offset(
            path,
            (bytes.len() - bytes.len() % 16) as u64,
            format!(
                "{} bytes is not a whole number of 16-byte points (x y z reflectance as f32): truncated",
                bytes.len()
            ),
        ));
    }
    let f = |b: &[u8]| f32::from_le_bytes([b[0], b[1], b[2], b[3]]);
    Ok(bytes.chunks_exact(16).map(|p| [f(&p[0..4]), f(&p[4..8]), f(&p[8..12]), f(&p[12..16])]).collect())
}

pub fn read_velodyne(path: &Path) -> Result<Vec<[f32; 4]>> {
    let bytes = std::fs::read(path).map_err(|e| read_err(path, e))?;
    decode_velodyne(&bytes, path)
}

/// One OXTS packet (the 30 fields of `oxts/dataformat.txt`); the ones slamcorr uses are named.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OxtsPacket {
    pub lat_deg: f64,
    pub lon_deg: f64,
    pub alt_m: f64,
    pub roll_rad: f64,
    pub pitch_rad: f64,
    pub yaw_rad: f64,
    /// Forward velocity `vf`, m/s.
    pub forward_mps: f64,
    /// Yaw rate about the up axis `wu`, rad/s.
    pub yaw_rate_radps: f64,
    pub fields: [f64; 30],
}

const OXTS_NAMES: [&str; 30] = [
    "lat",
    "lon",
    "alt",
    "roll",
    "pitch",
    "yaw",
    "vn",
    "ve",
    "vf",
    "vl",
    "vu",
    "ax",
    "ay",
    "az",
    "af",
    "al",
    "au",
    "wx",
    "wy",
    "wz",
    "wf",
    "wl",
    "wu",
    "pos_accuracy",
    "vel_accuracy",
    "navstat",
    "numsats",
    "posmode",
    "velmode",
    "orimode",
];

/// Parses one OXTS data file (one line of 30 numbers).
pub fn parse_oxts(text: &str, path: &Path) -> Result<OxtsPacket> {
    let rows: Vec<_> = crate::text::rows(text, None).collect();
    let [row] = rows.as_slice() else {
        return Err(Error::file(
            path,
            format!("an OXTS file holds one line of 30 numbers, found {} lines", rows.len()),
        ));
    };
    let v = row.numbers(path, &OXTS_NAMES)?;
    let plausible = || -> std::result::Result<(), String> {
        if !(v[0].abs() <= 90.0 && v[1].abs() <= 180.0) {
            return Err(format!("lat {} lon {}: outside [-90, 90] × [-180, 180] degrees", v[0], v[1]));
        }
        for (i, name) in OXTS_NAMES.iter().enumerate().skip(2) {
            let max = if (3..6).contains(&i) { 2.0 * std::f64::consts::TAU } else { crate::bounds::MAX_ABS_M };
            crate::bounds::check_bounded(name, v[i], max).map_err(|m| format!("field {}: {m}", i + 1))?;
        }
        Ok(())
    };
    plausible().map_err(|m| Error::line(path, row.line, m))?;
    let mut fields = [0.0; 30];
    fields.copy_from_slice(&v);
    Ok(OxtsPacket {
        lat_deg: v[0],
        lon_deg: v[1],
        alt_m: v[2],
        roll_rad: v[3],
        pitch_rad: v[4],
        yaw_rad: v[5],
        forward_mps: v[8],
        yaw_rate_radps: v[22],
        fields,
    })
}

pub fn read_oxts(path: &Path) -> Result<OxtsPacket> {
    parse_oxts(&crate::read_text(path)?, path)
}

/// The frame of the OXTS poses.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum OxtsFrame {
    /// East-North axes, origin at the first position; heading = the `yaw` field.
    #[default]
    EastNorth,
    /// Every pose relative to the first (`T₀⁻¹·Tᵢ`, the devkit's output), projected to 2D.
    FirstPose,
}

type Mat3 = [[f64; 3]; 3];

fn mul(a: &Mat3, b: &Mat3) -> Mat3 {
    let mut c = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            c[i][j] = (0..3).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    c
}

/// `Rz(yaw)·Ry(pitch)·Rx(roll)`, as in `convertOxtsToPose.m`.
fn rotation(p: &OxtsPacket) -> Mat3 {
    let (sx, cx) = p.roll_rad.sin_cos();
    let (sy, cy) = p.pitch_rad.sin_cos();
    let (sz, cz) = p.yaw_rad.sin_cos();
    let rx = [[1.0, 0.0, 0.0], [0.0, cx, -sx], [0.0, sx, cx]];
    let ry = [[cy, 0.0, sy], [0.0, 1.0, 0.0], [-sy, 0.0, cy]];
    let rz = [[cz, -sz, 0.0], [sz, cz, 0.0], [0.0, 0.0, 1.0]];
    mul(&rz, &mul(&ry, &rx))
}

/// Mercator position with the scale of the first latitude (`latlonToMercator.m`).
fn mercator(p: &OxtsPacket, scale: f64) -> [f64; 3] {
    const EARTH_RADIUS_M: f64 = 6378137.0;
    let x = scale * p.lon_deg * PI * EARTH_RADIUS_M / 180.0;
    let y = scale * EARTH_RADIUS_M * ((90.0 + p.lat_deg) * PI / 360.0).tan().ln();
    [x, y, p.alt_m]
}

/// The planar poses of OXTS packets (see the module doc).
pub fn oxts_poses(packets: &[OxtsPacket], frame: OxtsFrame) -> Vec<Pose2> {
    let Some(first) = packets.first() else { return Vec::new() };
    let scale = (first.lat_deg * PI / 180.0).cos();
    let t0 = mercator(first, scale);
    let r0 = rotation(first);
    packets
        .iter()
        .map(|p| {
            let t = mercator(p, scale);
            let d = [t[0] - t0[0], t[1] - t0[1], t[2] - t0[2]];
            let r = rotation(p);
            match frame {
                // Heading of the forward axis R·e_x seen from above.
                OxtsFrame::EastNorth => Pose2::new(d[0], d[1], r[1][0].atan2(r[0][0])),
                OxtsFrame::FirstPose => {
                    // T₀⁻¹·Tᵢ: rotation R₀ᵀ·Rᵢ, translation R₀ᵀ·(tᵢ − t₀).
                    let rel_t: Vec<f64> = (0..3).map(|i| (0..3).map(|k| r0[k][i] * d[k]).sum()).collect();
                    let rel_r = |i: usize, j: usize| (0..3).map(|k| r0[k][i] * r[k][j]).sum::<f64>();
                    Pose2::new(rel_t[0], rel_t[1], rel_r(1, 0).atan2(rel_r(0, 0)))
                }
            }
        })
        .collect()
}

/// OXTS packets as ground truth, stamped.
pub fn oxts_ground_truth(stamps_s: &[f64], packets: &[OxtsPacket], frame: OxtsFrame) -> Vec<GroundTruth> {
    assert_eq!(stamps_s.len(), packets.len(), "one stamp per OXTS packet");
    stamps_s
        .iter()
        .zip(oxts_poses(packets, frame))
        .map(|(&stamp_s, world_from_robot)| GroundTruth { stamp_s, world_from_robot })
        .collect()
}

/// Parses a KITTI raw timestamp `YYYY-MM-DD hh:mm:ss.fffffffff` (UTC) to Unix seconds.
pub fn parse_kitti_stamp(s: &str) -> std::result::Result<f64, String> {
    let bad = || format!("not a KITTI timestamp (YYYY-MM-DD hh:mm:ss.fff): {s:?}");
    let (date, time) = s.trim().split_once(' ').ok_or_else(bad)?;
    let d: Vec<i64> = date.split('-').map(|v| v.parse().map_err(|_| bad())).collect::<std::result::Result<_, _>>()?;
    let (hms, frac) = time.split_once('.').unwrap_or((time, "0"));
    let t: Vec<i64> = hms.split(':').map(|v| v.parse().map_err(|_| bad())).collect::<std::result::Result<_, _>>()?;
    let ([y, m, day], [hh, mm, ss]) = (d.as_slice(), t.as_slice()) else { return Err(bad()) };
    // Years of four digits: the date arithmetic below then cannot overflow.
    if !(1..=9999).contains(y)
        || !(1..=12).contains(m)
        || !(1..=31).contains(day)
        || !(0..24).contains(hh)
        || !(0..60).contains(mm)
        || !(0..61).contains(ss)
    {
        return Err(bad());
    }
    if frac.is_empty() || !frac.bytes().all(|b| b.is_ascii_digit()) {
        return Err(bad());
    }
    let frac_s: f64 = format!("0.{frac}").parse().map_err(|_| bad())?;
    // Days from 1970-01-01 of a proleptic Gregorian date (H. Hinnant, "days_from_civil").
    let (y, m) = if *m <= 2 { (y - 1, m + 9) } else { (*y, m - 3) };
    let era = y.div_euclid(400);
    let yoe = y - era * 400;
    let doy = (153 * m + 2) / 5 + day - 1;
    let doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
    let days = era * 146097 + doe - 719468;
    Ok((days * 86400 + hh * 3600 + mm * 60 + ss) as f64 + frac_s)
}

/// Reads a KITTI `timestamps*.txt` file.
pub fn read_kitti_stamps(path: &Path) -> Result<Vec<f64>> {
    let text = crate::read_text(path)?;
    text.lines()
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(i, l)| parse_kitti_stamp(l).map_err(|m| Error::line(path, i + 1, m)))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kitti_stamp_to_unix_seconds() {
        // date -u -d '2011-09-26 13:02:25' +%s = 1317042145
        let t = parse_kitti_stamp("2011-09-26 13:02:25.964389445").unwrap();
        assert!((t - 1_317_042_145.0 - 0.964_389_445).abs() < 1e-6, "{t}");
        assert_eq!(parse_kitti_stamp("1970-01-01 00:00:00.0").unwrap(), 0.0);
        assert!(parse_kitti_stamp("2011-13-26 13:02:25.9").is_err());
    }

    #[test]
    fn fuzz_crash_a_year_beyond_four_digits_is_an_error_not_an_overflow() {
        // Found by the `oxts` fuzz target: the date arithmetic overflowed an i64.
        let e = parse_kitti_stamp("2347616201102011-09-26 13:02:26.0").unwrap_err();
        assert!(e.contains("not a KITTI timestamp"), "{e}");
        assert!(parse_kitti_stamp("-5-09-26 13:02:26.0").is_err());
        assert!(parse_kitti_stamp("9999-12-31 23:59:59.0").is_ok());
    }

    #[test]
    fn cutter_rejects_a_step_that_does_not_divide_360() {
        assert!(Cutter::new(CutConfig { step_deg: 0.07, ..CutConfig::default() }).is_err());
        assert_eq!(Cutter::new(CutConfig::default()).unwrap().bins(), 4000);
    }
}

/// How a KITTI raw drive is read.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct KittiOptions {
    pub cut: CutConfig,
    pub oxts_frame: OxtsFrame,
}

/// A KITTI raw drive directory (`oxts/`, `velodyne_points/` of a `*_sync` drive) or a single
/// Velodyne `.bin`, as a stream: OXTS poses as ground truth and cut Velodyne sweeps as scans,
/// merged in time order. Sweep stamps are `velodyne_points/timestamps_start.txt`, or
/// `timestamps.txt` − period/2 when only that exists; a lone `.bin` is stamped 0.
pub struct KittiRawLog {
    cutter: Cutter,
    ground_truth: std::vec::IntoIter<GroundTruth>,
    sweeps: std::vec::IntoIter<(f64, std::path::PathBuf)>,
    next_gt: Option<GroundTruth>,
    next_sweep: Option<(f64, std::path::PathBuf)>,
    done: bool,
}

fn sorted_files(dir: &Path, ext: &str) -> Result<Vec<std::path::PathBuf>> {
    let mut files: Vec<_> = std::fs::read_dir(dir)
        .map_err(|e| read_err(dir, e))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == ext))
        .collect();
    files.sort();
    Ok(files)
}

impl KittiRawLog {
    pub fn open(path: &Path, options: &KittiOptions) -> Result<KittiRawLog> {
        let cutter =
            Cutter::new(options.cut.clone()).map_err(|m| Error::file(path, format!("cut configuration: {m}")))?;
        let mut ground_truth = Vec::new();
        let mut sweeps = Vec::new();
        if path.is_file() {
            sweeps.push((0.0, path.to_path_buf()));
        } else {
            let oxts = path.join("oxts");
            if oxts.is_dir() {
                let files = sorted_files(&oxts.join("data"), "txt")?;
                let stamps_path = oxts.join("timestamps.txt");
                let stamps = read_kitti_stamps(&stamps_path)?;
                if stamps.len() < files.len() {
                    return Err(Error::file(
                        &stamps_path,
                        format!("{} stamps for {} OXTS files", stamps.len(), files.len()),
                    ));
                }
                let packets = files.iter().map(|f| read_oxts(f)).collect::<Result<Vec<_>>>()?;
                ground_truth = oxts_ground_truth(&stamps[..packets.len()], &packets, options.oxts_frame);
            }
            let velo = path.join("velodyne_points");
            if velo.is_dir() {
                let data = velo.join("data");
                let files = if data.is_dir() { sorted_files(&data, "bin")? } else { Vec::new() };
                let start = velo.join("timestamps_start.txt");
                let (stamps_path, shift) = if start.exists() {
                    (start, 0.0)
                } else {
                    (velo.join("timestamps.txt"), -0.5 * options.cut.period_s)
                };
                if !files.is_empty() {
                    let stamps = read_kitti_stamps(&stamps_path)?;
                    if stamps.len() < files.len() {
                        return Err(Error::file(
                            &stamps_path,
                            format!("{} stamps for {} Velodyne files", stamps.len(), files.len()),
                        ));
                    }
                    sweeps = stamps.iter().map(|t| t + shift).zip(files).collect();
                }
            }
            if ground_truth.is_empty() && sweeps.is_empty() {
                return Err(Error::file(
                    path,
                    "not a KITTI raw drive: no oxts/data/*.txt nor velodyne_points/data/*.bin",
                ));
            }
        }
        let mut ground_truth = ground_truth.into_iter();
        let mut sweeps = sweeps.into_iter();
        Ok(KittiRawLog {
            cutter,
            next_gt: ground_truth.next(),
            next_sweep: sweeps.next(),
            ground_truth,
            sweeps,
            done: false,
        })
    }
}

impl Iterator for KittiRawLog {
    type Item = Result<LogRecord>;
    fn next(&mut self) -> Option<Self::Item> {
        if self.done {
            return None;
        }
        let gt_first = match (&self.next_gt, &self.next_sweep) {
            (None, None) => return None,
            (Some(g), Some((t, _))) => g.stamp_s <= *t,
            (g, _) => g.is_some(),
        };
        if gt_first {
            let g = self.next_gt.take();
            self.next_gt = self.ground_truth.next();
            return g.map(|g| Ok(LogRecord::GroundTruth(g)));
        }
        let (stamp_s, file) = self.next_sweep.take()?;
        self.next_sweep = self.sweeps.next();
        match read_velodyne(&file) {
            Ok(points) => Some(Ok(LogRecord::Scan(self.cutter.cut(&points, stamp_s)))),
            Err(e) => {
                self.done = true;
                Some(Err(e))
            }
        }
    }
}
