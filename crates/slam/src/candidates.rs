//! The candidate set and its order (DESIGN §4.2): a layout of positions around the prediction
//! times a fan of headings; by default a diamond of Manhattan radius 2 (13 positions, 0.05 m
//! apart) × 65 headings (±32 × 0.1°) = 845 candidates.
//!
//! **Order (stable, written to `slam.toml`)**: heading-major, `index = h · P + p`.
//! - `h = 0 .. H−1` is the heading offset `(h − (H−1)/2) · heading_step` (most clockwise first);
//! - `p = 0 .. P−1` runs over the position offsets `(i, j) · position_step` sorted by `j` (map y)
//!   then `i` (map x), both ascending. Offsets are along the **map axes** (x east, y north of the
//!   map frame), not the robot's: the candidate space is that of the grid, as in PML-SLAM.

use crate::config::{CandidateConfig, PositionLayout};

#[derive(Clone, Debug, PartialEq)]
pub struct CandidateSet {
    /// Position offsets in position steps, in candidate order.
    pub offsets: Vec<(i32, i32)>,
    pub position_step_m: f64,
    pub heading_count: usize,
    pub heading_step_rad: f64,
}

impl CandidateSet {
    /// The fine set of a (validated) config.
    pub fn new(cfg: &CandidateConfig) -> CandidateSet {
        CandidateSet::from_layout(
            cfg.layout,
            cfg.radius as i32,
            cfg.position_step_m,
            cfg.heading_count as usize,
            cfg.heading_step_deg.to_radians(),
        )
    }

    pub fn from_layout(
        layout: PositionLayout,
        radius: i32,
        position_step_m: f64,
        heading_count: usize,
        heading_step_rad: f64,
    ) -> CandidateSet {
        let mut offsets = Vec::new();
        for j in -radius..=radius {
            for i in -radius..=radius {
                let keep = match layout {
                    PositionLayout::Diamond => i.abs() + j.abs() <= radius,
                    PositionLayout::Square => true,
                };
                if keep {
                    offsets.push((i, j));
                }
            }
        }
        CandidateSet { offsets, position_step_m, heading_count, heading_step_rad }
    }

    pub fn position_count(&self) -> usize {
        self.offsets.len()
    }

    /// Number of candidates, `H · P`.
    pub fn len(&self) -> usize {
        self.heading_count * self.offsets.len()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Heading offset of heading index `h`, radians.
    pub fn heading_offset_rad(&self, h: usize) -> f64 {
        (h as f64 - ((self.heading_count - 1) / 2) as f64) * self.heading_step_rad
    }

    /// Index of (heading `h`, position `p`).
    pub fn index(&self, h: usize, p: usize) -> usize {
        h * self.offsets.len() + p
    }

    /// `(dx_m, dy_m, dtheta_rad)` of candidate `k` relative to the centre, map axes.
    pub fn offset(&self, k: usize) -> (f64, f64, f64) {
        let (h, p) = (k / self.offsets.len(), k % self.offsets.len());
        let (i, j) = self.offsets[p];
        (f64::from(i) * self.position_step_m, f64::from(j) * self.position_step_m, self.heading_offset_rad(h))
    }

    /// For mirror augmentation (DESIGN §6, y → −y, θ → −θ): `perm[k]` is the index of the
    /// candidate that `k` becomes in the mirrored world.
    pub fn mirror_permutation(&self) -> Vec<usize> {
        let h_last = self.heading_count - 1;
        (0..self.len())
            .map(|k| {
                let (h, p) = (k / self.offsets.len(), k % self.offsets.len());
                let (i, j) = self.offsets[p];
                let q = self.offsets.iter().position(|&o| o == (i, -j));
                assert!(q.is_some(), "layouts are symmetric in y");
                self.index(h_last - h, q.unwrap_or(p))
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_set_has_845_candidates_in_heading_major_order() {
        let set = CandidateSet::new(&CandidateConfig::default());
        assert_eq!(set.position_count(), 13);
        assert_eq!(set.len(), 845);
        assert_eq!(set.offsets[0], (0, -2));
        assert_eq!(set.offsets[6], (0, 0));
        assert_eq!(set.offsets[12], (0, 2));
        assert_eq!(&set.offsets[1..4], &[(-1, -1), (0, -1), (1, -1)]);
        // Candidate 0: most clockwise heading, southmost position.
        let (dx, dy, dth) = set.offset(0);
        assert!(dx.abs() < 1e-12 && (dy + 0.1).abs() < 1e-12 && (dth + 3.2f64.to_radians()).abs() < 1e-12);
        // The centre candidate is in the middle: h = 32, p = 6.
        assert_eq!(set.index(32, 6), 422);
        let (dx, dy, dth) = set.offset(422);
        assert!(dx.abs() < 1e-12 && dy.abs() < 1e-12 && dth.abs() < 1e-12);
        let (dx, _, dth) = set.offset(set.index(33, 7));
        assert!((dx - 0.05).abs() < 1e-12 && (dth - 0.1f64.to_radians()).abs() < 1e-12);
    }

    #[test]
    fn mirror_permutation_is_an_involution_that_flips_y_and_heading() {
        let set = CandidateSet::new(&CandidateConfig::default());
        let perm = set.mirror_permutation();
        for k in 0..set.len() {
            assert_eq!(perm[perm[k]], k);
            let (a, b) = (set.offset(k), set.offset(perm[k]));
            assert!((a.0 - b.0).abs() < 1e-12 && (a.1 + b.1).abs() < 1e-12 && (a.2 + b.2).abs() < 1e-12);
        }
    }
}
