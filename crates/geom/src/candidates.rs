//! The candidate layout of a likelihood SLAM (docs/design.md §4.2): which pose offset from the predicted
//! pose each value of a frame's likelihood distribution belongs to. One type for the SLAM that
//! scores the candidates (`slamcorr-slam`), the run directory that stores their distributions
//! (`slamcorr-io`, `slam.toml`) and the models that learn from them (`slamcorr-learn`: a model is
//! valid only for the layout it was trained on, mirror augmentation needs the mirrored order).
//!
//! Offsets are whole steps: positions `(dx, dy)` in steps of `position_step_m` along the **map
//! axes** (x east, y north of the map frame, not the robot's), headings in steps of
//! `heading_step_rad`. The index of candidate (position `p`, heading `h`) is given by the order:
//! heading-major `k = h · P + p` (what the SLAM writes) or position-major `k = p · H + h`.

use serde::{Deserialize, Serialize};

/// Index order of the candidates.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum CandidateOrder {
    /// `index = heading · positions + position`.
    HeadingMajor,
    /// `index = position · headings + heading`.
    PositionMajor,
}

/// Candidate offsets from the predicted pose, in steps of `position_step_m` and `heading_step_rad`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CandidateLayout {
    /// `[dx, dy]` of each position, in position steps along the map axes, in index order.
    pub positions: Vec<[i32; 2]>,
    /// Heading offsets in heading steps, in index order.
    pub headings: Vec<i32>,
    pub position_step_m: f64,
    pub heading_step_rad: f64,
    pub order: CandidateOrder,
}

/// A layout that lacks the mirror image of one of its candidates.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct NotSymmetric(pub String);

impl std::fmt::Display for NotSymmetric {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "candidate layout is not mirror-symmetric: {}", self.0)
    }
}

impl std::error::Error for NotSymmetric {}

impl CandidateLayout {
    /// Positions within `radius` steps of the centre (`keep(dx, dy)` decides which: a diamond
    /// `|dx| + |dy| ≤ r`, a square), sorted by `dy` then `dx`, both ascending; headings
    /// `−(H−1)/2 ..` for `heading_count = H`, most clockwise first; heading-major.
    pub fn lattice(
        radius: i32,
        keep: impl Fn(i32, i32) -> bool,
        position_step_m: f64,
        heading_count: usize,
        heading_step_rad: f64,
    ) -> CandidateLayout {
        let mut positions = Vec::new();
        for dy in -radius..=radius {
            for dx in -radius..=radius {
                if keep(dx, dy) {
                    positions.push([dx, dy]);
                }
            }
        }
        let first = -(heading_count.saturating_sub(1) as i32 / 2);
        CandidateLayout {
            positions,
            headings: (0..heading_count as i32).map(|h| first + h).collect(),
            position_step_m,
            heading_step_rad,
            order: CandidateOrder::HeadingMajor,
        }
    }

    /// The paper's 13 × 65 = 845 candidates: the diamond of Manhattan radius 2, 0.05 m apart, ×
    /// headings −32..=32 steps of 0.1°, heading-major.
    pub fn paper() -> CandidateLayout {
        CandidateLayout::lattice(2, |dx, dy| dx.abs() + dy.abs() <= 2, 0.05, 65, 0.1f64.to_radians())
    }

    /// Number of candidates, `P · H`.
    pub fn len(&self) -> usize {
        self.positions.len() * self.headings.len()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    pub fn position_count(&self) -> usize {
        self.positions.len()
    }

    pub fn heading_count(&self) -> usize {
        self.headings.len()
    }

    /// Index of (position `p`, heading `h`).
    pub fn index(&self, p: usize, h: usize) -> usize {
        match self.order {
            CandidateOrder::HeadingMajor => h * self.positions.len() + p,
            CandidateOrder::PositionMajor => p * self.headings.len() + h,
        }
    }

    /// (position, heading) of candidate `k`.
    pub fn split(&self, k: usize) -> (usize, usize) {
        match self.order {
            CandidateOrder::HeadingMajor => (k % self.positions.len(), k / self.positions.len()),
            CandidateOrder::PositionMajor => (k / self.headings.len(), k % self.headings.len()),
        }
    }

    /// Heading offset of heading index `h`, radians.
    pub fn heading_offset_rad(&self, h: usize) -> f64 {
        f64::from(self.headings[h]) * self.heading_step_rad
    }

    /// `(dx_m, dy_m, dtheta_rad)` of candidate `k` from the centre, map axes.
    pub fn offset(&self, k: usize) -> (f64, f64, f64) {
        let (p, h) = self.split(k);
        let [dx, dy] = self.positions[p];
        (f64::from(dx) * self.position_step_m, f64::from(dy) * self.position_step_m, self.heading_offset_rad(h))
    }

    /// For mirror augmentation (docs/design.md §6, y → −y, θ → −θ): `perm[k]` is the index of the
    /// candidate that `k` becomes in the mirrored world. Fails when the layout is not symmetric.
    pub fn mirror_permutation(&self) -> Result<Vec<usize>, NotSymmetric> {
        let mut perm = vec![0usize; self.len()];
        for (p, &[dx, dy]) in self.positions.iter().enumerate() {
            let mp = self
                .positions
                .iter()
                .position(|q| *q == [dx, -dy])
                .ok_or_else(|| NotSymmetric(format!("no position {:?}", [dx, -dy])))?;
            for (h, &head) in self.headings.iter().enumerate() {
                let mh = self
                    .headings
                    .iter()
                    .position(|g| *g == -head)
                    .ok_or_else(|| NotSymmetric(format!("no heading {}", -head)))?;
                perm[self.index(p, h)] = self.index(mp, mh);
            }
        }
        Ok(perm)
    }
}

/// One likelihood distribution per frame over the candidates of a [`CandidateLayout`]:
/// `frames × candidates` values, row-major (frame `t` is `values[t · candidates ..]`).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Likelihoods {
    pub candidates: usize,
    pub values: Vec<f32>,
}

impl Likelihoods {
    pub fn frames(&self) -> usize {
        self.values.len() / self.candidates.max(1)
    }

    /// The distribution of frame `t`.
    pub fn row(&self, t: usize) -> &[f32] {
        &self.values[t * self.candidates..(t + 1) * self.candidates]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_layout_order_and_offsets() {
        let l = CandidateLayout::paper();
        assert_eq!((l.position_count(), l.heading_count(), l.len()), (13, 65, 845));
        // Sorted by dy, then dx: the order the SLAM writes.
        assert_eq!(l.positions[0], [0, -2]);
        assert_eq!(&l.positions[1..4], &[[-1, -1], [0, -1], [1, -1]]);
        assert_eq!(l.positions[6], [0, 0]);
        assert_eq!(l.positions[12], [0, 2]);
        // Candidate 0: most clockwise heading (−3.2°), southmost position (dy = −0.1 m).
        let (dx, dy, dth) = l.offset(0);
        assert!(dx.abs() < 1e-12 && (dy + 0.1).abs() < 1e-12 && (dth + 3.2f64.to_radians()).abs() < 1e-12);
        // The centre candidate is h = 32, p = 6: index 32 · 13 + 6.
        assert_eq!(l.index(6, 32), 422);
        assert_eq!(l.split(422), (6, 32));
        let (dx, dy, dth) = l.offset(422);
        assert!(dx.abs() < 1e-12 && dy.abs() < 1e-12 && dth.abs() < 1e-12);
        let (dx, _, dth) = l.offset(l.index(7, 33));
        assert!((dx - 0.05).abs() < 1e-12 && (dth - 0.1f64.to_radians()).abs() < 1e-12);
        let pm = CandidateLayout { order: CandidateOrder::PositionMajor, ..l.clone() };
        assert_eq!(pm.index(6, 32), 6 * 65 + 32);
        assert_eq!(pm.split(6 * 65 + 32), (6, 32));
    }

    #[test]
    fn mirror_is_an_involution_that_flips_y_and_heading() {
        let l = CandidateLayout::paper();
        let perm = l.mirror_permutation().unwrap();
        for k in 0..l.len() {
            assert_eq!(perm[perm[k]], k);
            let (a, b) = (l.offset(k), l.offset(perm[k]));
            assert!((a.0 - b.0).abs() < 1e-12 && (a.1 + b.1).abs() < 1e-12 && (a.2 + b.2).abs() < 1e-12);
        }
        // (dx = 0, dy = −2) at heading +1 step ↦ (0, 2), the last position, at heading −1 step.
        assert_eq!(perm[33 * 13], 31 * 13 + 12);
        let asym = CandidateLayout { positions: vec![[0, 0], [0, 1]], ..l };
        assert_eq!(asym.mirror_permutation().unwrap_err().0, "no position [0, -1]");
    }

    #[test]
    fn even_heading_counts_and_squares() {
        let l = CandidateLayout::lattice(1, |_, _| true, 0.1, 4, 0.01);
        assert_eq!(l.positions.len(), 9);
        assert_eq!(l.headings, vec![-1, 0, 1, 2]);
        assert!(l.mirror_permutation().is_err(), "heading +2 has no mirror image");
    }
}
