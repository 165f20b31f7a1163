//! The candidate set and its order (docs/design.md §4.2): a layout of positions around the prediction
//! times a fan of headings; by default a diamond of Manhattan radius 2 (13 positions, 0.05 m
//! apart) × 65 headings (±32 × 0.1°) = 845 candidates.
//!
//! **Order (stable, written to `slam.toml`)**: heading-major, `index = h · P + p`.
//! - `h = 0 .. H−1` is the heading offset `(h − (H−1)/2) · heading_step` (most clockwise first);
//! - `p = 0 .. P−1` runs over the position offsets `(i, j) · position_step` sorted by `j` (map y)
//!   then `i` (map x), both ascending. Offsets are along the **map axes** (x east, y north of the
//!   map frame), not the robot's: the candidate space is that of the grid, as in PML-SLAM.

use crate::config::{CandidateConfig, PositionLayout};
use slamcorr_geom::CandidateLayout;

/// The fine set of a (validated) config.
pub fn layout(cfg: &CandidateConfig) -> CandidateLayout {
    lattice(
        cfg.layout,
        cfg.radius as i32,
        cfg.position_step_m,
        cfg.heading_count as usize,
        cfg.heading_step_deg.to_radians(),
    )
}

/// A diamond (`|i| + |j| ≤ radius`) or square of positions × `heading_count` headings, in the
/// order above.
pub fn lattice(
    shape: PositionLayout,
    radius: i32,
    position_step_m: f64,
    heading_count: usize,
    heading_step_rad: f64,
) -> CandidateLayout {
    let keep = |i: i32, j: i32| match shape {
        PositionLayout::Diamond => i.abs() + j.abs() <= radius,
        PositionLayout::Square => true,
    };
    CandidateLayout::lattice(radius, keep, position_step_m, heading_count, heading_step_rad)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_set_has_845_candidates_in_heading_major_order() {
        let set = layout(&CandidateConfig::default());
        assert_eq!(set, CandidateLayout::paper());
        assert_eq!(set.position_count(), 13);
        assert_eq!(set.len(), 845);
        assert_eq!(set.positions[0], [0, -2]);
        assert_eq!(set.positions[6], [0, 0]);
        assert_eq!(set.positions[12], [0, 2]);
        assert_eq!(&set.positions[1..4], &[[-1, -1], [0, -1], [1, -1]]);
        // Candidate 0: most clockwise heading, southmost position.
        let (dx, dy, dth) = set.offset(0);
        assert!(dx.abs() < 1e-12 && (dy + 0.1).abs() < 1e-12 && (dth + 3.2f64.to_radians()).abs() < 1e-12);
        // The centre candidate is in the middle: h = 32, p = 6.
        assert_eq!(set.index(6, 32), 422);
        let (dx, dy, dth) = set.offset(422);
        assert!(dx.abs() < 1e-12 && dy.abs() < 1e-12 && dth.abs() < 1e-12);
        let (dx, _, dth) = set.offset(set.index(7, 33));
        assert!((dx - 0.05).abs() < 1e-12 && (dth - 0.1f64.to_radians()).abs() < 1e-12);
    }

    #[test]
    fn squares_keep_every_position() {
        let set = lattice(PositionLayout::Square, 1, 0.05, 3, 0.01);
        assert_eq!(set.positions.len(), 9);
        assert_eq!(set.headings, vec![-1, 0, 1]);
    }
}
