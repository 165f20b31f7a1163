//! The out-of-fold shrinkage gain: ~1 when the error is a function of the inputs that every
//! track shares, ~0 when the "error" is noise the inputs cannot predict, and never outside [0, 1].

mod common;

use common::Rng;
use slamcorr_geom::Pose2;
use slamcorr_learn::*;

/// A curvy drive whose estimate errs by `e_x` along track per frame. `learnable`: a smooth speed
/// profile and an error that is a fixed function of the speed (3 % of its offset from 1 m a
/// frame), which every track shares. Otherwise an error of the same size drawn independently
/// each frame, and the speed drawn independently each frame too: the raw displacements (the dS
/// inputs, `v − e_x`) then cannot tell the error from the motion. (With a smooth speed they
/// could: a displacement off its neighbours' trend is the error, and a well-fitted model
/// learns exactly that, so the "noise" would be learnable.)
fn track(seed: u64, frames: usize, learnable: bool) -> TrainTrack {
    let mut r = Rng::new(seed);
    let (mut gt, mut est) = (vec![Pose2::identity()], vec![Pose2::identity()]);
    for t in 1..frames {
        let v = if learnable { 1.0 + 0.4 * (t as f64 / 30.0 + seed as f64).sin() } else { 0.6 + 0.8 * r.next_f64() };
        let delta = Pose2::new(v, 0.0, 0.01 * (t as f64 / 50.0).cos());
        let e_x = if learnable { 0.03 * (v - 1.0) } else { 0.012 * (r.next_f64() - 0.5) };
        let e_theta = 1e-4 * (r.next_f64() - 0.5);
        gt.push(gt[t - 1].compose(&delta));
        est.push(est[t - 1].compose(&delta.compose(&Pose2::new(e_x, 0.0, e_theta).inverse())));
    }
    TrainTrack { name: format!("t{seed}"), reference: gt, estimate: est, likelihoods: None }
}

fn gain(learnable: bool) -> Vec<f64> {
    let tracks: Vec<TrainTrack> = (0..4).map(|s| track(s, 500, learnable)).collect();
    let mut cfg = TrainConfig { guard: DriftGuard::OFF, ..Default::default() };
    cfg.ensemble.optim.max_epochs = 40;
    let model = Trainer::new(cfg).unwrap().fit(&tracks).unwrap();
    println!("learnable {learnable}: gain {:?}", model.gain);
    assert!(model.gain.iter().all(|g| (0.0..=1.0).contains(g)), "{:?}", model.gain);
    model.gain
}

#[test]
fn gain_is_near_one_for_a_learnable_error_and_near_zero_for_noise() {
    let learnable = gain(true);
    assert!(learnable[0] > 0.8, "learnable along-track error: gain {learnable:?}");
    let noise = gain(false);
    assert!(noise[0] < 0.3, "unpredictable along-track noise: gain {noise:?}");
}

#[test]
fn shrink_off_keeps_gain_one_and_one_track_cannot_be_held_out() {
    let tracks: Vec<TrainTrack> = (0..2).map(|s| track(s, 300, false)).collect();
    let mut cfg = TrainConfig::default();
    cfg.ensemble.optim.max_epochs = 5;
    cfg.shrink = Shrink::Off;
    assert_eq!(Trainer::new(cfg.clone()).unwrap().fit(&tracks).unwrap().gain, vec![1.0, 1.0]);
    cfg.shrink = Shrink::default();
    assert_eq!(
        Trainer::new(cfg).unwrap().fit(&tracks[..1]).unwrap().gain,
        vec![1.0, 1.0],
        "one track: nothing to hold out"
    );
}
