//! Urban 2D LiDAR simulator for slamcorr (docs/design.md §5): it stands in for the paper's data
//! (KITTI raw Velodyne cut to 2D, and a 9 km circuit driven with five IBEO Lux), with honest
//! physics, so that the SLAM's errors emerge from running it on these scans.
//!
//! - [`World`]: seeded 2D geometry (`city`, `residential`, `road`, `circuit`), with obstacle
//!   heights, materials, a street graph, moving cars and pedestrians; ray casts go through a
//!   `parry2d` BVH per height band ([`raycast`]).
//! - [`route`], [`vehicle`]: the drive — rounded route, speed profile with curve, acceleration
//!   and stop limits, bicycle kinematics, pitch and roll from the accelerations.
//! - [`SensorConfig`] presets `hdl64-cut` and `ibeo-lux-x5`; [`scanner`] casts each beam at its
//!   own time (motion distortion) and adds noise, drop-outs and mixed pixels.
//! - [`odometry`]: wheel and gyro dead reckoning with realistic errors.
//! - [`TrackSpec`] → [`Simulation`] → [`Track`] (scans, ground truth, odometry, [`TrackMeta`]),
//!   in memory: `slamcorr_io` writes the track directory. [`paper_protocol`] lists the paper's
//!   51 tracks; [`render_png`] draws a world and its drive, [`render_scan_png`] one scan.
//!
//! ```
//! use slamcorr_sim::{SensorPreset, Simulation, TrackSpec, WorldKind};
//!
//! let spec = TrackSpec::new("demo", WorldKind::City, SensorPreset::Hdl64Cut, 40.0, 7, None)?;
//! let mut sim = Simulation::new(&spec)?;
//! assert!(sim.frames() > 10);
//! let scan = sim.scan(0);
//! assert_eq!(scan.ranges_m.len(), 4000);
//! assert!(scan.time_offsets_s.as_ref().is_some_and(|t| t.len() == 4000));
//! assert!(scan.ranges_m.iter().any(|&r| r < 30.0), "facades nearby");
//! # Ok::<(), slamcorr_sim::Error>(())
//! ```

pub mod error;
pub mod movers;
pub mod odometry;
pub mod protocol;
pub mod raycast;
pub mod render;
pub mod rng;
pub mod route;
pub mod scanner;
pub mod sensor;
pub mod track;
pub mod vehicle;
pub mod world;

pub use error::{Error, Result};
pub use protocol::{paper_protocol, scaled_protocol, Factors, ProtocolTrack, Scale, Split};
pub use render::{render_png, render_scan_png};
pub use sensor::{SensorConfig, SensorPreset};
pub use track::{simulate, Simulation, Track, TrackMeta, TrackSpec};
pub use world::{Plan, World, WorldKind};
