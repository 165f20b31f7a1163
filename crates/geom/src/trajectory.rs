//! `Trajectory`: timestamped SE(2) poses, the common currency of readers, metrics and models.

use crate::Pose2;

/// A sequence of poses with one timestamp (seconds) each.
///
/// Timestamps are not required to be sorted here (the readers check that where a format demands
/// it); trajectories without timestamps of their own (KITTI pose files without a times file) use
/// the frame index, as documented by the reader that made them.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Trajectory {
    stamps_s: Vec<f64>,
    poses: Vec<Pose2>,
}

impl Trajectory {
    /// A trajectory from matching timestamps and poses.
    ///
    /// # Panics
    /// When the two vectors differ in length (a bug in the caller, not bad input).
    pub fn new(stamps_s: Vec<f64>, poses: Vec<Pose2>) -> Self {
        assert_eq!(stamps_s.len(), poses.len(), "one timestamp per pose");
        Self { stamps_s, poses }
    }

    /// Poses stamped with their index: `t_i = i` seconds.
    pub fn from_poses(poses: Vec<Pose2>) -> Self {
        let stamps_s = (0..poses.len()).map(|i| i as f64).collect();
        Self { stamps_s, poses }
    }

    pub fn with_capacity(n: usize) -> Self {
        Self { stamps_s: Vec::with_capacity(n), poses: Vec::with_capacity(n) }
    }

    pub fn push(&mut self, stamp_s: f64, pose: Pose2) {
        self.stamps_s.push(stamp_s);
        self.poses.push(pose);
    }

    pub fn len(&self) -> usize {
        self.poses.len()
    }

    pub fn is_empty(&self) -> bool {
        self.poses.is_empty()
    }

    pub fn stamps(&self) -> &[f64] {
        &self.stamps_s
    }

    pub fn poses(&self) -> &[Pose2] {
        &self.poses
    }

    /// Replaces the timestamps (same count).
    ///
    /// # Panics
    /// When the count differs from the number of poses.
    pub fn set_stamps(&mut self, stamps_s: Vec<f64>) {
        assert_eq!(stamps_s.len(), self.poses.len(), "one timestamp per pose");
        self.stamps_s = stamps_s;
    }

    /// The sub-trajectory at the given indices, in that order.
    ///
    /// # Panics
    /// When an index is out of range.
    pub fn select(&self, indices: &[usize]) -> Trajectory {
        Trajectory {
            stamps_s: indices.iter().map(|&i| self.stamps_s[i]).collect(),
            poses: indices.iter().map(|&i| self.poses[i]).collect(),
        }
    }

    /// Displacements `δ_t = x_t ⊖ x_{t−1}` for t = 1..len (docs/design.md §3); `len − 1` of them.
    pub fn displacements(&self) -> Vec<Pose2> {
        self.poses.windows(2).map(|w| w[1].relative_to(&w[0])).collect()
    }

    /// Integrates displacements from a start pose: `x_0 = start`, `x_t = x_{t−1} ⊕ δ_t`.
    /// The result has `deltas.len() + 1` poses, stamped with `stamps_s`.
    ///
    /// # Panics
    /// When `stamps_s.len() != deltas.len() + 1`.
    pub fn integrate(start: Pose2, deltas: &[Pose2], stamps_s: Vec<f64>) -> Trajectory {
        assert_eq!(stamps_s.len(), deltas.len() + 1, "one timestamp per pose");
        let mut poses = Vec::with_capacity(deltas.len() + 1);
        let mut current = start;
        poses.push(current);
        for delta in deltas {
            current = current.compose(delta);
            poses.push(current);
        }
        Trajectory { stamps_s, poses }
    }

    /// Cumulative path length at each pose (metres), starting at 0.
    pub fn path_lengths_m(&self) -> Vec<f64> {
        let mut out = Vec::with_capacity(self.len());
        let mut total = 0.0;
        for (i, p) in self.poses.iter().enumerate() {
            if i > 0 {
                let q = &self.poses[i - 1];
                total += (p.x - q.x).hypot(p.y - q.y);
            }
            out.push(total);
        }
        out
    }

    /// Applies `world_from_world'` on the left of every pose (alignment, re-anchoring).
    pub fn transformed(&self, new_from_old: &Pose2) -> Trajectory {
        Trajectory {
            stamps_s: self.stamps_s.clone(),
            poses: self.poses.iter().map(|p| new_from_old.compose(p)).collect(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_abs_diff_eq;

    #[test]
    fn displacements_and_integrate_round_trip() {
        let poses = vec![
            Pose2::new(1.0, 1.0, 0.3),
            Pose2::new(2.0, 1.5, 0.5),
            Pose2::new(2.5, 2.5, 1.2),
            Pose2::new(2.0, 3.0, 2.9),
        ];
        let traj = Trajectory::new(vec![0.0, 0.1, 0.2, 0.3], poses.clone());
        let deltas = traj.displacements();
        assert_eq!(deltas.len(), 3);
        let back = Trajectory::integrate(poses[0], &deltas, traj.stamps().to_vec());
        for (a, b) in back.poses().iter().zip(&poses) {
            assert_abs_diff_eq!(a.x, b.x, epsilon = 1e-12);
            assert_abs_diff_eq!(a.y, b.y, epsilon = 1e-12);
            assert_abs_diff_eq!(a.theta, b.theta, epsilon = 1e-12);
        }
    }

    #[test]
    fn displacement_is_in_the_previous_frame() {
        // Facing +y, moving 1 m along +y is 1 m forward.
        let traj = Trajectory::from_poses(vec![
            Pose2::new(0.0, 0.0, std::f64::consts::FRAC_PI_2),
            Pose2::new(0.0, 1.0, std::f64::consts::FRAC_PI_2),
        ]);
        let d = traj.displacements()[0];
        assert_abs_diff_eq!(d.x, 1.0, epsilon = 1e-12);
        assert_abs_diff_eq!(d.y, 0.0, epsilon = 1e-12);
    }

    #[test]
    fn path_lengths_accumulate() {
        let traj = Trajectory::from_poses(vec![
            Pose2::new(0.0, 0.0, 0.0),
            Pose2::new(3.0, 4.0, 0.0),
            Pose2::new(3.0, 5.0, 0.0),
        ]);
        assert_eq!(traj.path_lengths_m(), vec![0.0, 5.0, 6.0]);
        assert_eq!(traj.stamps(), &[0.0, 1.0, 2.0]);
    }
}
