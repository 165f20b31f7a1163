//! A reference trajectory for a laser log, associated with the log's scans (docs/design.md §8):
//! the "frames" of the paper's protocol on real data are the scans that have a reference pose,
//! and the SLAM runs on exactly those ([`SlamInput::on_reference`]), each frame with its
//! reference displacement.
//!
//! - A corrected CARMEN log (`slamcorr_io::read_carmen_reference`) keeps a subset of the log's
//!   scans with their ranges rounded to 2 decimals, under stamps of its own: its scans are
//!   associated by content, in order. Each reference scan takes the first scan after the previous
//!   match whose beams all agree within 5.1 mm (half the rounding step, and float slack; a
//!   non-finite range agrees only with a non-finite one); a reference scan that matches none is
//!   left out and counted.
//! - A TUM trajectory is associated by stamp (evo's nearest-timestamp rule, `metrics::associate`):
//!   each pose with the scan of the nearest stamp within `t_max_diff_s`, kept in scan order.
//!
//! The run keeps the associated scans whose stamps increase (a scan stamped before the previous
//! kept one is left out and counted). Fewer than 2 associated frames, or fewer than half of the reference's poses, is an error
//! naming the reference: it belongs to another log, or its scans are out of order.

use std::path::Path;

use slamcorr_geom::{Pose2, Scan, Trajectory};
use slamcorr_io::{read_carmen_reference, read_trajectory, CarmenReference, TrajectoryFormat};

use crate::slam_run::SlamInput;
use crate::{bad_input, Result};

/// Largest difference of an associated beam, metres: half the 1 cm rounding step of the
/// corrected logs, and float slack.
const RANGE_TOLERANCE_M: f32 = 0.0051;

/// A reference as read.
pub enum Reference {
    /// A corrected CARMEN log: scans and their corrected poses.
    Carmen(CarmenReference),
    /// A stamped trajectory.
    Tum(Trajectory),
}

impl Reference {
    /// Reads `path`: TUM for a `.tum` name, else a corrected CARMEN log (plain or gzip).
    pub fn read(path: &Path) -> Result<Reference> {
        Ok(match TrajectoryFormat::from_extension(path) {
            Some(TrajectoryFormat::Tum) => Reference::Tum(read_trajectory(path, TrajectoryFormat::Tum, None)?),
            _ => Reference::Carmen(read_carmen_reference(path)?),
        })
    }

    fn len(&self) -> usize {
        match self {
            Reference::Carmen(c) => c.poses.len(),
            Reference::Tum(t) => t.len(),
        }
    }
}

/// The reference's poses at the log's scans.
#[derive(Clone, Debug)]
pub struct Association {
    /// Index into the log's scans of each associated reference pose, increasing.
    pub scans: Vec<usize>,
    /// The reference pose at each of those scans.
    pub poses: Vec<Pose2>,
    /// Poses in the reference, associated or not.
    pub reference_poses: usize,
    /// Scans in the log.
    pub log_scans: usize,
    /// `scan content` or `stamp`.
    pub method: &'static str,
    /// Associated scans left out of the run because their stamp is not after the previous kept
    /// one's (a log's clock that steps back: intel 4 of its 910 frames); TUM needs increasing
    /// stamps, and a frame's likelihoods must stay paired with its pose.
    pub backward_stamps: usize,
}

/// Whether two scans are the same reading, one of them with its ranges rounded to 2 decimals.
fn same_reading(a: &Scan, b: &Scan) -> bool {
    a.ranges_m.len() == b.ranges_m.len()
        && a.ranges_m.iter().zip(&b.ranges_m).all(|(&x, &y)| match (x.is_finite(), y.is_finite()) {
            (true, true) => (x - y).abs() <= RANGE_TOLERANCE_M,
            (false, false) => true,
            _ => false,
        })
}

/// Associates `reference` (read from `path`) with the log's `scans` (read from `log`).
pub fn associate(
    scans: &[Scan],
    log: &str,
    reference: &Reference,
    path: &Path,
    t_max_diff_s: f64,
) -> Result<Association> {
    let (mut ids, mut poses) = (Vec::new(), Vec::new());
    let method = match reference {
        Reference::Carmen(r) => {
            let mut next = 0;
            for (scan, pose) in r.scans.iter().zip(&r.poses) {
                if let Some(k) = scans[next..].iter().position(|s| same_reading(s, scan)) {
                    ids.push(next + k);
                    poses.push(*pose);
                    next += k + 1;
                }
            }
            "scan content"
        }
        Reference::Tum(t) => {
            // evo's nearest-timestamp rule (`metrics::associate`) against the scans' stamps.
            let stamps =
                Trajectory::new(scans.iter().map(|s| s.stamp_s).collect(), vec![Pose2::identity(); scans.len()]);
            let pairs = slamcorr_metrics::associate(&stamps, t, t_max_diff_s);
            for (&i, &k) in pairs.reference.iter().zip(&pairs.estimate) {
                if ids.last().is_none_or(|&last| i > last) {
                    ids.push(i);
                    poses.push(t.poses()[k]);
                }
            }
            "stamp"
        }
    };
    let n = reference.len();
    if ids.len() < 2 || 2 * ids.len() < n {
        bad_input!(
            "{}: only {} of its {n} poses associate with the {} scans of {log} (by {method}, in order): the reference of another log, or its scans out of order",
            path.display(),
            ids.len(),
            scans.len(),
        );
    }
    Ok(Association { scans: ids, poses, reference_poses: n, log_scans: scans.len(), method, backward_stamps: 0 })
}

impl SlamInput {
    /// The input restricted to the scans that `path`'s reference associates with, each with its
    /// reference pose (written to the run's `reference.tum`).
    pub fn on_reference(self, path: &Path, t_max_diff_s: f64) -> Result<(SlamInput, Association)> {
        let reference = Reference::read(path)?;
        let mut a = associate(&self.scans, &self.source, &reference, path, t_max_diff_s)?;
        let mut last = f64::NEG_INFINITY;
        let keep: Vec<usize> = (0..a.scans.len())
            .filter(|&k| {
                let t = self.scans[a.scans[k]].stamp_s;
                let later = t > last;
                last = if later { t } else { last };
                later
            })
            .collect();
        a.backward_stamps = a.scans.len() - keep.len();
        let scans = keep.iter().map(|&k| self.scans[a.scans[k]].clone()).collect();
        let odometry = keep.iter().map(|&k| self.odometry[a.scans[k]]).collect();
        let reference = Some(keep.iter().map(|&k| a.poses[k]).collect());
        Ok((SlamInput { scans, odometry, source: self.source, reference }, a))
    }
}
