//! PML-style 2D maximum-likelihood grid SLAM that exposes its likelihood distribution
//! (docs/design.md §4; PML-SLAM, Alsayed et al. 2015, as used by the seed paper).
//!
//! Per scan: predict the pose (odometry or constant velocity, [`motion`]), optionally search a
//! coarse window ([`config::CoarseConfig`]), score the fine candidate set (default 13 positions ×
//! 65 headings = 845, a [`CandidateLayout`], order documented in [`candidates`]) against the log-likelihood field
//! ([`field`]) with the hot loop of [`matcher`], keep the arg-max (of likelihood × a Gaussian
//! motion prior, [`config::MotionConfig`]; σ = 0 gives the plain arg-max), return the distribution
//! ([`Frame::likelihoods`], sums to 1), then update the tiled log-odds grid ([`grid`]) whose map
//! manager keeps only a window of tiles around the vehicle in memory and LZ4-compresses the rest
//! into a [`TileStore`].
//!
//! Main types: [`SlamConfig`] (TOML-shaped, `Default`, validated by [`Slam::new`]), [`Slam`],
//! [`Frame`]. No file I/O here: the CLI reads logs and writes `trajectory.tum`,
//! `likelihoods.npy` and `slam.toml`.
//!
//! ```
//! use slamcorr_geom::Pose2;
//! use slamcorr_slam::{scene::Scene, Slam, SlamConfig};
//!
//! let hall = Scene::hall();
//! let mut slam = Slam::new(SlamConfig::default()).unwrap();
//! for k in 0..5 {
//!     let truth = Pose2::new(0.04 * k as f64, 0.0, 0.0);
//!     let scan = hall.scan(&truth, 0.1 * k as f64, 360, 6.0, 30.0);
//!     let odom = truth; // perfect odometry
//!     let frame = slam.process(&scan, Some(&odom)).unwrap();
//!     assert_eq!(frame.likelihoods.len(), 845);
//!     let sum: f64 = frame.likelihoods.iter().map(|&p| p as f64).sum();
//!     assert!((sum - 1.0).abs() < 1e-4);
//!     // The estimate is on the 5 cm lattice around the prediction: grid quantisation shows.
//!     assert!((frame.world_from_robot.x - truth.x).abs() <= 0.1);
//! }
//! ```

pub mod candidates;
pub mod config;
mod error;
pub mod field;
pub mod grid;
mod line;
pub mod matcher;
pub mod motion;
pub mod scene;
mod slam;
pub mod tiles;

pub use candidates::{lattice as candidate_lattice, layout as candidate_layout};
pub use config::{
    CandidateConfig, CoarseConfig, FieldConfig, GridConfig, MotionConfig, MotionModel, PositionLayout, SlamConfig,
    MAX_CANDIDATES, MAX_WINDOW_BYTES,
};
pub use error::{ConfigError, Error, Result};
pub use grid::MapExport;
pub use motion::odometry_at;
pub use slam::{Frame, Slam};
pub use slamcorr_geom::{CandidateLayout, CandidateOrder};
pub use tiles::{MemoryStore, TileKey, TileStore};
