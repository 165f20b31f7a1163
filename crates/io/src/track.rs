//! The track directory (docs/design.md §8) that `slamcorr simulate` and `slamcorr convert` write and the
//! SLAM reads:
//!
//! ```text
//! track.toml             [track] format_version sensor rate_hz source seed frames beams
//!                        [scan] angle_min_rad angle_increment_rad range_min_m range_max_m
//!                               robot_from_sensor = [x, y, theta]
//!                        [extra] free-form string pairs (world, route, ...)
//! scans.npy              f32, frames × beams, metres (NaN or ≥ range_max: no return)
//! time_offsets.npy       f32, frames × beams, seconds after the frame stamp (when present)
//! times.txt              one stamp a frame, seconds, strictly increasing
//! groundtruth.tum        ground-truth poses (when known)
//! odometry.tum           odometry poses (when the source has them)
//! world.png              a picture of the world and the route (simulated tracks)
//! manifest.toml          every file above and its size in bytes, written last
//! ```
//!
//! Every scan of a track shares one geometry (angles, range limits, mounting), which the reader
//! checks like every log reader does ([`crate::bounds`]: a non-zero angle step, `0 ≤ range_min <
//! range_max`, no negative range), with a finite `rate_hz` in [0, 1e6]. `numpy.load`
//! reads the arrays (`np.load("scans.npy").shape == (frames, beams)`). The directory is written
//! whole into a temporary sibling and renamed into place with its manifest
//! ([`crate::OutputDir`]), replacing a previous track only then: a killed `simulate` or `convert`
//! leaves no track, or the previous one whole, never new scans beside an old `track.toml`; the
//! reader refuses a directory whose files do not match its manifest.

use crate::trajectory::{read_times, read_trajectory, write_times, write_trajectory, TrajectoryFormat};
use crate::{bounds, npy, Error, Result};
use serde::{Deserialize, Serialize};
use slamcorr_geom::{Pose2, Scan, Trajectory};
use std::collections::BTreeMap;
use std::path::Path;

pub const FORMAT_VERSION: u32 = 1;
pub const TRACK_TOML: &str = "track.toml";
pub const SCANS_NPY: &str = "scans.npy";
pub const TIME_OFFSETS_NPY: &str = "time_offsets.npy";
pub const TIMES_TXT: &str = "times.txt";
pub const GROUNDTRUTH_TUM: &str = "groundtruth.tum";
pub const ODOMETRY_TUM: &str = "odometry.tum";
pub const WORLD_PNG: &str = "world.png";

/// Every name a track directory may hold (with the experiment's stage mark): an existing
/// directory holding anything else is not replaced.
const KNOWN: [&str; 8] =
    [TRACK_TOML, SCANS_NPY, TIME_OFFSETS_NPY, TIMES_TXT, GROUNDTRUTH_TUM, ODOMETRY_TUM, WORLD_PNG, "stage.json"];

/// What produced a track.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TrackMeta {
    /// Sensor preset or model (`hdl64-cut`, `ibeo-lux-x5`, `sick-lms`, ...).
    pub sensor: String,
    /// Nominal scan rate, Hz.
    pub rate_hz: f64,
    /// Where the track comes from (`simulate city`, `convert intel.orig.bag`, ...).
    pub source: String,
    /// Seed of a simulated track.
    pub seed: Option<u64>,
    /// Free-form metadata, sorted by key.
    #[serde(default)]
    pub extra: BTreeMap<String, String>,
}

/// A track in memory: scans with their geometry, and the poses that go with them.
#[derive(Clone, Debug, PartialEq)]
pub struct Track {
    pub meta: TrackMeta,
    pub scans: Vec<Scan>,
    pub ground_truth: Option<Trajectory>,
    pub odometry: Option<Trajectory>,
}

#[derive(Serialize, Deserialize)]
struct TrackToml {
    track: TrackSection,
    scan: ScanSection,
    #[serde(default)]
    extra: BTreeMap<String, String>,
}

#[derive(Serialize, Deserialize)]
struct TrackSection {
    format_version: u32,
    sensor: String,
    rate_hz: f64,
    source: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    seed: Option<u64>,
    frames: usize,
    beams: usize,
}

#[derive(Serialize, Deserialize)]
struct ScanSection {
    angle_min_rad: f64,
    angle_increment_rad: f64,
    range_min_m: f32,
    range_max_m: f32,
    robot_from_sensor: [f64; 3],
}

/// The first scan whose geometry (beams, angles, range limits, mounting, time offsets) differs
/// from scan 0's: a track has one geometry, so such scans cannot become a track.
pub fn first_geometry_change(scans: &[Scan]) -> Option<usize> {
    let first = scans.first()?;
    scans.iter().position(|s| !same_geometry(first, s))
}

fn same_geometry(a: &Scan, b: &Scan) -> bool {
    a.angle_min_rad == b.angle_min_rad
        && a.angle_increment_rad == b.angle_increment_rad
        && a.range_min_m == b.range_min_m
        && a.range_max_m == b.range_max_m
        && a.robot_from_sensor == b.robot_from_sensor
        && a.beam_count() == b.beam_count()
        && a.time_offsets_s.is_some() == b.time_offsets_s.is_some()
}

/// Writes a track directory (its parents created if missing), replacing a previous one whole.
pub fn write_track(dir: &Path, track: &Track) -> Result<()> {
    write_track_with(dir, track, &[])
}

/// [`write_track`] with `extra` files (name, bytes) of [`KNOWN`]'s names in the directory
/// (`world.png`).
pub fn write_track_with(dir: &Path, track: &Track, extra: &[(&str, &[u8])]) -> Result<()> {
    let mut w = TrackWriter::create(dir, track.scans.len())?;
    for s in &track.scans {
        w.push(s)?;
    }
    w.finish(&track.meta, track.ground_truth.as_ref(), track.odometry.as_ref(), extra)
}

/// Writes a track directory scan by scan, for tracks too long to hold in memory (a simulated
/// drive of 100 km has 3 GB of ranges and as much of time offsets): `scans.npy` and `time_offsets.npy` stream to disk
/// row by row. The directory appears whole at [`TrackWriter::finish`] (until then it is a
/// temporary sibling, removed if the writer is dropped unfinished), replacing a previous track.
pub struct TrackWriter {
    out: crate::OutputDir,
    toml_path: std::path::PathBuf,
    frames: usize,
    /// Scan 0: the geometry every scan must share.
    first: Option<Scan>,
    ranges: Option<npy::StreamWriter<f32>>,
    offsets: Option<npy::StreamWriter<f32>>,
    stamps: Vec<f64>,
}

impl TrackWriter {
    /// Starts a track of `frames` scans that will become `dir` (its parents are created).
    pub fn create(dir: &Path, frames: usize) -> Result<TrackWriter> {
        let toml_path = dir.join(TRACK_TOML);
        if frames == 0 {
            return Err(Error::file(&toml_path, "a track needs at least one scan"));
        }
        Ok(TrackWriter {
            out: crate::OutputDir::begin(dir, &KNOWN)?,
            toml_path,
            frames,
            first: None,
            ranges: None,
            offsets: None,
            stamps: Vec::with_capacity(frames),
        })
    }

    /// Appends the next scan: the geometry of scan 0, a stamp after the previous one.
    pub fn push(&mut self, s: &Scan) -> Result<()> {
        let i = self.stamps.len();
        let bad = |msg: String| Err(Error::file(&self.toml_path, msg));
        if i == self.frames {
            return bad(format!("more than the {} scans the track was started with", self.frames));
        }
        let beams = s.beam_count();
        if let Some(t) = s.time_offsets_s.as_ref().filter(|t| t.len() != beams) {
            return bad(format!("scan {i} has {} time offsets for {beams} beams", t.len()));
        }
        match &self.first {
            None if beams == 0 => return bad("scan 0 has no beams".into()),
            None => {
                let staging = self.out.path();
                self.ranges = Some(npy::StreamWriter::create(&staging.join(SCANS_NPY), self.frames, beams)?);
                if s.time_offsets_s.is_some() {
                    let path = staging.join(TIME_OFFSETS_NPY);
                    self.offsets = Some(npy::StreamWriter::create(&path, self.frames, beams)?);
                }
                self.first = Some(s.clone());
            }
            Some(first) if !same_geometry(first, s) => {
                return bad(format!(
                    "scan {i} differs from scan 0 in beams, angles, range limits, mounting or time offsets: \
                     a track has one geometry"
                ))
            }
            Some(_) if s.stamp_s <= self.stamps[i - 1] => {
                return bad(format!(
                    "scan {i} stamp {} does not follow {}: stamps must strictly increase",
                    s.stamp_s,
                    self.stamps[i - 1]
                ))
            }
            Some(_) => {}
        }
        self.ranges.as_mut().expect("created at scan 0").row(&s.ranges_m)?;
        if let (Some(w), Some(t)) = (self.offsets.as_mut(), &s.time_offsets_s) {
            w.row(t)?;
        }
        self.stamps.push(s.stamp_s);
        Ok(())
    }

    /// Writes the rest (`times.txt`, the trajectories, `extra` files of [`KNOWN`]'s names,
    /// `track.toml`, the manifest) and renames the directory into place; every scan announced
    /// at [`TrackWriter::create`] must have been pushed.
    pub fn finish(
        self,
        meta: &TrackMeta,
        ground_truth: Option<&Trajectory>,
        odometry: Option<&Trajectory>,
        extra: &[(&str, &[u8])],
    ) -> Result<()> {
        let (frames, pushed) = (self.frames, self.stamps.len());
        let (Some(first), Some(ranges)) = (self.first, self.ranges) else {
            return Err(Error::file(&self.toml_path, "a track needs at least one scan"));
        };
        if pushed != frames {
            return Err(Error::file(
                &self.toml_path,
                format!("{pushed} scans of the {frames} the track was started with"),
            ));
        }
        for (name, _) in extra {
            assert!(KNOWN.contains(name), "{name} is not a file of a track directory");
        }
        let beams = first.beam_count();
        ranges.finish()?;
        if let Some(w) = self.offsets {
            w.finish()?;
        }
        let staging = self.out.path();
        write_times(&staging.join(TIMES_TXT), &self.stamps)?;
        for (name, traj) in [(GROUNDTRUTH_TUM, ground_truth), (ODOMETRY_TUM, odometry)] {
            if let Some(t) = traj {
                write_trajectory(&staging.join(name), TrajectoryFormat::Tum, t)?;
            }
        }
        for (name, bytes) in extra {
            crate::write_bytes_atomic(&staging.join(name), bytes)?;
        }
        let m = first.robot_from_sensor;
        let doc = TrackToml {
            track: TrackSection {
                format_version: FORMAT_VERSION,
                sensor: meta.sensor.clone(),
                rate_hz: meta.rate_hz,
                source: meta.source.clone(),
                seed: meta.seed,
                frames,
                beams,
            },
            scan: ScanSection {
                angle_min_rad: first.angle_min_rad,
                angle_increment_rad: first.angle_increment_rad,
                range_min_m: first.range_min_m,
                range_max_m: first.range_max_m,
                robot_from_sensor: [m.x, m.y, m.theta],
            },
            extra: meta.extra.clone(),
        };
        let text = toml::to_string(&doc).map_err(|e| Error::file(&self.toml_path, format!("cannot encode: {e}")))?;
        crate::write_bytes_atomic(&staging.join(TRACK_TOML), text.as_bytes())?;
        self.out.commit()
    }
}

/// The 1-based line of `key = ...` in a TOML text (1 when not found).
fn key_line(text: &str, key: &str) -> usize {
    text.lines()
        .position(|l| l.trim_start().strip_prefix(key).is_some_and(|r| r.trim_start().starts_with('=')))
        .map_or(1, |i| i + 1)
}

/// The plausibility of `track.toml`'s numbers ([`crate::bounds`]), each error at its key's line.
fn check_meta(doc: &TrackToml, text: &str, path: &Path) -> Result<()> {
    let at = |key: &str, msg: String| Error::line(path, key_line(text, key), msg);
    let t = &doc.track;
    if !(t.rate_hz.is_finite() && (0.0..=1e6).contains(&t.rate_hz)) {
        return Err(at("rate_hz", format!("track.rate_hz {}: must be a finite rate in [0, 1e6] Hz", t.rate_hz)));
    }
    if t.frames == 0 || t.beams == 0 {
        return Err(at(
            "frames",
            format!("track.frames {} × beams {}: a track has scans and beams", t.frames, t.beams),
        ));
    }
    let s = &doc.scan;
    bounds::check_scan_geometry(s.angle_min_rad, s.angle_increment_rad, t.beams, s.range_min_m, s.range_max_m)
        .map_err(|m| {
            let key = ["angle_min", "angle_increment", "range_min", "range_max"]
                .into_iter()
                .find(|k| m.starts_with(k))
                .map_or("angle_increment_rad".to_string(), |k| {
                    format!("{k}_{}", if k.starts_with("angle") { "rad" } else { "m" })
                });
            at(&key, format!("scan: {m}"))
        })?;
    let [x, y, theta] = s.robot_from_sensor;
    bounds::check_xy_theta("robot_from_sensor", x, y, theta).map_err(|m| at("robot_from_sensor", format!("scan: {m}")))
}

/// `track.toml` parsed and checked: what the track is, its size, and the geometry every scan
/// shares (as a scan without ranges).
#[derive(Clone, Debug, PartialEq)]
pub struct TrackHeader {
    pub meta: TrackMeta,
    pub frames: usize,
    pub beams: usize,
    pub geometry: Scan,
}

/// Parses the text of a `track.toml` (`path` names it in errors, with the line of the field).
pub fn parse_track_toml(text: &str, path: &Path) -> Result<TrackHeader> {
    let doc: TrackToml = toml::from_str(text).map_err(|e| crate::text::toml_error(path, text, &e))?;
    let t = &doc.track;
    if t.format_version != FORMAT_VERSION {
        return Err(Error::file(
            path,
            format!("track format_version {}, this slamcorr reads {FORMAT_VERSION}", t.format_version),
        ));
    }
    check_meta(&doc, text, path)?;
    let s = &doc.scan;
    let [x, y, theta] = s.robot_from_sensor;
    Ok(TrackHeader {
        meta: TrackMeta {
            sensor: t.sensor.clone(),
            rate_hz: t.rate_hz,
            source: t.source.clone(),
            seed: t.seed,
            extra: doc.extra.clone(),
        },
        frames: t.frames,
        beams: t.beams,
        geometry: Scan {
            stamp_s: 0.0,
            angle_min_rad: s.angle_min_rad,
            angle_increment_rad: s.angle_increment_rad,
            range_min_m: s.range_min_m,
            range_max_m: s.range_max_m,
            ranges_m: Vec::new(),
            time_offsets_s: None,
            robot_from_sensor: Pose2::new(x, y, theta),
        },
    })
}

/// Reads a track directory, checking it against its manifest (when it has one: every directory
/// slamcorr writes) and every file against `track.toml`.
pub fn read_track(dir: &Path) -> Result<Track> {
    crate::check_manifest(dir)?;
    let toml_path = dir.join(TRACK_TOML);
    let header = parse_track_toml(&crate::read_text(&toml_path)?, &toml_path)?;
    let (frames, beams) = (header.frames, header.beams);
    let load = |name: &str| -> Result<Vec<f32>> {
        let path = dir.join(name);
        let (shape, data) = npy::read::<f32>(&path)?;
        if shape != [frames, beams] {
            return Err(Error::file(&path, format!("shape {shape:?}, track.toml says ({frames}, {beams})")));
        }
        Ok(data)
    };
    let ranges = load(SCANS_NPY)?;
    if let Some(k) = ranges.iter().position(|r| r.is_finite() && *r < 0.0) {
        return Err(Error::file(
            &dir.join(SCANS_NPY),
            format!(
                "frame {}, beam {}: range {} is negative; a range is never negative",
                k / beams,
                k % beams,
                ranges[k]
            ),
        ));
    }
    let offsets = if dir.join(TIME_OFFSETS_NPY).exists() { Some(load(TIME_OFFSETS_NPY)?) } else { None };
    let times_path = dir.join(TIMES_TXT);
    let stamps = read_times(&times_path)?;
    if stamps.len() != frames {
        return Err(Error::file(&times_path, format!("{} stamps for the {frames} frames of track.toml", stamps.len())));
    }
    let scans = (0..frames)
        .map(|i| Scan {
            stamp_s: stamps[i],
            ranges_m: ranges[i * beams..(i + 1) * beams].to_vec(),
            time_offsets_s: offsets.as_ref().map(|o| o[i * beams..(i + 1) * beams].to_vec()),
            ..header.geometry.clone()
        })
        .collect();
    let optional = |name: &str| -> Result<Option<Trajectory>> {
        let path = dir.join(name);
        if path.exists() {
            Ok(Some(read_trajectory(&path, TrajectoryFormat::Tum, None)?))
        } else {
            Ok(None)
        }
    };
    Ok(Track { meta: header.meta, scans, ground_truth: optional(GROUNDTRUTH_TUM)?, odometry: optional(ODOMETRY_TUM)? })
}

/// What [`track_from_log`] had to change to make a log a track.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FromLogStats {
    /// Scans that were out of time order in the log (the track is sorted by stamp).
    pub scans_reordered: usize,
    /// Records dropped because an earlier one of the same stream had the same stamp.
    pub scans_duplicate: usize,
    pub odometry_duplicate: usize,
    pub ground_truth_duplicate: usize,
}

/// Turns a log into a track: scans, odometry and ground truth each sorted by stamp (stable),
/// later duplicates of a stamp dropped. `meta.rate_hz` of 0 is replaced by the mean scan rate.
pub fn track_from_log(log: crate::LogData, mut meta: TrackMeta) -> (Track, FromLogStats) {
    let mut stats = FromLogStats::default();
    let mut scans = log.scans;
    stats.scans_reordered = scans.windows(2).filter(|w| w[1].stamp_s < w[0].stamp_s).count();
    scans.sort_by(|a, b| a.stamp_s.total_cmp(&b.stamp_s));
    let before = scans.len();
    scans.dedup_by(|b, a| a.stamp_s == b.stamp_s);
    stats.scans_duplicate = before - scans.len();
    let trajectory = |mut v: Vec<(f64, Pose2)>, dropped: &mut usize| -> Option<Trajectory> {
        v.sort_by(|a, b| a.0.total_cmp(&b.0));
        let before = v.len();
        v.dedup_by(|b, a| a.0 == b.0);
        *dropped = before - v.len();
        (!v.is_empty()).then(|| Trajectory::new(v.iter().map(|p| p.0).collect(), v.iter().map(|p| p.1).collect()))
    };
    let odometry = trajectory(
        log.odometry.iter().map(|o| (o.stamp_s, o.odom_from_robot)).collect(),
        &mut stats.odometry_duplicate,
    );
    let ground_truth = trajectory(
        log.ground_truth.iter().map(|g| (g.stamp_s, g.world_from_robot)).collect(),
        &mut stats.ground_truth_duplicate,
    );
    if meta.rate_hz == 0.0 && scans.len() > 1 {
        let span = scans[scans.len() - 1].stamp_s - scans[0].stamp_s;
        meta.rate_hz = if span > 0.0 { (scans.len() - 1) as f64 / span } else { 0.0 };
    }
    (Track { meta, scans, ground_truth, odometry }, stats)
}
