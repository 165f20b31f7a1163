//! Training data from files (docs/design.md §6): pairs of a ground truth and a raw estimate (a trajectory
//! file, or a `slamcorr slam` run directory with its likelihoods), as `slamcorr train` takes them.
//!
//! Pairs are taken in order. Inputs without timestamps (KITTI) pair with the ground truth by
//! index (same length required); timestamped inputs by nearest timestamp, and every estimated
//! frame must find its ground truth (displacements across a gap would be wrong). The runs' own
//! candidate layout (`slam.toml`) replaces the model's default one; all runs must share it.

use std::path::{Path, PathBuf};

use slamcorr_geom::{CandidateLayout, Trajectory};
use slamcorr_io::{read_slam_run, read_trajectory, TrajectoryFormat};
use slamcorr_learn::{self as learn, TrainConfig, TrainTrack};

use crate::pairs::reference_poses;
use crate::{bad_input, Error, Result};

/// Where the raw estimate of a training pair comes from.
pub enum Estimate {
    /// A trajectory file in the given format.
    File(PathBuf, TrajectoryFormat),
    /// A `slamcorr slam` run directory.
    Run(PathBuf),
}

/// One training pair: a ground-truth file (with its format) and its estimate.
pub struct Pair {
    pub gt: PathBuf,
    pub gt_format: TrajectoryFormat,
    pub estimate: Estimate,
}

/// Reads the pairs into training tracks for `cfg` (whose `layout` becomes the runs' when they
/// have one) and checks each against the configuration.
pub fn load_tracks(pairs: &[Pair], cfg: &mut TrainConfig) -> Result<Vec<TrainTrack>> {
    let ml = cfg.spec.features.uses_likelihoods();
    let mut tracks = Vec::with_capacity(pairs.len());
    let mut first_layout: Option<CandidateLayout> = None;
    for pair in pairs {
        let gt = read_trajectory(&pair.gt, pair.gt_format, None)?;
        let (name, est, likelihoods, layout, stamped): (&Path, Trajectory, _, _, bool) = match &pair.estimate {
            Estimate::File(path, format) => {
                if ml {
                    bad_input!(
                        "{}: --features {} needs the SLAM's likelihoods: give a slamcorr slam run directory, not a trajectory",
                        path.display(),
                        cfg.spec.features
                    );
                }
                (path, read_trajectory(path, *format, None)?, None, None, format.has_stamps())
            }
            Estimate::Run(dir) => {
                let r = read_slam_run(dir, ml)?;
                (dir, r.trajectory, r.likelihoods, r.layout, true)
            }
        };
        if let Some(l) = layout {
            match &first_layout {
                None => {
                    cfg.layout = Some(l.clone());
                    first_layout = Some(l);
                }
                Some(first) if *first != l => {
                    bad_input!("{}: candidate layout (slam.toml) differs from the first run's", name.display())
                }
                Some(_) => {}
            }
        }
        let reference = reference_poses(&pair.gt, &gt, pair.gt_format.has_stamps(), name, &est, stamped)?;
        let track =
            TrainTrack { name: name.display().to_string(), reference, estimate: est.poses().to_vec(), likelihoods };
        learn::check_track(&track, &cfg.spec, cfg.layout.as_ref().filter(|_| ml))
            .map_err(|e| Error::BadInput(e.to_string()))?;
        tracks.push(track);
    }
    Ok(tracks)
}
