//! Timestamp association, evo-compatible (evo 1.38.1, `evo/core/sync.py`:
//! `associate_trajectories` with `SyncMethod.nearest_time`, `matching_time_indices`, no offset).
//!
//! evo starts from the trajectory with fewer poses (the estimate when both have as many), and
//! for each of its timestamps takes the nearest timestamp of the other within `max_diff_s`
//! (inclusive). With sorted stamps it binary-searches (`searchsorted(side="right")`; on a tie the
//! earlier stamp wins); with unsorted stamps it scans for the first minimum. Pairs come out in the
//! order of the shorter trajectory; one pose of the longer trajectory can be used twice.

use slamcorr_geom::Trajectory;

/// Index pairs: pose `reference[k]` of the reference goes with pose `estimate[k]` of the estimate.
#[derive(Clone, Debug, PartialEq, Eq, Default)]
pub struct Association {
    pub reference: Vec<usize>,
    pub estimate: Vec<usize>,
}

impl Association {
    pub fn len(&self) -> usize {
        self.reference.len()
    }

    pub fn is_empty(&self) -> bool {
        self.reference.is_empty()
    }

    /// The paired poses: `(reference[k], estimate[k])` for every pair k, each with its own stamps.
    pub fn select(&self, reference: &Trajectory, estimate: &Trajectory) -> (Trajectory, Trajectory) {
        (reference.select(&self.reference), estimate.select(&self.estimate))
    }
}

/// evo's nearest-timestamp association of `reference` and `estimate`.
pub fn associate(reference: &Trajectory, estimate: &Trajectory, max_diff_s: f64) -> Association {
    let second_longer = estimate.len() > reference.len();
    let (short, long) = if second_longer { (reference, estimate) } else { (estimate, reference) };
    let (short_ids, long_ids) = matching_time_indices(short.stamps(), long.stamps(), max_diff_s);
    if second_longer {
        Association { reference: short_ids, estimate: long_ids }
    } else {
        Association { reference: long_ids, estimate: short_ids }
    }
}

/// evo `matching_time_indices(stamps_1, stamps_2, max_diff)`.
pub(crate) fn matching_time_indices(stamps_1: &[f64], stamps_2: &[f64], max_diff_s: f64) -> (Vec<usize>, Vec<usize>) {
    let index = StampIndex::new(stamps_2);
    let mut ids_1 = Vec::new();
    let mut ids_2 = Vec::new();
    for (i1, &t) in stamps_1.iter().enumerate() {
        if let Some(i2) = index.nearest(t, max_diff_s) {
            ids_1.push(i1);
            ids_2.push(i2);
        }
    }
    (ids_1, ids_2)
}

/// Timestamps to search, with evo's sortedness check done once.
pub(crate) struct StampIndex<'a> {
    stamps: &'a [f64],
    sorted: bool,
}

impl<'a> StampIndex<'a> {
    pub(crate) fn new(stamps: &'a [f64]) -> Self {
        // evo: `np.all(np.diff(stamps_2) >= 0)`, else the linear fallback.
        StampIndex { stamps, sorted: stamps.windows(2).all(|w| w[1] - w[0] >= 0.0) }
    }

    /// The index of the stamp nearest to `t` within `max_diff_s`, by evo's rules (module doc).
    pub(crate) fn nearest(&self, t: f64, max_diff_s: f64) -> Option<usize> {
        let stamps = self.stamps;
        let (&first, &last) = (stamps.first()?, stamps.last()?);
        if !self.sorted {
            // Linear fallback: np.argmin of |stamps − t| (first minimum).
            let mut best: Option<(usize, f64)> = None;
            for (i, &s) in stamps.iter().enumerate() {
                let d = (s - t).abs();
                if best.is_none_or(|(_, b)| d < b) {
                    best = Some((i, d));
                }
            }
            return best.filter(|&(_, d)| d <= max_diff_s).map(|(i, _)| i);
        }
        if t < first - max_diff_s || t > last + max_diff_s {
            return None;
        }
        let mut i2 = stamps.partition_point(|&s| s <= t); // searchsorted(side="right")
        if i2 >= stamps.len() {
            i2 = stamps.len() - 1;
        }
        let diff_ub = stamps[i2] - t;
        let diff_lb = if i2 > 0 { t - stamps[i2 - 1] } else { f64::INFINITY };
        if diff_ub <= max_diff_s && diff_ub < diff_lb {
            Some(i2)
        } else if diff_lb <= max_diff_s && diff_lb <= diff_ub {
            Some(i2 - 1)
        } else {
            None
        }
    }
}

impl StampIndex<'_> {
    /// `(k, f)` with `stamps[k] ≤ t ≤ stamps[k + 1]`, `f` the fraction of the way, when the two
    /// are at most `max_gap_s` apart; `None` for unsorted stamps or outside their span.
    pub(crate) fn bracket(&self, t: f64, max_gap_s: f64) -> Option<(usize, f64)> {
        let s = self.stamps;
        if !self.sorted || !t.is_finite() || s.len() < 2 {
            return None;
        }
        let k = s.partition_point(|&x| x <= t).checked_sub(1)?;
        if k + 1 >= s.len() {
            return None;
        }
        let gap = s[k + 1] - s[k];
        (gap > 0.0 && gap <= max_gap_s).then(|| (k, (t - s[k]) / gap))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use slamcorr_geom::Pose2;

    fn stamped(stamps: &[f64]) -> Trajectory {
        Trajectory::new(stamps.to_vec(), vec![Pose2::identity(); stamps.len()])
    }

    #[test]
    fn nearest_within_tolerance() {
        let gt = stamped(&[0.0, 0.1, 0.2, 0.3, 0.4]);
        let est = stamped(&[0.004, 0.108, 0.3, 0.5]);
        let a = associate(&gt, &est, 0.01);
        // The estimate is shorter: its stamps are matched in order; 0.5 has no partner.
        assert_eq!(a.estimate, vec![0, 1, 2]);
        assert_eq!(a.reference, vec![0, 1, 3]);
        assert_eq!(associate(&gt, &est, 0.001).estimate, vec![2]);
    }

    #[test]
    fn reference_is_the_base_when_shorter_and_ties_go_early() {
        let gt = stamped(&[0.05]);
        let est = stamped(&[0.0, 0.1, 0.2]);
        // 0.05 is 0.05 from both 0.0 and 0.1: evo takes the earlier one.
        let a = associate(&gt, &est, 0.06);
        assert_eq!((a.reference, a.estimate), (vec![0], vec![0]));
    }

    #[test]
    fn unsorted_stamps_fall_back_to_a_linear_scan() {
        let unsorted = StampIndex::new(&[0.3, 0.1, 0.2]);
        assert!(!unsorted.sorted);
        assert_eq!(unsorted.nearest(0.21, 0.05), Some(2));
        assert_eq!(unsorted.nearest(0.9, 0.05), None);
        assert_eq!(StampIndex::new(&[]).nearest(0.0, 1.0), None);
    }
}
