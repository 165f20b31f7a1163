//! The reference pose of every frame of an estimate: the ground truth paired frame by frame with
//! a SLAM run (by nearest timestamp within 0.01 s when both are stamped, else by index), as
//! training and scoring need it.

use std::path::Path;

use slamcorr_geom::{Pose2, Trajectory};
use slamcorr_io::{read_slam_run, read_trajectory, SlamRun, TrajectoryFormat};

use crate::{bad_input, Result};

/// Pairs `gt` with `est` frame by frame: one ground-truth pose per estimate pose. `gt_path` and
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
    if !gt_stamped || !est_stamped {
        if gt.len() != est.len() {
            bad_input!(
                "{}: {} poses, but the ground truth {} has {}; files without timestamps pair by index",
                est_name.display(),
                est.len(),
                gt_path.display(),
                gt.len()
            );
        }
        return Ok(gt.poses().to_vec());
    }
    let a = slamcorr_metrics::associate(gt, est, 0.01);
    let mut by_est = vec![usize::MAX; est.len()];
    for (r, e) in a.reference.iter().zip(&a.estimate) {
        by_est[*e] = *r;
    }
    if let Some(missing) = by_est.iter().position(|r| *r == usize::MAX) {
        bad_input!(
            "{}: frame {missing} (t = {}) has no ground-truth pose in {} within 0.01 s",
            est_name.display(),
            est.stamps()[missing],
            gt_path.display()
        );
    }
    Ok(by_est.iter().map(|r| gt.poses()[*r]).collect())
}

/// A SLAM run with the ground truth of its track at its frames.
pub struct Paired {
    /// The ground-truth pose of every frame, stamped like the run.
    pub reference: Trajectory,
    pub run: SlamRun,
}

/// The run in `slam_dir` (with its likelihoods when asked) paired with the ground truth of the
/// track directory `track_dir`.
pub fn paired_run(track_dir: &Path, slam_dir: &Path, likelihoods: bool) -> Result<Paired> {
    let gt_path = track_dir.join(slamcorr_io::track::GROUNDTRUTH_TUM);
    let gt = read_trajectory(&gt_path, TrajectoryFormat::Tum, None)?;
    let run = read_slam_run(slam_dir, likelihoods)?;
    let est_path = slam_dir.join(slamcorr_io::slam_run::TRAJECTORY);
    let poses = reference_poses(&gt_path, &gt, true, &est_path, &run.trajectory, true)?;
    Ok(Paired { reference: Trajectory::new(run.trajectory.stamps().to_vec(), poses), run })
}

/// `est` moved rigidly so that it starts at the first pose of `gt` (the SLAM starts at the
/// identity, the ground truth in its world frame); frame errors do not change.
pub fn anchored(gt: &Trajectory, est: &Trajectory) -> Trajectory {
    let (Some(g0), Some(e0)) = (gt.poses().first(), est.poses().first()) else { return est.clone() };
    let gt_from_est = g0.compose(&e0.inverse());
    Trajectory::new(est.stamps().to_vec(), est.poses().iter().map(|p| gt_from_est.compose(p)).collect())
}
