//! File formats of slamcorr (docs/design.md §8). This crate and the CLI are the only places that touch
//! files; everything else works on the in-memory types of `slamcorr-geom`.
//!
//! - [`trajectory`]: TUM, KITTI (with an optional times file) and the 2D CSV, readers and writers
//!   in pairs, with the projection of 3D inputs to the plane documented there.
//! - [`relations`]: the Freiburg `.relations` ground truth.
//! - [`spread`]: the per-frame ensemble spread of a correction (`slamcorr correct --spread`).
//! - [`log`]: laser logs as a stream of scans, odometry and ground truth ([`LaserLog`]): CARMEN
//!   (plain or gzip, reader and writer), ROS1 bags (format 2.0, bz2 / lz4 chunks), ROS 2 bags in
//!   MCAP storage (CDR messages; none / lz4 / zstd chunks), the KITTI raw
//!   Velodyne cut and OXTS poses; [`LogSummary`] is what `slamcorr info` prints.
//! - [`track`]: the track directory (`track.toml`, `scans.npy`, `times.txt`, `groundtruth.tum`,
//!   `odometry.tum`) the simulator writes and the SLAM reads; [`npy`]: `.npy` arrays.
//! - [`slam_run`]: the SLAM run directory (`trajectory.tum`, `likelihoods.npy`, `slam.toml`, ...),
//!   [`read_slam_run`] and [`SlamRunWriter`].
//! - [`write_atomic`], [`OutputDir`]: every output file, and every output directory with its
//!   `manifest.toml`, is written under a temporary name and renamed into place; readers check
//!   a directory's manifest ([`check_manifest`]). [`file_name`]: a name read from an input that
//!   becomes part of an output path is one plain file name.
//!
//! Every error names the file, and for text formats the 1-based line and the field:
//!
//! ```
//! use slamcorr_io::{parse_trajectory, TrajectoryFormat};
//! use std::path::Path;
//!
//! let text = "0.0 1 2 0 0 0 0 1\n0.1 1.5 2 0 0 0 0 one\n";
//! let err = parse_trajectory(text, Path::new("run.tum"), TrajectoryFormat::Tum).unwrap_err();
//! assert_eq!(err.to_string(), "run.tum:2: field 8 (qw): not a number: \"one\"");
//! ```

mod atomic;
pub mod bounds;
mod error;
mod file_name;
pub mod log;
pub mod npy;
pub mod relations;
pub mod slam_run;
pub mod spread;
mod text;
pub mod tile_dir;
pub mod track;
pub mod trajectory;

pub use atomic::{
    check_manifest, remove_stale_temporaries, write_atomic, write_bytes_atomic, write_manifest, OutputDir, MANIFEST,
};
pub use error::{Error, Result};
pub use file_name::{file_name, MAX_NAME_LEN};
pub use log::{
    read_carmen_reference, read_log, CarmenReference, GroundTruth, LaserLog, LogData, LogFormat, LogOptions, LogRecord,
    LogSummary,
};
pub use relations::{read_relations, write_relations};
pub use slam_run::{read_slam_run, SlamRun, SlamRunWriter};
pub use spread::{read_spread, write_spread, FrameSpread};
pub use text::read_text;
pub use track::{
    parse_track_toml, read_track, track_from_log, write_track, write_track_with, Track, TrackMeta, TrackWriter,
};
pub use trajectory::{parse_trajectory, read_times, read_trajectory, write_times, write_trajectory, TrajectoryFormat};
