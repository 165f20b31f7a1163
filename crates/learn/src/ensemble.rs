//! The paper's Ensemble MLP (section IV-A): ξ perceptrons `[I × λ × O]`, each from its own seed,
//! its own bootstrap sample of the fitting frames and its own validation tracks for early
//! stopping (docs/design.md §6). The prediction is the members' mean; their spread is the uncertainty.
//!
//! Members train in parallel (rayon) but each depends only on its own derived seed, so the
//! result is identical for any thread count.

use crate::mlp::{Mlp, MlpShape};
use crate::optim::{self, MemberReport, OptimConfig};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use slamcorr_geom::SplitMix64;

/// Ensemble settings.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EnsembleConfig {
    /// Hidden units λ (paper, Table VI: dS 4, ML 9, dSML 25).
    pub hidden: usize,
    /// Members ξ (paper: 5).
    pub members: usize,
    /// Draw each member's fitting rows with replacement (bootstrap); else use them all.
    pub bootstrap: bool,
    /// Fraction of the frames (whole groups) held out per member for early stopping.
    pub val_fraction: f64,
    pub optim: OptimConfig,
}

impl Default for EnsembleConfig {
    fn default() -> Self {
        EnsembleConfig { hidden: 4, members: 5, bootstrap: true, val_fraction: 0.15, optim: OptimConfig::default() }
    }
}

/// A trained ensemble.
#[derive(Clone, Debug, PartialEq)]
pub struct Ensemble {
    members: Vec<Mlp>,
    pub reports: Vec<MemberReport>,
    /// Every member's packed parameters back to back, for [`Ensemble::predict_members`].
    packed: Vec<f32>,
}

/// Picks whole groups for validation until `fraction` of the rows is reached (at least one
/// group, never all of them). Returns `(fit, val)` row lists, each sorted.
fn split_by_group(groups: &[u32], fraction: f64, rng: &mut SplitMix64) -> (Vec<u32>, Vec<u32>) {
    let n_groups = groups.iter().map(|g| *g as usize + 1).max().unwrap_or(0);
    let mut sizes = vec![0usize; n_groups];
    for g in groups {
        sizes[*g as usize] += 1;
    }
    let mut order: Vec<usize> = (0..n_groups).filter(|g| sizes[*g] > 0).collect();
    rng.shuffle(&mut order);
    let mut is_val = vec![false; n_groups];
    let target = (fraction * groups.len() as f64).ceil() as usize;
    let mut taken = 0;
    for &g in order.iter().take(order.len().saturating_sub(1)) {
        if taken >= target || fraction <= 0.0 {
            break;
        }
        is_val[g] = true;
        taken += sizes[g];
    }
    let (mut fit, mut val) = (Vec::new(), Vec::new());
    for (r, g) in groups.iter().enumerate() {
        if is_val[*g as usize] {
            val.push(r as u32);
        } else {
            fit.push(r as u32);
        }
    }
    (fit, val)
}

impl Ensemble {
    /// Trains on standardised inputs `x` (N × I) and targets `y` (N × O); `groups` gives each
    /// row's track (or block) for the validation split.
    pub(crate) fn fit(
        cfg: &EnsembleConfig,
        inputs: usize,
        outputs: usize,
        x: &[f32],
        y: &[f32],
        groups: &[u32],
        seed: u64,
    ) -> Ensemble {
        let shape = MlpShape { inputs, hidden: cfg.hidden, outputs };
        assert_eq!(x.len(), groups.len() * inputs);
        assert_eq!(y.len(), groups.len() * outputs);
        let results: Vec<(Mlp, MemberReport)> = (0..cfg.members)
            .into_par_iter()
            .map(|m| {
                let mut rng = SplitMix64::derive(seed, m as u64);
                let (fit, val) = split_by_group(groups, cfg.val_fraction, &mut rng);
                let fit = if cfg.bootstrap { (0..fit.len()).map(|_| fit[rng.below(fit.len())]).collect() } else { fit };
                let init = Mlp::init(shape, &mut rng);
                optim::train(init, optim::Rows { x, y, fit: &fit, val: &val }, &cfg.optim, &mut rng)
            })
            .collect();
        let (members, reports) = results.into_iter().unzip();
        Ensemble::new(members, reports)
    }

    /// An ensemble of trained members (at least one, all of one shape).
    pub fn new(members: Vec<Mlp>, reports: Vec<MemberReport>) -> Ensemble {
        assert!(!members.is_empty(), "an ensemble without members");
        assert!(members.iter().all(|m| m.shape == members[0].shape), "members of different shapes");
        let packed = members.iter().flat_map(|m| m.packed().iter().copied()).collect();
        Ensemble { members, reports, packed }
    }

    pub fn members(&self) -> &[Mlp] {
        &self.members
    }

    pub fn shape(&self) -> MlpShape {
        self.members[0].shape
    }

    /// Every member's standardised prediction of one standardised input row, member-major
    /// (`members × O` values into `out`).
    #[inline]
    pub fn predict_members(&self, x: &[f32], out: &mut [f32]) {
        self.members[0].packing().forward_many(&self.packed, x, out);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn split_keeps_groups_whole() {
        let groups: Vec<u32> = (0..100).map(|i| (i / 10) as u32).collect();
        let (fit, val) = split_by_group(&groups, 0.25, &mut SplitMix64::new(3));
        assert_eq!(fit.len() + val.len(), 100);
        assert_eq!(val.len(), 30, "three whole groups of ten reach 25 %");
        for v in &val {
            let g = groups[*v as usize];
            assert!(fit.iter().all(|f| groups[*f as usize] != g));
        }
        // one group only: nothing can be held out
        let (fit, val) = split_by_group(&[0; 5], 0.5, &mut SplitMix64::new(3));
        assert_eq!((fit.len(), val.len()), (5, 0));
    }

    #[test]
    fn members_differ_and_the_ensemble_is_reproducible() {
        let mut r = SplitMix64::new(2);
        let n = 400;
        let x: Vec<f32> = (0..n * 2).map(|_| (r.next_f64() * 2.0 - 1.0) as f32).collect();
        let y: Vec<f32> = x.chunks(2).flat_map(|v| [v[0] * v[1], v[0] - v[1]]).collect();
        let groups: Vec<u32> = (0..n as u32).map(|i| i / 50).collect();
        let cfg = EnsembleConfig {
            hidden: 5,
            members: 3,
            optim: OptimConfig { max_epochs: 30, ..Default::default() },
            ..Default::default()
        };
        let a = Ensemble::fit(&cfg, 2, 2, &x, &y, &groups, 42);
        let b = Ensemble::fit(&cfg, 2, 2, &x, &y, &groups, 42);
        assert_eq!(a, b);
        assert_ne!(a.members()[0].params(), a.members()[1].params());
        let c = Ensemble::fit(&cfg, 2, 2, &x, &y, &groups, 43);
        assert_ne!(a.members()[0].params(), c.members()[0].params());
    }
}
