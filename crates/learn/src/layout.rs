//! The candidate layout of the SLAM's likelihoods as the models see it (docs/design.md §4.2): the type
//! itself is [`slamcorr_geom::CandidateLayout`], shared with the SLAM and the run directory; a
//! model trained on likelihoods is only valid for the layout it was trained with (the model file
//! stores it and refuses any other), mirror augmentation (docs/design.md §6) needs the mirrored candidate
//! order, and ML features in the vehicle's axes ([`crate::features::MlAxes`]) need its quarter
//! turns ([`QuarterTurns`]).

use crate::{Error, Result};
pub use slamcorr_geom::{CandidateLayout, CandidateOrder};

impl From<slamcorr_geom::NotSymmetric> for Error {
    fn from(e: slamcorr_geom::NotSymmetric) -> Error {
        Error::Config(e.to_string())
    }
}

/// The four quarter turns of a layout's positions (headings unchanged), for the ML features in
/// the vehicle's axes ([`crate::features::MlAxes::Vehicle`]): the SLAM's position offsets are
/// along the map axes, the predicted error along the vehicle's; turning a frame's distribution
/// by the quarter turn nearest to its heading puts the along-track direction on `+dx` (within
/// ±45°). A turn of a lattice that is closed under quarter turns (the paper's diamond) is an
/// exact permutation of the candidates: no interpolation, no lost mass.
#[derive(Clone, Debug, PartialEq)]
pub struct QuarterTurns {
    /// `perms[q][i]`: where candidate `i` goes under `q` clockwise quarter turns of the offsets
    /// (`(dx, dy) → (dy, −dx)` once).
    perms: [Vec<u32>; 4],
}

impl QuarterTurns {
    /// Fails when the positions are not closed under a quarter turn.
    pub fn new(layout: &CandidateLayout) -> Result<QuarterTurns> {
        let mut perms: [Vec<u32>; 4] = Default::default();
        for (q, perm) in perms.iter_mut().enumerate() {
            *perm = vec![0; layout.len()];
            for (p, &[x, y]) in layout.positions.iter().enumerate() {
                let turned = match q {
                    0 => [x, y],
                    1 => [y, -x],
                    2 => [-x, -y],
                    _ => [-y, x],
                };
                let tp = layout
                    .positions
                    .iter()
                    .position(|o| *o == turned)
                    .ok_or_else(|| Error::Config(format!("candidate layout is not closed under quarter turns: no position {turned:?} (vehicle-axes ML features need it)")))?;
                for h in 0..layout.headings.len() {
                    perm[layout.index(p, h)] = layout.index(tp, h) as u32;
                }
            }
        }
        Ok(QuarterTurns { perms })
    }

    /// The quarter turns that bring heading `theta` (rad, map frame) nearest to `+dx`:
    /// `round(theta / 90°) mod 4`.
    pub fn quarter(theta: f64) -> usize {
        ((theta / std::f64::consts::FRAC_PI_2).round() as i64).rem_euclid(4) as usize
    }

    /// Writes `src` (a frame's distribution, map axes) turned into the axes of a vehicle heading
    /// `theta` into `dst` (same length).
    pub fn apply(&self, theta: f64, src: &[f32], dst: &mut [f32]) {
        for (&to, &v) in self.perm(theta).iter().zip(src) {
            dst[to as usize] = v;
        }
    }

    /// The permutation of heading `theta`: candidate `i` goes to `perm[i]`.
    pub fn perm(&self, theta: f64) -> &[u32] {
        &self.perms[Self::quarter(theta)]
    }

    /// The permutations of 0, 1, 2 and 3 quarter turns ([`QuarterTurns::quarter`] picks one).
    pub fn perms(&self) -> &[Vec<u32>; 4] {
        &self.perms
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
        // the SLAM's order (`slamcorr_slam::candidates`): sorted by dy, then dx
        assert_eq!(&l.positions[..4], &[[0, -2], [-1, -1], [0, -1], [1, -1]]);
        // (dx=0,dy=−2) at heading +1 step ↦ (0, 2), the last position, at heading −1 step
        assert_eq!(l.positions[12], [0, 2]);
        assert_eq!(perm[33 * 13], 31 * 13 + 12);
        let asym = CandidateLayout { positions: vec![[0, 0], [0, 1]], ..l };
        assert!(asym.mirror_permutation().is_err());
        assert!(QuarterTurns::new(&asym).is_err());
    }

    #[test]
    fn quarter_turns_put_the_heading_on_plus_dx() {
        let l = CandidateLayout::paper();
        let turns = QuarterTurns::new(&l).unwrap();
        let at = |pos: [i32; 2], h: usize| l.index(l.positions.iter().position(|p| *p == pos).unwrap(), h);
        // All mass at 2 steps north (map +dy), heading offset index 40: for a vehicle heading
        // north (90°) that is 2 steps ahead (+dx), for one heading south 2 steps behind, for one
        // heading east 2 steps to its left (+dy), for one heading west to its right.
        let mut src = vec![0f32; l.len()];
        src[at([0, 2], 40)] = 1.0;
        let mut dst = vec![0f32; l.len()];
        for (deg, expect) in [
            (90.0, [2, 0]),
            (-90.0, [-2, 0]),
            (10.0, [0, 2]),
            (181.0, [0, -2]),
            (-170.0, [0, -2]),
            (44.0, [0, 2]),
            (46.0, [2, 0]),
        ] {
            turns.apply(f64::to_radians(deg), &src, &mut dst);
            assert_eq!(dst[at(expect, 40)], 1.0, "heading {deg}°");
            assert_eq!(dst.iter().sum::<f32>(), 1.0);
        }
        assert_eq!(QuarterTurns::quarter(0.0), 0);
        assert_eq!(QuarterTurns::quarter(std::f64::consts::PI), 2);
    }
}
