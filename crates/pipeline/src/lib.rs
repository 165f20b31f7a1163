//! The stages of slamcorr's pipeline as library functions, and the paper's study built from
//! them (docs/design.md §2, §7). The `slamcorr` program parses its arguments and calls these; a program
//! of one's own can call them the same way.
//!
//! - [`slam_run`]: the SLAM over a laser log or a simulated track into a run directory
//!   ([`slam_run::run_slam`], what `slamcorr slam` does).
//! - [`reference`]: a reference trajectory (corrected CARMEN log, TUM) associated with a laser
//!   log's scans, the frames of a run on real data.
//! - [`simulation`]: a simulated track into a track directory ([`simulation::simulate_track`]).
//! - [`pairs`]: the ground-truth pose of every frame of a run, for training and scoring.
//! - [`training`]: training tracks from ground-truth / estimate pairs ([`training::load_tracks`]).
//! - [`evaluation`]: scoring trajectory files, the association and the JSON report (what
//!   `slamcorr eval` does).
//! - [`model_files`]: model files on disk ([`model_files::load_model`], [`model_files::save_model`]).
//! - [`experiment`]: the paper's protocol end to end ([`experiment::run`]: simulate → SLAM → train
//!   with model selection → correct and evaluate → real-data sections → report), cached stage by
//!   stage.
//!
//! Files are read and written only through `slamcorr-io`'s readers and writers (one owner per
//! format); progress goes to a [`Progress`] the caller chooses.

pub mod bench;
mod error;
pub mod evaluation;
pub mod experiment;
mod json;
pub mod model_files;
pub mod pairs;
mod progress;
pub mod reference;
pub mod simulation;
pub mod slam_run;
pub mod training;

pub use error::{Context, Error, Result};
pub use progress::{Progress, Quiet};

/// The README's Rust examples, compiled as doctests.
#[doc = include_str!("../../../README.md")]
#[cfg(doctest)]
pub struct ReadmeDoctests;
