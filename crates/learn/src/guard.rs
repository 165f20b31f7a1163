//! Drift guard: keeps the correction's low-frequency content from integrating into drift
//! (docs/design.md §7.2; the paper's own caveat, its Fig. 6(a)).
//!
//! Why it is needed: the corrected trajectory integrates `δ'_t = δ̂_t ⊕ ε̂_t` (paper eq. 3), so a
//! heading correction with a mean `b` rad/frame turns the path by `b · N` after N frames and moves
//! it sideways by ~`b · N² · d / 2` (d metres a frame). The KITTI segment metric (100–800 m) sees
//! exactly that integral. A per-frame model learns the frame errors' *oscillation* well (what
//! the dS inputs can explain), but its mean over hundreds of frames reflects the training
//! tracks' bias (turn balance, speed profile), which does not transfer: the scikit-learn
//! prototype's 3e-5 rad/frame made KITTI t_err 14–100 % worse while cutting per-frame RMSE.
//!
//! Remedy (a causal high-pass of the applied correction, per component): with
//! `m_t = m_{t−1} + α (p_t − m_{t−1})`, `α = 1/τ`, apply `c_t = p_t − m_{t−1}`. Then
//! `Σ_{t≤T} c_t = (m_T − m_0) / α`: the integrated correction stays bounded by `τ · max|p|`,
//! it can never grow with the track length, while frequencies above ~1/τ pass unchanged.
//! `m_0` is the training-set mean prediction, so the filter starts settled. [`Filter::Center`]
//! only subtracts that constant (a zero-mean constraint on the training set), the weaker remedy.
//!
//! The guard is part of the model (stored in the file), applied identically online and offline.
//! Its time constant is data-dependent: τ 5/3 frames was chosen on KITTI (its dS corrections'
//! low frequencies do not transfer); on the simulated protocol the ML corrections' slow part
//! does, and τ 5/3 throws most of it away. Model selection ([`crate::select()`]) therefore picks
//! the guard too, from [`crate::guard_ladder`], as the best CV score among the guards whose
//! corrected held-out tracks drift no more than the raw ones.

use serde::{Deserialize, Serialize};

/// What happens to one predicted component before it is applied.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum Filter {
    /// Applied as predicted.
    Off,
    /// Not applied at all (the component is left to the SLAM).
    Zero,
    /// Minus the training-set mean prediction.
    Center,
    /// Causal high-pass with time constant `frames` (see the module doc).
    HighPass { frames: f64 },
}

/// Filters for the along-track (`ε.x`, and `ε.y` for 3 outputs) and the heading component.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct DriftGuard {
    pub lin: Filter,
    pub rot: Filter,
}

impl Default for DriftGuard {
    /// The measured default (BENCHMARKS.md, "learn"; chosen by leave-one-sequence-out
    /// cross-validation on KITTI 00–07): along-track high-passed with τ = 5 frames, heading with
    /// τ = 3 frames.
    fn default() -> Self {
        DriftGuard { lin: Filter::HighPass { frames: 5.0 }, rot: Filter::HighPass { frames: 3.0 } }
    }
}

impl DriftGuard {
    pub const OFF: DriftGuard = DriftGuard { lin: Filter::Off, rot: Filter::Off };

    pub fn validate(&self) -> Result<(), String> {
        for f in [self.lin, self.rot] {
            if let Filter::HighPass { frames } = f {
                if !(frames.is_finite() && frames >= 1.0) {
                    return Err(format!("high-pass time constant must be ≥ 1 frame, got {frames}"));
                }
            }
        }
        Ok(())
    }

    /// The filter of output `i` of `n` (the last output is the heading).
    pub fn filter(&self, i: usize, n: usize) -> Filter {
        if i + 1 == n {
            self.rot
        } else {
            self.lin
        }
    }
}

/// Running state of the guard: one low-pass value per output.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct GuardState {
    low: Vec<f64>,
}

impl GuardState {
    /// Starts at the training-set mean prediction.
    pub(crate) fn new(train_mean_prediction: &[f64]) -> Self {
        GuardState { low: train_mean_prediction.to_vec() }
    }

    /// Turns the prediction `pred` into the applied correction, in place.
    #[inline]
    pub(crate) fn apply(&mut self, guard: &DriftGuard, train_mean: &[f64], pred: &mut [f64]) {
        let n = pred.len();
        for i in 0..n {
            match guard.filter(i, n) {
                Filter::Off => {}
                Filter::Zero => pred[i] = 0.0,
                Filter::Center => pred[i] -= train_mean[i],
                Filter::HighPass { frames } => {
                    let p = pred[i];
                    pred[i] = p - self.low[i];
                    self.low[i] += (p - self.low[i]) / frames;
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn high_pass_bounds_the_integral_of_a_biased_correction() {
        // A prediction = constant bias 3e-5 plus an oscillation: over 5000 frames the raw sum is
        // 0.15 rad; the high-passed sum stays below τ · |bias − m_0| and the oscillation passes.
        let guard = DriftGuard { lin: Filter::Off, rot: Filter::HighPass { frames: 100.0 } };
        let mut st = GuardState::new(&[0.0, 0.0]);
        let (mut raw_sum, mut sum, mut osc_err) = (0.0, 0.0, 0f64);
        for t in 0..5000 {
            let osc = if t % 2 == 0 { 1e-3 } else { -1e-3 };
            let mut p = [0.5, 3e-5 + osc];
            st.apply(&guard, &[0.0, 0.0], &mut p);
            assert_eq!(p[0], 0.5, "lin untouched");
            raw_sum += 3e-5 + osc;
            sum += p[1];
            if t > 1000 {
                osc_err = osc_err.max((p[1] - osc).abs());
            }
        }
        assert!((raw_sum - 0.15f64).abs() < 1e-9);
        assert!(sum.abs() <= 100.0 * 3e-5 + 1e-3 + 1e-12, "integrated correction {sum}");
        assert!(osc_err < 2e-5, "the oscillation passes almost unchanged: {osc_err}");
    }

    #[test]
    fn center_subtracts_the_training_mean() {
        let guard = DriftGuard { lin: Filter::Center, rot: Filter::Off };
        let mut st = GuardState::new(&[0.1, 0.2]);
        let mut p = [0.3, 0.3];
        st.apply(&guard, &[0.1, 0.2], &mut p);
        assert!((p[0] - 0.2).abs() < 1e-15 && p[1] == 0.3);
        assert!(DriftGuard { lin: Filter::HighPass { frames: 0.5 }, rot: Filter::Off }.validate().is_err());
    }
}
