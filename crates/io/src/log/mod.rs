//! Laser logs (docs/design.md §8): CARMEN text (plain or gzip), ROS1 bags (format 2.0), ROS 2 bags
//! in MCAP or SQLite storage and KITTI raw
//! drives (Velodyne cut, OXTS), read as one stream of [`LogRecord`]s: scans, odometry and ground truth, in file
//! order.
//!
//! [`LaserLog`] is an iterator that holds one line (CARMEN) or one chunk (bag, MCAP) or one batch of rows (SQLite) in memory at a
//! time, so a 100k-scan log is never loaded whole unless [`LaserLog::read_all`] is asked for.
//! Each item is a `Result`: the first error (naming the file and the line or byte offset) ends the
//! stream, and a log that held no scan ends with an error. Every record is checked for
//! plausibility ([`crate::bounds`]): no negative range, a non-zero angle step, `0 ≤ range_min <
//! range_max`, poses and stamps finite and bounded.
//!
//! ```no_run
//! use slamcorr_io::log::{LaserLog, LogOptions, LogRecord};
//! use std::path::Path;
//!
//! let mut scans = 0;
//! for record in LaserLog::open(Path::new("intel.orig.bag"), &LogOptions::default())? {
//!     if let LogRecord::Scan(scan) = record? {
//!         scans += 1;
//!     }
//! }
//! # Ok::<(), slamcorr_io::Error>(())
//! ```

pub mod bag;
pub mod bag_write;
pub mod carmen;
pub mod cdr;
pub mod kitti_raw;
pub mod mcap;
mod point_cloud;
pub mod reference;
pub mod ros_msg;
pub mod sqlite;
mod summary;
mod topics;

mod laser_log;
mod reading;
mod record;

pub use laser_log::{read_log, LaserLog, LogData, LogFormat, LogOptions};
pub use record::{GroundTruth, LogRecord};
pub use reference::{read_carmen_reference, CarmenReference};
pub use summary::LogSummary;
