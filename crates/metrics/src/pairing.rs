//! The reference pose of each estimate frame (docs/design.md §3, §8): the one pairing that every caller
//! of the metrics uses before computing them (`eval`, `train`, the experiment, the report).
//!
//! - [`Pairing::Index`]: pose `i` with pose `i`, for inputs without timestamps of their own
//!   (KITTI pose files without a times file); the lengths must agree.
//! - [`Pairing::Timestamp`]: each estimate frame with the reference pose of nearest timestamp
//!   within `max_diff_s`, on evo's rules ([`crate::associate`]: inclusive tolerance, the earlier
//!   stamp on a tie). What happens to a frame without a partner is the caller's choice
//!   ([`Unmatched`]): training and per-frame errors need every frame (a displacement across a gap
//!   would be wrong), while `eval` follows evo and leaves such frames out.

use crate::sync::{associate, Association, StampIndex};
use crate::{Error, Result};
use slamcorr_geom::Trajectory;

/// What to do with an estimate frame that has no reference pose within the tolerance.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Unmatched {
    /// Every estimate frame must find its own reference pose ([`Error::NoPartner`]), and no two
    /// frames may share one ([`Error::SharedPartner`]).
    Error,
    /// evo's association (`associate_trajectories`): frames without a partner are left out; pairs
    /// are searched from the shorter trajectory, as evo does.
    Skip,
}

/// How the poses of an estimate find their reference poses.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Pairing {
    /// Pose `i` with pose `i`.
    Index,
    /// Nearest timestamp within `max_diff_s` seconds.
    Timestamp { max_diff_s: f64, unmatched: Unmatched },
}

impl Pairing {
    /// By index when either side has no timestamps of its own, else by timestamp.
    pub fn for_inputs(reference_stamped: bool, estimate_stamped: bool, max_diff_s: f64, unmatched: Unmatched) -> Self {
        if reference_stamped && estimate_stamped {
            Pairing::Timestamp { max_diff_s, unmatched }
        } else {
            Pairing::Index
        }
    }

    /// `index` or `timestamp`.
    pub fn method(&self) -> &'static str {
        match self {
            Pairing::Index => "index",
            Pairing::Timestamp { .. } => "timestamp",
        }
    }
}

/// Pairs `estimate` with `reference` frame by frame. With [`Unmatched::Error`] (and by index)
/// `estimate` of the result is `0..estimate.len()`. The errors name the frame; the caller adds
/// the file names.
pub fn pair_frames(reference: &Trajectory, estimate: &Trajectory, pairing: Pairing) -> Result<Association> {
    let max_diff_s = match pairing {
        Pairing::Index => {
            if reference.len() != estimate.len() {
                return Err(Error::IndexPairing { reference: reference.len(), estimate: estimate.len() });
            }
            let all: Vec<usize> = (0..estimate.len()).collect();
            return Ok(Association { reference: all.clone(), estimate: all });
        }
        Pairing::Timestamp { max_diff_s, .. } => max_diff_s,
    };
    if !(max_diff_s >= 0.0 && max_diff_s.is_finite()) {
        return Err(Error::InvalidParameter {
            name: "max_diff_s",
            value: max_diff_s,
            why: "must be a finite number ≥ 0",
        });
    }
    if pairing == (Pairing::Timestamp { max_diff_s, unmatched: Unmatched::Skip }) {
        return Ok(associate(reference, estimate, max_diff_s));
    }
    let index = StampIndex::new(reference.stamps());
    let mut used_by = vec![usize::MAX; reference.len()];
    let mut ids = Vec::with_capacity(estimate.len());
    for (frame, &stamp_s) in estimate.stamps().iter().enumerate() {
        let Some(r) = index.nearest(stamp_s, max_diff_s) else {
            return Err(Error::NoPartner { frame, stamp_s, max_diff_s });
        };
        if used_by[r] != usize::MAX {
            return Err(Error::SharedPartner { first: used_by[r], second: frame, reference: r });
        }
        used_by[r] = frame;
        ids.push(r);
    }
    Ok(Association { reference: ids, estimate: (0..estimate.len()).collect() })
}

#[cfg(test)]
mod tests {
    use super::*;
    use slamcorr_geom::Pose2;

    fn stamped(stamps: &[f64]) -> Trajectory {
        Trajectory::new(stamps.to_vec(), (0..stamps.len()).map(|i| Pose2::new(i as f64, 0.0, 0.0)).collect())
    }

    const STRICT: Pairing = Pairing::Timestamp { max_diff_s: 0.01, unmatched: Unmatched::Error };

    #[test]
    fn by_index_needs_equal_lengths() {
        let (three, two) = (stamped(&[0.0, 1.0, 2.0]), stamped(&[5.0, 6.0]));
        let a = pair_frames(&three, &stamped(&[7.0, 8.0, 9.0]), Pairing::Index).unwrap();
        assert_eq!((a.reference, a.estimate), (vec![0, 1, 2], vec![0, 1, 2]));
        assert_eq!(pair_frames(&three, &two, Pairing::Index), Err(Error::IndexPairing { reference: 3, estimate: 2 }));
        assert_eq!(Pairing::for_inputs(true, false, 0.01, Unmatched::Error), Pairing::Index);
        assert_eq!(Pairing::for_inputs(true, true, 0.01, Unmatched::Error), STRICT);
    }

    #[test]
    fn every_estimate_frame_finds_its_nearest_reference_pose() {
        // The reference runs at 10 Hz from 0.0 s; the estimate's stamps are off by a few ms and
        // skip 0.2 s: frames 0, 1, 2 go with reference poses 0, 1, 3.
        let reference = stamped(&[0.0, 0.1, 0.2, 0.3, 0.4]);
        let estimate = stamped(&[0.004, 0.097, 0.305]);
        let a = pair_frames(&reference, &estimate, STRICT).unwrap();
        assert_eq!((a.reference.clone(), a.estimate.clone()), (vec![0, 1, 3], vec![0, 1, 2]));
        let (r, e) = a.select(&reference, &estimate);
        assert_eq!(r.poses()[2].x, 3.0);
        assert_eq!(e.len(), 3);
    }

    #[test]
    fn a_frame_without_partner_is_named() {
        let reference = stamped(&[0.0, 0.1, 0.2]);
        let estimate = stamped(&[0.0, 0.1, 0.25]);
        assert_eq!(
            pair_frames(&reference, &estimate, STRICT),
            Err(Error::NoPartner { frame: 2, stamp_s: 0.25, max_diff_s: 0.01 })
        );
        let msg = pair_frames(&reference, &estimate, STRICT).unwrap_err().to_string();
        assert_eq!(msg, "frame 2 (t = 0.25 s) has no reference pose within 0.01 s");
    }

    #[test]
    fn two_frames_on_one_reference_pose_are_an_error() {
        // With a 30 ms tolerance the estimate's frames at 0.0 s and 0.02 s both take reference
        // pose 0: the reference would not move between them.
        let reference = stamped(&[0.0, 0.1, 0.2]);
        let estimate = stamped(&[0.0, 0.02, 0.1]);
        let loose = Pairing::Timestamp { max_diff_s: 0.03, unmatched: Unmatched::Error };
        assert_eq!(
            pair_frames(&reference, &estimate, loose),
            Err(Error::SharedPartner { first: 0, second: 1, reference: 0 })
        );
    }

    #[test]
    fn skip_is_evos_association() {
        let reference = stamped(&[0.0, 0.1, 0.2, 0.3, 0.4]);
        let estimate = stamped(&[0.004, 0.108, 0.3, 0.5]);
        let skip = Pairing::Timestamp { max_diff_s: 0.01, unmatched: Unmatched::Skip };
        let a = pair_frames(&reference, &estimate, skip).unwrap();
        // 0.5 has no partner and is left out (evo); the strict pairing names it instead.
        assert_eq!((a.reference, a.estimate), (vec![0, 1, 3], vec![0, 1, 2]));
        assert!(matches!(pair_frames(&reference, &estimate, STRICT), Err(Error::NoPartner { frame: 3, .. })));
        let nan = Pairing::Timestamp { max_diff_s: f64::NAN, unmatched: Unmatched::Skip };
        assert!(matches!(pair_frames(&reference, &estimate, nan), Err(Error::InvalidParameter { .. })));
    }
}
