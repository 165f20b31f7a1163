//! [`LaserLog`]: any supported log, detected from its content, as one stream of records.

use super::reading::{open, read_err, read_up_to};
use super::record::{GroundTruth, LogRecord};
use super::{bag, carmen, kitti_raw, mcap, sqlite};
use crate::{Error, Result};
use slamcorr_geom::{Odometry, Scan, Trajectory};
use std::path::{Path, PathBuf};

/// The log formats `slamcorr` reads.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum LogFormat {
    /// CARMEN text log, plain (`.log`, `.clf`) or gzip-compressed (detected from the content).
    Carmen,
    /// ROS1 bag, format 2.0.
    RosBag,
    /// ROS 2 bag in MCAP storage: a `.mcap` file, or a rosbag2 directory (`metadata.yaml`) with one.
    Ros2Mcap,
    /// ROS 2 bag in SQLite storage: a `.db3` file, or a rosbag2 directory with one.
    Ros2Sqlite,
    /// KITTI raw: a drive directory (`oxts/`, `velodyne_points/`) or one Velodyne `.bin`.
    KittiRaw,
}

impl LogFormat {
    pub fn name(self) -> &'static str {
        match self {
            LogFormat::Carmen => "carmen",
            LogFormat::RosBag => "rosbag",
            LogFormat::Ros2Mcap => "rosbag2-mcap",
            LogFormat::Ros2Sqlite => "rosbag2-sqlite3",
            LogFormat::KittiRaw => "kitti-raw",
        }
    }

    /// Detects the format: a directory with a `metadata.yaml` is a rosbag2 bag (MCAP or SQLite
    /// by the extension of its storage file), another directory or a `.bin` file is KITTI raw; a
    /// file starting with the bag magic `#ROSBAG V` is a ROS1 bag, one with the MCAP magic a ROS 2
    /// MCAP bag, one with the SQLite magic a ROS 2 SQLite bag; an empty file, or a `.bag`,
    /// `.mcap` or `.db3` without its magic, is an error; anything else is read as CARMEN text.
    pub fn detect(path: &Path) -> Result<LogFormat> {
        if path.is_dir() {
            if path.join("metadata.yaml").is_file() {
                let storage = super::reading::rosbag2_storage_file(path)?;
                if storage.extension().is_some_and(|e| e == "db3") {
                    return Ok(LogFormat::Ros2Sqlite);
                }
                return Ok(LogFormat::Ros2Mcap);
            }
            return Ok(LogFormat::KittiRaw);
        }
        if path.extension().is_some_and(|e| e == "bin") {
            // A Velodyne scan: it must exist ("no such file", not "not a KITTI raw drive").
            open(path)?;
            return Ok(LogFormat::KittiRaw);
        }
        let mut head = [0u8; 16];
        let mut file = open(path)?;
        let n = read_up_to(&mut file, &mut head).map_err(|source| read_err(path, source))?;
        if head[..n].starts_with(b"#ROSBAG V") {
            return Ok(LogFormat::RosBag);
        }
        if head[..n].starts_with(mcap::MAGIC) {
            return Ok(LogFormat::Ros2Mcap);
        }
        if head[..n].starts_with(sqlite::MAGIC) {
            return Ok(LogFormat::Ros2Sqlite);
        }
        if n == 0 {
            return Err(Error::file(path, "the file is empty (0 bytes): not a laser log"));
        }
        if path.extension().is_some_and(|e| e.eq_ignore_ascii_case("bag")) {
            return Err(Error::offset(path, 0, "not a ROS bag: the file does not start with \"#ROSBAG V\""));
        }
        if path.extension().is_some_and(|e| e.eq_ignore_ascii_case("mcap")) {
            return Err(Error::offset(path, 0, "not an MCAP file: the file does not start with the MCAP magic"));
        }
        if path.extension().is_some_and(|e| e.eq_ignore_ascii_case("db3")) {
            return Err(Error::offset(
                path,
                0,
                "not an SQLite database: the file does not start with \"SQLite format 3\\0\"",
            ));
        }
        Ok(LogFormat::Carmen)
    }
}

impl std::fmt::Display for LogFormat {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// How to read a log: which bag topics (ROS1 and ROS 2) hold what, and which CARMEN odometry to use.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LogOptions {
    pub bag: bag::BagTopics,
    pub carmen: carmen::CarmenOptions,
    pub kitti: kitti_raw::KittiOptions,
}

/// A streaming laser log: an iterator over its records, in file order.
/// The stream ends with an error when it held no scan: a log without one is unusable to every
/// command, and an empty result would hide a wrong file or topic.
pub struct LaserLog {
    format: LogFormat,
    path: PathBuf,
    inner: Box<dyn Iterator<Item = Result<LogRecord>> + Send>,
    scans: u64,
    done: bool,
}

impl LaserLog {
    /// Opens a log, detecting its format from its content.
    pub fn open(path: &Path, options: &LogOptions) -> Result<LaserLog> {
        let format = LogFormat::detect(path)?;
        // Point clouds (ROS 2 bags) are cut as KITTI raw sweeps are.
        let cloud_cutter = match (&options.bag.cloud, format) {
            (None, _) => None,
            (Some(_), LogFormat::Ros2Mcap | LogFormat::Ros2Sqlite) => Some(
                kitti_raw::Cutter::new(options.kitti.cut.clone())
                    .map_err(|m| Error::file(path, format!("point cloud cut configuration: {m}")))?,
            ),
            (Some(t), _) => {
                return Err(Error::file(
                    path,
                    format!(
                        "point cloud topic {t:?}: only ROS 2 bags are read for point clouds, this is a {format} log"
                    ),
                ))
            }
        };
        let inner: Box<dyn Iterator<Item = Result<LogRecord>> + Send> = match format {
            LogFormat::RosBag => Box::new(bag::BagLog::open(path, &options.bag)?),
            LogFormat::Ros2Mcap => Box::new(mcap::McapLog::open(path, &options.bag)?.cutting_clouds(cloud_cutter)),
            LogFormat::Ros2Sqlite => Box::new(sqlite::Db3Log::open(path, &options.bag)?.cutting_clouds(cloud_cutter)),
            LogFormat::Carmen => Box::new(carmen::CarmenLog::open(path, &options.carmen)?),
            LogFormat::KittiRaw => Box::new(kitti_raw::KittiRawLog::open(path, &options.kitti)?),
        };
        Ok(LaserLog { format, path: path.to_path_buf(), inner, scans: 0, done: false })
    }

    pub fn format(&self) -> LogFormat {
        self.format
    }

    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Reads the whole log into memory.
    pub fn read_all(self) -> Result<LogData> {
        let mut data = LogData::default();
        for record in self {
            match record? {
                LogRecord::Scan(s) => data.scans.push(s),
                LogRecord::Odometry(o) => data.odometry.push(o),
                LogRecord::GroundTruth(g) => data.ground_truth.push(g),
            }
        }
        Ok(data)
    }
}

impl Iterator for LaserLog {
    type Item = Result<LogRecord>;
    fn next(&mut self) -> Option<Self::Item> {
        if self.done {
            return None;
        }
        match self.inner.next() {
            Some(Ok(record)) => {
                self.scans += matches!(record, LogRecord::Scan(_)) as u64;
                Some(Ok(record))
            }
            Some(Err(e)) => {
                self.done = true;
                Some(Err(e))
            }
            None => {
                self.done = true;
                (self.scans == 0).then(|| {
                    Err(Error::file(&self.path, format!("no scans: the {} log holds no laser scan", self.format)))
                })
            }
        }
    }
}

/// A whole log in memory, each stream in file order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct LogData {
    pub scans: Vec<Scan>,
    pub odometry: Vec<Odometry>,
    pub ground_truth: Vec<GroundTruth>,
}

impl LogData {
    /// The odometry poses as a trajectory (in file order; stamps may not increase).
    pub fn odometry_trajectory(&self) -> Trajectory {
        Trajectory::new(
            self.odometry.iter().map(|o| o.stamp_s).collect(),
            self.odometry.iter().map(|o| o.odom_from_robot).collect(),
        )
    }

    /// The ground-truth poses as a trajectory.
    pub fn ground_truth_trajectory(&self) -> Trajectory {
        Trajectory::new(
            self.ground_truth.iter().map(|g| g.stamp_s).collect(),
            self.ground_truth.iter().map(|g| g.world_from_robot).collect(),
        )
    }
}

/// Reads a whole log (any format) into memory.
pub fn read_log(path: &Path, options: &LogOptions) -> Result<LogData> {
    LaserLog::open(path, options)?.read_all()
}
