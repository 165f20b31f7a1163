//! The candidate layout of a likelihood SLAM (DESIGN §4.2): which pose offset each of the
//! likelihood values belongs to. A model trained on likelihoods is only valid for the layout it
//! was trained with (the model file stores it and refuses any other), and mirror augmentation
//! (DESIGN §6) needs the mirrored candidate order.

use crate::{Error, Result};
use serde::{Deserialize, Serialize};

/// Index order of the candidates.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum CandidateOrder {
    /// `index = heading · positions + position`.
    HeadingMajor,
    /// `index = position · headings + heading`.
    PositionMajor,
}

/// Candidate offsets from the predicted pose, in steps of `position_step_m` and
/// `heading_step_rad`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CandidateLayout {
    /// `(dx, dy)` of each position, in position steps, in index order.
    pub positions: Vec<[i32; 2]>,
    /// Heading offsets in heading steps, in index order.
    pub headings: Vec<i32>,
    pub position_step_m: f64,
    pub heading_step_rad: f64,
    pub order: CandidateOrder,
}

impl CandidateLayout {
    /// The paper's 13 × 65 = 845 candidates: the diamond of Manhattan radius 2 (positions sorted
    /// by `dx`, then `dy`), headings −32..=32 steps of 0.1°, 0.05 m, heading-major.
    pub fn paper() -> CandidateLayout {
        let mut positions = Vec::new();
        for dx in -2i32..=2 {
            for dy in -2i32..=2 {
                if dx.abs() + dy.abs() <= 2 {
                    positions.push([dx, dy]);
                }
            }
        }
        CandidateLayout {
            positions,
            headings: (-32..=32).collect(),
            position_step_m: 0.05,
            heading_step_rad: 0.1f64.to_radians(),
            order: CandidateOrder::HeadingMajor,
        }
    }

    pub fn len(&self) -> usize {
        self.positions.len() * self.headings.len()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    fn index(&self, p: usize, h: usize) -> usize {
        match self.order {
            CandidateOrder::HeadingMajor => h * self.positions.len() + p,
            CandidateOrder::PositionMajor => p * self.headings.len() + h,
        }
    }

    /// `perm[i]` = index of the mirror image (`dy → −dy`, `dθ → −dθ`) of candidate `i`. Fails
    /// when the layout is not symmetric.
    pub fn mirror_permutation(&self) -> Result<Vec<usize>> {
        let mut perm = vec![0usize; self.len()];
        for (p, pos) in self.positions.iter().enumerate() {
            let mp = self
                .positions
                .iter()
                .position(|q| *q == [pos[0], -pos[1]])
                .ok_or_else(|| Error::Config(format!("candidate layout is not mirror-symmetric: no position {:?}", [pos[0], -pos[1]])))?;
            for (h, head) in self.headings.iter().enumerate() {
                let mh = self
                    .headings
                    .iter()
                    .position(|g| *g == -head)
                    .ok_or_else(|| Error::Config(format!("candidate layout is not mirror-symmetric: no heading {}", -head)))?;
                perm[self.index(p, h)] = self.index(mp, mh);
            }
        }
        Ok(perm)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_layout_and_its_mirror() {
        let l = CandidateLayout::paper();
        assert_eq!(l.positions.len(), 13);
        assert_eq!(l.len(), 845);
        let perm = l.mirror_permutation().unwrap();
        // an involution that fixes the centre candidate (0, 0, 0)
        assert!(perm.iter().enumerate().all(|(i, &j)| perm[j] == i));
        let centre = 32 * 13 + 6;
        assert_eq!(l.positions[6], [0, 0]);
        assert_eq!(perm[centre], centre);
        // (dx=-2,dy=0) at heading +1 step ↦ (-2, 0) at heading −1 step
        assert_eq!(l.positions[0], [-2, 0]);
        assert_eq!(perm[33 * 13], 31 * 13);
        let asym = CandidateLayout { positions: vec![[0, 0], [0, 1]], ..l };
        assert!(asym.mirror_permutation().is_err());
    }
}
