//! The reference pose of every frame of an estimate: the ground truth paired frame by frame with
//! a SLAM run (by nearest timestamp within 0.01 s when both are stamped, else by index), as
//! training and scoring need it.

use std::path::{Path, PathBuf};

use slamcorr_geom::{Pose2, Trajectory};
use slamcorr_io::{read_slam_run, read_trajectory, SlamRun, TrajectoryFormat};

use slamcorr_metrics::{pair_frames, Pairing, Unmatched};

use crate::{Error, Result};

/// Pairs `gt` with `est` frame by frame: one ground-truth pose per estimate pose
/// (`slamcorr_metrics::pair_frames`, 0.01 s, every frame must have its own). `gt_path` and
/// `est_name` name the inputs in errors; without stamps on either side they pair by index and
/// must have the same length.
pub fn reference_poses(
    gt_path: &Path,
    gt: &Trajectory,
    gt_stamped: bool,
    est_name: &Path,
    est: &Trajectory,
    est_stamped: bool,
) -> Result<Vec<Pose2>> {
    let pairing = Pairing::for_inputs(gt_stamped, est_stamped, 0.01, Unmatched::Error);
    let a = pair_frames(gt, est, pairing).map_err(|e| {
        Error::BadInput(format!("{}: {e}; the reference is the ground truth {}", est_name.display(), gt_path.display()))
    })?;
    Ok(gt.select(&a.reference).poses().to_vec())
}

/// A SLAM run with the ground truth of its track at its frames.
pub struct Paired {
    /// The ground-truth pose of every frame, stamped like the run.
    pub reference: Trajectory,
    pub run: SlamRun,
}

/// The ground truth of a track directory, and the path it was read from (for errors).
pub struct TrackTruth {
    pub path: PathBuf,
    pub trajectory: Trajectory,
}

/// Reads the ground truth of the track directory `track_dir`.
pub fn track_truth(track_dir: &Path) -> Result<TrackTruth> {
    let path = track_dir.join(slamcorr_io::track::GROUNDTRUTH_TUM);
    let trajectory = read_trajectory(&path, TrajectoryFormat::Tum, None)?;
    Ok(TrackTruth { path, trajectory })
}

/// The run in `slam_dir` (with its likelihoods when asked) paired with its track's ground truth.
pub fn paired_run(truth: &TrackTruth, slam_dir: &Path, likelihoods: bool) -> Result<Paired> {
    let run = read_slam_run(slam_dir, likelihoods)?;
    let est_path = slam_dir.join(slamcorr_io::slam_run::TRAJECTORY);
    let poses = reference_poses(&truth.path, &truth.trajectory, true, &est_path, &run.trajectory, true)?;
    Ok(Paired { reference: Trajectory::new(run.trajectory.stamps().to_vec(), poses), run })
}
